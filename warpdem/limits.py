"""Size limits of a run, checked before anything is allocated (docs/config.md, "Size limits").

- ``MAX_PARTICLES`` = 2e7: about 60x the paper's largest layer (324,884); at the measured
  3.6-6.9 kB of device memory per particle it is 70-140 GB, more than one GPU holds.
- particles x contact capacity < 2^31: the contact tables are addressed with int32 indices.
"""

from __future__ import annotations

from .errors import ConfigError

MAX_PARTICLES = 20_000_000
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
