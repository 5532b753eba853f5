"""Runs: a config, a list of operations (:mod:`warpdem.operations`), in memory or in a run folder.

:func:`run_case` is the headless entry point (sweeps, notebooks)::

    result = warpdem.run_case({"vibration": {...}, "particles": {...}, "time": {"cycles": 2}},
                              device="cuda:0")
    result.observables["com_height"], result.landings, result.frames.positions, result.state

In memory (``run_dir=None``) nothing touches the disk: frames, observables, landings and
statistics come back in the :class:`RunResult`. With a ``run_dir`` the same operations also
write the run folder: ``config.yaml`` (the resolved config that is running, with its history),
``log.txt``, ``trajectory.h5md`` (H5MD, :mod:`warpdem.h5md`; ``trajectory.xdmf`` for ParaView),
``frames/`` (its segments) and ``checkpoint.npz``, held by a folder lock
(:mod:`warpdem.rundir`). ``warpdem run`` is a thin caller of :class:`Run`.

Each run logs to a logger of its own (``warpdem.run.<name>.<k>``, propagating to ``warpdem``
for the console); a run folder's ``log.txt`` is a handler of that logger only, so two runs in
one process never write into each other's logs.
"""

from __future__ import annotations

import itertools
import logging
import math
import shutil
import sys
import time as _time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .budget import preflight, run_steps
from .checkpoint import CheckpointError, history_precision, load_checkpoint, read_meta, save_checkpoint
from .config import SimulationConfig, physics_hash, resolved_mapping
from .errors import ConfigError
from .h5md import PHASE, TrajectoryWriter, atomic_write_text
from .jsonio import jsonable
from .operations import LandingSnapshots, Observables, StatisticsSeries, default_operations
from .rundir import FolderLock, clear_unfinished, config_text, history_entry, history_of
from .simulation import Simulation
from .stats import StatisticsRecorder
from .yaml_loader import parse_yaml

log = logging.getLogger("warpdem")
_RUN_IDS = itertools.count()

#: Layout of the driver's part of a checkpoint (``extra``): 1 = fixed keys (observables,
#: detector, statistics_rows), 2 = one state per operation. Version 1 still loads.
DRIVER_STATE_FORMAT = 2


class Progress:
    """Progress of a run: a one-line bar on a terminal; otherwise log lines (a log file, a batch job).

    Off a terminal (and always in ``log.txt``) the first line comes at once, then one every
    ``step_percent`` of the run (the run loop stops at those steps: :meth:`next_step`), or
    sooner when an operation's step comes after ``max_interval`` seconds.
    """

    def __init__(self, total_steps, n, period, logger, quiet=False, step_percent=5.0, max_interval=300.0):
        self.total, self.n, self.period, self.log = total_steps, n, period, logger
        self.step_percent, self.max_interval = step_percent, max_interval
        # quiet: no bar; the log lines still reach log.txt (the console handler drops INFO)
        self.tty = sys.stderr.isatty() and not quiet
        self.start = _time.perf_counter()
        self.last = -math.inf
        self.start_step = None
        self.next_percent = 0.0
        self.last_frac = None
        self.closed = False

    def update(self, sim, force=False):
        now = _time.perf_counter()
        if self.start_step is None:
            self.start_step = sim.steps
        frac = min(sim.steps / max(self.total, 1), 1.0)
        if self.tty:
            due = now - self.last >= 0.5
        else:
            due = 100 * frac >= self.next_percent or now - self.last >= self.max_interval
        if not (due or force) or (force and frac == self.last_frac):
            return
        self.last, self.last_frac = now, frac
        self.next_percent = (math.floor(100 * frac / self.step_percent) + 1) * self.step_percent
        done = sim.steps - self.start_step
        rate = done / max(now - self.start, 1e-9)
        eta = f"{(self.total - sim.steps) / rate:7.0f} s" if rate > 0 else "      - s"
        cycle = sim.time / self.period if math.isfinite(self.period) else 0.0
        text = (f"t = {sim.time:.5f} s  cycle {cycle:7.2f}  {rate:9.3g} steps/s  {rate * self.n:9.3g} "
                f"particle-steps/s  ETA {eta}")
        if self.tty:
            bar = "#" * int(30 * frac) + "-" * (30 - int(30 * frac))
            sys.stderr.write(f"\r[{bar}] {100 * frac:5.1f}%  {text}")
            sys.stderr.flush()
        else:
            self.log.info("%5.1f%%  %s", 100 * frac, text)

    def next_step(self, now: int) -> int:
        """The next step at which a progress line is due (the run stops there too): every step_percent."""
        return max(now + 1, math.ceil(self.next_percent / 100.0 * self.total))

    def close(self):
        if self.tty and not self.closed:
            sys.stderr.write("\n")
        self.closed = True


