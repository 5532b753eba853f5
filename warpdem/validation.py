"""Checks of explicit particle arrays; every error names the offending indices."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .errors import ParticleInputError
from .materials import default_overlap_tolerance

_MAX_LISTED = 10


def _indices(mask_or_idx) -> str:
    idx = np.flatnonzero(mask_or_idx) if np.asarray(mask_or_idx).dtype == bool else np.asarray(mask_or_idx)
    shown = ", ".join(str(int(i)) for i in idx[:_MAX_LISTED])
    more = f" and {len(idx) - _MAX_LISTED} more" if len(idx) > _MAX_LISTED else ""
    return f"[{shown}{more}]"


def _vectors(name, value, n):
    if value is None:
        return np.zeros((n, 3))
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n, 3):
        raise ParticleInputError(f"{name} must have shape ({n}, 3), got {arr.shape}")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        raise ParticleInputError(f"{name} has non-finite entries at particles {_indices(bad)}")
    return arr.copy()


def validate_particles(config, *, positions, diameters, velocities, angular_velocities, species,
                       overlap_tolerance=None):
    """Return clean float64/int32 arrays or raise ParticleInputError.

    Checks shapes, finiteness, diameters > 0, centres inside the container (any x or y on
    periodic axes; below the lid only if there is one), wall overlaps and pair overlaps
    beyond ``overlap_tolerance`` (fraction of the radius, resp. of the mean diameter; default
    None: the resting overlap under the set's weight, ``materials.default_overlap_tolerance``,
    so that a settled state round-trips, from Python and from a particle file alike).
    """
    d = np.asarray(diameters, dtype=float).reshape(-1)
    n = d.size
    if n == 0:
        raise ParticleInputError("the particle set is empty")
    if not np.isfinite(d).all():
        raise ParticleInputError(f"diameters are not finite at particles {_indices(~np.isfinite(d))}")
    if (d <= 0).any():
        raise ParticleInputError(f"diameters must be > 0; particles {_indices(d <= 0)} are not")
    if overlap_tolerance is None:
        overlap_tolerance = default_overlap_tolerance(d, config.particle_material, config.wall_material,
                                                      config.gravity)
    x = _vectors("positions", positions, n)
    v = _vectors("velocities", velocities, n)
    w = _vectors("angular_velocities", angular_velocities, n)
    s = np.zeros(n, dtype=np.int32) if species is None else np.asarray(species).reshape(-1)
    if s.shape != (n,) or not np.issubdtype(s.dtype, np.integer) or (s < 0).any():
        raise ParticleInputError(f"species must be {n} non-negative integers")

    box = config.box
    r = 0.5 * d
    points, normals, enabled = box.wall_planes()
    for k in np.flatnonzero(enabled):
        overlap = r - (x - points[k]) @ normals[k]
        bad = overlap > overlap_tolerance * r
        if bad.any():
            raise ParticleInputError(
                f"particles {_indices(bad)} overlap or lie beyond wall {k} "
                f"({['floor', 'lid', 'x=0', 'x=Lx', 'y=0', 'y=Ly'][k]}) of the box {box.lengths} m"
            )

    wrapped = x.copy()
    span = np.ptp(x, axis=0) + 4 * d.max() + 1.0
    boxsize = np.array([box.lengths[0] if box.periodic[0] else span[0] * 3,
                        box.lengths[1] if box.periodic[1] else span[1] * 3, span[2] * 3])
    for axis in range(3):
        if axis < 2 and box.periodic[axis]:
            wrapped[:, axis] = np.mod(wrapped[:, axis], box.lengths[axis])
        else:
            wrapped[:, axis] = wrapped[:, axis] - x[:, axis].min() + d.max()
    wrapped = np.minimum(wrapped, np.nextafter(boxsize, 0))
    tree = cKDTree(wrapped, boxsize=boxsize)
    pairs = tree.query_pairs(r=float(d.max()), output_type="ndarray")
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        dx = wrapped[i] - wrapped[j]
        dx -= boxsize * np.round(dx / boxsize)
        dist = np.linalg.norm(dx, axis=1)
        overlap = r[i] + r[j] - dist
        bad = overlap > overlap_tolerance * (r[i] + r[j])
        if bad.any():
            worst = np.argmax(overlap)
            raise ParticleInputError(
                f"{int(bad.sum())} initial pair overlaps beyond {overlap_tolerance:g} of the mean diameter, "
                f"e.g. particles {int(i[worst])} and {int(j[worst])} overlap by {overlap[worst]:.3g} m "
                f"(pairs {[(int(a), int(b)) for a, b in pairs[bad][:5]]})"
            )
    return {"positions": x, "diameters": d, "velocities": v, "angular_velocities": w,
            "species": s.astype(np.int32)}
