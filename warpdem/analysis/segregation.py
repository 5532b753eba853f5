"""Size segregation: vertical volume-fraction profiles, centre-of-mass heights, Lacey index."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SegregationProfile:
    """Per species: volume in each height bin / total particle volume in that bin.

    ``z_edges`` [m] (B + 1,), ``fraction`` (S, B) (NaN where a bin is empty), ``com_height`` [m]
    (S,) volume-weighted mean height of each species, ``com_ratio`` = com[0] / com[1].
    """

    z_edges: np.ndarray
    fraction: np.ndarray
    com_height: np.ndarray
    com_ratio: float


def segregation_profile(positions, diameters, species, *, bins=20, z_range=None) -> SegregationProfile:
    x = np.asarray(positions, float)
    d = np.asarray(diameters, float)
    s = np.asarray(species, int)
    vol = np.pi / 6 * d**3
    z = x[:, 2]
    if z_range is None:
        z_range = (z.min(), z.max() + 1e-12)
    edges = np.linspace(z_range[0], z_range[1], bins + 1)
    n_species = int(s.max()) + 1
    per = np.array([np.histogram(z[s == k], bins=edges, weights=vol[s == k])[0] for k in range(n_species)])
    total = per.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        fraction = np.where(total > 0, per / total, np.nan)
    com = np.array([np.sum(vol[s == k] * z[s == k]) / np.sum(vol[s == k]) for k in range(n_species)])
    ratio = float(com[0] / com[1]) if n_species > 1 else float("nan")
    return SegregationProfile(z_edges=edges, fraction=fraction, com_height=com, com_ratio=ratio)


def lacey_index_auto(positions, diameters, species, lengths, *, reference=0, offsets=8, per_cell=8) -> float:
    """Lacey index on a grid chosen from the layer, not aligned with it by chance.

    Vertical cells one largest diameter thick over the centres' height range, horizontal cells
    as many (at most 8 x 8) as keep ``per_cell`` particles per cell on average; M is evaluated
    with the vertical grid shifted by ``offsets`` fractions of a cell and the smallest value is
    reported: a stratified layer then has an interface within 1/(2 offsets) of a cell edge and
    gives M near 0 wherever the interface lies; a random mixture gives about 1 on every grid.
    """
    x = np.asarray(positions, float)
    d = np.asarray(diameters, float)
    z = x[:, 2]
    dz = float(d.max())
    nz = max(2, int(np.ceil((z.max() - z.min()) / dz)) + 1)
    nxy = int(np.clip(np.floor(np.sqrt(len(x) / (per_cell * nz))), 1, 8))
    values = []
    for k in range(offsets):
        lo = z.min() - dz * (1.0 - k / offsets)
        values.append(lacey_index(x, d, species, lengths, cells=(nxy, nxy, nz + 1), z_range=(lo, lo + dz * (nz + 1)),
                                  reference=reference))
    return float(min(values))


def lacey_index(positions, diameters, species, lengths, *, cells=(4, 4, 4), z_range=None, reference=0) -> float:
    """Lacey mixing index M = (s0^2 - s^2) / (s0^2 - sR^2) of the volume fraction of ``reference``.

    s^2: variance over sampling cells (a grid of ``cells`` over x, y and z_range) of the
    species' volume fraction, weighted by the cell's particle volume; s0^2 = p (1 - p) (fully
    segregated), sR^2 = p (1 - p) / n (random mixture, n the mean number of particles per
    occupied cell). M = 0 for complete segregation, ~1 for a random mixture.
    """
    x = np.asarray(positions, float)
    d = np.asarray(diameters, float)
    s = np.asarray(species, int)
    vol = np.pi / 6 * d**3
    if z_range is None:
        z_range = (x[:, 2].min(), x[:, 2].max() + 1e-12)
    edges = [np.linspace(0, lengths[0], cells[0] + 1), np.linspace(0, lengths[1], cells[1] + 1),
             np.linspace(z_range[0], z_range[1], cells[2] + 1)]
    sample = np.column_stack([np.clip(x[:, 0], 0, lengths[0] * (1 - 1e-12)),
                              np.clip(x[:, 1], 0, lengths[1] * (1 - 1e-12)), x[:, 2]])
    total, _ = np.histogramdd(sample, bins=edges, weights=vol)
    ref, _ = np.histogramdd(sample[s == reference], bins=edges, weights=vol[s == reference])
    count, _ = np.histogramdd(sample, bins=edges)
    occupied = total > 0
    p = ref.sum() / total.sum()
    frac = ref[occupied] / total[occupied]
    w = total[occupied] / total[occupied].sum()
    s2 = float(np.sum(w * (frac - p) ** 2))
    s0 = p * (1 - p)
    sr = s0 / count[occupied].mean()
    return float((s0 - s2) / (s0 - sr))
