"""One sweep point, run where it is scheduled: run folder, analysis, results and provenance on disk.

:func:`run_point` is what a Dask worker (or the in-process executor) calls. Everything it
produces goes into the point's folder, which is an ordinary run folder (``warpdem analyze``,
``report`` and ``run --resume`` work on it) plus:

- ``point.json``: status (``running``, ``finished``, ``failed``), the result row of the sweep
  table, the errors of every attempt, provenance (warpdem and warp versions, config hashes,
  device, seed, host, Dask worker) and wall time [s]; written atomically;
- ``final_state.npz``: the final particle state as a ``particles.file`` (continuation chains);
- ``point.lock``: held (OS flock, released when the process dies) while a process works on
  the point, so that two workers never run the same point.

The return value is a small dict (name, status, folder): the scheduler holds no data.
"""

from __future__ import annotations

import copy
import json
import os
import platform
import socket
import sys
import time
import traceback
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from .records import FINAL_STATE, PointLock, read_record, write_record
#: Errors that a retry cannot change: the point is recorded failed at once.
_DETERMINISTIC = ("ConfigError", "ParticleInputError")


def _now():
    return datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def provenance(device=None, config=None, point_key=None, seed=None) -> dict:
    """Versions, hashes, device and host of a point (JSON-able)."""
    import warp

    from .._version import __version__
    from ..config import physics_hash

    worker = None
    try:
        from distributed import get_worker

        worker = get_worker().address
    except Exception:  # not on a Dask worker (in-process executor, or distributed absent)
        pass
    return {
        "warpdem_version": __version__, "warp_version": warp.__version__,
        "python_version": platform.python_version(), "numpy_version": np.__version__,
        "physics_hash": physics_hash(config) if config is not None else None,
        "point_hash": point_key, "device": device, "seed": seed,
        "particles_seed": (config.particles or {}).get("seed") if config is not None else None,
        "host": socket.gethostname(), "pid": os.getpid(), "dask_worker": worker,
        "cuda_visible_devices": os.environ.get("CUDA_VISIBLE_DEVICES"),
    }


def run_point(task: dict, previous: dict | None = None) -> dict:
    """Run (or resume, or skip) one point; returns {name, status, folder, skipped}.

    ``task``: name, folder (absolute), mapping (the config), key (Point.key), seed, device
    (None: the config's), retries, frames and from_cycle (analysis), continue_from (a chain point: start from
    ``previous``'s final state), busy_timeout [s] (wait for another process holding the point).
    Never raises for a failing point: the failure is recorded in point.json. A finished point
    whose analysis settings differ from the task's is analysed again, not run again.
    """
    folder = Path(task["folder"])
    folder.mkdir(parents=True, exist_ok=True)
    deadline = time.monotonic() + float(task.get("busy_timeout", 3600.0))
    while True:
        record = read_record(folder)
        if _ran(record, task) and _analysed_as(record, task):
            return _reply(task, record, skipped=True)
        try:
            lock = PointLock(folder)
            break
        except BlockingIOError:
            if time.monotonic() > deadline:
                return _reply(task, _fail(task, folder, [f"{_now()} the point stayed locked by another process "
                                                           f"for {task.get('busy_timeout')} s"], 0, 0.0))
            time.sleep(0.5)
    import logging

    runs = logging.getLogger("warpdem.run")  # the runs' INFO lines go to their log.txt, not the console
    propagate, runs.propagate = runs.propagate, False
    try:
        record = read_record(folder)  # the other process may have finished it meanwhile
        if _ran(record, task):
            if _analysed_as(record, task):
                return _reply(task, record, skipped=True)
            return _reply(task, _reanalyse(task, folder, record))
        return _reply(task, _attempts(task, folder, previous))
    finally:
        runs.propagate = propagate
        lock.release()


def analysis_settings(task) -> dict:
    """The analysis settings a point's result row was made with (kept in point.json)."""
    return {"frames": task.get("frames", "landing"), "from_cycle": float(task.get("from_cycle", 0.0))}


