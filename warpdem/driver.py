"""Run driver: one config, one run folder, resumable.

The run folder holds ``config.yaml`` (fully resolved), ``log.txt``, ``trajectory.h5md`` (H5MD,
see :mod:`warpdem.h5md`; ``trajectory.xdmf`` for ParaView), ``frames/`` (their segments) and
``checkpoint.npz``. Events, in steps of the vibration clock:

- phase snapshots: ``output.snapshots_per_cycle`` frames at phases j / P of every
  ``output.snapshot_every_cycles``-th cycle, at step round((c + j/P) T / dt);
- landing snapshots (``output.landing_snapshots``): the floor contacts are polled 256 times
  a cycle; a poll is airborne when they are <= 5% of the most seen in the last two cycles,
  and the layer has landed at the first poll with at least one floor contact after at least
  8 airborne polls (1/32 cycle), at most once per half cycle: a frame is written there. The
  airborne minimum ignores ragged take-offs, the half-cycle refractory time single grains
  that touch the floor during the flight;
- observables: ``output.observables_per_cycle`` samples a cycle of container displacement,
  drive phase, kinetic energies, centre-of-mass height, floor clearance (lowest particle
  bottom), floor contacts, and (with
  ``statistics: true``) the collision and energy series of :mod:`warpdem.stats`;
- checkpoints every ``output.checkpoint_every_cycles`` cycles and at the end; each one also
  publishes the frames and observables so far in ``trajectory.h5md``.
"""

from __future__ import annotations

import logging
import math
import shutil
import sys
import time as _time
from pathlib import Path

import numpy as np
import yaml

from .budget import preflight
from .checkpoint import CheckpointError, load_checkpoint, read_meta, save_checkpoint
from .config import SimulationConfig, physics_hash, resolved_mapping
from .errors import ConfigError
from .h5md import LANDING, PHASE, TrajectoryWriter, _atomic_write_text
from .rundir import FolderLock, clear_unfinished, config_text, history_entry, history_of
from .simulation import Simulation
from .yaml_loader import parse_yaml
from .stats import StatisticsRecorder, unit_of

log = logging.getLogger("warpdem")

LANDING_POLLS_PER_CYCLE = 256
LANDING_FRACTION = 0.05
OBSERVABLE_UNITS = {"container_displacement": "m", "drive_phase": "1", "kinetic_translational": "J",
                    "kinetic_rotational": "J", "com_height": "m", "floor_clearance": "m", "floor_contacts": "1"}


