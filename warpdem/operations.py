"""What a run does besides stepping: operations, each with a trigger, an action and its own state.

As in HOOMD-blue (``writers.append(GSD(trigger=...))``), a run walks a list of operations. Each
has a :class:`Trigger` that names the steps at which it acts; the run steps the simulation
straight to the next step any trigger names (jump-to-next-event, which suits graph replay) and
calls, in list order, every operation due there. An operation keeps what it collects
(observables, landings, statistics rows) in memory and hands it to the run's sinks; its
``state_dict`` goes into checkpoints, so a resumed run continues it exactly.

Triggers count steps of the vibration clock; a "cycle" is one drive period (1e4 steps when the
container is at rest). Default operations (:func:`default_operations`) follow ``output``:

- :class:`LandingSnapshots`: polls the floor contacts 256 times a cycle; a poll is airborne when
  they are <= 5% of the most seen in the last four cycles, and the layer has landed at the first
  poll above that after at least 8 airborne polls (1/32 cycle), at most once per half cycle: a
  frame is written there. A few loose grains touching the floor in flight, or the last ones to
  leave it at take-off, stay below the 5% and are not a landing;
- :class:`PhaseSnapshots`: ``output.snapshots_per_cycle`` frames at phases j / P of every
  ``output.snapshot_every_cycles``-th cycle, at step round((c + j/P) T / dt);
- :class:`Observables`: ``output.observables_per_cycle`` samples a cycle of container
  displacement, drive phase, kinetic energies, centre-of-mass height, floor clearance (lowest
  particle bottom) and floor contacts;
- :class:`StatisticsSeries` (``statistics: true``): the interval rows of :mod:`warpdem.stats`,
  on the observables' trigger;
- :class:`Checkpoints` (run folders only): every ``output.checkpoint_every_cycles`` and at the end.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from .h5md import LANDING, PHASE

LANDING_POLLS_PER_CYCLE = 256
LANDING_FRACTION = 0.05
#: Cycles over which the landing detector takes the peak floor contacts: longer than any flight
#: (flight = 2T near Gamma 6.36, validation.md B), so a layer in the air is measured against its last
#: landing, not against the loose grains of its flight.
LANDING_PEAK_CYCLES = 4
#: Observables sampled by :class:`Observables`, with their units.
OBSERVABLE_UNITS = {"container_displacement": "m", "drive_phase": "1", "kinetic_translational": "J",
                    "kinetic_rotational": "J", "com_height": "m", "floor_clearance": "m", "floor_contacts": "1",
                    "overlap_mean": "1", "overlap_max": "1", "floor_overlap_max": "1"}


# ---------------------------------------------------------------- triggers
class Trigger:
    """Steps at which an operation acts: ``next(now)`` is the first after ``now``."""

    def next(self, now: int) -> int:
        raise NotImplementedError

    def due(self, now: int) -> bool:
        raise NotImplementedError


class CycleTrigger(Trigger):
    """Steps round((c + f) * steps_per_cycle) for cycles c (every ``every``-th) and fractions f of a cycle."""

    def __init__(self, steps_per_cycle: float, fractions, every: int = 1):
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


class Never(Trigger):
    def next(self, now):
        return 2**62

    def due(self, now):
        return False


def per_cycle(steps_per_cycle: float, count: int, every: int = 1) -> Trigger:
    """``count`` equally spaced steps in every ``every``-th cycle (Never for count 0)."""
    if count <= 0:
        return Never()
    return CycleTrigger(steps_per_cycle, [j / count for j in range(count)], every=every)


# ---------------------------------------------------------------- operations
class Operation:
    """Base class: ``trigger``, ``act(run)`` at its steps, ``finish(run)`` at the end, and state."""

    name = "operation"

    def __init__(self, trigger: Trigger):
        self.trigger = trigger

    def start(self, run) -> None:
        """At step 0 of a fresh run (after settling), before the first step."""

    def act(self, run) -> None:
        raise NotImplementedError

    def finish(self, run) -> None:
        """At the last step, after the last ``act``."""

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        pass


class LandingDetector:
    """Finds the instant the falling layer touches the floor again (see the module docstring)."""

    def __init__(self, polls_per_cycle=LANDING_POLLS_PER_CYCLE, fraction=LANDING_FRACTION):
        self.polls_per_cycle = polls_per_cycle
        self.fraction = fraction
        self.min_airborne = max(1, polls_per_cycle // 32)
        # the floor contacts of the last LANDING_PEAK_CYCLES cycles only: memory stays bounded on long runs
        self.history: deque[int] = deque(maxlen=LANDING_PEAK_CYCLES * polls_per_cycle)
        self.polls = 0  # polls fed so far
        self.airborne = 0  # consecutive airborne polls
        self.last_landing_poll = -10**9

    def update(self, contacts: int) -> bool:
        """Feed one poll; True when this poll is a landing.

        Airborne: at most ``fraction`` of the peak contacts of the last LANDING_PEAK_CYCLES (4) cycles
        (longer than any flight, f/4 ones included; none while no
        contact has been seen). A landing: the first poll above that after ``min_airborne`` airborne polls,
        at most once per half cycle. (A rule of "any contact" took a loose grain at take-off, half a
        cycle after a landing, for the next landing: 12 of 66 in the first 55 cycles of a 5-layer
        layer at e = 0.7, docs/output.md.)
        """
        self.history.append(int(contacts))
        peak = max(self.history)
        poll = self.polls
        self.polls += 1
        airborne = peak > 0 and contacts <= self.fraction * peak
        landed = contacts >= 1 and contacts > self.fraction * peak
        refractory = poll - self.last_landing_poll < self.polls_per_cycle // 2
        if landed and self.airborne >= self.min_airborne and not refractory:
            self.airborne = 0
            self.last_landing_poll = poll
            return True
        self.airborne = self.airborne + 1 if airborne else 0
        return False

    def state_dict(self):
        return {"history": list(self.history), "airborne": self.airborne,
                "since_landing": self.polls - self.last_landing_poll}

    def load_state_dict(self, state):
        self.history = deque(state["history"], maxlen=self.history.maxlen)
        self.polls = len(self.history)
        self.airborne = state["airborne"]
        self.last_landing_poll = self.polls - state["since_landing"]


class LandingSnapshots(Operation):
    """A frame at each landing of the layer; ``landings`` lists their step, time [s] and drive phase."""

    name = "landing"

    def __init__(self, steps_per_cycle: float):
        super().__init__(per_cycle(steps_per_cycle, LANDING_POLLS_PER_CYCLE))
        self.detector = LandingDetector()
        self.landings: list[dict] = []

    def act(self, run):
        if self.detector.update(run.sim.floor_contacts()):
            run.write_frame(LANDING)
            self.landings.append({"step": run.sim.steps, "time": run.sim.time, "phase": run.phase()})

    def state_dict(self):
        return {"detector": self.detector.state_dict(), "landings": self.landings}

    def load_state_dict(self, state):
        self.detector.load_state_dict(state["detector"])
        self.landings = list(state.get("landings", []))


class PhaseSnapshots(Operation):
    """Frames at equally spaced phases of every n-th cycle."""

    name = "phase"

    def __init__(self, steps_per_cycle: float, per_cycle_count: int, every: int = 1):
        super().__init__(per_cycle(steps_per_cycle, per_cycle_count, every))

    def act(self, run):
        run.write_frame(PHASE)


class Observables(Operation):
    """Time series of the layer (OBSERVABLE_UNITS), sampled on the trigger and at the start and end."""

    name = "observables"

    def __init__(self, steps_per_cycle: float, samples_per_cycle: int):
        super().__init__(per_cycle(steps_per_cycle, samples_per_cycle))
        self.series: dict[str, list] = {"step": [], "time": []}

    def start(self, run):
        self.act(run)

    def act(self, run):
        sim = run.sim
        trans, rot = sim.kinetic_energy()
        row = {
            "container_displacement": float(run.config.vibration.displacement(sim.time)),
            "drive_phase": run.phase(),
            "kinetic_translational": trans,
            "kinetic_rotational": rot,
            "com_height": float(sim.center_of_mass()[2]),
            "floor_clearance": sim.floor_clearance(),
            "floor_contacts": sim.floor_contacts(),
        }
        overlaps = sim.contact_overlaps()  # pairs: S / (r_i + r_j); floor: S / d
        row.update(overlap_mean=overlaps["mean"], overlap_max=overlaps["max"], floor_overlap_max=overlaps["floor_max"])
        self.series["step"].append(sim.steps)
        self.series["time"].append(sim.time)
        for key, value in row.items():
            self.series.setdefault(key, []).append(value)

    def finish(self, run):
        if not self.series["step"] or self.series["step"][-1] != run.sim.steps:
            self.act(run)

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.series.items()}

    def for_writer(self) -> dict:
        """name -> (steps, times, values, unit), as TrajectoryWriter.publish takes them."""
        s = self.series
        return {key: (s["step"], s["time"], s[key], unit) for key, unit in OBSERVABLE_UNITS.items() if key in s}

    def state_dict(self):
        return {"series": self.series}

    def load_state_dict(self, state):
        self.series = {k: list(v) for k, v in state["series"].items()}
        n = len(self.series.get("step", []))
        for key in OBSERVABLE_UNITS:  # a series added since the checkpoint: NaN before the resume
            if key not in self.series:
                self.series[key] = [float("nan")] * n


class StatisticsSeries(Operation):
    """Interval rows of the collision and energy statistics (warpdem.stats), on a trigger."""

    name = "statistics"

    def __init__(self, trigger: Trigger, recorder):
        super().__init__(trigger)
        self.recorder = recorder

    def act(self, run):
        if run.sim.steps > 0:
            self.recorder.record()

    def finish(self, run):
        rows = self.recorder.rows
        if run.sim.steps > 0 and (not rows or rows[-1].get("step") != run.sim.steps):
            self.recorder.record()

    def for_writer(self) -> dict:
        from .stats import unit_of

        if not self.recorder.rows:
            return {}
        series = self.recorder.series
        return {f"statistics/{key}": (series["step"], series["time"], values, unit_of(key))
                for key, values in series.items() if key not in ("step", "time")}

    def state_dict(self):
        return {"rows": self.recorder.rows}

    def load_state_dict(self, state):
        from .stats import StatisticsRecorder

        self.recorder = StatisticsRecorder(self.recorder.statistics, rows=state.get("rows", []))


class Checkpoints(Operation):
    """A checkpoint of the run folder every ``cycles`` drive periods and at the end."""

    name = "checkpoint"

    def __init__(self, steps_per_cycle: float, cycles: float):
        super().__init__(CycleTrigger(steps_per_cycle * cycles, [0.0]) if cycles > 0 else Never())

    def act(self, run):
        if run.sim.steps < run.total_steps:
            run.checkpoint()

    def finish(self, run):
        run.checkpoint()


def default_operations(config, steps_per_cycle: float, *, statistics_recorder=None, checkpoints=True) -> list:
    """The operations ``output`` asks for, in the order they act at a shared step."""
    out = config.output
    spc = steps_per_cycle if math.isfinite(steps_per_cycle) else 1e4  # at rest: a "cycle" of 1e4 steps
    ops = []
    if out.landing_snapshots:
        ops.append(LandingSnapshots(spc))
    ops.append(PhaseSnapshots(spc, out.snapshots_per_cycle, out.snapshot_every_cycles))
    observables = Observables(spc, out.observables_per_cycle)
    ops.append(observables)
    if statistics_recorder is not None:
        ops.append(StatisticsSeries(observables.trigger, statistics_recorder))
    if checkpoints:
        ops.append(Checkpoints(spc, out.checkpoint_every_cycles))
    return ops
