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
    """Derived sizes of a run: particles, contact capacity, device bytes, steps, CPU time [s]."""

    particles: int
    capacity: int
    device_bytes: int
    steps: int | None  # None: the config gives no run length

    @property
    def cpu_seconds(self) -> float | None:
        """Estimated wall time on the CPU kernels, from the measured CPU rate."""
        return None if self.steps is None else self.particles * self.steps / CPU_PARTICLE_STEPS_PER_S


def run_steps(config, dt: float) -> int | None:
    """Steps of vibration the config asks for (``time.cycles`` or ``time.duration``), or None."""
    t = config.time
    if t.cycles is not None:
        return int(round(t.cycles * config.vibration.period / dt))
    if t.duration is not None:
        return int(round(t.duration / dt))
    return None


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
