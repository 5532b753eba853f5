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

from .errors import ConfigError


@dataclass(frozen=True)
class Layer:
    """``count`` lattice layers of spheres of ``diameter`` [m], labelled ``species``."""

    diameter: float
    count: int
    species: int = 0


def spheres_per_row(length: float, diameter: float) -> int:
    """n = ceil(L / d) - 1: 124 for 0.16 mm in 2 cm (reproduces the paper's 107,632)."""
    return int(math.ceil(length / diameter - 1e-12)) - 1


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


def layers_from_mapping(items) -> list[Layer]:
    if not isinstance(items, Sequence) or not items:
        raise ConfigError("particles.layers must be a non-empty list of {diameter, count, species}")
    out = []
    for k, item in enumerate(items):
        if not isinstance(item, Mapping) or set(item) - {"diameter", "count", "species"}:
            raise ConfigError(f"particles.layers[{k}] must have keys diameter [m], count, species")
        out.append(Layer(float(item["diameter"]), int(item["count"]), int(item.get("species", k))))
    return out


def particles_from_config(config):
    """Particle arrays for Simulation(config) from its ``particles`` section."""
    section = config.particles
    if not section:
        raise ConfigError("the config has no 'particles' section; use Simulation.from_particles for explicit sets")
    unknown = set(section) - {"layers", "delta", "jitter", "seed"}
    if unknown:
        raise ConfigError(f"unknown key(s) {sorted(unknown)} in 'particles' (allowed: layers, delta, jitter, seed)")
    x, d, s = stratified_layers(
        config.box.lengths, config.box.periodic, layers_from_mapping(section.get("layers")),
        delta=float(section.get("delta", 0.002)), jitter=float(section.get("jitter", 0.0)),
        seed=int(section.get("seed", 0)),
    )
    zeros = np.zeros_like(x)
    return {"positions": x, "diameters": d, "velocities": zeros, "angular_velocities": zeros.copy(), "species": s}