# ---------------------------------------------------------------- results
@dataclass
class Frames:
    """Frames kept in memory: step, time [s], kind (0 phase, 1 landing), drive phase, positions [m]."""

    step: list = field(default_factory=list)
    time: list = field(default_factory=list)
    kind: list = field(default_factory=list)
    phase: list = field(default_factory=list)
    positions: list = field(default_factory=list)  # (N, 3) float64 arrays, container frame, wrapped

    def write_frame(self, *, step, time, kind, phase, position, **_):
        self.step.append(int(step))
        self.time.append(float(time))
        self.kind.append(int(kind))
        self.phase.append(float(phase))
        self.positions.append(np.array(position, dtype=np.float64))


@dataclass
class RunResult:
    """What a run produced, as numpy data (SI units).

    observables: name -> array, with "step" and "time" (operations.OBSERVABLE_UNITS);
    landings: [{"step", "time" [s], "phase"}]; statistics: name -> array (warpdem.stats units) or
    None; frames: the frames (in memory runs only, else None: read them from run_dir);
    state: Simulation.state() at the end; log: the run's log lines; summary: the pattern
    analysis of the landings (warpdem.analysis.run.analyze_frames; ``run_case(analyze=True)``),
    else None.
    """

    config: SimulationConfig
    steps: int
    time: float
    observables: dict
    landings: list
    statistics: dict | None
    frames: Frames | None
    state: dict
    run_dir: Path | None
    log: list
    summary: dict | None = None


class _ListHandler(logging.Handler):
    def __init__(self):
        super().__init__(logging.INFO)
        self.lines: list[str] = []

    def emit(self, record):
        self.lines.append(record.getMessage())


