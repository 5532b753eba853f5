"""What a config will cost, estimated before anything is allocated: particles, memory, time.

``warpdem check`` prints these numbers; :class:`~warpdem.simulation.Simulation` and the lattice
generator refuse sizes beyond the documented limits with a ConfigError instead of running out of
memory (or hanging) while allocating.

The limits themselves are in :mod:`warpdem.limits`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from .container import WALL_NAMES
from .errors import ConfigError
from .layers import lattice_particle_count, load_particle_file, particles_from_config
from .limits import check_particle_count, check_periodic_width, check_run_steps, check_table_size
from .materials import automatic_time_step, shortest_contact_duration
from .contacts import table_bytes
from .neighbors import INITIAL_CAPACITY, estimate_capacity

#: Particle-steps per second of the CPU kernels, measured on a 2-core machine (docs/performance.md).
CPU_PARTICLE_STEPS_PER_S = 3.0e6


def state_bytes(n: int, capacity: int, pair_rolling: bool = False, wall_rolling: bool = False,
                precision: str = "float64", *, walls: int = len(WALL_NAMES), spill: int = 0) -> int:
    """Device bytes of n particles' state and contact tables (pair capacity ``capacity``), without the cell list.

    ``pair_rolling`` / ``wall_rolling``: the tables hold rolling-moment history too; ``precision``:
    the storage of the history ("float64" or "float32", config ``precision.history``); ``walls``:
    how many walls the box has (``Box.present_walls``), one wall-table slot each; ``spill``: slots of
    the pair tables' spill pool (rows longer than ``capacity``).
    """
    state = 24 * 5  # position, velocity, angular velocity, force, torque (vec3d)
    model = 8 * 6 + 4  # radius, mass, inverse mass and inertia, two stiffnesses (float64), species (int32)
    neighbor_list = 24 + 12  # reference positions (vec3d), binned points (vec3 float32)
    order = 4  # the user's index of each device index (int32)
    per_particle = state + model + neighbor_list + order
    return (n * per_particle + 2 * table_bytes(n, capacity, pair_rolling, precision, spill)
            + table_bytes(n, walls, wall_rolling, precision))


@dataclass(frozen=True)
class Estimate:
    """Derived sizes of a run, from the config alone (no device allocation).

    sizes, counts: distinct diameters [m] and how many particles have each; contact_time: the
    shortest loading contact time [s]; dt [s]; skin [m]; capacity: partners of a particle in the
    densest packing (the most a row can list: the memory bound); start_capacity: the slots of a row
    (longer rows spill into a pool); device_bytes: state and contact tables with every row at
    ``capacity`` (an upper bound);
    steps: of vibration (None: no run length).
    """

    particles: int
    sizes: tuple
    counts: tuple
    contact_time: float
    dt: float
    skin: float
    capacity: int
    device_bytes: int
    steps: int | None
    start_capacity: int = INITIAL_CAPACITY

    @property
    def cpu_seconds(self) -> float | None:
        """Estimated wall time [s] on the CPU kernels, from the measured CPU rate."""
        return None if self.steps is None else self.particles * self.steps / CPU_PARTICLE_STEPS_PER_S


def estimate(config) -> Estimate:
    """Sizes, time step and memory of ``config`` (lattice layers are counted, not built)."""
    import numpy as np

    section = config.particles
    if not section:
        raise ConfigError("the config has no 'particles' section (layers or a file)")
    if "layers" in section:
        layers = section["layers"]
        n = lattice_particle_count(config.box.lengths, config.box.periodic, layers)
        check_particle_count(n, "particles.layers")
        per_size = {}
        for item in layers:
            per_size[item["diameter"]] = per_size.get(item["diameter"], 0) + int(
                lattice_particle_count(config.box.lengths, config.box.periodic, [item]))
        sizes, counts = tuple(sorted(per_size)), tuple(per_size[d] for d in sorted(per_size))
    else:
        d = np.asarray(load_particle_file(section["file"])["diameters"], dtype=float).ravel()
        check_particle_count(len(d), f"particles.file {section['file']}")
        values, tally = np.unique(d, return_counts=True)
        sizes, counts = tuple(float(v) for v in values), tuple(int(c) for c in tally)
    n = int(sum(counts))
    t_c = shortest_contact_duration(sizes, config.particle_material, config.wall_material)
    dt = config.time.dt or automatic_time_step(t_c, config.time.dt_fraction, config.particle_particle,
                                               config.particle_wall)
    skin = config.neighbors.skin or 0.2 * min(sizes)
    capacity = config.neighbors.capacity or estimate_capacity(np.asarray(sizes), skin)
    check_table_size(n, capacity)
    memory = state_bytes(n, capacity, config.particle_particle.has_rolling_resistance,
                         config.particle_wall.has_rolling_resistance, config.precision.history,
                         walls=len(config.box.present_walls()))
    return Estimate(n, sizes, counts, t_c, dt, skin, capacity, memory, run_steps(config, dt),
                    config.neighbors.capacity or INITIAL_CAPACITY)


def run_steps(config, dt: float) -> int | None:
    """Steps of vibration the config asks for (``time.cycles`` or ``time.duration``), or None."""
    if not (dt > 0 and math.isfinite(dt)):
        raise ConfigError(f"the time step is {dt!r} s: not a positive number (check time.dt, the materials "
                          f"and the restitution)")
    t = config.time
    if t.cycles is not None:
        return int(round(t.cycles * config.vibration.period / dt))
    if t.duration is not None:
        return int(round(t.duration / dt))
    return None


def preflight(config, device: str | None, *, require_device: bool = True) -> tuple[Estimate, dict]:
    """Everything ``warpdem run`` needs before it writes anything; ``warpdem check`` runs the same.

    A run length of 1 to MAX_STEPS steps, particles that build and validate (lattice rows that
    fit, a particle file whose arrays pass ``validate_particles``), a periodic box wide enough for
    the neighbour search, the device (``require_device``), and the memory: on a GPU against its
    free memory, on the CPU against the host's available memory. Raises ConfigError (or
    ParticleInputError) with one line saying what is wrong and what to do instead. Returns the
    estimate and the particle arrays it built (``Simulation(config, _particles=...)`` reuses them).
    """
    est = estimate(config)
    if est.steps is None:
        raise ConfigError("the config gives no run length: set time.cycles (drive periods) or time.duration [s]")
    check_run_steps(est.steps, est.dt)
    particles = particles_from_config(config)  # builds the lattice / validates the file (cheap: numpy)
    check_periodic_width(config, float(particles["diameters"].max()), est.skin)
    if require_device:
        resolve_device(device, est)
    check_memory(est, device)
    return est, particles


def check_memory(est: Estimate, device: str | None) -> None:
    """Refuse a run whose estimated memory exceeds the GPU's free memory or the host's available memory."""
    free = device_free_bytes(device)
    if free is not None and est.device_bytes > free:
        raise ConfigError(f"the run needs about {est.device_bytes / 2**20:.0f} MiB of device memory, "
                          f"{device} has {free / 2**20:.0f} MiB free")
    host = host_available_bytes()
    if free is None and host is not None and est.device_bytes > host:
        raise ConfigError(f"the run needs about {est.device_bytes / 2**30:.1f} GiB of memory, this machine has "
                          f"{host / 2**30:.1f} GiB available: use a smaller box or a GPU with more memory")


def host_available_bytes() -> int | None:
    """Memory available to a new allocation on this machine [bytes] (Linux /proc/meminfo), or None."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def resolve_device(device: str | None, est: Estimate | None = None) -> str:
    """The Warp device name ``device`` stands for; ConfigError when this machine lacks it."""
    import warp as wp

    if device is None:
        return str(wp.get_device())
    if device.startswith("cuda") and not wp.is_cuda_available():
        hint = ""
        if est is not None and est.cpu_seconds is not None:
            hint = (f" (estimated {human_seconds(est.cpu_seconds)} for {est.particles} particles x "
                    f"{est.steps:.3g} steps at {CPU_PARTICLE_STEPS_PER_S:.0e} particle-steps/s)")
        raise ConfigError(f"device {device!r}: this machine has no CUDA GPU; run on the CPU with "
                          f"--device cpu{hint}")
    try:
        return str(wp.get_device(device))
    except (ValueError, RuntimeError):
        names = ", ".join(str(d) for d in wp.get_devices())
        raise ConfigError(f"device {device!r} is not available here (devices: {names})") from None


def device_free_bytes(device: str | None) -> int | None:
    """Free memory [bytes] of a CUDA device, or None for the CPU / when it cannot be read."""
    try:
        import warp as wp

        dev = wp.get_device(device)
        if not dev.is_cuda:
            return None
        return int(dev.free_memory)
    except Exception:  # noqa: BLE001 (an estimate only: any failure means "unknown")
        return None


def human_seconds(seconds: float) -> str:
    """'45 s', '12 min', '3.4 h', '2.1 days'."""
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    if seconds < 172800:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} days"