class LandingDetector:
    """Finds the instant the falling layer touches the floor again (see module docstring)."""

    def __init__(self, polls_per_cycle=LANDING_POLLS_PER_CYCLE, fraction=LANDING_FRACTION):
        self.polls_per_cycle = polls_per_cycle
        self.fraction = fraction
        self.min_airborne = max(1, polls_per_cycle // 32)
        self.history: list[int] = []
        self.airborne = 0  # consecutive airborne polls
        self.last_landing_poll = -10**9

    def update(self, contacts: int) -> bool:
        """Feed one poll; True when this poll is a landing."""
        self.history.append(int(contacts))
        window = self.history[-2 * self.polls_per_cycle:]
        peak = max(window)
        poll = len(self.history) - 1
        refractory = poll - self.last_landing_poll < self.polls_per_cycle // 2
        if contacts >= 1 and self.airborne >= self.min_airborne and not refractory:
            self.airborne = 0
            self.last_landing_poll = poll
            return True
        if peak > 0 and contacts <= self.fraction * peak:
            self.airborne += 1
        else:
            self.airborne = 0
        return False

    def state_dict(self):
        return {"history": self.history[-2 * self.polls_per_cycle:], "airborne": self.airborne,
                "since_landing": len(self.history) - self.last_landing_poll}

    def load_state_dict(self, state):
        self.history = list(state["history"])
        self.airborne = state["airborne"]
        self.last_landing_poll = len(self.history) - state["since_landing"]


class Progress:
    """Progress of a run: a one-line bar on a terminal; otherwise log lines (a log file, a batch job).

    Off a terminal (and always in ``log.txt``) the first line comes at once, then one every
    ``step_percent`` of the run or every ``max_interval`` seconds, whichever is first.
    """

    def __init__(self, total_steps, n, period, quiet=False, step_percent=5.0, max_interval=300.0):
        self.total, self.n, self.period, self.quiet = total_steps, n, period, quiet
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
            log.info("%5.1f%%  %s", 100 * frac, text)

    def close(self):
        if self.tty and not self.closed:
            sys.stderr.write("\n")
        self.closed = True


class Run:
    """A configured run in a folder: ``Run(config, folder).execute()``; ``Run.resume(folder)``.

    Nothing but the folder lock (``.lock``, :mod:`warpdem.rundir`) is written before the run is
    known to start: the config is checked for what a run needs (run length, device, memory,
    :func:`warpdem.budget.preflight`) and the particles are built first.
    """

    def __init__(self, config: SimulationConfig, run_dir, *, device=None, quiet=False, _resume=None):
        self.config = config
        self.run_dir = Path(run_dir)
        self.quiet = quiet
        device = device or config.device
        created = not self.run_dir.exists()
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self._lock = _resume["lock"] if _resume else FolderLock(self.run_dir)
        try:
            if not _resume and (self.run_dir / "checkpoint.npz").exists():
                raise CheckpointError(f"{self.run_dir} already holds a run; use --resume {self.run_dir} or another --out")
            preflight(config, device)
            self.sim = Simulation(config, device=device, statistics=config.statistics)
        except BaseException:
            self._lock.release()
            if created and not any(p.name != ".lock" for p in self.run_dir.iterdir()):
                shutil.rmtree(self.run_dir, ignore_errors=True)  # leave no empty folder behind
            raise
        if not _resume:
            removed = clear_unfinished(self.run_dir)
            history = [history_entry("started", 0)]
        else:
            history = _resume["history"] + [history_entry("resumed", _resume["step"], _resume["overrides"])]
        config_path = self.run_dir / "config.yaml"
        self.config_text = config_text(resolved_mapping(config), history)
        _atomic_write_text(config_path, self.config_text)
        self._log_handler = logging.FileHandler(self.run_dir / "log.txt", mode="a" if _resume else "w")
        self._log_handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
        self._log_handler.setLevel(logging.INFO)
        log.addHandler(self._log_handler)
        if log.getEffectiveLevel() > logging.INFO:
            log.setLevel(logging.INFO)  # the file gets INFO; the console handler filters by itself
        if not _resume and removed:
            log.info("removed %s left by a run that never reached a checkpoint", ", ".join(removed))
        sim = self.sim
        vib = config.vibration
        self.period = vib.period
        self.total_steps = _total_steps(config, sim.dt)
        self.steps_per_cycle = self.period / sim.dt if math.isfinite(self.period) else math.inf
        self.writer = TrajectoryWriter(
            self.run_dir, diameter=2 * sim.particles.radius.numpy(), species=sim.particles.species.numpy(),
            box_edges=config.box.lengths, periodic=(*config.box.periodic, False),
            config_yaml=self.config_text, compression=config.output.compression,
            velocities=config.output.velocities,
        )
        self.recorder = StatisticsRecorder(sim.statistics) if sim.statistics is not None else None
        self.detector = LandingDetector()
        self.observables: dict[str, list] = {"step": [], "time": []}
        self._mass = sim.particles.mass.numpy()
        log.info("run %s: %d particles, dt %.4g s, %d steps (%s steps/cycle), device %s", config.name, sim.n,
                 sim.dt, self.total_steps, f"{self.steps_per_cycle:.0f}", sim.device)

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
            for assignment in overrides:
                apply_override(mapping, assignment)
            config = SimulationConfig.from_mapping(mapping)
            meta = read_meta(ckpt)
            if meta["physics_hash"] != physics_hash(config):
                raise CheckpointError(
                    f"refusing to resume {run_dir}: the physics config differs from the checkpoint's "
                    f"(only output, device, name, statistics and the run length may change)"
                )
            if config.statistics and not meta.get("statistics"):
                raise ConfigError(f"{run_dir} ran without statistics; they cannot be switched on at a resume "
                                  f"(their sums would miss the cycles before it): start a new run with "
                                  f"statistics: true")
            steps = _total_steps(config, meta["dt"])
            if steps <= meta["step"]:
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
        run.observables = {k: list(v) for k, v in extra["observables"].items()}
        run.detector.load_state_dict(extra["detector"])
        if run.sim.statistics is not None:
            run.recorder = StatisticsRecorder(run.sim.statistics, rows=extra.get("statistics_rows", []))
        log.info("resumed %s at step %d (t = %.6g s)%s", run_dir, run.sim.steps, run.sim.time,
                 "".join(f" --set {o}" for o in overrides))
        return run

    # ---------------------------------------------------------------- loop
    def execute(self):
        sim, cfg = self.sim, self.config
        if sim.steps == 0 and cfg.time.settle_time > 0:
            log.info("settling %.4g s with damping %.4g 1/s", cfg.time.settle_time, cfg.time.settle_damping)
            sim.settle(cfg.time.settle_time, damping_rate=cfg.time.settle_damping)
        if sim.steps == 0:
            self._frame(PHASE)
            self._sample()
        progress = Progress(self.total_steps, sim.n, self.period, quiet=self.quiet)
        progress.update(sim)  # a first line at once
        schedules = self._schedules()
        try:
            while sim.steps < self.total_steps:
                target = min(min(s.next(sim.steps) for s in schedules.values()), self.total_steps)
                sim.step(target - sim.steps)
                now = sim.steps
                if schedules["landing"].due(now) and self.detector.update(sim.floor_contacts()):
                    self._frame(LANDING)
                if schedules["phase"].due(now):
                    self._frame(PHASE)
                if schedules["observables"].due(now):
                    self._sample()
                if schedules["checkpoint"].due(now) and now < self.total_steps:
                    self.checkpoint()
                progress.update(sim)
            if self.observables["step"][-1] != sim.steps:
                self._sample()
            self.checkpoint()
            progress.update(sim, force=True)
            progress.close()
            log.info("finished %s: %d steps, t = %.6g s", cfg.name, sim.steps, sim.time)
        finally:
            progress.close()
            self.writer.close()
            log.removeHandler(self._log_handler)
            self._log_handler.close()
            self._lock.release()
        return self.run_dir

    def checkpoint(self):
        # segment closed before the checkpoint, trajectory published after it: the published
        # trajectory is never ahead of checkpoint.npz (docs/output.md, crash safety)
        self.writer.close_segment()
        extra = {"segments": len(self.writer.segments), "observables": self.observables,
                 "detector": self.detector.state_dict()}
        if self.recorder is not None:
            extra["statistics_rows"] = self.recorder.rows
        save_checkpoint(self.sim, self.run_dir / "checkpoint.npz", extra=_jsonable(extra))
        self.writer.publish(self._observable_arrays())

    # ---------------------------------------------------------------- pieces
    def _schedules(self):
        out = self.config.output
        spc = self.steps_per_cycle
        if not math.isfinite(spc):  # no vibration: time-based equivalents of one "cycle" = 1e4 steps
            spc = 1e4
        phase_times = []
        if out.snapshots_per_cycle > 0:
            phase_times = [(j / out.snapshots_per_cycle) for j in range(out.snapshots_per_cycle)]
        return {
            "phase": _CycleSchedule(spc, phase_times, every=out.snapshot_every_cycles),
            "observables": _CycleSchedule(spc, [j / out.observables_per_cycle for j in range(out.observables_per_cycle)]),
            "landing": _CycleSchedule(spc, [j / LANDING_POLLS_PER_CYCLE for j in range(LANDING_POLLS_PER_CYCLE)])
            if out.landing_snapshots else _Never(),
            "checkpoint": _CycleSchedule(spc * out.checkpoint_every_cycles, [0.0])
            if out.checkpoint_every_cycles > 0 else _Never(),
        }

    def _frame(self, kind):
        sim = self.sim
        s = sim.state()
        phase = (sim.time / self.period) % 1.0 if math.isfinite(self.period) else 0.0
        self.writer.write_frame(step=sim.steps, time=sim.time, kind=kind, phase=phase, position=s["position"],
                                velocity=s["velocity"], angular_velocity=s["angular_velocity"])

    def _sample(self):
        sim = self.sim
        trans, rot = sim.kinetic_energy()
        z = sim.particles.position.numpy()[:, 2]
        radius = sim.particles.radius.numpy()
        vib = self.config.vibration
        row = {
            "container_displacement": float(vib.displacement(sim.time)),
            "drive_phase": (sim.time / self.period) % 1.0 if math.isfinite(self.period) else 0.0,
            "kinetic_translational": trans,
            "kinetic_rotational": rot,
            "com_height": float(np.sum(self._mass * z) / self._mass.sum()),
            "floor_clearance": float(np.min(z - radius)),
            "floor_contacts": sim.floor_contacts(),
        }
        self.observables["step"].append(sim.steps)
        self.observables["time"].append(sim.time)
        for key, value in row.items():
            self.observables.setdefault(key, []).append(value)
        if self.recorder is not None and sim.steps > 0:
            self.recorder.record()

    def _observable_arrays(self):
        obs = self.observables
        out = {}
        for key, unit in OBSERVABLE_UNITS.items():
            out[key] = (obs["step"], obs["time"], obs[key], unit)
        if self.recorder is not None and self.recorder.rows:
            series = self.recorder.series
            for key, values in series.items():
                if key not in ("step", "time"):
                    out[f"statistics/{key}"] = (series["step"], series["time"], values, unit_of(key))
        return out


class _CycleSchedule:
    """Steps round((c + f) * steps_per_cycle) for cycles c (every ``every``-th) and fractions f."""

    def __init__(self, steps_per_cycle, fractions, every=1):
        self.spc, self.fractions, self.every = steps_per_cycle, sorted(fractions), max(1, every)

    def _step(self, cycle, frac):
        return int(round((cycle + frac) * self.spc))

    def next(self, now):
        cycle = int(now // self.spc) - 1
        while True:
            if cycle % self.every == 0:
                for frac in self.fractions:
                    s = self._step(cycle, frac)
                    if s > now:
                        return s
            cycle += 1

    def due(self, now):
        cycle = int(now // self.spc)
        for c in (cycle - 1, cycle, cycle + 1):
            if c >= 0 and c % self.every == 0 and any(self._step(c, f) == now for f in self.fractions):
                return True
        return False


class _Never:
    def next(self, now):
        return 2**62

    def due(self, now):
        return False


def _read_config_text(path):
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise CheckpointError(f"{path} is missing: the run folder is incomplete and cannot be resumed") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ConfigError(f"{path} is damaged (not UTF-8 text); it cannot be resumed") from None


def _total_steps(config, dt):
    t = config.time
    if t.cycles is not None:
        return int(round(t.cycles * config.vibration.period / dt))
    if t.duration is not None:
        return int(round(t.duration / dt))
    raise ConfigError("the config gives no run length: set time.cycles or time.duration [s]")


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj
