"""What a config will cost, estimated before anything is allocated: particles, memory, time.

``warpdem check`` prints these numbers; :class:`~warpdem.simulation.Simulation` and the lattice
generator refuse sizes beyond the documented limits with a ConfigError instead of running out of
memory (or hanging) while allocating.

Limits (docs/config.md, "Size limits"):

- ``MAX_PARTICLES`` = 2e7: about 60x the paper's largest layer (324,884); at the measured
  3.6-6.9 kB of device memory per particle it is 70-140 GB, more than one GPU holds.
- particles x contact capacity < 2^31: the contact tables are addressed with int32 indices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import ConfigError

MAX_PARTICLES = 20_000_000
#: int32 addressing of the contact tables: particles x capacity must stay below this.
MAX_TABLE_SLOTS = 2**31 - 1
#: Particle-steps per second of the CPU kernels, measured on a 2-core machine (docs/performance.md).
CPU_PARTICLE_STEPS_PER_S = 3.0e6


def lattice_particle_count(lengths, periodic, layers) -> float:
    """Spheres the stratified lattice of ``layers`` (mappings with diameter [m] and count) holds.

    Float arithmetic, so absurd inputs give a large number instead of an allocation.
    """
    total = 0.0
    for item in layers:
        per_layer = 1.0
        for axis in range(2):
            per_layer *= max(0.0, math.ceil(min(lengths[axis] / item["diameter"], 1e30) - 1e-12) - 1.0)
        total += per_layer * item["count"]
    return total


def check_particle_count(n: float, what: str = "the config") -> None:
    """Refuse more than MAX_PARTICLES particles before they are built."""
    if n > MAX_PARTICLES:
        raise ConfigError(f"{what} makes {n:.3g} particles, more than the limit of {MAX_PARTICLES:.3g} "
                          f"(docs/config.md, size limits): use a smaller box or larger spheres")


def check_table_size(n: int, capacity: int) -> None:
    """Refuse contact tables that int32 indices cannot address."""
    check_particle_count(n)
    if n * capacity > MAX_TABLE_SLOTS:
        raise ConfigError(f"{n} particles x {capacity} contact partners = {n * capacity:.3g} table slots exceed "
                          f"int32 addressing (2^31): the size ratio is too wide for the automatic capacity; "
                          f"set neighbors.capacity")


@dataclass(frozen=True)
class Estimate:
    """Derived sizes of a run, from the config alone (no device allocation).

    sizes, counts: distinct diameters [m] and how many particles have each; contact_time: the
    shortest loading contact time [s]; dt [s]; skin [m]; capacity: contact partners per
    particle; device_bytes: state and contact tables; steps: of vibration (None: no run length).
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

    @property
    def cpu_seconds(self) -> float | None:
        """Estimated wall time [s] on the CPU kernels, from the measured CPU rate."""
        return None if self.steps is None else self.particles * self.steps / CPU_PARTICLE_STEPS_PER_S


def estimate(config) -> Estimate:
    """Sizes, time step and memory of ``config`` (lattice layers are counted, not built)."""
    import numpy as np

    from .materials import shortest_contact_duration
    from .neighbors import estimate_capacity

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
        from .layers import load_particle_file

        d = np.asarray(load_particle_file(section["file"])["diameters"], dtype=float).ravel()
        check_particle_count(len(d), f"particles.file {section['file']}")
        values, tally = np.unique(d, return_counts=True)
        sizes, counts = tuple(float(v) for v in values), tuple(int(c) for c in tally)
    n = int(sum(counts))
    t_c = shortest_contact_duration(sizes, config.particle_material, config.wall_material)
    dt = config.time.dt or config.time.dt_fraction * t_c
    skin = config.neighbors.skin or 0.2 * min(sizes)
    capacity = config.neighbors.capacity or estimate_capacity(np.asarray(sizes), skin)
    check_table_size(n, capacity)
    from .simulation import state_bytes

    memory = state_bytes(n, capacity, config.particle_particle.has_rolling_resistance,
                         config.particle_wall.has_rolling_resistance)
    return Estimate(n, sizes, counts, t_c, dt, skin, capacity, memory, run_steps(config, dt))


def run_steps(config, dt: float) -> int | None:
    """Steps of vibration the config asks for (``time.cycles`` or ``time.duration``), or None."""
    t = config.time
    if t.cycles is not None:
        return int(round(t.cycles * config.vibration.period / dt))
    if t.duration is not None:
        return int(round(t.duration / dt))
    return None


def preflight(config, device: str | None) -> Estimate:
    """What ``warpdem run`` needs before it writes anything: a run length, the device, the memory.

    Raises ConfigError with one line saying what is missing and what to do instead.
    """
    est = estimate(config)
    if est.steps is None:
        raise ConfigError("the config gives no run length: set time.cycles (drive periods) or time.duration [s]")
    resolve_device(device, est)
    free = device_free_bytes(device)
    if free is not None and est.device_bytes > free:
        raise ConfigError(f"the run needs about {est.device_bytes / 2**20:.0f} MiB of device memory, "
                          f"{device} has {free / 2**20:.0f} MiB free")
    return est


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
