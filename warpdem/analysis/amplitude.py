"""Vertical amplitude of a layer at the landing instant."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .heightfield import HeightField


@dataclass(frozen=True)
class VerticalAmplitude:
    """``extension`` [m]: highest particle top minus lowest particle bottom, the paper's "maximum
    vertical extension of the particle distribution"; ``peak_to_valley`` [m]: max - min of the
    top-surface height field (a different, surface-only measure)."""

    extension: float
    peak_to_valley: float


def vertical_amplitude(positions, diameters, field: HeightField) -> VerticalAmplitude:
    z = np.asarray(positions, float)[:, 2]
    r = 0.5 * np.asarray(diameters, float)
    return VerticalAmplitude(extension=float(np.max(z + r) - np.min(z - r)),
                             peak_to_valley=float(np.ptp(field.z)))
