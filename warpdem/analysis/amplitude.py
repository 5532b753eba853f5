"""Vertical amplitude of a layer at the landing instant."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .heightfield import HeightField, height_field

#: The robust bottom of the layer: this percentile of the particle bottoms z - r.
BOTTOM_PERCENTILE = 1.0


@dataclass(frozen=True)
class VerticalAmplitude:
    """Two definitions side by side.

    The paper's (the highest grains set them): ``extension`` [m], highest particle top minus
    lowest particle bottom, "the maximum vertical extension of the particle distribution";
    ``peak_to_valley`` [m], max - min of the top-surface height field (highest grain per cell).

    Robust (saltating grains above the layer do not count): ``extension_robust`` [m], the
    highest point of the robust surface (``height_field(..., surface="robust")``: the top of the
    dense slab in each cell) minus the 1st percentile of the particle bottoms;
    ``peak_to_valley_robust`` [m], max - min of the robust surface.
    """

    extension: float
    peak_to_valley: float
    extension_robust: float = float("nan")
    peak_to_valley_robust: float = float("nan")


def vertical_amplitude(positions, diameters, field: HeightField, *, robust: HeightField | None = None) -> VerticalAmplitude:
    """``field``: the top-surface height field; ``robust``: the robust surface on the same grid
    (computed from the particles when not given)."""
    x = np.asarray(positions, float)
    z = x[:, 2]
    r = 0.5 * np.asarray(diameters, float)
    if robust is None:
        robust = height_field(x, 2 * r, field.lengths, field.z.shape[1], periodic=field.periodic, surface="robust")
    return VerticalAmplitude(extension=float(np.max(z + r) - np.min(z - r)),
                             peak_to_valley=float(np.ptp(field.z)),
                             extension_robust=float(np.max(robust.z) - np.percentile(z - r, BOTTOM_PERCENTILE)),
                             peak_to_valley_robust=float(np.ptp(robust.z)))