# ---------------------------------------------------------------- the run
class Run:
    """One run of a config: in memory (``run_dir=None``) or in a run folder; ``execute()`` runs it.

    In a folder, nothing but the folder lock (``.lock``) is written before the run is known to
    start: the config is checked for what a run needs (run length, device, memory,
    :func:`warpdem.budget.preflight`) and the particles are built first. ``Run.resume(folder)``
    continues a folder's run from its last checkpoint.

    Args:
        operations: the list to walk; default :func:`warpdem.operations.default_operations`.
    """

    def __init__(self, config: SimulationConfig, run_dir=None, *, device=None, quiet=False, operations=None,
                 _resume=None):
        self.config = config if isinstance(config, SimulationConfig) else SimulationConfig.from_mapping(config)
        config = self.config
        self.run_dir = None if run_dir is None else Path(run_dir)
        self.quiet = quiet
        self.log = logging.getLogger(f"warpdem.run.{config.name}.{next(_RUN_IDS)}")
        self.log.setLevel(logging.INFO)
        self._memory_log = _ListHandler()
        self.log.addHandler(self._memory_log)
        device = device or config.device
        self._lock = None
        created = _first_missing(self.run_dir) if self.run_dir is not None else None
        try:
            if self.run_dir is not None:
                if self.run_dir.exists() and not self.run_dir.is_dir():
                    raise ConfigError(f"--out {self.run_dir} is a file, not a folder")
                try:
                    self.run_dir.mkdir(parents=True, exist_ok=True)
                except OSError as exc:
                    raise ConfigError(f"cannot create the run folder {self.run_dir}: {exc.strerror}") from None
                self._lock = _resume["lock"] if _resume else FolderLock(self.run_dir)
                if not _resume and (self.run_dir / "checkpoint.npz").exists():
                    raise CheckpointError(
                        f"{self.run_dir} already holds a run; use --resume {self.run_dir} or another --out")
            _, particles = preflight(config, device)  # the particles are built (and checked) once
            self.sim = Simulation(config, device=device, statistics=config.statistics, _particles=particles)
            removed = clear_unfinished(self.run_dir) if self.run_dir is not None and not _resume else []
        except BaseException:
            if self._lock is not None:
                self._lock.release(discard=not _resume)  # a rejected run leaves nothing behind
            if created is not None and self.run_dir.is_dir() and not any(self.run_dir.iterdir()):
                shutil.rmtree(created, ignore_errors=True)  # the folders this call created, if still empty
            self.log.removeHandler(self._memory_log)
            raise
        sim = self.sim
        self.period = config.vibration.period
        self.total_steps = run_steps(config, sim.dt)
        self.steps_per_cycle = self.period / sim.dt if math.isfinite(self.period) else math.inf
        recorder = StatisticsRecorder(sim.statistics) if sim.statistics is not None else None
        self.operations = operations if operations is not None else default_operations(
            config, self.steps_per_cycle, statistics_recorder=recorder, checkpoints=self.run_dir is not None)
        self.writer = None
        self.frames = Frames()
        self._log_handler = None
        if self.run_dir is not None:
            self._open_folder(_resume, removed)
        self.log.info("run %s: %d particles, dt %.4g s, %d steps (%s steps/cycle), device %s", config.name, sim.n,
                      sim.dt, self.total_steps, f"{self.steps_per_cycle:.0f}", sim.device)

    def _open_folder(self, resume, removed):
        config, sim = self.config, self.sim
        if not resume:
            history = [history_entry("started", 0, device=str(sim.device))]
        else:
            history = resume["history"] + [history_entry("resumed", resume["step"], resume["overrides"],
                                                         device=str(sim.device))]
        mapping = resolved_mapping(config)
        mapping["device"] = str(sim.device)  # the device that runs it (a --device override included)
        self.config_text = config_text(mapping, history)
        atomic_write_text(self.run_dir / "config.yaml", self.config_text)
        self._log_handler = logging.FileHandler(self.run_dir / "log.txt", mode="a" if resume else "w")
        self._log_handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
        self._log_handler.setLevel(logging.INFO)
        self.log.addHandler(self._log_handler)
        if removed:
            self.log.info("removed %s left by a run that never reached a checkpoint", ", ".join(removed))
        self.writer = TrajectoryWriter(
            self.run_dir, diameter=sim.diameters, species=sim.species,
            box_edges=config.box.lengths, periodic=(*config.box.periodic, False),
            config_yaml=self.config_text, compression=config.output.compression,
            velocities=config.output.velocities,
        )

    # ---------------------------------------------------------------- resume
    @classmethod
    def resume(cls, run_dir, *, device=None, quiet=False, overrides=()):
        """Continue the run in ``run_dir`` from its last checkpoint.

        ``overrides`` may change only non-physics keys (output, device, time.cycles/duration);
        ``config.yaml`` then records the config that runs, with the resume in its history.
        """
        from .config import apply_override

        run_dir = Path(run_dir)
        if not run_dir.is_dir():
            raise CheckpointError(f"run folder not found: {run_dir}")
        lock = FolderLock(run_dir)
        try:
            ckpt = run_dir / "checkpoint.npz"
            if not ckpt.exists():
                raise CheckpointError(
                    f"no checkpoint in {run_dir}: the run stopped before its first checkpoint and cannot be "
                    f"resumed; run it again with the same command (warpdem run CONFIG --out {run_dir})")
            text = _read_config_text(run_dir / "config.yaml")
            mapping = parse_yaml(text, str(run_dir / "config.yaml"))
            if not isinstance(mapping, dict):
                raise ConfigError(f"{run_dir / 'config.yaml'} is damaged: not a mapping of sections")
            meta = read_meta(ckpt)
            if "precision" not in mapping:  # a folder from before the key: its history was stored as recorded
                mapping["precision"] = {"history": history_precision(meta)}
            for assignment in overrides:
                apply_override(mapping, assignment)
            config = SimulationConfig.from_mapping(mapping)
            if config.precision.history != history_precision(meta):
                raise CheckpointError(
                    f"refusing to resume {run_dir}: its checkpoint stores the contact history in "
                    f"{history_precision(meta)}, the config asks for {config.precision.history} (precision.history "
                    f"is part of the physics and cannot change at a resume)")
            if meta["physics_hash"] != physics_hash(config):
                raise CheckpointError(
                    f"refusing to resume {run_dir}: the physics config differs from the checkpoint's "
                    f"(only output, device, name, statistics and the run length may change)"
                )
            if config.statistics and not meta.get("statistics"):
                raise ConfigError(f"{run_dir} ran without statistics; they cannot be switched on at a resume "
                                  f"(their sums would miss the cycles before it): start a new run with "
                                  f"statistics: true")
            steps = run_steps(config, meta["dt"])
            if steps is not None and steps <= meta["step"]:
                raise ConfigError(f"{run_dir} is already at step {meta['step']} of the {steps} that "
                                  f"{'the overrides ask for' if overrides else 'its config asks for'}: "
                                  f"nothing to run; raise time.cycles or time.duration with --set")
        except BaseException:
            lock.release()
            raise
        resume = {"lock": lock, "history": history_of(text), "step": meta["step"], "overrides": list(overrides)}
        run = cls(config, run_dir, device=device, quiet=quiet, _resume=resume)
        meta = load_checkpoint(run.sim, ckpt)
        extra = meta["extra"]
        run.writer.discard_uncommitted(extra["segments"])
        run.restore_operations(extra)
        run.log.info("resumed %s at step %d (t = %.6g s)%s", run_dir, run.sim.steps, run.sim.time,
                     "".join(f" --set {o}" for o in overrides))
        return run

    def restore_operations(self, extra):
        """Load the operations' states from a checkpoint's driver part (format 1 or 2)."""
        states = extra.get("operations")
        if extra.get("format", 1) < 2:  # format 1: fixed keys
            states = {"observables": {"series": extra["observables"]},
                      "landing": {"detector": extra["detector"], "landings": []},
                      "statistics": {"rows": extra.get("statistics_rows", [])}}
        elif extra["format"] > DRIVER_STATE_FORMAT:
            raise CheckpointError(f"the checkpoint's driver state has format {extra['format']}, this warpdem "
                                  f"reads up to {DRIVER_STATE_FORMAT}: resume it with a newer warpdem")
        for op in self.operations:
            if op.name in states:
                op.load_state_dict(states[op.name])

    # ---------------------------------------------------------------- loop
    def execute(self) -> RunResult:
        """Run to the end of the run length; returns the results."""
        sim, cfg = self.sim, self.config
        try:
            if sim.steps == 0:
                if cfg.time.settle_time > 0:
                    self.log.info("settling %.4g s with damping %.4g 1/s", cfg.time.settle_time,
                                  cfg.time.settle_damping)
                    sim.settle(cfg.time.settle_time, damping_rate=cfg.time.settle_damping)
                self.write_frame(PHASE)  # the initial state
                for op in self.operations:
                    op.start(self)
            progress = Progress(self.total_steps, sim.n, self.period, self.log, quiet=self.quiet)
            progress.update(sim)  # a first line at once
            if self.total_steps <= sim.steps:
                raise ConfigError(f"the run length is {self.total_steps} steps: nothing to run (dt = {sim.dt:.3g} s)")
            while sim.steps < self.total_steps:
                target = min(min(op.trigger.next(sim.steps) for op in self.operations),
                             progress.next_step(sim.steps), self.total_steps)
                sim.step(target - sim.steps)
                for op in self.operations:
                    if op.trigger.due(sim.steps):
                        op.act(self)
                progress.update(sim)
            for op in self.operations:
                op.finish(self)
            progress.update(sim, force=True)
            progress.close()
            self.log.info("finished %s: %d steps, t = %.6g s", cfg.name, sim.steps, sim.time)
        except KeyboardInterrupt:
            where = f"; resume with warpdem run --resume {self.run_dir}" if self.run_dir is not None else ""
            self.log.info("interrupted at step %d (t = %.6g s)%s", sim.steps, sim.time, where)
            raise
        finally:
            self.close()
        return self.result()

    def close(self):
        """Release the folder (trajectory writer, log file, lock); idempotent."""
        if self.writer is not None:
            self.writer.close()
        if self._log_handler is not None:
            self.log.removeHandler(self._log_handler)
            self._log_handler.close()
            self._log_handler = None
        if self._lock is not None:
            self._lock.release()
        self.log.removeHandler(self._memory_log)  # the lines stay in self._memory_log.lines

    def result(self) -> RunResult:
        ops = {op.name: op for op in self.operations}
        observables = ops["observables"].arrays() if isinstance(ops.get("observables"), Observables) else {}
        landing = ops.get("landing")
        stats = ops.get("statistics")
        return RunResult(
            config=self.config, steps=self.sim.steps, time=self.sim.time, observables=observables,
            landings=list(landing.landings) if isinstance(landing, LandingSnapshots) else [],
            statistics=stats.recorder.series if isinstance(stats, StatisticsSeries) and stats.recorder.rows else None,
            frames=self.frames if self.writer is None else None, state=self.sim.state(), run_dir=self.run_dir,
            log=list(self._memory_log.lines),
        )

    # ---------------------------------------------------------------- sinks
    def phase(self) -> float:
        """Drive phase t / T mod 1 (0 at rest)."""
        return (self.sim.time / self.period) % 1.0 if math.isfinite(self.period) else 0.0

    def write_frame(self, kind: int):
        """A frame of the current state (kind: h5md.PHASE or h5md.LANDING) into the run's sink."""
        sim = self.sim
        s = sim.state()
        sink = self.writer if self.writer is not None else self.frames
        sink.write_frame(step=sim.steps, time=sim.time, kind=kind, phase=self.phase(), position=s["position"],
                         velocity=s["velocity"], angular_velocity=s["angular_velocity"])

    def checkpoint(self):
        """Checkpoint the run folder; then publish the trajectory (never ahead of the checkpoint)."""
        if self.writer is None:
            return
        self.writer.close_segment()
        extra = {"format": DRIVER_STATE_FORMAT, "segments": len(self.writer.segments),
                 "operations": {op.name: op.state_dict() for op in self.operations}}
        save_checkpoint(self.sim, self.run_dir / "checkpoint.npz", extra=jsonable(extra, nan_to_null=False))
        published = {}
        for op in self.operations:
            if hasattr(op, "for_writer"):
                published.update(op.for_writer())
        self.writer.publish(published)


