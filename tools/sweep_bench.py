#!/usr/bin/env python3
"""Overhead of the sweep machinery against running the points one by one (issue 14, "Measured").

On a GPU host (not run by the test suite)::

    python3 tools/sweep_bench.py --gpus 1 --points 4            # one GPU: local-GPU executor, 1 worker
    python3 tools/sweep_bench.py --gpus 2 --points 8 --cycles 3

It builds ``--points`` small points (a periodic cell of ``--spheres`` x ``--spheres`` x 7 spheres of
0.16 mm at 200 Hz, Gamma spread over 2.5-4.0) and times, on the same machine:

1. ``baseline``: each point one after the other with ``warpdem.run_case(..., run_dir=...)`` and
   ``analyze_run`` in this process (what a shell loop over ``warpdem run`` does, minus start-up);
2. ``in-process``: ``run_sweep`` without Dask;
3. ``local-gpu``: ``run_sweep`` on the local-GPU executor with ``--gpus`` workers (cluster start
   included in its total, and given separately).

It prints a Markdown table (wall time per point: median and range; total; overhead against the
baseline, for the local-GPU executor against baseline / gpus) for docs/performance.md, and writes
it with the raw numbers to ``OUT/sweep_bench.json``. ``--device cpu --gpus 0`` runs steps 1-2 on the
CPU (a smoke test of the script itself).
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import time
from pathlib import Path


def base_mapping(spheres: int, cycles: float, device: str) -> dict:
    d = 1.6e-4
    edge = spheres * d * 1.005
    return {
        "device": device,
        "container": {"size": [edge, edge, 40 * d], "periodic": [True, True], "lid": False},
        "vibration": {"gamma": 3.0, "frequency": 200.0},
        "particles": {"layers": [{"diameter": d, "count": 7, "species": 0}], "delta": 0.005, "jitter": 0.002,
                      "seed": 1},
        "time": {"cycles": cycles},
        "output": {"snapshots_per_cycle": 8, "observables_per_cycle": 32, "checkpoint_every_cycles": 1},
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=4)
    ap.add_argument("--gpus", type=int, default=1, help="local-GPU executor workers (0: skip it)")
    ap.add_argument("--spheres", type=int, default=40, help="spheres along each edge of the cell (x 7 layers)")
    ap.add_argument("--cycles", type=float, default=2.0)
    ap.add_argument("--device", default="cuda:0")
    ap.add_argument("--out", default="sweep_bench")
    args = ap.parse_args(argv)

    import warpdem
    from warpdem.analysis.run import analyze_run
    from warpdem.sweep import expand, run_sweep
    from warpdem.sweep.executors import local_gpu

    out = Path(args.out)
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    gammas = [round(2.5 + 1.5 * k / max(args.points - 1, 1), 4) for k in range(args.points)]
    data = {"name": "bench", "base": base_mapping(args.spheres, args.cycles, args.device),
            "axes": {"vibration.gamma": gammas}, "retries": 0}
    sweep = expand(data)
    n = 7 * args.spheres**2
    print(f"{args.points} points of {n} particles, {args.cycles:g} cycles at 200 Hz, device {args.device}",
          file=sys.stderr)

    # warm-up: compile/load the kernels once so that no variant pays for it
    warm = dict(sweep.points[0].mapping, time={"cycles": 0.01}, name="warmup")
    warpdem.run_case(warm, device=args.device)

    results = {}
    per_point = []
    t0 = time.perf_counter()
    for p in sweep.points:
        t = time.perf_counter()
        warpdem.run_case(p.mapping, device=args.device, run_dir=out / "baseline" / p.name, analyze=False)
        analyze_run(out / "baseline" / p.name)
        per_point.append(time.perf_counter() - t)
    results["baseline"] = {"total": time.perf_counter() - t0, "per_point": per_point}

    res = run_sweep(sweep, out / "inprocess", device=args.device, quiet=True)
    results["in-process"] = {"total": res.wall_time, "per_point": [r["wall_time"] for r in res.rows]}

    if args.gpus:
        t = time.perf_counter()
        cluster, client = local_gpu(args.gpus, dashboard=None)
        start = time.perf_counter() - t
        try:
            res = run_sweep(sweep, out / "localgpu", client=client, device="cuda:0", quiet=True)
        finally:
            client.close()
            cluster.close()
        results["local-gpu"] = {"total": res.wall_time + start, "cluster_start": start, "workers": args.gpus,
                                "per_point": [r["wall_time"] for r in res.rows],
}

    base = results["baseline"]["total"]
    lines = ["| executor | points | wall per point [s] (median, min-max) | total [s] | overhead |",
             "|---|---|---|---|---|"]
    for name, r in results.items():
        pp = r["per_point"]
        ideal = base / r.get("workers", 1)
        over = "-" if name == "baseline" else f"{100 * (r['total'] - ideal) / ideal:+.1f}% vs baseline" + (
            f"/{r['workers']}" if r.get("workers", 1) > 1 else "")
        extra = f" (cluster start {r['cluster_start']:.1f} s)" if "cluster_start" in r else ""
        lines.append(f"| {name} | {len(pp)} | {statistics.median(pp):.2f} ({min(pp):.2f}-{max(pp):.2f}) | "
                     f"{r['total']:.1f}{extra} | {over} |")
    table = "\n".join(lines)
    print(table)
    (out / "sweep_bench.json").write_text(json.dumps({"args": vars(args), "particles": n, "results": results,
                                                       "table": table}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
