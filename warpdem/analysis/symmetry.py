"""Pattern symmetry from the angular distribution of spectral power in the peak shell."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .spectrum import SpectrumResult

#: Label thresholds (docs/analysis.md). Stripes from Q2 >= 0.5 (0.7 before calibration on wavy
#: stripes with defects and cross-rolls, tools/analysis_accuracy.py); squares need Q2 < 0.35.
STRIPES_Q2 = 0.5
SQUARES_Q4 = 0.6
SQUARES_Q2 = 0.35
HEXAGONS_Q6 = 0.6
LOW = 0.4
#: Flat: surface rms at most this many grain diameters, whatever the spectrum.
FLAT_RMS_D = 0.05
#: Flat as well: no significant pattern and rms at most this many diameters (an estimate of the
#: grain-scale roughness of a settled layer's top surface, 0.1-0.25 d; not yet measured on one).
GRAIN_RMS_D = 0.3
#: Without a grain diameter, only a numerically flat field [m] is flat.
FLAT_RMS_ABS = 1e-12
#: Nominal significance level of the test that the peak's power is concentrated in a few
#: directions. The search for the peak (the strongest shell is tested) and the window's
#: correlation of neighbouring pixels make the real rate higher: measured 0-2% of random fields
#: labelled as a pattern (tools/analysis_accuracy.py), the issue's target.
ALPHA = 0.002
#: Labels from fewer wavelengths than this across the box are flagged (``few_wavelengths``).
MIN_WAVELENGTHS = 5.0
#: "isotropic" only with ``subharmonic=True`` (one frame cannot tell it from band-limited noise):
#: warpdem.analysis.run gives it to a "disordered" landing whose surface inverts against a landing
#: up to two before or after it.
PATTERNS = ("stripes", "squares", "hexagons", "mixed", "isotropic")


@dataclass(frozen=True)
class SymmetryResult:
    """Q_m = |sum P exp(i m theta)| / sum P over the peak shell (|k - k_peak| <= dk), and a label.

    label: "flat" (rms <= ``flat_rms``, or no significant peak and rms <= ``grain_rms``),
    "disordered" (no significant peak, or all Q < 0.4), "stripes" (Q2 >= 0.5), "squares"
    (Q4 >= 0.6, Q2 < 0.35), "hexagons" (Q6 >= 0.6, Q2 < 0.4, Q4 < 0.4), "mixed" otherwise.

    Continuous measures beside the label: ``significance``: the largest Q_m of the radially
    normalised power near the peak over its (1 - ALPHA) quantile for a random field (see
    :func:`angular_significance`): above 1 the peak is a pattern. ``margin``: how far
    (in Q) the frame is from the nearest threshold that would change its label (NaN for flat or
    insignificant frames). ``wavelengths_across``: pattern wavelengths across the shorter box
    side; ``few_wavelengths``: fewer than ``MIN_WAVELENGTHS``, a label to trust less (walled
    hexagons of <= 4.5 wavelengths are labelled right only 58-96% of the time).
    """

    q2: float
    q4: float
    q6: float
    label: str
    rms: float  # surface roughness [m]
    significance: float = float("nan")
    margin: float = float("nan")
    wavelengths_across: float = float("nan")
    few_wavelengths: bool = False

    @property
    def is_pattern(self) -> bool:
        return self.label in PATTERNS


def _classify(q2, q4, q6):
    if q2 >= STRIPES_Q2:
        return "stripes"
    if q4 >= SQUARES_Q4 and q2 < SQUARES_Q2:
        return "squares"
    if q6 >= HEXAGONS_Q6 and q2 < LOW and q4 < LOW:
        return "hexagons"
    if max(q2, q4, q6) >= LOW:
        return "mixed"
    return "disordered"


def _margin(q):
    label = _classify(*q)
    best = np.inf
    for i in range(3):
        for t in sorted({STRIPES_Q2, SQUARES_Q4, SQUARES_Q2, HEXAGONS_Q6, LOW}):
            for eps in (-1e-9, 1e-9):
                moved = list(q)
                moved[i] = t + eps
                if _classify(*moved) != label:
                    best = min(best, abs(q[i] - t))
    return float(best) if np.isfinite(best) else 1.0


def _normalised_shell(spectrum: SpectrumResult):
    KX, KY = np.meshgrid(spectrum.kx, spectrum.ky)
    K = np.hypot(KX, KY)
    dk = spectrum.shell_k[1] - spectrum.shell_k[0]
    near = np.abs(K - spectrum.peak_k) <= dk
    radial = np.interp(K[near], spectrum.shell_k, spectrum.shell_power)
    p = spectrum.power[near] / np.maximum(radial, np.finfo(float).tiny)
    n_pixels = np.count_nonzero(near)
    pairs = spectrum.independent_pairs if np.isfinite(spectrum.independent_pairs) else 0.5 * n_pixels
    return p, np.arctan2(KY[near], KX[near]), n_pixels, max(float(pairs), 1.0)


def _max_q(p, theta):
    return max(float(np.abs(np.sum(p * np.exp(1j * m * theta))) / p.sum()) for m in (2, 4, 6)) if p.sum() > 0 else 0.0


@lru_cache(maxsize=512)
def critical_q(pairs: int, alpha: float = ALPHA, draws: int = 20000) -> float:
    """(1 - alpha) quantile of max(Q2, Q4, Q6) of ``pairs`` independent exponential powers at
    evenly spaced pair angles (a shell's +-k pairs cover half a turn; fixed seed): the null
    distribution of :func:`angular_significance`. Large N tends to the Rayleigh law
    P(Q > q) = 3 exp(-N q^2); few pairs have a lighter tail."""
    n = max(int(pairs), 1)
    rng = np.random.default_rng(12345)
    p = rng.exponential(size=(draws, n))
    theta = np.pi * (np.arange(n) + rng.uniform(0, 1, size=(draws, 1))) / n
    total = p.sum(axis=1)
    q = np.max([np.abs(np.sum(p * np.exp(1j * m * theta), axis=1)) / total for m in (2, 4, 6)], axis=0)
    return float(np.quantile(q, 1.0 - alpha))


def angular_significance(spectrum: SpectrumResult, alpha: float = ALPHA) -> float:
    """max_m Q_m of the radially normalised power near the peak over its critical value for a
    random field. Each pixel's power divided by its shell mean is, for a random field of any
    radial spectrum, exponential with mean 1, so the null distribution is that of N independent
    exponential powers (:func:`critical_q`), N the independent +-k pairs
    (``SpectrumResult.independent_pairs``: the Hann window on a walled axis correlates
    neighbouring pixels). Above 1, the peak's power is concentrated in directions that noise
    does not give."""
    p, theta, _, pairs = _normalised_shell(spectrum)
    return _max_q(p, theta) / critical_q(int(round(pairs)), alpha)


def symmetry(spectrum: SpectrumResult, *, rms: float | None = None, flat_rms: float | None = None,
             diameter: float | None = None, grain_rms: float | None = None,
             subharmonic: bool = False) -> SymmetryResult:
    """Q2, Q4, Q6 of the peak shell, the significance of the peak and a label.

    ``rms`` [m]: surface roughness (default: of the detrended field, ``spectrum.rms``).
    ``diameter`` [m]: grain diameter (default: the height field's, if known). ``flat_rms`` [m]:
    at or below it the layer is flat (default ``FLAT_RMS_D`` = 0.05 diameters, or 1e-12 m with no
    diameter known); ``grain_rms`` [m]: a field with no significant peak is flat at or below it,
    disordered above (default ``GRAIN_RMS_D`` = 0.3 diameters; 0 with no diameter known).
    ``subharmonic``: the frames around this one show its surface inverting within two landings
    (warpdem.analysis.run); a "disordered" frame with a spectral peak is then ``isotropic``.
    """
    if rms is None:
        rms = spectrum.rms
    if diameter is None:
        diameter = spectrum.diameter
    if flat_rms is None:
        flat_rms = FLAT_RMS_D * diameter if diameter else FLAT_RMS_ABS
    if grain_rms is None:
        grain_rms = GRAIN_RMS_D * diameter if diameter else 0.0
    KX, KY = np.meshgrid(spectrum.kx, spectrum.ky)
    K = np.hypot(KX, KY)
    dk = spectrum.shell_k[1] - spectrum.shell_k[0]
    shell = np.abs(K - spectrum.peak_k) <= dk
    theta = np.arctan2(KY[shell], KX[shell])
    P = spectrum.power[shell]
    total = P.sum()
    q = {m: float(np.abs(np.sum(P * np.exp(1j * m * theta))) / total) if total > 0 else 0.0 for m in (2, 4, 6)}
    significance = angular_significance(spectrum)
    margin = float("nan")
    if rms <= flat_rms:
        label = "flat"
    elif significance < 1.0:
        label = "flat" if rms <= grain_rms else "disordered"
    else:
        label = _classify(q[2], q[4], q[6])
        margin = _margin((q[2], q[4], q[6]))
    if subharmonic and label == "disordered" and np.isfinite(spectrum.wavelength):
        label, margin = "isotropic", float("nan")  # a wavelength, no orientational order
    across = spectrum.wavelengths_across
    few = bool(label in PATTERNS and np.isfinite(across) and across < MIN_WAVELENGTHS)
    return SymmetryResult(q2=q[2], q4=q[4], q6=q[6], label=label, rms=float(rms), significance=float(significance),
                          margin=margin, wavelengths_across=across, few_wavelengths=few)
