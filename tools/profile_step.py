"""Per-kernel profile of one vibrated step: where the step's time goes, kernel by kernel.

    python tools/profile_step.py --device cuda:0 --cases mono binary [--steps 200] [--json FILE]

Builds each case as ``warpdem bench`` does (``warpdem.bench.build``), settles it for ``--settle``
seconds, runs ``--warmup`` vibrated steps, then launches ``--steps`` steps kernel by kernel (no
graph) under Warp's CUDA-event timing (``wp.timing_begin(cuda_filter=wp.TIMING_KERNEL)``) and
prints, per kernel, the GPU time per step [us] and its share of the summed kernel time. The last
line times the same number of steps replayed from the captured graph, for the step time without
launch overhead. Works with any tree that has ``Simulation.integrator.launch_step`` (the
architecture of December 2026 onwards), so an old and a new tree can be profiled in one session.
"""

from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict

import warp as wp

wp.config.log_level = wp.LOG_WARNING

from warpdem.bench import build, default_edge  # noqa: E402


def profile(case: str, edge: float, device: str, settle: float, warmup: int, steps: int) -> dict:
    """Per-kernel GPU time of ``steps`` vibrated steps (dict: case, n, kernels {name: us/step}, graph_us)."""
    sim = build(case, edge, device, use_graph=True)
    if settle > 0:
        sim.settle(settle, damping_rate=3000.0)
    sim.step(warmup)
    wp.synchronize_device(sim.device)
    integrator = sim.integrator
    stats = sim._no_stats  # noqa: SLF001 - the disabled statistics record the step passes when stats are off
    drive = sim._drive  # noqa: SLF001
    wp.timing_begin(cuda_filter=wp.TIMING_KERNEL)
    for _ in range(steps):
        integrator.launch_step(drive=drive, damping_rate=0.0, stats=stats)
    results = wp.timing_end()
    per_kernel = defaultdict(float)
    launches = defaultdict(int)
    for r in results:
        name = r.name.split("forward kernel ")[-1].split(" ")[0] if "kernel" in r.name else r.name
        per_kernel[name] += r.elapsed * 1e3 / steps  # ms -> us per step
        launches[name] += 1
    wp.synchronize_device(sim.device)
    t0 = time.perf_counter()
    sim.step(steps)
    wp.synchronize_device(sim.device)
    graph_us = (time.perf_counter() - t0) / steps * 1e6
    return {"case": case, "n": sim.n, "steps": steps, "kernels": dict(per_kernel),
            "launches_per_step": {k: v / steps for k, v in launches.items()}, "graph_us_per_step": graph_us,
            "rebuilds": sim.neighbor_rebuilds, "uses_graph": sim.uses_graph}


def print_profile(p: dict):
    total = sum(p["kernels"].values())
    print(f"\n{p['case']}: {p['n']} particles, {p['steps']} steps kernel by kernel")
    if total == 0:
        print("no kernel timings (Warp times kernels with CUDA events: CUDA devices only)")
    print(f"{'kernel':40s} {'us/step':>9s} {'share':>7s} {'launches/step':>14s}")
    for name, us in sorted(p["kernels"].items(), key=lambda kv: -kv[1]):
        print(f"{name:40s} {us:9.2f} {us / max(total, 1e-30):7.1%} {p['launches_per_step'][name]:14.2f}")
    print(f"{'sum of kernel times':40s} {total:9.2f}")
    rate = p["n"] / (p["graph_us_per_step"] * 1e-6)
    print(f"graph replay: {p['graph_us_per_step']:.2f} us/step = {rate:.3e} particle-steps/s "
          f"(graph: {p['uses_graph']})")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cuda:0")
    parser.add_argument("--cases", nargs="+", default=["mono", "binary"])
    parser.add_argument("--edge", type=float, default=None, help="box edge [m] (default: the case's own, bench.default_edge)")
    parser.add_argument("--settle", type=float, default=2.0e-3, help="settling time [s]")
    parser.add_argument("--warmup", type=int, default=500)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    out = []
    for case in args.cases:
        p = profile(case, args.edge or default_edge(case), args.device, args.settle, args.warmup, args.steps)
        print_profile(p)
        out.append(p)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
