"""The straightforward reference engine: what the engine's performance is compared against (issue 12).

A hash-grid query every step, one thread per particle, a full neighbour list, no atomics, and a
per-particle copy of each contact's history in a double-buffered table (``kernels/reference.py``
has the design and why Newton's third law holds exactly). It runs the engine's physics for what
the benchmark cases use: the hysteretic and spring-dashpot normal laws and the Coulomb
tangential law (``kernels.contact_laws``), gravity, the container's inertial force and the walls
(``kernels.forces.body_and_wall_forces``), and the velocity-Verlet step of
``kernels.integrate`` (``kick_drift``, ``advance_clock``, ``kick``), launched in the order of
``warpdem.integrator``. Refused (ValueError): rolling resistance and statistics; there is no
settling either (``step`` runs the vibrated container). The pair and wall history are stored as
float64 whatever the Simulation's ``precision.history``.

    ref = ReferenceEngine.from_simulation(sim)   # a copy of sim's model, state, walls and history
    ref.step(1000)                               # advances the copy only
    ref.state()["position_unwrapped"]
"""

from __future__ import annotations

import logging
import math

import numpy as np
import warp as wp

from .contacts import allocate_table, host_view, listed_mask, slot_index, table_bytes
from .errors import ContactCapacityError, SimulationError
from .kernels import errors as kerr
from .kernels import forces as kf
from .kernels import integrate as ki
from .kernels import reference as kr
from .kernels.contact_laws import InteractionParams
from .kernels.contacts import for_table
from .kernels.drive import Drive
from .kernels.errors import ErrorFlags
from .kernels.neighbors import HALTED, NEEDED_SLOTS
from .kernels.state import Box, ParticleModel, ParticleState, Walls
from .stats import disabled_stats

log = logging.getLogger("warpdem")

#: Relative padding of the grid's cell and query radius over 2 r_max (the rounding of scaled coordinates).
QUERY_PAD = 1.0e-6

_ERROR_TEXT = {kerr.NONFINITE: "non-finite position or velocity", kerr.RUNAWAY_SPEED: "runaway speed",
               kerr.WALL_PENETRATION: "wall penetration"}


def _copy_struct(cls, src):
    """A new ``cls`` record with the fields of ``src``, its arrays cloned (same device)."""
    out = cls()
    for name in cls.vars:
        value = getattr(src, name)
        setattr(out, name, wp.clone(value) if isinstance(value, wp.array) else value)
    return out


def _write_slots(target, slots, values):
    """target[slots] = values for a whole per-slot device array, every other slot zero."""
    flat = np.zeros(target.shape[0:1] + values.shape[1:], dtype=values.dtype)
    flat[slots] = values
    target.assign(flat)


def default_capacity(radius: np.ndarray) -> int:
    """Contact slots per particle: the most spheres of the smallest radius that can touch the largest
    without overlapping each other, by area (2 / (1 - cos theta), sin theta = r_min / (r_max + r_min)):
    15 for one size, 35 for the 2:1 mix."""
    r_min, r_max = float(np.min(radius)), float(np.max(radius))
    sin_theta = r_min / (r_max + r_min)
    return int(math.ceil(2.0 / (1.0 - math.sqrt(1.0 - sin_theta**2)) - 1e-9))


class ReferenceEngine:
    """A copy of a Simulation's particles advanced by the straightforward design (module docstring).

    Build it with :meth:`from_simulation`. ``capacity``: contact slots per particle
    (:func:`default_capacity`); a particle with more open contacts stops the step and raises
    ContactCapacityError. Device order is the Simulation's at the time of the copy; :meth:`state`
    and :meth:`pair_contacts` are in the user's order.
    """

    def __init__(self, *, model, state, walls, wall_table, pair_history, box, pair_params, wall_params, drive,
                 gravity, dt, clock, speed_limit, penetration_limit, check_interval, user_ids, capacity, device,
                 use_graph=True):
        self.model, self.particle_state, self.walls, self.wall_table, self.box = model, state, walls, wall_table, box
        self.pair_params, self.wall_params, self.drive, self.gravity = pair_params, wall_params, drive, gravity
        self.dt, self.clock, self.speed_limit, self.penetration_limit = dt, clock, speed_limit, penetration_limit
        self.check_interval, self.device = max(1, int(check_interval)), device
        self.user_ids = np.asarray(user_ids)
        self.n = state.position.shape[0]
        self.capacity = int(capacity)
        self._tables = [allocate_table(self.n, self.capacity, device) for _ in range(2)]
        self._current = 0  # the table holding the history of the current time
        self._fill(self._tables[0], *pair_history)
        self.halt = wp.zeros(3, dtype=wp.int32, device=device)  # kernels.neighbors HALTED, NEEDED_SLOTS, + particle
        self.errors = ErrorFlags()
        for name, dtype in (("raised", wp.int32), ("particle", wp.int32), ("step", wp.int64), ("value", wp.float64)):
            setattr(self.errors, name, wp.zeros(kerr.NUM_ERROR_CODES, dtype=dtype, device=device))
        self._no_stats = disabled_stats(device)
        self._setup_grid()
        self.uses_graph = bool(use_graph) and wp.get_device(device).is_cuda
        self._graph = None
        self._valid = True
        self.steps = 0  # steps advanced by this engine (each builds the grid once)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_simulation(cls, sim, *, capacity=None, use_graph=True) -> "ReferenceEngine":
        """A reference engine on a copy of ``sim``'s model, state, walls, box, interactions, drive, dt,
        gravity, clock and contact history (pair and wall); ``sim`` itself is left as it is.

        Raises ValueError for what the reference does not do: rolling resistance (mu_r > 0),
        statistics (``statistics=True``).
        """
        cfg = sim.config
        rolling = [name for name, inter in (("particle_particle", cfg.particle_particle),
                                            ("particle_wall", cfg.particle_wall)) if inter.has_rolling_resistance]
        if rolling:
            raise ValueError(f"the reference engine has no rolling resistance: interactions.{rolling[0]}."
                             f"rolling_resistance must be 0")
        if sim.statistics is not None:
            raise ValueError("the reference engine books no statistics: build the Simulation with statistics=False")
        dev = sim.device
        history = _full_pair_history(sim.contacts.pair_view())
        if capacity is None:
            capacity = max(default_capacity(sim.model.radius.numpy()), int(history[0].max(initial=0)))
        walls = len(sim.contacts.wall_ids)  # the walls the box has, the engine's columns
        wall_table = allocate_table(sim.n, walls, dev)  # float64 history, copied from the engine's
        wall_view, index = host_view(sim.contacts.walls), slot_index(sim.n, walls).ravel()
        for name in ("normal_force", "overlap", "tangential_force", "sliding"):
            values = wall_view[name]
            _write_slots(getattr(wall_table, name), index, values.reshape(index.size, *values.shape[2:]))
        wall_table.count.assign(wall_view["count"])
        drive, vib = Drive(), cfg.vibration  # the vibrated container, as the Simulation drives it
        drive.amplitude, drive.omega, drive.phase, drive.ramp_time = vib.amplitude, vib.omega, vib.phase, vib.ramp_time
        parts = sim.integrator  # the records the engine's step launches on
        return cls(model=_copy_struct(ParticleModel, sim.model), state=_copy_struct(ParticleState, sim.particle_state),
                   walls=_copy_struct(Walls, parts.walls), wall_table=wall_table, pair_history=history,
                   box=_copy_struct(Box, parts.box), pair_params=_copy_struct(InteractionParams, parts.pair_params),
                   wall_params=_copy_struct(InteractionParams, parts.wall_params), drive=drive,
                   gravity=wp.vec3d(parts.gravity), dt=float(sim.dt), clock=wp.clone(sim.clock),
                   speed_limit=cfg.guard.speed_limit, penetration_limit=cfg.guard.penetration_limit,
                   check_interval=cfg.guard.check_interval, user_ids=sim.order.user_ids, capacity=capacity,
                   device=dev, use_graph=use_graph)

    def _fill(self, table, counts, rows, partners, normal_force, overlap, tangential_force, sliding):
        """Write the full-list history (one entry per particle and contact, rows sorted) into ``table``."""
        if counts.size and counts.max() > self.capacity:
            i = int(np.argmax(counts))
            raise ContactCapacityError(
                f"reference engine: particle {int(self.user_ids[i])} has {int(counts[i])} open contacts, more than "
                f"the {self.capacity} slots of its row; pass capacity >= {int(counts.max())}",
                needed=int(counts.max()), capacity=self.capacity, particle=int(self.user_ids[i]))
        k = np.arange(rows.size) - np.repeat(np.cumsum(counts) - counts, counts)  # rank within the row
        slot = k * self.n + rows
        table.count.assign(counts.astype(np.int32))
        for name, values in (("partner", partners), ("normal_force", normal_force), ("overlap", overlap),
                             ("tangential_force", tangential_force), ("sliding", sliding)):
            _write_slots(getattr(table, name), slot, values)

    def _setup_grid(self):
        """The hash grid, in scaled coordinates: cells at least 2 r_max (padded) wide [m], a periodic edge a
        whole number of cells; ``query_radius`` in cells."""
        reach = 2.0 * float(self.model.radius.numpy().max()) * (1.0 + QUERY_PAD)
        lengths, periodic = np.array(self.box.lengths, dtype=float), np.array(self.box.periodic)
        dims, scale = [], []
        for axis in range(2):
            L = lengths[axis]
            if periodic[axis]:
                dims.append(max(1, int(L // reach)))
                scale.append(dims[-1] / L)
            else:
                dims.append(max(1, int(math.ceil(L / reach))))
                scale.append(1.0 / reach)
        # z (never periodic): enough cells for a layer, not the whole container height
        per_column = int(math.ceil(2 * self.n / (dims[0] * dims[1]))) + 8
        dims.append(max(1, min(int(math.ceil(lengths[2] / reach)), per_column)))
        scale.append(1.0 / reach)
        self.grid_dims = tuple(dims)
        self.scale = wp.vec3d(*scale)
        self.query_radius = reach * max(scale)  # <= 1 cell
        self.grid = wp.HashGrid(*dims, device=self.device, dtype=wp.float64)
        self.grid.reserve(self.n)
        self.points = wp.zeros(self.n, dtype=wp.vec3d, device=self.device)

    # ------------------------------------------------------------------ the step
    @property
    def pairs(self):
        """The contact table of the current time (kernels.contacts.ContactTable64, full list)."""
        return self._tables[self._current]

    def _launch_step(self):
        """One velocity-Verlet step (the order of warpdem.integrator), reading one table and writing the other."""
        dev, n, halt, model, state = self.device, self.n, self.halt, self.model, self.particle_state
        old, new = self._tables[self._current], self._tables[1 - self._current]
        wp.launch(ki.kick_drift, n, inputs=[model, state, self.dt, self.drive, self.clock, self._no_stats, halt],
                  device=dev)
        wp.launch(ki.advance_clock, 1, inputs=[self.clock, halt], device=dev)
        wp.launch(for_table(kf.body_and_wall_forces, self.wall_table), n, device=dev, inputs=[
            model, state, self.walls, self.wall_table, self.wall_params, self.drive, self.gravity, 0.0, self.dt,
            self.dt, self.clock, self.penetration_limit, self.errors, self._no_stats, halt])
        wp.launch(kr.grid_points, n, inputs=[state.position, self.box, self.scale, self.points, halt], device=dev)
        self.grid.build(self.points, 1.0)
        wp.launch(kr.reference_pair_forces, n, device=dev, inputs=[
            self.grid.id, self.points, self.query_radius, model, state, self.box, old, new, self.pair_params,
            self.dt, halt])
        wp.launch(ki.kick, n, inputs=[model, state, self.dt, self.speed_limit, self.clock, self.errors, halt],
                  device=dev)
        self._current = 1 - self._current

    def _capture(self):
        """Two steps in one CUDA graph (the table swap inside it), instantiated by running it once (two
        steps); None if capturing or instantiating fails here (then nothing ran)."""
        current = self._current
        try:
            with wp.ScopedCapture(device=self.device) as capture:
                self._launch_step()
                self._launch_step()
            wp.capture_launch(capture.graph)  # instantiation: where a capture of HashGrid.build can fail
        except Exception as exc:  # noqa: BLE001 - any capture failure falls back to plain launches
            log.warning("reference engine: CUDA graph capture failed (%s); kernel-by-kernel launches", exc)
            self._current = current
            self.uses_graph = False
            return None
        return capture.graph

    def _run(self, steps):
        """Launch ``steps`` steps: pairs of steps as graph replays where a graph is in use."""
        if self.uses_graph and self._current == 1 and steps > 0:
            self._launch_step()  # back to the table the graph starts from
            steps -= 1
        if self.uses_graph and steps >= 2 and self._graph is None:
            self._graph = self._capture()
            steps -= 2 if self._graph is not None else 0
        if self._graph is not None:
            for _ in range(steps // 2):
                wp.capture_launch(self._graph)
            steps %= 2
        for _ in range(steps):
            self._launch_step()

    def step(self, n: int = 1):
        """Advance n steps of the vibrated container; errors are read every ``guard.check_interval`` steps."""
        if n < 0:
            raise ValueError(f"step count must be >= 0, got {n}")
        if not self._valid:
            raise SimulationError("this reference engine stopped on an error earlier; its state is invalid")
        done = 0
        while done < n:
            k = min(self.check_interval, n - done)
            self._run(k)
            done += k
            self.steps += k
            self._check()

    def _check(self):
        halt = self.halt.numpy()
        if halt[HALTED]:
            self._valid = False
            particle = int(self.user_ids[int(halt[kr.OVERFLOW_PARTICLE])])
            raise ContactCapacityError(
                f"reference engine: particle {particle} touched {int(halt[NEEDED_SLOTS])} partners in a step, more "
                f"than the {self.capacity} slots of its contact row (its history would be lost); the step stopped. "
                f"Build it with ReferenceEngine.from_simulation(sim, capacity={int(halt[NEEDED_SLOTS])}) or more",
                needed=int(halt[NEEDED_SLOTS]), capacity=self.capacity, particle=particle)
        raised = self.errors.raised.numpy()
        if raised.any():
            self._valid = False
            steps, codes = self.errors.step.numpy(), np.flatnonzero(raised)
            code = int(codes[np.argmin(steps[codes])])
            raise SimulationError(
                f"reference engine: {_ERROR_TEXT[code]} at step {int(steps[code])}, particle "
                f"{int(self.user_ids[int(self.errors.particle.numpy()[code])])} (value "
                f"{float(self.errors.value.numpy()[code]):.3g})")

    # ------------------------------------------------------------------ queries
    @property
    def time(self) -> float:
        """t = clock dt [s] (the Simulation's clock, carried on)."""
        return int(self.clock.numpy()[0]) * self.dt

    @property
    def neighbor_rebuilds(self) -> int:
        """Hash-grid builds so far: one per step (the benchmark's rebuild count)."""
        return self.steps

    def contacts_per_particle(self) -> float:
        """Open pair contacts per particle (each pair counted for both particles)."""
        return float(self.pairs.count.numpy().sum()) / self.n

    def memory_bytes(self) -> int:
        """Device bytes of the state, model, both contact tables, the wall table, the grid points and the grid."""
        per_particle = 24 * 5 + 8 * 6 + 4 + 24  # state, model, scaled points
        cells = self.grid_dims[0] * self.grid_dims[1] * self.grid_dims[2]
        grid = 8 * cells + 16 * self.n  # cell starts and ends; point cells and ids (the sort's scratch not counted)
        return (self.n * per_particle + 2 * table_bytes(self.n, self.capacity) + table_bytes(self.n, self.wall_table.capacity)
                + grid)

    def contact_view(self) -> dict[str, np.ndarray]:
        """Host copy of the current contact table in device order, per row and slot (``warpdem.contacts.host_view``)."""
        return host_view(self.pairs)

    def state(self) -> dict[str, np.ndarray]:
        """Numpy copies in the user's order: ``position_unwrapped`` [m], ``velocity`` [m/s], ``angular_velocity``
        [rad/s], ``force`` [N], ``torque`` [N m]."""
        out, p = {}, self.particle_state
        for key, array in (("position_unwrapped", p.position), ("velocity", p.velocity),
                           ("angular_velocity", p.angular_velocity), ("force", p.force), ("torque", p.torque)):
            values = array.numpy()
            out[key] = np.empty_like(values)
            out[key][self.user_ids] = values
        return out

    def pair_contacts(self) -> dict[str, np.ndarray]:
        """Open pair contacts as ``Simulation.pair_contacts()`` gives them: ``pairs`` (M, 2) user indices (i < j),
        ``normal_force``, ``overlap``, ``tangential_force`` on i, ``sliding``; rows sorted by (i, j)."""
        view = self.contact_view()
        rows, slots = np.nonzero(listed_mask(view))
        a, b = self.user_ids[rows], self.user_ids[view["partner"][rows, slots]]
        keep = a < b  # the copy of the lower user index: its F_t acts on i
        rows, slots, a, b = rows[keep], slots[keep], a[keep], b[keep]
        order = np.lexsort((b, a))
        out = {"pairs": np.stack([a, b], axis=1)[order]}
        for name in ("normal_force", "overlap", "tangential_force", "sliding"):
            out[name] = view[name][rows, slots][order]
        return out


def _full_pair_history(view):
    """The engine's half-list history (``Contacts.pair_view()``) as a full list: each open contact in both
    particles' rows, F_t negated in the partner's row. Returns (counts (N,), rows, partners, F_n, S, F_t,
    sliding), entries sorted by row."""
    n = view["count"].shape[0]
    rows, slots = np.nonzero(listed_mask(view) & (view["overlap"] > 0.0))
    partners = view["partner"][rows, slots].astype(np.int64)
    pick = {name: view[name][rows, slots] for name in ("normal_force", "overlap", "tangential_force", "sliding")}
    all_rows = np.concatenate([rows, partners])
    order = np.argsort(all_rows, kind="stable")
    both = lambda x, y: np.concatenate([x, y])[order]  # noqa: E731
    return (np.bincount(all_rows, minlength=n), all_rows[order], both(partners, rows).astype(np.int32),
            both(pick["normal_force"], pick["normal_force"]), both(pick["overlap"], pick["overlap"]),
            both(pick["tangential_force"], -pick["tangential_force"]), both(pick["sliding"], pick["sliding"]))
