"""Collision statistics and energy accounting (paper Section 2.3, Eqs. 15-21).

The kernels book, every step and on the contact law's own increments, each contact's
dissipated work (Eq. 15), shear work (Eq. 17) and sliding-friction dissipation, the contacts
that begin, and the work of the container's inertial force (see ``warpdem.kernels.stats``). :class:`Statistics` owns
those device buffers; :meth:`Statistics.sample` reads and resets them once per output
interval (one host copy per interval, none per step) and returns an :class:`IntervalSample`.

Energy budget (container frame): with W_diss the cumulative Eq. 15 work and W_roll the
cumulative Eq. 16 rolling-resistance work (zero unless rolling resistance is on),

    KE + PE + W_diss + W_roll = KE_0 + PE_0 + W_input        (+ residual of the integrator)

W_diss and W_roll contain the elastic energy still stored in open contacts, so the energy
actually dissipated is W_diss + W_roll - (E_stored - E_stored,0), with E_stored =
F_n^2/(2 K_u) + |F_t|^2/(2 K_t) + |M_r|^2/(2 K_r) (K S^2/2 for the spring-dashpot normal
part). W_shear (Eq. 17, |F_t| |dS_t|) is reported for comparison with the paper and is NOT a part of
W_diss: it also counts the reversible work of a sticking tangential spring. W_slide, the
frictional dissipation of sliding (the tangential work less the change of the tangential
spring energy), is a part of W_diss; neither is ever added to the budget again.
Attribution: half of a particle-particle contact to each particle, all of a wall contact to
its particle, so per-particle values sum to the system total.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from .kernels.stats import ContactStats

UNITS = {
    "time": "s", "interval": "s", "pair_collisions": "1", "wall_collisions": "1",
    "pair_collision_frequency": "1/s", "wall_collision_frequency": "1/s", "active_pair_contacts": "1",
    "active_wall_contacts": "1", "dissipated_work": "J", "shear_work": "J", "dissipated_power": "W",
    "shear_power": "W", "mean_dissipated_power": "W", "mean_shear_power": "W", "input_work": "J",
    "sliding_work": "J", "sliding_power": "W", "mean_sliding_power": "W", "cumulative_sliding_work": "J",
    "rolling_work": "J", "rolling_power": "W", "cumulative_rolling_work": "J",
    "kinetic_translational": "J", "kinetic_rotational": "J", "potential": "J", "stored_elastic": "J",
    "cumulative_dissipated_work": "J", "cumulative_shear_work": "J", "cumulative_input_work": "J",
    "dissipated_energy": "J", "energy_residual": "J",
}


#: The ContactStats arrays that accumulate over one output interval (zeroed at each sample).
INTERVAL_FIELDS = ("work_diss", "work_shear", "work_slide", "work_roll", "owner_diss", "owner_shear", "input_work",
                   "pair_collisions", "wall_collisions")


def unit_of(name: str) -> str:
    """Unit of a recorded series, including the per-species ones (``<series>_species_<a>``, ``pair_collisions_<a>_<b>``)."""
    if name in UNITS:
        return UNITS[name]
    base = name.split("_species_")[0]
    if base in UNITS:
        return UNITS[base]
    return "1"


def disabled_stats(device) -> ContactStats:
    """A ContactStats record that books nothing (statistics off)."""
    s = ContactStats()
    s.enabled = 0
    s.species_count = 1
    one_f = wp.zeros(1, dtype=wp.float64, device=device)
    one_i = wp.zeros(1, dtype=wp.int32, device=device)
    s.work_diss = s.work_shear = s.work_slide = s.work_roll = s.owner_diss = s.owner_shear = s.input_work = one_f
    s.pair_collisions = s.wall_collisions = one_i
    return s


@dataclass(frozen=True)
class IntervalSample:
    """Statistics of one output interval [t - interval, t]; per-particle arrays have shape (N,).

    ``pair_collisions[a, b]`` counts the particle-particle contacts begun in the interval whose
    record-owning particle (the one whose contact row holds the pair) is of species a and whose partner is of species b;
    ``pair_collisions_by_type`` folds it into unordered species pairs. A contact "begins" when
    its overlap turns positive with no history; a contact that opens (S <= 0) and closes again
    counts again (chatter counts every closing).
    """

    time: float
    interval: float
    pair_collisions: np.ndarray  # (S, S) begun in the interval, [row species, partner species]
    wall_collisions: np.ndarray  # (S,) wall contacts begun, by species
    active_pair_contacts: int
    active_wall_contacts: int
    dissipated_work: np.ndarray  # (N,) attributed Eq. 15 work in the interval [J]
    shear_work: np.ndarray  # (N,) attributed Eq. 17 work in the interval [J] (not a part of W_diss)
    sliding_work: np.ndarray  # (N,) attributed sliding-friction dissipation in the interval [J] (part of W_diss)
    rolling_work: np.ndarray  # (N,) attributed Eq. 16 rolling-resistance work in the interval [J]
    species: np.ndarray  # (N,) species of each particle
    owner_dissipated_work: float  # system total booked whole per contact [J]
    owner_shear_work: float
    input_work: float  # work of the inertial force in the interval [J]

    @property
    def pair_collisions_by_type(self) -> dict[tuple[int, int], int]:
        """Contacts begun per unordered species pair (a <= b)."""
        m = self.pair_collisions
        out = {}
        for a in range(m.shape[0]):
            for b in range(a, m.shape[0]):
                out[(a, b)] = int(m[a, b] + (m[b, a] if b != a else 0))
        return out

    @property
    def total_pair_collisions(self) -> int:
        return int(self.pair_collisions.sum())

    @property
    def dissipated_power(self) -> np.ndarray:
        """Per-particle dissipated power, Eq. 18 [W]."""
        return self.dissipated_work / self.interval

    @property
    def shear_power(self) -> np.ndarray:
        """Per-particle shear power, Eq. 19 [W]."""
        return self.shear_work / self.interval

    def by_species(self, per_particle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(sum, mean per particle) of a per-particle array over each species, shapes (S,)."""
        S = len(self.wall_collisions)  # one entry per species
        total = np.bincount(self.species, weights=per_particle, minlength=S)
        count = np.bincount(self.species, minlength=S)
        return total, np.divide(total, count, out=np.zeros(S), where=count > 0)

    @property
    def sliding_power(self) -> np.ndarray:
        """Per-particle sliding-friction dissipation rate [W]."""
        return self.sliding_work / self.interval

    @property
    def rolling_power(self) -> np.ndarray:
        """Per-particle rolling-resistance dissipation rate (Eq. 16 work / interval) [W]."""
        return self.rolling_work / self.interval


