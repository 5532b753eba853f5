"""The sweep driver: plan the points, hand them to an executor, show progress, write the results.

The driver holds no results: each worker writes its point folder (``points/<name>/``) and the
driver reads them back at the end (:mod:`warpdem.sweep.results`). Killing the driver therefore
loses nothing finished; the same command again skips finished points (point.json ``finished``
with the same point hash), resumes checkpointed ones (``Run.resume``) and reruns the rest
(failed points included).

Sweep folder::

    SWEEP_DIR/sweep.yaml          the sweep file as given (a rerun must not change the points)
    SWEEP_DIR/plan.json           the points: name, parameters, seed, hash, chain predecessor
    SWEEP_DIR/points/<name>/      one run folder per point (+ point.json, final_state.npz)
    SWEEP_DIR/results*.csv, results.h5, pattern_map.png, wavelength_vs_frequency.png, fits.json
"""

from __future__ import annotations

import logging
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ..errors import ConfigError
from .spec import Sweep, layer_depth
from .worker import read_record, run_point, write_record

log = logging.getLogger("warpdem.sweep")


@dataclass
class SweepResult:
    """What a sweep produced: the folder, the rows of both tables, counts and the figures."""

    folder: Path
    rows: list
    aggregated: list
    finished: int
    failed: int
    skipped: int
    figures: list
    wall_time: float


def tasks_of(sweep: Sweep, out: Path, device=None, busy_timeout=3600.0) -> list[dict]:
    """The task dicts that :func:`warpdem.sweep.worker.run_point` takes, in run order."""
    tasks = []
    for p in sweep.points:
        try:
            h = layer_depth(p.mapping)
        except ConfigError:
            h = None
        tasks.append({
            "name": p.name, "folder": str((out / "points" / p.name).resolve()), "mapping": p.mapping, "key": p.key,
            "seed": p.seed, "params": p.params, "branch": p.branch, "device": device or sweep.device,
            "retries": sweep.retries, "frames": sweep.frames, "from_cycle": sweep.from_cycle, "continue_from": p.previous, "layer_depth": h,
            "busy_timeout": busy_timeout,
        })
    return tasks


def _check_folder(sweep: Sweep, out: Path):
    """Refuse a sweep folder whose points were run with other parameters."""
    for p in sweep.points:
        record = read_record(out / "points" / p.name)
        if record and record.get("point_hash") not in (None, p.key):
            raise ConfigError(f"{out / 'points' / p.name} holds a point of another sweep (its config differs from "
                              f"this sweep file's): choose another --out or remove that folder")


def _write_plan(sweep: Sweep, out: Path):
    from .. import jsonio

    out.mkdir(parents=True, exist_ok=True)
    if sweep.source:
        (out / "sweep.yaml").write_text(sweep.source, encoding="utf-8")
    plan = [{"name": p.name, "params": p.params, "seed": p.seed, "key": p.key, "previous": p.previous,
             "branch": p.branch} for p in sweep.points]
    (out / "plan.json").write_text(jsonio.dumps({"sweep": sweep.name, "axes": sweep.axes, "points": plan}, indent=1))


class _Progress:
    """Points done / running / failed with an ETA: a tqdm bar when tqdm is there, else log lines."""

    def __init__(self, total, quiet=False, dashboard=None):
        self.total, self.done, self.failed, self.skipped = total, 0, 0, 0
        self.start = time.perf_counter()
        self.bar = None
        self.quiet = quiet
        if dashboard and not quiet:
            print(f"Dask dashboard: {dashboard}", file=sys.stderr)
        if not quiet:
            try:
                from tqdm import tqdm

                self.bar = tqdm(total=total, unit="point", file=sys.stderr, dynamic_ncols=True, smoothing=0)
            except ImportError:
                pass

    def update(self, reply, running=None):
        self.done += 1
        self.failed += reply["status"] == "failed"
        self.skipped += bool(reply.get("skipped"))
        if self.quiet:
            return
        if self.bar is not None:
            post = {"failed": self.failed, "skipped": self.skipped}
            if running is not None:
                post["running"] = running
            self.bar.set_postfix(post, refresh=False)
            self.bar.update(1)
        else:
            rate = (time.perf_counter() - self.start) / self.done
            log.info("%d/%d points (%d failed, %d skipped), ETA %.0f s: %s %s", self.done, self.total, self.failed,
                     self.skipped, rate * (self.total - self.done), reply["name"], reply["status"])
        if reply["status"] == "failed" or reply.get("error"):
            what = "failed" if reply["status"] == "failed" else "kept its earlier result; its new analysis failed"
            msg = f"point {reply['name']} {what}: {reply.get('error')}"
            (self.bar.write(msg, file=sys.stderr) if self.bar is not None else log.warning(msg))

    def close(self):
        if self.bar is not None:
            self.bar.close()


