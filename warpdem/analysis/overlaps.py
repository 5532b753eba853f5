"""Contact overlaps of one frame, from positions alone: how soft the spring is in practice.

A soft spring (a smaller Young's modulus, for a larger time step) is acceptable only while the
overlaps stay small against the grains. :func:`contact_overlaps` measures them in a frame of the
container frame (floor at z = 0; periodic x, y wrapped): for every touching pair the overlap
delta = r_i + r_j - |x_i - x_j| relative to the contact distance r_i + r_j, and for every grain
on the floor r_i - z_i relative to its diameter. Landing frames catch the layer at its densest.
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


def contact_overlaps(positions, diameters, edges, periodic=(True, True)) -> OverlapStats:
    """``positions`` (N, 3) [m] in the container frame, ``diameters`` (N,) [m], ``edges`` the box
    (Lx, Ly, ...) [m], ``periodic`` (x, y)."""
    x = np.array(positions, dtype=np.float64)
    r = 0.5 * np.asarray(diameters, dtype=np.float64)
    if len(x) == 0:
        nan = float("nan")
        return OverlapStats(0.0, nan, nan, nan, 0.0)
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
    overlap = (reach - np.linalg.norm(sep, axis=1)) / reach
    overlap = overlap[overlap > 0]
    z = np.asarray(positions, dtype=np.float64)[:, 2]
    floor = (r - z) / (2 * r)
    floor_max = float(max(floor.max(), 0.0))
    if len(overlap) == 0:
        nan = float("nan")
        return OverlapStats(0.0, nan, nan, nan, floor_max)
    return OverlapStats(contacts_per_particle=2.0 * len(overlap) / len(x), mean=float(overlap.mean()),
                        p99=float(np.percentile(overlap, 99)), max=float(overlap.max()), floor_max=floor_max)