class Statistics:
    """Device accumulators of one simulation; created by ``Simulation(..., statistics=True)``."""

    def __init__(self, sim, species_count: int):
        dev = sim.device
        n = sim.n
        self.sim = sim
        self.species_count = int(species_count)
        s = ContactStats()
        s.enabled = 1
        s.species_count = self.species_count
        s.work_diss = wp.zeros(n, dtype=wp.float64, device=dev)
        s.work_shear = wp.zeros(n, dtype=wp.float64, device=dev)
        s.work_slide = wp.zeros(n, dtype=wp.float64, device=dev)
        s.work_roll = wp.zeros(n, dtype=wp.float64, device=dev)
        s.owner_diss = wp.zeros(n, dtype=wp.float64, device=dev)
        s.owner_shear = wp.zeros(n, dtype=wp.float64, device=dev)
        s.input_work = wp.zeros(n, dtype=wp.float64, device=dev)
        s.pair_collisions = wp.zeros(n * self.species_count, dtype=wp.int32, device=dev)
        s.wall_collisions = wp.zeros(n, dtype=wp.int32, device=dev)
        self.record = s
        self._species = sim.species  # the user's order: samples map the per-particle arrays to it
        self._last_time = sim.time
        self.cumulative_dissipated = 0.0
        self.cumulative_shear = 0.0
        self.cumulative_sliding = 0.0
        self.cumulative_rolling = 0.0
        self.cumulative_input = 0.0
        self._e0 = None

    def state_dict(self) -> dict:
        """Host-side cumulative sums and budget origin (for checkpoints)."""
        return {"last_time": self._last_time, "cumulative_dissipated": self.cumulative_dissipated,
                "cumulative_shear": self.cumulative_shear, "cumulative_sliding": self.cumulative_sliding,
                "cumulative_rolling": self.cumulative_rolling,
                "cumulative_input": self.cumulative_input,
                "e0": list(self._e0) if self._e0 is not None else None}

    def load_state_dict(self, state: dict):
        self._last_time = state["last_time"]
        self.cumulative_dissipated = state["cumulative_dissipated"]
        self.cumulative_shear = state["cumulative_shear"]
        self.cumulative_sliding = state.get("cumulative_sliding", 0.0)  # absent in older checkpoints
        self.cumulative_rolling = state["cumulative_rolling"]
        self.cumulative_input = state["cumulative_input"]
        self._e0 = tuple(state["e0"]) if state["e0"] is not None else None

    def reset(self):
        """Zero the interval accumulators and the cumulative sums; the budget restarts now."""
        self._zero_interval()
        self._last_time = self.sim.time
        self.cumulative_dissipated = self.cumulative_shear = self.cumulative_sliding = 0.0
        self.cumulative_rolling = self.cumulative_input = 0.0
        self._e0 = self._mechanical()

    def sample(self) -> IntervalSample:
        """Read and reset the interval accumulators (one host copy)."""
        s = self.record
        S = self.species_count
        sp = self._species
        user = self.sim.order.to_user
        pair_rows = user(s.pair_collisions.numpy().reshape(-1, S))
        pair = np.zeros((S, S), dtype=np.int64)
        np.add.at(pair, sp, pair_rows)
        wall = np.bincount(sp, weights=user(s.wall_collisions.numpy()), minlength=S).astype(np.int64)
        diss = user(s.work_diss.numpy())
        shear = user(s.work_shear.numpy())
        slide = user(s.work_slide.numpy())
        roll = user(s.work_roll.numpy())
        _, open_pairs, open_walls = self.sim.open_contacts()
        sample = IntervalSample(
            time=self.sim.time,
            interval=self.sim.time - self._last_time,
            pair_collisions=pair,
            wall_collisions=wall,
            active_pair_contacts=int(open_pairs.sum()),
            active_wall_contacts=int(open_walls.sum()),
            dissipated_work=diss,
            shear_work=shear,
            sliding_work=slide,
            rolling_work=roll,
            species=sp,
            owner_dissipated_work=float(s.owner_diss.numpy().sum()),
            owner_shear_work=float(s.owner_shear.numpy().sum()),
            input_work=float(s.input_work.numpy().sum()),
        )
        self.cumulative_dissipated += float(diss.sum())
        self.cumulative_shear += float(shear.sum())
        self.cumulative_sliding += float(slide.sum())
        self.cumulative_rolling += float(roll.sum())
        self.cumulative_input += sample.input_work
        self._zero_interval()
        self._last_time = self.sim.time
        return sample

    def per_particle_arrays(self):
        """(arrays, blocks) that move with the particles when they are reordered in memory: the (N,)
        accumulators, and the pair collisions as (array, species count) blocks."""
        s = self.record
        arrays = [getattr(s, f) for f in INTERVAL_FIELDS if f != "pair_collisions"]
        return arrays, [(s.pair_collisions, self.species_count)]

    def _zero_interval(self):
        for field in INTERVAL_FIELDS:
            getattr(self.record, field).zero_()

    def _mechanical(self):
        trans, rot = self.sim.kinetic_energy()
        return trans + rot + self.sim.potential_energy(), self.sim.stored_elastic_energy()

    def energy_budget(self) -> dict[str, float]:
        """Energy terms [J] since the last :meth:`reset` (call right after :meth:`sample`)."""
        if self._e0 is None:
            raise RuntimeError("call Statistics.reset() before the run whose budget you want")
        trans, rot = self.sim.kinetic_energy()
        pe = self.sim.potential_energy()
        stored = self.sim.stored_elastic_energy()
        (mech0, stored0) = self._e0
        lost = self.cumulative_dissipated + self.cumulative_rolling
        residual = trans + rot + pe + lost - mech0 - self.cumulative_input
        return {
            "kinetic_translational": trans,
            "kinetic_rotational": rot,
            "potential": pe,
            "stored_elastic": stored,
            "cumulative_dissipated_work": self.cumulative_dissipated,
            "cumulative_shear_work": self.cumulative_shear,
            "cumulative_sliding_work": self.cumulative_sliding,
            "cumulative_rolling_work": self.cumulative_rolling,
            "cumulative_input_work": self.cumulative_input,
            "dissipated_energy": lost - (stored - stored0),
            "energy_residual": residual,
        }


