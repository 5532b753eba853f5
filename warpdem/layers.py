"""Stratified square-lattice layers, the paper's initial condition (model.md section 6).

Each layer holds n x n spheres with n = ceil(L / d) - 1 per row: spaced d (1 + delta)
on walled axes (centred in the box) and L / n on periodic axes. Layers are stacked
bottom to top in the listed order with centre-to-centre spacing (d_a + d_b)/2 (1 + delta),
the first at height d/2 (1 + delta) above the floor. An optional seeded jitter of at
most ``jitter`` x d (per component) must stay below delta/2 so no overlap is created.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .checks import check_value, reject_unknown, show
from .errors import ConfigError
from .limits import check_particle_count


@dataclass(frozen=True)
class Layer:
    """``count`` lattice layers of spheres of ``diameter`` [m], labelled ``species``."""

    diameter: float
    count: int
    species: int = 0


def spheres_per_row(length: float, diameter: float) -> int:
    """n = ceil(L / d) - 1: 124 for 0.16 mm in 2 cm (reproduces the paper's 107,632)."""
    return int(math.ceil(length / diameter - 1e-12)) - 1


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


def stratified_layers(lengths, periodic, layers: Sequence[Layer], *, delta=0.002, jitter=0.0, seed=0):
    """Positions [m], diameters [m] and species of stacked square-lattice layers.

    Raises ConfigError when a layer does not fit the box or the jitter could create overlaps.
    """
    if jitter < 0 or (jitter > 0 and 2 * jitter >= delta):
        raise ConfigError(f"particles.jitter = {jitter} must be >= 0 and below delta/2 = {delta / 2}")
    rng = np.random.default_rng(seed)
    positions, diameters, species = [], [], []
    z, previous = 0.0, None
    for k, layer in enumerate(layers):
        d = float(layer.diameter)
        if d <= 0 or layer.count < 1:
            raise ConfigError(f"particles.layers[{k}]: diameter must be > 0 and count >= 1")
        axes = []
        for axis in range(2):
            L = lengths[axis]
            n = spheres_per_row(L, d)
            if n < 1:
                raise ConfigError(f"particles.layers[{k}]: diameter {d} m does not fit the box edge {L} m")
            if periodic[axis]:
                coords = (np.arange(n) + 0.5) * (L / n)
            else:
                pitch = d * (1 + delta)
                if n * pitch > L:
                    raise ConfigError(
                        f"particles.layers[{k}]: {n} spheres of {d} m at spacing factor 1 + {delta} "
                        f"need {n * pitch:.6g} m > box edge {L} m; lower particles.delta"
                    )
                coords = 0.5 * L + (np.arange(n) - 0.5 * (n - 1)) * pitch
            axes.append(coords)
        gx, gy = np.meshgrid(axes[0], axes[1], indexing="ij")
        for _ in range(layer.count):
            z = 0.5 * d * (1 + delta) if previous is None else z + 0.5 * (previous + d) * (1 + delta)
            previous = d
            xyz = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)])
            positions.append(xyz)
            diameters.append(np.full(gx.size, d))
            species.append(np.full(gx.size, layer.species, dtype=np.int32))
    x = np.concatenate(positions)
    d = np.concatenate(diameters)
    if jitter > 0:
        x = x + rng.uniform(-jitter, jitter, size=x.shape) * d[:, None]
    if x[:, 2].max() + 0.5 * d.max() > lengths[2]:
        raise ConfigError(f"the layers reach z = {x[:, 2].max():.4g} m, above the box height {lengths[2]} m")
    return x, d, np.concatenate(species)


PARTICLE_KEYS = ("layers", "file", "delta", "jitter", "seed")
#: Defaults of the lattice keys of the particles section.
PARTICLE_DEFAULTS = {"delta": 0.002, "jitter": 0.0, "seed": 0}
FILE_ARRAYS = ("positions", "diameters", "velocities", "angular_velocities", "species")