def _ran(record, task) -> bool:
    """Whether ``record`` is this point's, finished (its result may have other analysis settings)."""
    return bool(record) and record.get("status") == "finished" and record.get("point_hash") == task["key"]


def _analysed_as(record, task) -> bool:
    """Whether ``record``'s row was made with the task's analysis settings and the current analysis
    revision (``warpdem.analysis.revision``; records without one are revision 1)."""
    from ..analysis.revision import REVISION

    return record.get("analysis") == analysis_settings(task) and record.get("analysis_revision", 1) == REVISION


def _reanalyse(task, folder, record):
    """A finished point analysed again with the task's analysis settings (the run is not touched).

    If the new analysis fails, the point stays finished with its earlier row and settings, and
    ``reanalysis_error`` says why (the next rerun tries again)."""
    from ..analysis.revision import REVISION
    from ..analysis.run import analyze_run
    from ..config import SimulationConfig
    from .results import point_row

    settings = analysis_settings(task)
    try:
        analyze_run(folder, **settings)
        row = point_row(folder, SimulationConfig.from_mapping(copy.deepcopy(task["mapping"])), task)
    except Exception as exc:  # the run and its earlier result stay; record why the new analysis failed
        record = {**record, "reanalysis_error": f"{_now()} analysis with {settings}: {type(exc).__name__}: {exc}"}
        write_record(folder, record)
        return record
    row["wall_time"] = record.get("wall_time", row["wall_time"])
    record = {k: v for k, v in record.items() if k != "reanalysis_error"}
    record.update(row=row, analysis=settings, analysis_revision=REVISION, reanalysed_at=_now())
    write_record(folder, record)
    return record


def _reply(task, record, skipped=False):
    return {"name": task["name"], "status": record["status"], "folder": task["folder"], "skipped": skipped,
            "error": (record.get("errors") or [None])[-1] if record["status"] == "failed"
            else record.get("reanalysis_error")}


def _fail(task, folder, errors, attempts, wall):
    record = {"name": task["name"], "status": "failed", "point_hash": task["key"], "attempts": attempts,
              "errors": errors, "wall_time": wall, "finished_at": _now(), "params": task.get("params"),
              "row": None, "provenance": _safe_provenance(task)}
    write_record(folder, record)
    return record


def _safe_provenance(task, config=None, device=None):
    try:
        return provenance(device or task.get("device"), config, task["key"], task.get("seed"))
    except Exception as exc:  # provenance must never hide the point's own error
        return {"error": f"{type(exc).__name__}: {exc}"}


def _attempts(task, folder, previous):
    from ..config import SimulationConfig

    mapping = copy.deepcopy(task["mapping"])
    if task.get("continue_from"):
        ok = previous is not None and previous.get("status") == "finished"
        if not ok:
            why = (previous or {}).get("error") or "it did not finish"
            return _fail(task, folder, [f"{_now()} the previous point of the chain, {task['continue_from']}, "
                                        f"failed: {why}"], 0, 0.0)
    continuation = None
    started = _now()
    write_record(folder, {"name": task["name"], "status": "running", "point_hash": task["key"],
                          "started_at": started, "params": task.get("params"),
                          "provenance": _safe_provenance(task)})
    errors = []
    retries = int(task.get("retries", 1))
    total = 0.0
    for attempt in range(1, retries + 2):
        t0 = time.perf_counter()
        try:
            if task.get("continue_from"):
                continuation = _continue(task, folder, mapping, previous, continuation)
            config = SimulationConfig.from_mapping(mapping)
            device, resumed = _run_folder(folder, config, task.get("device"))
            from ..analysis.revision import REVISION
            from ..analysis.run import analyze_run

            analyze_run(folder, **analysis_settings(task))
            from .results import point_row

            row = point_row(folder, config, task)
            total += time.perf_counter() - t0
            row["wall_time"] = total
            record = {"name": task["name"], "status": "finished", "point_hash": task["key"], "attempts": attempt,
                      "resumed": resumed, "errors": errors, "wall_time": total, "started_at": started,
                      "finished_at": _now(), "params": task.get("params"), "row": row, "analysis": analysis_settings(task),
                      "analysis_revision": REVISION,
                      "continuation": continuation,
                      "provenance": _safe_provenance(task, config, device)}
            write_record(folder, record)
            return record
        except Exception as exc:  # recorded; retried unless deterministic
            total += time.perf_counter() - t0
            tb = traceback.extract_tb(exc.__traceback__)
            where = f" ({Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
            errors.append(f"{_now()} attempt {attempt}: {type(exc).__name__}: {exc}{where}")
            if type(exc).__name__ in _DETERMINISTIC:
                break
    return _fail(task, folder, errors, attempt, total)


