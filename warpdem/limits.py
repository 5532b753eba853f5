"""Size limits of a run, checked before anything is allocated (docs/config.md, "Size limits").

- ``MAX_PARTICLES`` = 2e7: about 60x the paper's largest layer (324,884); at the measured
  3.6-6.9 kB of device memory per particle it is 70-140 GB, more than one GPU holds.
- particles x contact capacity < 2^31: the contact tables are addressed with int32 indices.
- 1 <= steps <= ``MAX_STEPS`` = 1e11 per run (38 days for 1e5 particles at 3e9 particle-steps/s).
- periodic edges at least 2 (2 r_max + skin), so that the neighbour search finds each pair once.
"""

from __future__ import annotations

from .errors import ConfigError, ParticleInputError

MAX_PARTICLES = 20_000_000
#: Most steps one run may ask for: 1e11 is 38 days for 1e5 particles at 3e9 particle-steps/s.
MAX_STEPS = 10**11
#: int32 addressing of the contact tables: particles x capacity must stay below this.
MAX_TABLE_SLOTS = 2**31 - 1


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


def check_run_steps(steps: int, dt: float) -> None:
    """Refuse a run length of no step or of more than MAX_STEPS steps."""
    if steps < 1:
        raise ConfigError(f"the run length is shorter than one time step (dt = {dt:.3g} s): nothing to run")
    if steps > MAX_STEPS:
        raise ConfigError(f"the run asks for {steps:.3g} steps of dt = {dt:.3g} s, more than the limit of "
                          f"{MAX_STEPS:.0e} (docs/config.md, size limits): check time.dt and the run length")


def required_periodic_width(d_max: float, skin: float) -> float:
    """Smallest periodic box edge [m]: twice the neighbour cell, 2 (2 r_max + skin)."""
    return 2.0 * (d_max + skin)


def check_periodic_width(config, d_max: float, skin: float) -> None:
    """Refuse periodic edges narrower than required_periodic_width (a pair would be found twice)."""
    width = required_periodic_width(d_max, skin)
    for axis in range(2):
        if config.box.periodic[axis] and config.box.lengths[axis] < width:
            raise ParticleInputError(
                f"periodic box edge {'xy'[axis]} = {config.box.lengths[axis]:.6g} m is narrower than "
                f"2 (2 r_max + skin) = {width:.6g} m")
