"""Top surface of a layer on a regular grid."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

#: Robust surface: the local packing fraction of the top slab (one largest diameter thick, over a
#: 3 x 3 cell neighbourhood) that counts as "the surface"; grains above it (saltating, isolated)
#: do not set the height (docs/analysis.md).
SURFACE_PACKING = 0.3


@dataclass(frozen=True)
class HeightField:
    """Surface height z [m] above the floor on a grid of ``spacing`` [m]; ``z[iy, ix]`` at (x[ix], y[iy]).

    ``diameter`` [m]: the grain diameter (largest), when known; it sets the physical flatness
    threshold of :func:`~warpdem.analysis.symmetry.symmetry` (None for images given without one).
    """

    z: np.ndarray  # (ny, nx) [m]
    spacing: tuple[float, float]  # (dx, dy) [m]
    lengths: tuple[float, float]  # (Lx, Ly) [m]
    periodic: tuple[bool, bool]
    diameter: float | None = None

    @property
    def x(self) -> np.ndarray:
        return (np.arange(self.z.shape[1]) + 0.5) * self.spacing[0]

    @property
    def y(self) -> np.ndarray:
        return (np.arange(self.z.shape[0]) + 0.5) * self.spacing[1]

    @classmethod
    def from_array(cls, z, lengths, periodic=(False, False), *, diameter=None) -> "HeightField":
        """A bare (ny, nx) array of heights [m] over a box of ``lengths`` (Lx, Ly) [m]."""
        z = np.asarray(z, dtype=float)
        if z.ndim != 2:
            raise ValueError(f"height array must be 2-D, got shape {z.shape}")
        ny, nx = z.shape
        if isinstance(periodic, (bool, np.bool_)):
            periodic = (periodic, periodic)
        return cls(z=z, spacing=(float(lengths[0]) / nx, float(lengths[1]) / ny),
                   lengths=(float(lengths[0]), float(lengths[1])), periodic=tuple(bool(p) for p in periodic),
                   diameter=None if diameter is None else float(diameter))


def height_field(positions, diameters, lengths, resolution, *, periodic=(False, False),
                 surface="top") -> HeightField:
    """Top surface [m] on an ``resolution`` x ``resolution``-spaced grid.

    Args:
        positions: (N, 3) [m], container frame (floor at z = 0); diameters: (N,) [m].
        lengths: (Lx, Ly) [m] of the box; resolution: cells along x (y gets the same spacing).
        surface: "top" (the paper's definition: the highest particle top z + r of the particles
            whose centres lie in the cell) or "robust" (the height where the top slab stops being
            dense: in the 3 x 3 neighbourhood of each cell, the k-th highest particle top, k the
            number of grains that fill a slab of one largest diameter to a packing fraction of
            ``SURFACE_PACKING``; isolated saltating grains above the layer do not count).
    Empty cells (no particle centre inside) take the value of the nearest non-empty cell, so
    that a sparse top layer does not read as holes down to the floor.
    """
    x = np.asarray(positions, float)
    d = np.asarray(diameters, float)
    r = 0.5 * d
    Lx, Ly = float(lengths[0]), float(lengths[1])
    nx = int(resolution)
    ny = max(1, int(round(nx * Ly / Lx)))
    dx, dy = Lx / nx, Ly / ny
    px = np.mod(x[:, 0], Lx) if periodic[0] else x[:, 0]
    py = np.mod(x[:, 1], Ly) if periodic[1] else x[:, 1]
    ix = np.clip((px / dx).astype(int), 0, nx - 1)
    iy = np.clip((py / dy).astype(int), 0, ny - 1)
    top = x[:, 2] + r
    if surface == "top":
        z = np.full((ny, nx), -np.inf)
        np.maximum.at(z, (iy, ix), top)
    elif surface == "robust":
        z = _robust_surface(top, d, ix, iy, nx, ny, dx, dy, periodic)
    else:
        raise ValueError(f"surface must be 'top' or 'robust', got {surface!r}")
    empty = ~np.isfinite(z)
    if empty.all():
        raise ValueError("no particle inside the grid")
    if empty.any():
        _, (jy, jx) = ndimage.distance_transform_edt(empty, return_indices=True)
        z = z[jy, jx]
    return HeightField(z=z, spacing=(dx, dy), lengths=(Lx, Ly), periodic=tuple(bool(p) for p in periodic),
                       diameter=float(d.max()))


def _robust_surface(top, d, ix, iy, nx, ny, dx, dy, periodic, depth=4):
    """Per cell, the highest of its ``depth`` highest grain tops that has enough grains below it
    (tops within one largest diameter under it, in the cell's 3 x 3 neighbourhood) to make the
    slab a packing fraction of at least ``SURFACE_PACKING``; -inf for empty cells."""
    dmax = float(d.max())
    grain = float(np.mean(np.pi / 6 * d**3))
    support = max(1, int(round(SURFACE_PACKING * 9 * dx * dy * dmax / grain)) - 1)
    cell = iy * nx + ix
    order = np.lexsort((-top, cell))  # by cell, highest first
    cell_s, top_s = cell[order], top[order]
    first = np.searchsorted(cell_s, np.arange(nx * ny))
    rank = np.arange(len(cell_s)) - first[cell_s]
    best = np.full((ny, nx, depth), -np.inf)  # the highest tops of each cell
    keep = rank < depth
    best.reshape(-1, depth)[cell_s[keep], rank[keep]] = top_s[keep]
    stack = []
    for oy in (-1, 0, 1):
        for ox in (-1, 0, 1):
            shifted = best
            for axis, o, per in ((0, oy, periodic[1]), (1, ox, periodic[0])):
                if o == 0:
                    continue
                shifted = np.roll(shifted, o, axis=axis)
                if not per:  # no neighbour beyond a wall
                    shifted = shifted.copy()
                    idx = [slice(None)] * 3
                    idx[axis] = 0 if o > 0 else -1
                    shifted[tuple(idx)] = -np.inf
            stack.append(shifted)
    neighbourhood = np.concatenate(stack, axis=2)  # (ny, nx, 9 depth)
    z = np.full((ny, nx), -np.inf)
    for j in range(depth - 1, -1, -1):  # highest supported candidate wins
        t = best[..., j][..., None]
        count = np.count_nonzero((neighbourhood < t) & (neighbourhood >= t - dmax), axis=2)
        ok = np.isfinite(best[..., j]) & (count >= support)
        z = np.where(ok, best[..., j], z)
    lowest = np.where(np.isfinite(best), best, np.inf).min(axis=2)
    return np.where(np.isfinite(z), z, np.where(np.isfinite(lowest), lowest, -np.inf))


def height_field_from_image(image, lengths, *, z_range=(0.0, 1.0), periodic=(False, False), origin="lower",
                            resolution=None, diameter=None) -> HeightField:
    """A top-view image (grey level as height) as a height field.

    ``image``: (ny, nx) or (ny, nx, 3|4) array (colour channels are averaged). Grey levels are
    scaled by dtype: uint8 by 255, uint16 by 65535 (any integer type by its maximum), bool as
    0/1, floats taken as levels in [0, 1] (a float image with values above 1 is read as 0-255
    levels, with a warning); then mapped linearly to ``z_range`` [m].
    ``origin``: "lower" if row 0 is y = 0, "upper" if row 0 is the top of the picture (renders,
    photographs).
    ``resolution``: cells along x after block-averaging (binning) the image, e.g. one cell per
    grain diameter, so that the grains of a render or photograph do not read as the pattern
    (None: one cell per pixel). ``diameter`` [m]: the grain diameter, for the flatness threshold.
    """
    raw = np.asarray(image)
    if raw.dtype == bool:
        img = raw.astype(float)
    elif np.issubdtype(raw.dtype, np.integer):
        img = raw.astype(float) / float(np.iinfo(raw.dtype).max)
    else:
        img = raw.astype(float)
        if np.nanmax(img) > 1.0:
            warnings.warn("float image with values above 1: read as 0-255 grey levels; pass levels in [0, 1]",
                          stacklevel=2)
            img = img / 255.0
    if origin == "upper":
        img = img[::-1]
    if img.ndim == 3:
        img = img[..., :3].mean(axis=2)
    if resolution is not None:
        img = _bin(img, int(resolution), float(lengths[1]) / float(lengths[0]))
    z = z_range[0] + img * (z_range[1] - z_range[0])
    return HeightField.from_array(z, lengths, periodic, diameter=diameter)


def _bin(img, nx_out, aspect):
    """Block-average ``img`` to ``nx_out`` cells along x (and the same spacing along y): every
    output cell is the mean of the pixels whose centres fall in it."""
    ny, nx = img.shape
    nx_out = max(1, min(nx_out, nx))
    ny_out = max(1, min(ny, int(round(nx_out * aspect))))
    cx = np.minimum((np.arange(nx) + 0.5) * nx_out // nx, nx_out - 1).astype(int)
    cy = np.minimum((np.arange(ny) + 0.5) * ny_out // ny, ny_out - 1).astype(int)
    idx = (cy[:, None] * nx_out + cx[None, :]).ravel()
    sums = np.bincount(idx, weights=img.ravel(), minlength=nx_out * ny_out)
    counts = np.bincount(idx, minlength=nx_out * ny_out)
    return (sums / np.maximum(counts, 1)).reshape(ny_out, nx_out)