def validate_particles_section(section) -> dict | None:
    """Check a ``particles`` section and return it normalised; raises ConfigError.

    Either ``layers`` (list, bottom to top, of {diameter [m], count (lattice layers), species})
    with optional ``delta``, ``jitter`` and ``seed``, or ``file``: a .npz with arrays
    positions [m] (N, 3), diameters [m] (N,) and optionally velocities [m/s], angular_velocities
    [rad/s] and species (container frame).
    """
    if section is None:
        return None
    if not isinstance(section, Mapping):
        raise ConfigError(f"'particles' must be a mapping, got {type(section).__name__}")
    reject_unknown(section, set(PARTICLE_KEYS), "particles")
    section = {k: v for k, v in section.items() if v is not None}  # null: not given (--set particles.layers=null)
    if ("layers" in section) == ("file" in section):
        raise ConfigError("'particles' needs exactly one of 'layers' (lattice layers) or 'file' (a .npz)")
    if "file" in section:
        if not isinstance(section["file"], str) or not section["file"]:
            raise ConfigError(f"'particles.file' must be a path to a .npz file, got {show(section['file'])}")
        return {"file": section["file"]}
    items = section["layers"]
    if not isinstance(items, Sequence) or isinstance(items, str) or not items:
        raise ConfigError("'particles.layers' must be a non-empty list of {diameter [m], count, species}")
    layers = []
    for k, item in enumerate(items):
        path = f"particles.layers[{k}]"
        if not isinstance(item, Mapping) or set(item) - {"diameter", "count", "species"} or \
                not {"diameter", "count"} <= set(item):
            raise ConfigError(f"'{path}' must be a mapping with keys diameter [m], count and optional species")
        if isinstance(item["count"], int) and not isinstance(item["count"], bool) and item["count"] < 1:
            raise ConfigError(f"'{path}.count' = {item['count']}: must be >= 1 lattice layer")
        layers.append({"diameter": check_value(f"{path}.diameter", item["diameter"]),
                       "count": check_value(f"{path}.count", item["count"]),
                       "species": check_value(f"{path}.species", item.get("species", min(k, 255)))})
    return {"layers": layers, **{key: check_value(f"particles.{key}", section.get(key, default))
                                 for key, default in PARTICLE_DEFAULTS.items()}}


def load_particle_file(path) -> dict:
    """Arrays of an explicit particle file (.npz, see :func:`validate_particles_section`)."""
    import zipfile

    try:
        data = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise ConfigError(f"'particles.file': {path} does not exist") from None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        kind = "an archive numpy cannot read" if isinstance(exc, (ValueError, EOFError)) else str(exc)
        raise ConfigError(f"'particles.file': {path} is not a .npz of particle arrays ({kind})") from None
    if not isinstance(data, np.lib.npyio.NpzFile):
        raise ConfigError(f"'particles.file': {path} holds a single array (.npy); save the arrays with "
                          f"numpy.savez(path, positions=..., diameters=...)")
    try:
        with data:
            arrays = {k: np.asarray(data[k]) for k in FILE_ARRAYS if k in data}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise ConfigError(f"'particles.file': cannot read {path}: {type(exc).__name__}") from None
    missing = [k for k in ("positions", "diameters") if k not in arrays]
    if missing:
        raise ConfigError(f"'particles.file' {path} lacks the array(s) {missing} (positions [m] (N, 3), diameters [m])")
    if arrays["diameters"].size == 0:
        raise ConfigError(f"'particles.file' {path} holds no particles (empty diameters)")
    for name, values in arrays.items():
        wanted = np.integer if name == "species" else np.number
        if not (np.issubdtype(values.dtype, wanted) and not np.issubdtype(values.dtype, np.complexfloating)):
            kind = "integers" if name == "species" else "real numbers"
            raise ConfigError(f"'particles.file' {path}: array '{name}' holds {values.dtype} values, not {kind}")
    return arrays


def particles_from_config(config):
    """Particle arrays for Simulation(config) from its (validated) ``particles`` section."""
    section = config.particles
    if not section:
        raise ConfigError("the config has no 'particles' section; use Simulation.from_particles for explicit sets")
    if "file" in section:
        from .validation import validate_particles

        a = load_particle_file(section["file"])
        return validate_particles(config, positions=a["positions"], diameters=a["diameters"],
                                  velocities=a.get("velocities"), angular_velocities=a.get("angular_velocities"),
                                  species=a.get("species"))
    check_particle_count(lattice_particle_count(config.box.lengths, config.box.periodic, section["layers"]),
                         "particles.layers")
    layers = [Layer(item["diameter"], item["count"], item["species"]) for item in section["layers"]]
    x, d, s = stratified_layers(config.box.lengths, config.box.periodic, layers, delta=section["delta"],
                                jitter=section["jitter"], seed=section["seed"])
    zeros = np.zeros_like(x)
    return {"positions": x, "diameters": d, "velocities": zeros, "angular_velocities": zeros.copy(), "species": s}
