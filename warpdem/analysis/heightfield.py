"""Top surface of a layer on a regular grid."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage


@dataclass(frozen=True)
class HeightField:
    """Surface height z [m] above the floor on a grid of ``spacing`` [m]; ``z[iy, ix]`` at (x[ix], y[iy])."""

    z: np.ndarray  # (ny, nx) [m]
    spacing: tuple[float, float]  # (dx, dy) [m]
    lengths: tuple[float, float]  # (Lx, Ly) [m]
    periodic: tuple[bool, bool]

    @property
    def x(self) -> np.ndarray:
        return (np.arange(self.z.shape[1]) + 0.5) * self.spacing[0]

    @property
    def y(self) -> np.ndarray:
        return (np.arange(self.z.shape[0]) + 0.5) * self.spacing[1]


def height_field(positions, diameters, lengths, resolution, *, periodic=(False, False)) -> HeightField:
    """Highest particle top (z + r) [m] in each cell of an ``resolution`` x ``resolution`` grid.

    Args:
        positions: (N, 3) [m], container frame (floor at z = 0); diameters: (N,) [m].
        lengths: (Lx, Ly) [m] of the box; resolution: cells along x (y gets the same spacing).
    Empty cells (no particle centre inside) take the value of the nearest non-empty cell, so
    that a sparse top layer does not read as holes down to the floor.
    """
    x = np.asarray(positions, float)
    r = 0.5 * np.asarray(diameters, float)
    Lx, Ly = float(lengths[0]), float(lengths[1])
    nx = int(resolution)
    ny = max(1, int(round(nx * Ly / Lx)))
    dx, dy = Lx / nx, Ly / ny
    px = np.mod(x[:, 0], Lx) if periodic[0] else x[:, 0]
    py = np.mod(x[:, 1], Ly) if periodic[1] else x[:, 1]
    ix = np.clip((px / dx).astype(int), 0, nx - 1)
    iy = np.clip((py / dy).astype(int), 0, ny - 1)
    z = np.full((ny, nx), -np.inf)
    np.maximum.at(z, (iy, ix), x[:, 2] + r)
    empty = ~np.isfinite(z)
    if empty.all():
        raise ValueError("no particle inside the grid")
    if empty.any():
        _, (jy, jx) = ndimage.distance_transform_edt(empty, return_indices=True)
        z = z[jy, jx]
    return HeightField(z=z, spacing=(dx, dy), lengths=(Lx, Ly), periodic=tuple(bool(p) for p in periodic))


def height_field_from_image(image, lengths, *, z_range=(0.0, 1.0), periodic=(False, False),
                            origin="lower") -> HeightField:
    """A top-view image (grey level as height) as a height field.

    ``origin``: "lower" if row 0 is y = 0, "upper" if row 0 is the top of the picture (renders,
    photographs).

    ``image``: (ny, nx) or (ny, nx, 3|4) array; grey levels in [0, 1] (or 0-255) map linearly to
    ``z_range`` [m]. The same analysis then applies to renders and to photographs.
    """
    img = np.asarray(image, float)
    if origin == "upper":
        img = img[::-1]
    if img.ndim == 3:
        img = img[..., :3].mean(axis=2)
    if img.max() > 1.0:
        img = img / 255.0
    z = z_range[0] + img * (z_range[1] - z_range[0])
    ny, nx = z.shape
    return HeightField(z=z, spacing=(lengths[0] / nx, lengths[1] / ny), lengths=tuple(lengths),
                       periodic=tuple(bool(p) for p in periodic))
