"""Contact overlaps of one frame, from positions alone: how soft the spring is in practice.

A soft spring (a smaller Young's modulus, for a larger time step) is acceptable only while the
overlaps stay small against the grains. :func:`contact_overlaps` measures them in a frame of the
container frame (floor at z = 0; periodic x, y wrapped): for every touching pair the overlap
delta = r_i + r_j - |x_i - x_j| relative to the contact distance r_i + r_j, and for every grain
on the floor r_i - z_i relative to its diameter. Overlaps within float32 rounding are not counted
(for float64 positions too, so that both count the same contacts): float32 frames resolve about
2e-5 of a 0.16 mm grain in a 1.28 cm box, so a stiff
spring's resting overlaps are invisible here; the run's observables ``overlap_mean`` /
``overlap_max`` (the engine's stored float64 overlaps, docs/output.md) see them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class OverlapStats:
    """Overlaps of one frame, each relative to the contact distance (pairs: r_i + r_j; floor: d_i)."""

    contacts_per_particle: float  # 2 x touching pairs / N
    mean: float  # mean relative overlap of the touching pairs (NaN without any)
    p99: float  # its 99th percentile
    max: float  # its largest
    floor_max: float  # largest relative overlap with the floor (0 when no grain touches it)
    noise: float  # [m] overlaps up to this are not counted (the positions' rounding)


def position_noise(positions) -> float:
    """How far float32 rounding can move a distance between two of ``positions`` [m]: 2 eps32 |x|max
    (3e-9 m at 1.28 cm, 2e-5 of a 0.16 mm grain), whatever their dtype, so that in-memory float64
    frames and the float32 frames of a trajectory file count the same contacts."""
    x = np.asarray(positions)
    return float(2 * np.finfo(np.float32).eps * np.abs(x).max()) if x.size else 0.0


def contact_overlaps(positions, diameters, edges, periodic=(True, True), noise=None) -> OverlapStats:
    """``positions`` (N, 3) [m] in the container frame, ``diameters`` (N,) [m], ``edges`` the box
    (Lx, Ly, ...) [m], ``periodic`` (x, y); overlaps up to ``noise`` [m] (default: float32
    rounding, :func:`position_noise`) are not counted: a stiff spring's resting overlaps (1e-11 m)
    are below what float32 frames resolve, its impacts are not."""
    if noise is None:
        noise = position_noise(positions)
    x = np.array(positions, dtype=np.float64)
    r = 0.5 * np.asarray(diameters, dtype=np.float64)
    if len(x) == 0:
        nan = float("nan")
        return OverlapStats(0.0, nan, nan, nan, 0.0, float(noise))
    box = np.empty(3)
    span = np.ptp(x, axis=0) + 4 * r.max() + 1.0  # non-periodic axes: a box too large to wrap
    for axis in range(3):
        if axis < 2 and periodic[axis]:
            box[axis] = float(edges[axis])
            x[:, axis] %= box[axis]
            x[x[:, axis] >= box[axis], axis] = 0.0  # -tiny % L rounds to L
        else:
            x[:, axis] -= x[:, axis].min()
            box[axis] = span[axis] * 2
    tree = cKDTree(x, boxsize=box)
    pairs = tree.query_pairs(2 * r.max(), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    sep = x[i] - x[j]
    for axis in range(2):
        if periodic[axis]:
            sep[:, axis] -= box[axis] * np.round(sep[:, axis] / box[axis])
    reach = r[i] + r[j]
    depth = reach - np.linalg.norm(sep, axis=1)
    overlap = depth[depth > noise] / reach[depth > noise]
    z = np.asarray(positions, dtype=np.float64)[:, 2]
    floor = r - z
    floor_max = float(max((floor / (2 * r)).max(), 0.0)) if floor.max() > noise else 0.0
    if len(overlap) == 0:
        nan = float("nan")
        return OverlapStats(0.0, nan, nan, nan, floor_max, float(noise))
    return OverlapStats(contacts_per_particle=2.0 * len(overlap) / len(x), mean=float(overlap.mean()),
                        p99=float(np.percentile(overlap, 99)), max=float(overlap.max()), floor_max=floor_max,
                        noise=float(noise))
