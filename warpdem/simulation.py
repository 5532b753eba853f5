"""The :class:`Simulation`: particle state, container, contacts and the time loop.

One step (velocity Verlet, see docs/model.md):

1. half kick with the forces of t, drift the positions by dt;
2. advance the device clock to t + dt;
3. neighbour-list check, conditional rebuild (on the device);
4. body forces + wall contacts, then particle pairs, at t + dt with mid-step velocities;
5. second half kick, blow-up checks.

Everything is preallocated and the time lives on the device, so on CUDA the step is
captured once in a graph and replayed (:class:`~warpdem.integrator.Integrator`, which owns the
launchers and the graph cache; the Simulation builds the parts and is the public facade). Device error flags are read every
``guard.check_interval`` steps; a raised flag stops the run with a SimulationError.
"""

from __future__ import annotations

import logging
import math
import time as _time

import numpy as np
import warp as wp

from . import kernels as _kernels  # noqa: F401  (documents that kernels ship with the package)
from .config import SimulationConfig
from .container import WALL_NAMES, Wall
from .budget import state_bytes
from .limits import check_periodic_width, check_table_size
from .errors import ParticleInputError, SimulationError
from .kernels import errors as kerr
from .kernels import stats as kstats
from .kernels.contact_laws import InteractionParams
from .kernels.contacts import for_table
from .kernels.drive import Drive
from .kernels.errors import ErrorFlags
from .kernels.state import Box as BoxStruct
from .kernels.state import ParticleModel, ParticleState, Walls
from .materials import (
    NORMAL_MODELS,
    automatic_time_step,
    particle_stiffness,
    shortest_contact_duration,
    sphere_mass,
    wall_loading_stiffness,
)
from .contacts import Contacts, listed_mask
from .integrator import Integrator
from .neighbors import INITIAL_CAPACITY, NeighborList
from .ordering import ParticleOrder
from .stats import Statistics, disabled_stats
from .validation import validate_particles

log = logging.getLogger("warpdem")

_ERROR_TEXT = {
    kerr.NONFINITE: "non-finite position or velocity (NaN/inf)",
    kerr.RUNAWAY_SPEED: "runaway speed",
    kerr.WALL_PENETRATION: "wall penetration",
}


def _interaction_struct(interaction) -> InteractionParams:
    p = InteractionParams()
    p.model = NORMAL_MODELS[interaction.model]
    p.restitution = interaction.restitution
    p.mu_static = interaction.static_friction
    p.mu_dynamic = interaction.dynamic_friction
    p.tangential_ratio = interaction.tangential_stiffness_ratio
    p.damping_factor = interaction.damping_factor
    p.rolling_resistance = interaction.rolling_resistance
    return p


class Simulation:
    """A vibrated granular layer (or any sphere packing) in a container.

    Args:
        config: a :class:`~warpdem.config.SimulationConfig` or a mapping for
            :meth:`SimulationConfig.from_mapping`; its ``particles`` section generates
            the particles (see :mod:`warpdem.layers`).
        device: Warp device, ``"cpu"`` or ``"cuda:0"``; default: Warp's default device.
        use_graph: capture the step in a CUDA graph (CUDA only; default True).
        statistics: book collision and energy statistics in the step (``sim.statistics``,
            see :mod:`warpdem.stats`); off by default.
    """

    def __init__(self, config=None, *, device=None, use_graph=True, statistics=False, _particles=None):
        self.config = config if isinstance(config, SimulationConfig) else SimulationConfig.from_mapping(config)
        self.device = wp.get_device(device)
        if _particles is None:
            from .layers import particles_from_config

            _particles = particles_from_config(self.config)
        self._use_graph = bool(use_graph)
        self._valid = True
        self._step = 0
        self._open_buffers = None
        self._floor_count = None
        self._overlap_buffers = None
        self.statistics = None
        self._setup(**_particles)
        self._no_stats = disabled_stats(self.device)
        if statistics:
            self.statistics = Statistics(self, species_count=int(self._species.max()) + 1)
            self.statistics.reset()

    @classmethod
    def from_particles(
        cls,
        config=None,
        *,
        positions,
        diameters,
        velocities=None,
        angular_velocities=None,
        species=None,
        device=None,
        overlap_tolerance=None,
        use_graph=True,
        statistics=False,
    ) -> "Simulation":
        """Simulation of an explicit particle set (container frame, SI units).

        Args:
            config: config or mapping; default: the paper's materials, container at rest.
            positions: centres [m], shape (N, 3).
            diameters: [m], shape (N,), all > 0.
            velocities: [m/s] relative to the container, shape (N, 3); default 0.
            angular_velocities: [rad/s], shape (N, 3); default 0.
            species: integer labels, shape (N,); default 0.
            overlap_tolerance: largest initial overlap accepted, as a fraction of the
                pair's mean diameter (particle-particle) or of the radius (walls); default:
                the resting overlap under the set's weight (``materials.default_overlap_tolerance``),
                so a settled state round-trips.
        """
        cfg = config if isinstance(config, SimulationConfig) else SimulationConfig.from_mapping(config)
        particles = validate_particles(
            cfg,
            positions=positions,
            diameters=diameters,
            velocities=velocities,
            angular_velocities=angular_velocities,
            species=species,
            overlap_tolerance=overlap_tolerance,
        )
        return cls(cfg, device=device, use_graph=use_graph, statistics=statistics, _particles=particles)

    # ------------------------------------------------------------------ setup
    def _setup(self, *, positions, diameters, velocities, angular_velocities, species):
        cfg = self.config
        dev = self.device
        n = len(diameters)
        if n == 0:
            raise ParticleInputError("the particle set is empty")
        self.n = n
        radius = 0.5 * diameters
        mass = sphere_mass(diameters, cfg.particle_material.density)
        inertia = 0.4 * mass * radius**2

        model = ParticleModel()  # what the particles are (fixed during the run)
        model.radius = wp.array(radius, dtype=wp.float64, device=dev)
        model.mass = wp.array(mass, dtype=wp.float64, device=dev)
        model.inv_mass = wp.array(1.0 / mass, dtype=wp.float64, device=dev)
        model.inv_inertia = wp.array(1.0 / inertia, dtype=wp.float64, device=dev)
        model.stiffness = wp.array(particle_stiffness(diameters, cfg.particle_material), dtype=wp.float64,
                                   device=dev)
        model.wall_stiffness = wp.array(
            wall_loading_stiffness(diameters, cfg.particle_material, cfg.wall_material), dtype=wp.float64, device=dev
        )
        model.species = wp.array(species, dtype=wp.int32, device=dev)
        self.model = model
        self._diameters = np.array(diameters, dtype=np.float64)  # the user's order (host copies)
        self._species = np.array(species, dtype=np.int32)
        self._masses = np.array(mass, dtype=np.float64)
        state = ParticleState()  # how they move (every step)
        state.position = wp.array(positions, dtype=wp.vec3d, device=dev)
        state.velocity = wp.array(velocities, dtype=wp.vec3d, device=dev)
        state.angular_velocity = wp.array(angular_velocities, dtype=wp.vec3d, device=dev)
        state.force = wp.zeros(n, dtype=wp.vec3d, device=dev)
        state.torque = wp.zeros(n, dtype=wp.vec3d, device=dev)
        self.particle_state = state

        box = BoxStruct()
        box.lengths = wp.vec3d(*cfg.box.lengths)
        box.periodic = wp.vec3i(int(cfg.box.periodic[0]), int(cfg.box.periodic[1]), 0)
        self._box = box

        points, normals, _ = cfg.box.wall_planes()
        present = list(cfg.box.present_walls())  # one wall-table column each; absent walls take no slot
        walls = Walls()
        walls.point = wp.array(points[present], dtype=wp.vec3d, device=dev)
        walls.normal = wp.array(normals[present], dtype=wp.vec3d, device=dev)
        walls.velocity = wp.zeros(len(present), dtype=wp.vec3d, device=dev)
        self._walls = walls
        self._wall_normals = normals

        self.contact_time = shortest_contact_duration(diameters, cfg.particle_material, cfg.wall_material)
        # automatic step: shortened for hysteretic e < 0.5, whose unloading branch is stiffer by 1/e^2
        auto_dt = automatic_time_step(self.contact_time, cfg.time.dt_fraction, cfg.particle_particle,
                                      cfg.particle_wall)
        self.dt = cfg.time.dt if cfg.time.dt is not None else auto_dt
        if cfg.time.dt is not None and self.dt > auto_dt * (1 + 1e-9):
            log.warning("time.dt = %.3g s is longer than the %.3g s that resolves the hysteretic unloading branch "
                        "(K_u = K_l/e^2) at the smallest restitution; restitution may be off (docs/model.md)",
                        self.dt, auto_dt)
        self.skin = cfg.neighbors.skin if cfg.neighbors.skin is not None else 0.2 * float(np.min(diameters))
        capacity = cfg.neighbors.capacity or INITIAL_CAPACITY  # longer rows spill into a pool grown as needed
        check_table_size(n, capacity)

        drive = Drive()
        drive.amplitude = cfg.vibration.amplitude
        drive.omega = cfg.vibration.omega
        drive.phase = cfg.vibration.phase
        drive.ramp_time = cfg.vibration.ramp_time
        self._drive = drive
        rest = Drive()
        rest.amplitude, rest.omega, rest.phase, rest.ramp_time = 0.0, 0.0, 0.0, 0.0
        self._rest = rest
        self._gravity = wp.vec3d(0.0, 0.0, -cfg.gravity)
        self._pp = _interaction_struct(cfg.particle_particle)
        self._pw = _interaction_struct(cfg.particle_wall)

        self.clock = wp.zeros(1, dtype=wp.int64, device=dev)
        errors = ErrorFlags()
        errors.raised = wp.zeros(kerr.NUM_ERROR_CODES, dtype=wp.int32, device=dev)
        errors.particle = wp.zeros(kerr.NUM_ERROR_CODES, dtype=wp.int32, device=dev)
        errors.step = wp.zeros(kerr.NUM_ERROR_CODES, dtype=wp.int64, device=dev)
        errors.value = wp.zeros(kerr.NUM_ERROR_CODES, dtype=wp.float64, device=dev)
        self._errors = errors

        self.contacts = Contacts(n, capacity, dev, walls=cfg.box.present_walls(), pair_rolling=cfg.particle_particle.has_rolling_resistance,
                                 wall_rolling=cfg.particle_wall.has_rolling_resistance,
                                 precision=cfg.precision.history)
        self.neighbors = NeighborList(model.radius, box, skin=self.skin, contacts=self.contacts, device=dev)
        if cfg.neighbors.bucket_capacity is not None:
            log.warning("neighbors.bucket_capacity has no effect: the cell list is sorted and has no per-cell "
                        "capacity; remove the key")
        self.order = ParticleOrder(n, dev, cfg.neighbors.sort_interval)
        check_periodic_width(cfg, float(np.max(diameters)), self.skin)
        self.integrator = Integrator(
            model=self.model, state=self.particle_state, contacts=self.contacts, neighbors=self.neighbors,
            walls=walls, box=box, pair_params=self._pp, wall_params=self._pw, gravity=self._gravity,
            clock=self.clock, errors=errors, dt=self.dt, speed_limit=cfg.guard.speed_limit,
            penetration_limit=cfg.guard.penetration_limit, device=dev, use_graph=self._use_graph,
        )
        if self.order.interval > 0:
            self.sort_particles()  # the user's order can be anything: start from a spatial one
        # the forces of t = 0 (velocity Verlet needs them); no history increment
        self.integrator.initial_forces(drive=self._drive, stats=disabled_stats(dev))
        self._check_errors()

    # ------------------------------------------------------------ the step
    def _advance(self, steps, drive, damping_rate, mode, stats):
        if not self._valid:
            raise SimulationError("this simulation stopped on an error earlier; its state is invalid")
        self.integrator.advance(steps, drive=drive, damping_rate=damping_rate, stats=stats, mode=mode,
                                chunk=self.config.guard.check_interval, after_chunk=self._after_chunk)

    def _after_chunk(self, steps):
        before, self._step = self._step, self._step + steps
        self._check_errors()
        if self.order.due(before, self._step):
            self.sort_particles()

    # -------------------------------------------------------- memory order
    def _per_particle_arrays(self):
        """(arrays, blocks) of every per-particle device array outside the contact tables and the list."""
        m, p = self.model, self.particle_state
        arrays = [m.radius, m.mass, m.inv_mass, m.inv_inertia, m.stiffness, m.wall_stiffness, m.species,
                  p.position, p.velocity, p.angular_velocity, p.force, p.torque]
        blocks = []
        if self.statistics is not None:
            extra, blocks = self.statistics.per_particle_arrays()
            arrays += extra
        return arrays, blocks

    def _apply_order(self, perm):
        arrays, blocks = self._per_particle_arrays()
        self.order.apply(perm, arrays=arrays, blocks=blocks, contacts=self.contacts, neighbors=self.neighbors)

    def sort_particles(self):
        """Sort the particles in device memory by cell now (``warpdem.ordering``); results do not change
        beyond the order of floating-point sums. Runs by itself every ``neighbors.sort_interval`` steps (if > 0)."""
        self._apply_order(self.neighbors.spatial_order(self.particle_state.position))

    def adopt_order(self, ids):
        """Put the particles in the device order ``ids`` (ids[s]: the user's index at device index s;
        checkpoint loading: the model is rebuilt in the user's order, the state is then restored)."""
        ids = np.asarray(ids, dtype=np.int64)
        if ids.shape != (self.n,) or not np.array_equal(np.sort(ids), np.arange(self.n)):
            raise ValueError(f"particle ids must be a permutation of 0..{self.n - 1}")
        where = np.empty(self.n, dtype=np.int64)
        where[self.order.user_ids] = np.arange(self.n)  # device index of each user particle now
        self._apply_order(wp.array(where[ids].astype(np.int32), dtype=wp.int32, device=self.device))

    def step(self, n: int = 1):
        """Advance n time steps of the vibrated container."""
        if n < 0:
            raise ValueError(f"step count must be >= 0, got {n}")
        stats = self.statistics.record if self.statistics is not None else self._no_stats
        self._advance(int(n), self._drive, 0.0, "vibrate", stats)

    def run(self, duration: float | None = None, cycles: float | None = None, *, progress_every: float = 30.0):
        """Advance by ``duration`` seconds or by ``cycles`` drive periods (exactly one of them).

        The step count is rounded to the nearest integer. Logs progress (simulated time,
        steps/s, particle-steps/s) at most every ``progress_every`` wall-clock seconds.
        """
        if (duration is None) == (cycles is None):
            raise ValueError("give exactly one of duration [s] or cycles")
        if cycles is not None:
            period = self.config.vibration.period
            if not math.isfinite(period):
                raise ValueError("cycles need a vibration frequency > 0")
            duration = cycles * period
        total = int(round(duration / self.dt))
        start, last = _time.perf_counter(), _time.perf_counter()
        chunk = max(1, self.config.guard.check_interval)
        done = 0
        while done < total:
            k = min(chunk, total - done)
            self.step(k)
            done += k
            now = _time.perf_counter()
            if now - last > progress_every:
                rate = done / (now - start)
                log.info("t = %.6g s, %d/%d steps, %.3g steps/s, %.3g particle-steps/s, ETA %.0f s",
                         self.time, done, total, rate, rate * self.n, (total - done) / rate)
                last = now

    def settle(self, duration: float, *, damping_rate: float):
        """Let the packing settle for ``duration`` [s] with the container at rest.

        A global viscous drag (force -rate m v, torque -rate I w, ``damping_rate`` in 1/s)
        is on only here. Afterwards the clock restarts at 0, so the vibration starts at
        rest relative to the container; the contact histories are kept.
        """
        steps = int(round(duration / self.dt))
        self._advance(steps, self._rest, float(damping_rate), ("settle", float(damping_rate)), self._no_stats)
        self.clock.zero_()
        self._step = 0
        if self.statistics is not None:
            self.statistics.reset()

    # ------------------------------------------------------------- errors
    def _check_errors(self):
        raised = self._errors.raised.numpy()
        if not raised.any():
            return
        self._valid = False
        particle = self._errors.particle.numpy()
        step = self._errors.step.numpy()
        value = self._errors.value.numpy()
        codes = np.flatnonzero(raised)
        code = int(codes[np.argmin(step[codes])])  # the first event (each code keeps its own first one)
        i, s, v = self.order.user_index(int(particle[code])), int(step[code]), float(value[code])
        where = f"at step {s} (t = {s * self.dt:.6g} s), particle {i}"
        if code == kerr.WALL_PENETRATION:
            detail = f"overlap {v:.3g} radii > limit {self.config.guard.penetration_limit}"
        elif code == kerr.RUNAWAY_SPEED:
            detail = f"speed {v:.3g} m/s > limit {self.config.guard.speed_limit} m/s"
        else:
            detail = "the state blew up"
        raise SimulationError(
            f"{_ERROR_TEXT[code]} {where}: {detail}. Likely cause: a time step too large for the "
            f"contact stiffness (dt = {self.dt:.3g} s, shortest contact {self.contact_time:.3g} s), "
            f"or overlapping initial positions"
        )

    # ------------------------------------------------------------ queries
    @property
    def steps(self) -> int:
        """Completed steps since the vibration started."""
        return self._step

    def state_arrays(self) -> dict:
        """The evolving device arrays (checkpoints; device order): x, v, w, F, tau, the clock and the order."""
        p = self.particle_state
        return {"position": p.position, "velocity": p.velocity, "angular_velocity": p.angular_velocity,
                "force": p.force, "torque": p.torque, "clock": self.clock, **self.order.arrays()}

    @property
    def diameters(self) -> np.ndarray:
        """Particle diameters [m], in the user's order (copy)."""
        return self._diameters.copy()

    @property
    def species(self) -> np.ndarray:
        """Species labels, in the user's order (copy)."""
        return self._species.copy()

    @property
    def masses(self) -> np.ndarray:
        """Particle masses [kg], in the user's order (copy)."""
        return self._masses.copy()

    def set_contact_capacity(self, capacity: int, spill: int = 0):
        """Reallocate the pair tables with ``capacity`` slots per row and a spill pool of ``spill`` slots,
        empty (checkpoint loading)."""
        self.contacts.resize(capacity, spill=spill, keep=False)
        self.integrator.drop_graphs()

    def resume_at(self, step: int):
        """Set the step counter after the device state (the clock included) was restored (checkpoints)."""
        self._step = int(step)

    @property
    def steps_per_graph(self) -> int:
        """Steps captured in one CUDA graph launch (default 1; more means fewer launches). Set it to
        change; the graphs are recaptured. No effect without graphs (the CPU)."""
        return self.integrator.steps_per_graph

    @steps_per_graph.setter
    def steps_per_graph(self, value):
        self.integrator.steps_per_graph = value

    @property
    def uses_graph(self) -> bool:
        """Whether steps replay a captured CUDA graph (False on the CPU or after a capture failure)."""
        return self.integrator.uses_graph

    @property
    def time(self) -> float:
        """Simulated time t = steps * dt [s] (float64)."""
        return self._step * self.dt

    @property
    def neighbor_rebuilds(self) -> int:
        """Number of neighbour-list builds so far (including the first)."""
        return int(self.neighbors.rebuilds.numpy()[0])

    def state(self) -> dict[str, np.ndarray]:
        """Numpy copies of the per-particle arrays (container frame, SI units), in the user's order.

        Keys: ``position`` [m] (wrapped into the box on periodic axes), ``position_unwrapped``,
        ``velocity`` [m/s] relative to the container, ``angular_velocity`` [rad/s],
        ``diameter`` [m], ``species``, ``force`` [N], ``torque`` [N m].
        """
        p, user = self.particle_state, self.order.to_user
        unwrapped = user(p.position.numpy())
        wrapped = unwrapped.copy()
        for axis in range(2):
            if self.config.box.periodic[axis]:
                L = self.config.box.lengths[axis]
                wrapped[:, axis] -= L * np.floor(wrapped[:, axis] / L)
        return {
            "position": wrapped,
            "position_unwrapped": unwrapped,
            "velocity": user(p.velocity.numpy()),
            "angular_velocity": user(p.angular_velocity.numpy()),
            "diameter": self.diameters,
            "species": self.species,
            "force": user(p.force.numpy()),
            "torque": user(p.torque.numpy()),
        }

    def pair_contacts(self, *, open_only: bool = True) -> dict[str, np.ndarray]:
        """The pair contact table in the user's numbering, one entry per listed pair (host copy).

        Keys: ``pairs`` (M, 2) user indices (i < j), ``normal_force`` F_n [N], ``overlap`` S [m]
        (0: not touching), ``tangential_force`` F_t on particle i [N], ``sliding`` (0/1) and, with
        rolling resistance on, ``rolling_torque`` on i [N m]; rows sorted by (i, j). ``open_only``:
        only the pairs touching now (S > 0), else every pair of the neighbour list.
        """
        view, ids = self.contacts.pair_view(), self.order.user_ids
        listed = listed_mask(view)
        rows, slots = np.nonzero(listed)
        keep = view["overlap"][rows, slots] > 0 if open_only else np.ones(len(rows), dtype=bool)
        rows, slots = rows[keep], slots[keep]
        a, b = ids[rows], ids[view["partner"][rows, slots]]
        turned = a > b  # stored in the row of the higher user index: F_t and M_r act on that particle
        pairs = np.stack([np.minimum(a, b), np.maximum(a, b)], axis=1)
        order = np.lexsort((pairs[:, 1], pairs[:, 0]))
        out = {"pairs": pairs[order]}
        for name in ("normal_force", "overlap", "sliding", "tangential_force", "rolling_torque"):
            if name not in view:
                continue
            values = view[name][rows, slots]
            if name in ("tangential_force", "rolling_torque"):
                values = np.where(turned[:, None], -values, values)
            out[name] = values[order]
        return out

    def wall_forces(self) -> dict[str, np.ndarray]:
        """Contact force [N] exerted by the particles on each wall, shape (3,) per wall name."""
        view = self.contacts.wall_view()
        fn, ft = view["normal_force"], view["tangential_force"]
        on_particles = fn[:, :, None] * self._wall_normals[None, :, :] + ft
        total = -on_particles.sum(axis=0)
        return {name: total[k] for k, name in enumerate(WALL_NAMES)}

    def kinetic_energy(self) -> tuple[float, float]:
        """(translational, rotational) kinetic energy [J] in the container frame."""
        p = self.particle_state
        m = self.model.mass.numpy()
        v = p.velocity.numpy()
        w = p.angular_velocity.numpy()
        inertia = 1.0 / self.model.inv_inertia.numpy()
        return 0.5 * float(np.sum(m * np.sum(v * v, axis=1))), 0.5 * float(np.sum(inertia * np.sum(w * w, axis=1)))

    def potential_energy(self) -> float:
        """Gravitational potential energy sum m g z [J] (container frame, floor at z = 0)."""
        z = self.particle_state.position.numpy()[:, 2]
        return float(np.sum(self.model.mass.numpy() * self.config.gravity * z))

    def center_of_mass(self) -> np.ndarray:
        """Centre of mass [m], shape (3,), container frame, unwrapped positions."""
        m = self.model.mass.numpy()
        return (m[:, None] * self.particle_state.position.numpy()).sum(axis=0) / m.sum()

    def floor_clearance(self) -> float:
        """Smallest z - r over the particles [m] (negative: some particle presses into the floor)."""
        return float(np.min(self.particle_state.position.numpy()[:, 2] - self.model.radius.numpy()))

    def open_contacts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per particle, in the user's order: stored elastic energy of the contacts it owns [J], open
        pair contacts it owns (a pair is owned by the particle whose contact row holds it) and open wall
        contacts; computed on the device."""
        if self._open_buffers is None:
            self._open_buffers = (wp.zeros(self.n, dtype=wp.float64, device=self.device),
                                  wp.zeros(self.n, dtype=wp.int32, device=self.device),
                                  wp.zeros(self.n, dtype=wp.int32, device=self.device))
        energy, pairs, walls = self._open_buffers
        wp.launch(for_table(kstats.open_contact_energy, self.contacts.pairs), self.n,
                  inputs=[self.model, self.contacts.pairs, self.contacts.walls, self._pp, self._pw,
                          energy, pairs, walls], device=self.device)
        user = self.order.to_user
        return user(energy.numpy()), user(pairs.numpy()), user(walls.numpy())

    def floor_contacts(self) -> int:
        """Number of particles touching the floor now (one scalar copied from the device)."""
        if self._floor_count is None:
            self._floor_count = wp.zeros(1, dtype=wp.int32, device=self.device)
        self._floor_count.zero_()
        wp.launch(for_table(kstats.count_wall_contacts, self.contacts.walls), self.n, device=self.device,
                  inputs=[self.contacts.walls, self.contacts.wall_column(Wall.FLOOR), self._floor_count])
        return int(self._floor_count.numpy()[0])

    def contact_overlaps(self) -> dict[str, float]:
        """Overlaps of the open contacts now, from the stored (float64 or ``precision.history``)
        overlaps: ``mean`` and ``max`` of S / (r_i + r_j) over the pair contacts (NaN without any),
        ``floor_max`` of S / d over the floor contacts (0 without any), ``pairs`` [1]."""
        if self._overlap_buffers is None:
            self._overlap_buffers = (wp.zeros(self.n, dtype=wp.float64, device=self.device),
                                     wp.zeros(self.n, dtype=wp.float64, device=self.device),
                                     wp.zeros(self.n, dtype=wp.int32, device=self.device),
                                     wp.zeros(self.n, dtype=wp.float64, device=self.device))
        total, largest, pairs, floor = self._overlap_buffers
        wp.launch(for_table(kstats.contact_overlaps, self.contacts.pairs), self.n,
                  inputs=[self.model, self.contacts.pairs, self.contacts.walls, self.contacts.wall_column(Wall.FLOOR),
                          total, largest, pairs, floor], device=self.device)
        n = int(pairs.numpy().sum())
        return {"mean": float(total.numpy().sum() / n) if n else float("nan"),
                "max": float(largest.numpy().max()) if n else float("nan"),
                "floor_max": float(floor.numpy().max()) if self.n else 0.0, "pairs": n}

    def stored_elastic_energy(self) -> float:
        """Elastic energy of the open contacts [J]: F_n^2/(2 K_u) + |F_t|^2/(2 K_t) (docs/model.md)."""
        return float(self.open_contacts()[0].sum())

    def memory_bytes(self) -> int:
        """Device memory held by the particle state, contact tables and cell list [bytes]."""
        cfg = self.config
        return state_bytes(self.n, self.neighbors.capacity, cfg.particle_particle.has_rolling_resistance,
                           cfg.particle_wall.has_rolling_resistance, cfg.precision.history,
                           walls=len(self.contacts.wall_ids), spill=self.contacts.spill) + self.neighbors.grid_bytes()

    def __repr__(self):
        return (f"Simulation(n={self.n}, device={self.device}, dt={self.dt:.3g} s, steps={self._step}, "
                f"box={self.config.box.lengths})")
