"""Temporal response of a pattern from snapshots at the same phase of successive cycles.

Simulated layers need the fields smoothed to the pattern's scale first: at one cell per grain,
each snapshot's grain-scale roughness is new noise that dominates the variance. On a 5-layer
layer with a clear f/2 pattern (docs/analysis.md, "Calibration on simulated layers") the raw
landing-to-landing correlations were -0.26 / +0.31 (lag 1 / 2); smoothed with a Gaussian of
lambda / 8 (:func:`pattern_smoothing`) they were -0.89 / +0.93.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from ..checks import whole_number
from .heightfield import HeightField
from .pattern import NODE_SMOOTH
from .spectrum import radial_spectrum

#: A correlation above this counts as "repeats", below minus this as "inverts".
THRESHOLD = 0.5


@dataclass(frozen=True)
class TemporalResponse:
    """Median normalised correlation of mean-removed height fields 1, 2 and 4 frames apart (the
    median, so that a transient shorter than half the run, or a stray frame, does not set it), and a label.

    label, for frames one drive cycle apart: "f/2" (lag 1 inverts or fails to repeat, lag 2
    repeats), "f/4" (lags 1 and 2 do not repeat, lag 4 repeats), "f" (lag 1 repeats), "none"
    otherwise or with too few snapshots. With frames ``cycles_per_frame`` cycles apart (a layer
    that lands every other cycle) the period in cycles is that many times the period in frames:
    landings two cycles apart that invert and repeat at the next but one are "f/4"; with
    ``cycles_per_frame`` None (landings not a whole number of cycles apart) the label is "none".
    """

    lag1: float
    lag2: float
    lag4: float
    label: str
    cycles_per_frame: int | None = 1


def correlation(a, b) -> float:
    """Normalised correlation of two mean-removed fields (0 when either is constant)."""
    a = a - a.mean()
    b = b - b.mean()
    denom = np.sqrt(np.sum(a * a) * np.sum(b * b))
    return float(np.sum(a * b) / denom) if denom > 0 else 0.0


def smoothed(z: np.ndarray, sigma: float, periodic=(True, True)) -> np.ndarray:
    """``z`` convolved with a Gaussian of ``sigma`` cells (wrapped on periodic axes; 0: ``z`` itself)."""
    z = np.asarray(z, float)
    if sigma <= 0:
        return z
    modes = ["wrap" if periodic[1] else "nearest", "wrap" if periodic[0] else "nearest"]  # axes (y, x)
    return ndimage.gaussian_filter(z, sigma, mode=modes)


def pattern_smoothing(fields: list[HeightField]) -> float:
    """Gaussian width [cells] for correlating ``fields`` on their pattern's scale: NODE_SMOOTH
    (1/8) of the median spectral-peak wavelength of the fields, whether or not the peak is a
    significant pattern; 0 when no field has a peak."""
    if not fields:
        return 0.0
    wavelengths = [radial_spectrum(f).wavelength for f in fields]
    wavelengths = [w for w in wavelengths if np.isfinite(w) and w > 0]
    if not wavelengths:
        return 0.0
    return float(NODE_SMOOTH * np.median(wavelengths) / min(fields[0].spacing))


def temporal_response(fields, *, smooth: float = 0.0, periodic=(True, True),
                      cycles_per_frame: int | None = 1) -> TemporalResponse:
    """``fields``: sequence of (ny, nx) height arrays [m], one per cycle, all at the same phase
    (or successive landings, ``cycles_per_frame`` drive cycles apart: :func:`landing_interval`;
    None: no whole number, no label).
    ``smooth``: Gaussian width [cells] applied to each field first (:func:`pattern_smoothing`;
    ``periodic`` (x, y) wraps it)."""
    if cycles_per_frame is not None:
        if not whole_number(cycles_per_frame):
            raise ValueError(f"cycles_per_frame must be a whole number >= 1 or None, got {cycles_per_frame!r}")
        cycles_per_frame = int(cycles_per_frame)
    z = [smoothed(f, smooth, periodic) for f in fields]

    def lag(n):
        values = [correlation(z[i], z[i + n]) for i in range(len(z) - n)]
        return float(np.median(values)) if values else float("nan")

    c1, c2, c4 = lag(1), lag(2), lag(4)
    if np.isfinite(c1) and c1 >= THRESHOLD:
        frames = 1
    elif np.isfinite(c2) and c2 >= THRESHOLD:
        frames = 2
    elif np.isfinite(c4) and c4 >= THRESHOLD and c2 < THRESHOLD:
        frames = 4
    else:
        frames = 0
    period = frames * (cycles_per_frame or 0)  # drive cycles (0: no label)
    label = "none" if period == 0 else "f" if period == 1 else f"f/{period}"
    return TemporalResponse(lag1=c1, lag2=c2, lag4=c4, label=label, cycles_per_frame=cycles_per_frame)


#: How far from a whole number of cycles the landings' median spacing may be.
INTERVAL_TOLERANCE = 0.25


def landing_interval(cycles) -> int | None:
    """Drive cycles between successive landings, as a whole number >= 1, from the landing cycles
    ``cycles`` (non-finite ones left out; 1 with fewer than two): the median of half the span of
    each two successive intervals, so that flights alternating long and short (period-doubled:
    1.5 and 0.5 periods, say) count as one landing a cycle, and flights of about two periods as
    one every two. None where that median is more than INTERVAL_TOLERANCE from a whole number
    (flights of 1 and 2 periods in turn, say: a landing every 1.5 cycles)."""
    c = np.sort(np.asarray(cycles, dtype=float).ravel())
    c = c[np.isfinite(c)]
    if c.size < 2:
        return 1
    spacing = float(np.median((c[2:] - c[:-2]) / 2.0 if c.size >= 3 else np.diff(c)))
    whole = max(1, int(round(spacing)))
    return whole if abs(spacing - whole) <= INTERVAL_TOLERANCE else None