def run_sweep(sweep: Sweep, out, *, client=None, device=None, quiet=False, write=True,
              busy_timeout=3600.0, on_reply=None) -> SweepResult:
    """Run every point of ``sweep`` into ``out``: in this process (``client=None``) or on a Dask client.

    ``device`` overrides the points' device (None: the sweep file's ``device``, else each
    config's). ``on_reply(reply)`` is called as each point ends (tests, tools).
    """
    out = Path(out)
    _check_folder(sweep, out)
    _write_plan(sweep, out)
    tasks = tasks_of(sweep, out, device=device, busy_timeout=busy_timeout)
    t0 = time.perf_counter()
    progress = _Progress(len(tasks), quiet=quiet, dashboard=_dashboard(client))
    try:
        if client is None:
            _in_process(tasks, progress, on_reply)
        else:
            _on_dask(client, tasks, progress, on_reply)
    finally:
        progress.close()
    from .results import write_results

    res = write_results(out, sweep) if write else {"rows": [], "aggregated": [], "figures": []}
    return SweepResult(folder=out, rows=res["rows"], aggregated=res["aggregated"],
                       finished=sum(r["status"] == "finished" for r in res["rows"]),
                       failed=sum(r["status"] == "failed" for r in res["rows"]), skipped=progress.skipped,
                       figures=res["figures"], wall_time=time.perf_counter() - t0)


def _dashboard(client):
    """The Dask dashboard's address (it needs bokeh), or a note on how to get one; None in-process."""
    if client is None:
        return None
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return "none (the dashboard needs bokeh: python3 -m pip install 'bokeh>=3.1')"
    return getattr(client, "dashboard_link", None)


def _in_process(tasks, progress, on_reply):
    replies = {}
    for task in tasks:
        previous = replies.get(task["continue_from"]) if task["continue_from"] else None
        reply = run_point(task, previous)
        replies[task["name"]] = reply
        progress.update(reply)
        if on_reply:
            on_reply(reply)


def _on_dask(client, tasks, progress, on_reply):
    from distributed import as_completed

    futures, by_future = {}, {}
    for task in tasks:
        previous = futures.get(task["continue_from"]) if task["continue_from"] else None
        # pure=False: a rerun is a new task; a chain point waits for its predecessor's future
        fut = client.submit(run_point, task, previous, key=f"point-{task['name']}-{time.time_ns()}", pure=False)
        futures[task["name"]] = fut
        by_future[fut.key] = task
    for fut in as_completed(list(futures.values())):
        task = by_future[fut.key]
        try:
            reply = fut.result()
        except Exception as exc:  # the task itself was lost (worker killed too often, cluster gone)
            error = f"{type(exc).__name__}: {exc}"
            record = read_record(task["folder"]) or {}
            status = "finished" if record.get("status") == "finished" else "failed"
            if status == "failed":  # recorded by the driver: no worker could
                write_record(task["folder"], {"name": task["name"], "status": "failed", "point_hash": task["key"],
                                              "attempts": record.get("attempts", 0), "errors": [error],
                                              "wall_time": math.nan, "params": task["params"], "row": None})
            reply = {"name": task["name"], "status": status, "folder": task["folder"], "skipped": False,
                     "error": error}
        try:
            # tasks on workers, at most one per worker thread (the rest wait in the workers' queues)
            running = sum(min(len(v), client.nthreads().get(w, 1)) for w, v in client.processing().items())
        except Exception:
            running = None
        progress.update(reply, running=running)
        if on_reply:
            on_reply(reply)


def describe(sweep: Sweep) -> str:
    """A few lines on a sweep: points, axes, chains."""
    chains = {p.chain[0] for p in sweep.points if p.chain}
    lines = [f"sweep {sweep.name}: {len(sweep.points)} points, axes {', '.join(sweep.axes) or '(none)'}"
             + (f", {len(chains)} continuation chain(s)" if chains else "")]
    lines += [f"  {p.name}" for p in sweep.points[:5]]
    if len(sweep.points) > 5:
        lines.append(f"  ... ({len(sweep.points) - 5} more)")
    return "\n".join(lines)


def main(args) -> int:
    """``warpdem sweep SWEEP.yaml [--scheduler ADDRESS | --local-gpus N | --workers N | --slurm JOBS] [--out DIR]``."""
    from . import executors
    from .spec import load_sweep

    for flag in ("workers", "local_gpus", "slurm"):
        value = getattr(args, flag)
        if value is not None and value < 1:
            raise ConfigError(f"--{flag.replace('_', '-')} must be at least 1, got {value}")
    sweep = load_sweep(args.sweep)
    if args.job_script:
        print(executors.job_script(sweep.slurm))
        return 0
    out = Path(args.out) if args.out else Path("sweeps") / sweep.name
    if args.dry_run:
        print(describe(sweep))
        return 0
    device = args.device
    cluster = client = None
    if args.workers:
        cluster, client = executors.local_cpu(args.workers)
        device = device or "cpu"
    elif args.local_gpus:
        cluster, client = executors.local_gpu(args.local_gpus)
        device = device or "cuda:0"  # each worker sees only its own GPU
    elif args.scheduler:
        cluster, client = executors.connect(args.scheduler)
    elif args.slurm:
        cluster = executors.slurm_cluster(sweep.slurm)
        cluster.scale(jobs=args.slurm)
        from distributed import Client

        client = Client(cluster)
    if not args.quiet:
        print(describe(sweep).splitlines()[0] + f" -> {out}", file=sys.stderr)
    try:
        result = run_sweep(sweep, out, client=client, device=device, quiet=args.quiet)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    print(f"sweep finished: {result.finished} finished, {result.failed} failed ({result.skipped} already done) "
          f"in {result.wall_time:.1f} s: {out / 'results.csv'}")
    return 0 if result.failed == 0 else 1