def run_case(config, *, device=None, run_dir=None, operations=None, quiet=True, analyze=True) -> RunResult:
    """Run a config (SimulationConfig or mapping) to the end of its run length; returns a RunResult.

    ``run_dir=None`` (default) runs in memory; a folder gives the run folder of ``warpdem run``
    (and, with ``analyze``, its analysis/ folder). ``analyze``: put the pattern analysis of the
    landing frames in ``RunResult.summary`` (docs/analysis.md).
    """
    result = Run(config, run_dir, device=device, quiet=quiet, operations=operations).execute()
    if analyze:
        result.summary = _analyze(result)
    return result


def _analyze(result: RunResult) -> dict:
    import json

    from .analysis.run import analyze_frames, analyze_run

    if result.run_dir is not None:
        return json.loads((analyze_run(result.run_dir) / "summary.json").read_text())
    cfg, frames = result.config, result.frames
    info = {"diameter": result.state["diameter"], "species": result.state["species"],
            "edges": np.asarray(cfg.box.lengths), "periodic": tuple(cfg.box.periodic),
            "step": np.asarray(frames.step), "time": np.asarray(frames.time), "kind": np.asarray(frames.kind),
            "phase": np.asarray(frames.phase)}
    energy = None
    if result.statistics is not None:
        from .analysis.run import ENERGY_SERIES

        energy = {name: float(result.statistics[name][-1]) for name in ENERGY_SERIES if name in result.statistics}
    _, _, summary = analyze_frames(frames.positions, info, frequency=cfg.vibration.frequency, energy=energy)
    return summary


def _first_missing(path: Path) -> Path | None:
    """The outermost folder of ``path`` that does not exist yet (None if it all exists)."""
    missing = None
    for candidate in [path, *path.parents]:
        if candidate.exists():
            break
        missing = candidate
    return missing


def _read_config_text(path):
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise CheckpointError(f"{path} is missing: the run folder is incomplete and cannot be resumed") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ConfigError(f"{path} is damaged (not UTF-8 text); it cannot be resumed") from None