def _continue(task, folder, mapping, previous, done):
    """particles.file = this point's initial_state.npz, made once from the previous point's final state.

    A resumed point keeps the initial_state.npz it started from (its physics hash names it).
    """
    from .continuation import prepare
    from .records import INITIAL_STATE

    path = folder / INITIAL_STATE
    if done is None:
        if path.exists() and (folder / "checkpoint.npz").exists():
            with np.load(path) as z:
                shift = float(z["max_shift"]) if "max_shift" in z.files else float("nan")
        else:
            _, shift = prepare(previous["folder"], folder, mapping)
        done = {"from": task["continue_from"], "max_shift": shift, "max_shift_unit": "m"}
    mapping["particles"] = {"file": str(path)}
    return done


def _run_folder(folder: Path, config, device):
    """Run the point's run folder to its end: fresh, resumed from its checkpoint, or already done.

    Returns (device actually used, whether it resumed). Writes final_state.npz.
    """
    from ..budget import run_steps
    from ..checkpoint import read_meta
    from ..driver import Run

    ckpt = folder / "checkpoint.npz"
    resumed = False
    if ckpt.exists():
        meta = read_meta(ckpt)
        steps = run_steps(config, meta["dt"])
        if steps is not None and meta["step"] >= steps:  # ran to its end; killed before its record
            if not (folder / FINAL_STATE).exists():
                _state_from_folder(folder)
            return device or config.device or "unknown (finished by an earlier process)", False
        run = Run.resume(folder, device=device, quiet=True)
        resumed = True
    else:
        run = Run(config, folder, device=device, quiet=True)
    used = str(run.sim.device)
    result = run.execute()
    _write_state(folder, result.state)
    return used, resumed


def _write_state(folder: Path, state: dict):
    """final_state.npz in the particles.file format (container frame, SI)."""
    tmp = folder / (FINAL_STATE + ".tmp.npz")
    np.savez(tmp, positions=state["position"], diameters=state["diameter"], velocities=state["velocity"],
             angular_velocities=state["angular_velocity"], species=state["species"])
    os.replace(tmp, folder / FINAL_STATE)


def _state_from_folder(folder: Path):
    """final_state.npz from the end checkpoint (state) and the trajectory (diameters, species)."""
    from ..h5md import Trajectory

    with np.load(folder / "checkpoint.npz") as ck, Trajectory(folder) as traj:
        # the checkpoint holds device order (spatial reordering, format 4): back to the user's order
        ids = ck["particle_ids"] if "particle_ids" in ck else np.arange(ck["position"].shape[0])
        state = {"diameter": traj.diameter, "species": traj.species}
        for key in ("position", "velocity", "angular_velocity"):
            values = ck[key]
            state[key] = np.empty_like(values)
            state[key][ids] = values
    _write_state(folder, state)


if __name__ == "__main__":  # pragma: no cover - debugging aid: python -m warpdem.sweep.worker TASK.json
    print(run_point(json.loads(Path(sys.argv[1]).read_text())))