class StatisticsRecorder:
    """Time series of samples and energy budgets, with per-cycle peaks and HDF5 output.

    Usage: ``rec = StatisticsRecorder(sim.statistics)``; every output interval call
    ``rec.record()``; then ``rec.series`` (dict of numpy arrays, units in :data:`UNITS`),
    ``rec.cycle_peaks(period)``; runs publish the series as H5MD observables
    (``operations.StatisticsSeries``).
    """

    def __init__(self, statistics: Statistics, rows: list[dict] | None = None):
        self.statistics = statistics
        self._rows: list[dict] = list(rows or [])

    @property
    def rows(self) -> list[dict]:
        """The recorded samples, one dict per call of :meth:`record` (JSON-serialisable)."""
        return self._rows

    def record(self) -> IntervalSample:
        sample = self.statistics.sample()
        budget = self.statistics.energy_budget()
        n = len(sample.dissipated_work)
        dt = sample.interval if sample.interval > 0 else float("nan")
        row = {
            "step": self.statistics.sim.steps,
            "time": sample.time,
            "interval": sample.interval,
            "pair_collisions": sample.total_pair_collisions,
            "wall_collisions": int(sample.wall_collisions.sum()),
            "pair_collision_frequency": sample.total_pair_collisions / dt,
            "wall_collision_frequency": int(sample.wall_collisions.sum()) / dt,
            "active_pair_contacts": sample.active_pair_contacts,
            "active_wall_contacts": sample.active_wall_contacts,
            "dissipated_work": float(sample.dissipated_work.sum()),
            "shear_work": float(sample.shear_work.sum()),
            "dissipated_power": float(sample.dissipated_work.sum()) / dt,
            "shear_power": float(sample.shear_work.sum()) / dt,
            "mean_dissipated_power": float(sample.dissipated_work.sum()) / dt / n,
            "mean_shear_power": float(sample.shear_work.sum()) / dt / n,
            "sliding_work": float(sample.sliding_work.sum()),
            "sliding_power": float(sample.sliding_work.sum()) / dt,
            "mean_sliding_power": float(sample.sliding_work.sum()) / dt / n,
            "rolling_work": float(sample.rolling_work.sum()),
            "rolling_power": float(sample.rolling_work.sum()) / dt,
            "input_work": sample.input_work,
            **budget,
        }
        for (a, b), count in sample.pair_collisions_by_type.items():
            row[f"pair_collisions_{a}_{b}"] = count
        for name, work in (("dissipated_power", sample.dissipated_work), ("shear_power", sample.shear_work),
                           ("sliding_power", sample.sliding_work)):
            total, mean = sample.by_species(work / dt)
            for a in range(len(total)):  # Eqs. 18-21 per species: total and per-particle average [W]
                row[f"{name}_species_{a}"] = float(total[a])
                row[f"mean_{name}_species_{a}"] = float(mean[a])
        self._rows.append(row)
        return sample

    @property
    def series(self) -> dict[str, np.ndarray]:
        keys = self._rows[0].keys() if self._rows else []
        return {k: np.array([r.get(k, 0) for r in self._rows]) for k in keys}

    def cycle_peaks(self, period: float, quantities=("pair_collision_frequency", "dissipated_power")):
        """Per drive cycle: the peak of each quantity and the phase (0-1) of the sample holding it.

        A sample belongs to the cycle containing the midpoint of its interval.
        """
        series = self.series
        mid = series["time"] - 0.5 * series["interval"]
        cycle = np.floor(mid / period).astype(int)
        out = {"cycle": np.unique(cycle)}
        for q in quantities:
            peaks, phases = [], []
            for c in out["cycle"]:
                sel = np.flatnonzero(cycle == c)
                k = sel[np.argmax(series[q][sel])]
                peaks.append(series[q][k])
                phases.append((mid[k] / period) % 1.0)
            out[f"peak_{q}"] = np.array(peaks)
            out[f"peak_{q}_phase"] = np.array(phases)
        return out
