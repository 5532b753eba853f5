"""Local order of a pattern: ridges (stripes, labyrinths) and hexagon triads within a few wavelengths.

The symmetry label (:mod:`warpdem.analysis.symmetry`) reads the angular distribution of the
whole field's spectrum, so a labyrinth of stripe domains and a field of cells both read as
``isotropic``. The structure tensor tells them apart locally. The field is band-passed around its
wavenumber k0 = 1 / wavelength, and the tensor J = <grad h grad h^T> is averaged in a Gaussian
window of ``window`` wavelengths (standard deviation). Its coherence

    c = sqrt((Jxx - Jyy)^2 + 4 Jxy^2) / (Jxx + Jyy),  0 <= c <= 1,

is 1 for straight stripes, near 0 for perfect squares and hexagons (their wave vectors sum to an
isotropic tensor) and in between for a field of random phases. Hexagons are told by their triads
instead: three wave vectors of the band that sum to zero with locked phases make the band-passed
field skewed (:func:`triad_skewness`: +-0.7 to 0.8 for hexagons of peaks or of cells, 0 for
stripes and squares). A field's own reference is its phase-randomised surrogate: the same power
spectrum, no phase order (:func:`surrogates`). docs/analysis.md "Local order" has the
calibration; :func:`verdict` reads the three numbers as ``ridges``, ``hexagonal`` or ``as its
spectrum``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .heightfield import HeightField
from .spectrum import detrended

#: Gaussian window of the structure tensor, in wavelengths (standard deviation).
WINDOW_WAVELENGTHS = 1.0
#: Relative width (standard deviation / k0) of the Gaussian band-pass around the wavenumber.
BAND = 0.35
#: The shortest wavelength measured, in grid cells of the height field.
MIN_WAVELENGTH_CELLS = 4
#: Verdict thresholds; the numbers are from ``tools/local_order_calibration.py`` (boxes of 5
#: wavelengths, 80 x 80 cells; docs/analysis.md "Local order"). Ridges from this median coherence:
#: Swift-Hohenberg stripes and labyrinths 0.52-1.0 with up to 4x their rms in white noise; random
#: fields of a ring spectrum 0.2 k0 wide: 99th percentile 0.36, 0.1 k0 wide 0.45 (a narrow spectrum
#: in a small box holds few modes, and few modes look like ridges whatever their phases) ...
RIDGES_COHERENCE = 0.45
#: ... or this coherence / surrogate ratio (in a box of 12 wavelengths labyrinths 2.1-2.4, random
#: fields 0.94-1.08).
RIDGES_RATIO = 1.3
#: Hexagonal from this triad skewness (hexagons 0.77-0.81; with 2x and 4x their rms in noise
#: 0.71-0.76 and 0.58-0.65; random fields: 99th percentile of the size 0.24-0.33, largest of 400
#: 0.39) ...
HEXAGONAL_SKEWNESS = 0.5
#: ... or from this many standard deviations of the surrogates' skewness (for a random field z is
#: sqrt(1 + 1/draws) times a Student t of draws - 1 degrees of freedom: above 3 in 2.5% of fields
#: at 8 draws, 0.4% at 64). For a spectrum of few modes the surrogates
#: spread widely (three waves of random phases skew anywhere in +-0.8), so this test is for broad
#: spectra, the absolute one for clean patterns.
HEXAGONAL_Z = 3.0


@dataclass(frozen=True)
class LocalOrder:
    """The structure-tensor coherence of one height field.

    ``coherence`` (ny, nx), 0..1; ``orientation`` (ny, nx) [rad]: the local wave vector's angle
    from x, in [0, pi); ``median``: of the coherence over the field (walled margins of one window
    left out); ``wavelength`` [m]: the k0 used; ``window`` [m]: the Gaussian's standard deviation;
    ``band_fraction``: the share of the field's variance that passes the band-pass (1 for a clean
    pattern, lower the more grain-scale roughness there is: the signal-to-noise of the measure).
    """

    coherence: np.ndarray
    orientation: np.ndarray
    median: float
    wavelength: float
    window: float
    band_fraction: float


def _padding(field: HeightField, pixels: tuple[int, int]) -> tuple[tuple[int, int], tuple[int, int]]:
    """Reflective padding on walled axes only: ((before, after) along y, along x)."""
    py = pixels[1] if not field.periodic[1] else 0
    px = pixels[0] if not field.periodic[0] else 0
    return ((py, py), (px, px))


def _band_pass(z: np.ndarray, spacing, k0: float, band: float):
    """(transform of ``z`` band-passed around |k| = k0 [1/m], KX, KY [1/m], share of the variance
    passed); a periodic transform."""
    ny, nx = z.shape
    KX, KY = np.meshgrid(np.fft.fftfreq(nx, d=spacing[0]), np.fft.fftfreq(ny, d=spacing[1]))
    F = np.fft.fft2(z - z.mean())
    passed = F * np.exp(-0.5 * ((np.hypot(KX, KY) - k0) / (band * k0)) ** 2)
    total = float(np.sum(np.abs(F) ** 2))
    return passed, KX, KY, float(np.sum(np.abs(passed) ** 2)) / total if total > 0 else 0.0


def _coherence(z, field: HeightField, wavelength: float, window: float, band: float):
    sigma_px = (window * wavelength / field.spacing[1], window * wavelength / field.spacing[0])  # (y, x)
    pad = _padding(field, (int(np.ceil(3 * sigma_px[1])), int(np.ceil(3 * sigma_px[0]))))
    zp = np.pad(z, pad, mode="reflect") if any(sum(p) for p in pad) else z
    F, KX, KY, fraction = _band_pass(zp, field.spacing, 1.0 / wavelength, band)
    gx = np.fft.ifft2(2j * np.pi * KX * F).real  # d z / dx of the band-passed field
    gy = np.fft.ifft2(2j * np.pi * KY * F).real
    modes = ["wrap" if field.periodic[1] else "reflect", "wrap" if field.periodic[0] else "reflect"]
    jxx = ndimage.gaussian_filter(gx * gx, sigma_px, mode=modes)
    jyy = ndimage.gaussian_filter(gy * gy, sigma_px, mode=modes)
    jxy = ndimage.gaussian_filter(gx * gy, sigma_px, mode=modes)
    (y0, y1), (x0, x1) = pad
    crop = (slice(y0, zp.shape[0] - y1), slice(x0, zp.shape[1] - x1))
    jxx, jyy, jxy = jxx[crop], jyy[crop], jxy[crop]
    trace = jxx + jyy
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.where(trace > 0, np.sqrt((jxx - jyy) ** 2 + 4 * jxy**2) / trace, 0.0)
    theta = (0.5 * np.arctan2(2 * jxy, jxx - jyy)) % np.pi
    return np.clip(c, 0.0, 1.0), theta, fraction


def _interior(field: HeightField, shape, wavelength: float, window: float) -> tuple[slice, slice]:
    """The field less a margin of one window on walled sides (where the padding is reflected)."""
    my = 0 if field.periodic[1] else int(np.ceil(window * wavelength / field.spacing[1]))
    mx = 0 if field.periodic[0] else int(np.ceil(window * wavelength / field.spacing[0]))
    if 2 * my >= shape[0] or 2 * mx >= shape[1]:
        raise ValueError(f"the box ({field.lengths[0]:.3g} x {field.lengths[1]:.3g} m) is too small for a "
                         f"{window:g}-wavelength window at wavelength {wavelength:.3g} m")
    return slice(my, shape[0] - my), slice(mx, shape[1] - mx)


def resolves(field: HeightField, wavelength: float) -> bool:
    """Whether ``field``'s grid resolves ``wavelength`` [m]: finite, positive and at least
    ``MIN_WAVELENGTH_CELLS`` grid cells long. A field without a pattern can peak at the grain
    scale, under that; tools skip (and count) such fields instead of measuring them."""
    return bool(np.isfinite(wavelength) and wavelength >= MIN_WAVELENGTH_CELLS * max(field.spacing))


def _check(wavelength: float, window: float, band: float, field: HeightField):
    if not np.all(np.isfinite(field.z)):
        raise ValueError(f"the height field has {int(np.count_nonzero(~np.isfinite(field.z)))} non-finite values")
    if not np.isfinite(wavelength) or wavelength <= 0:
        raise ValueError(f"wavelength must be a positive length [m], got {wavelength!r}")
    if not resolves(field, wavelength):
        raise ValueError(f"wavelength {wavelength:.3g} m is under {MIN_WAVELENGTH_CELLS} grid cells "
                         f"({max(field.spacing):.3g} m each)")
    if not (window > 0 and band > 0):
        raise ValueError(f"window and band must be positive, got {window!r} and {band!r}")


def local_order(field: HeightField, wavelength: float, *, window: float = WINDOW_WAVELENGTHS,
                band: float = BAND) -> LocalOrder:
    """Structure-tensor coherence of ``field`` at ``wavelength`` [m] (for example the spectrum's
    peak, :func:`~warpdem.analysis.spectrum.radial_spectrum`). ``window``: the averaging window in
    wavelengths; ``band``: the band-pass width relative to 1 / wavelength."""
    _check(wavelength, window, band, field)
    z = detrended(field, 0 if all(field.periodic) else 2)
    c, theta, fraction = _coherence(z, field, wavelength, window, band)
    inner = _interior(field, c.shape, wavelength, window)
    return LocalOrder(coherence=c, orientation=theta, median=float(np.median(c[inner])),
                      wavelength=float(wavelength), window=float(window * wavelength), band_fraction=fraction)


def alternating_mean(fields) -> HeightField:
    """The f/2 pattern of consecutive landings: the mean of their surfaces (minus their means) with
    alternating signs, h0 - h1 + h2 - ... (each landing inverts the last one's surface, so the
    pattern adds up; grain-scale roughness that is fresh at each landing averages down as
    1 / sqrt(n), and that of grains that do not move cancels for even n).
    ``fields``: HeightFields on one grid [m]; the result has the first one's sign and grid."""
    fields = list(fields)
    if not fields:
        raise ValueError("alternating_mean needs at least one height field")
    shape = fields[0].z.shape
    if any(f.z.shape != shape or f.lengths != fields[0].lengths for f in fields):
        raise ValueError("alternating_mean: the height fields must share one grid")
    z = sum((-1) ** i * (f.z - f.z.mean()) for i, f in enumerate(fields)) / len(fields)
    return HeightField(z=z, spacing=fields[0].spacing, lengths=fields[0].lengths, periodic=fields[0].periodic,
                       diameter=fields[0].diameter)


def verdict(coherence: float, ratio: float, skewness: float, skewness_z: float) -> str:
    """``ridges``, ``hexagonal`` or ``as its spectrum`` from a median ``coherence``, its ``ratio`` to
    the phase-randomised surrogates', the triad ``skewness`` and it in the surrogates' standard
    deviations (``skewness_z``; signs are ignored); ``none`` if ``coherence`` or ``skewness`` is not
    finite. A NaN ratio or z (surrogates without coherence or without spread) is left out of the
    test it belongs to. Squares read ``as its spectrum`` (neither ridges nor triads): the
    spectrum's Q4 is their measure."""
    if not (np.isfinite(coherence) and np.isfinite(skewness)):
        return "none"
    if coherence >= RIDGES_COHERENCE or (np.isfinite(ratio) and ratio >= RIDGES_RATIO):
        return "ridges"
    if abs(skewness) >= HEXAGONAL_SKEWNESS or (np.isfinite(skewness_z) and abs(skewness_z) >= HEXAGONAL_Z):
        return "hexagonal"
    return "as its spectrum"


def band_passed(field: HeightField, wavelength: float, *, band: float = BAND) -> np.ndarray:
    """The (detrended) field band-passed around 1 / ``wavelength`` [m], (ny, nx) [m]: the pattern
    without the grain-scale roughness."""
    _check(wavelength, 1.0, band, field)
    z = detrended(field, 0 if all(field.periodic) else 2)
    F, _, _, _ = _band_pass(z, field.spacing, 1.0 / wavelength, band)
    return np.fft.ifft2(F).real


def triad_skewness(field: HeightField, wavelength: float, *, band: float = BAND) -> float:
    """Skewness of the field band-passed around 1 / ``wavelength`` [m]: the sum over the band's
    triads (k1 + k2 + k3 = 0, near 120 degrees apart) of their phase locking. Hexagons of peaks
    about +0.75, of cells about -0.75; stripes, squares 0; random phases about 0 +- 0.1."""
    b = band_passed(field, wavelength, band=band)
    b = b - b.mean()
    sd = float(np.sqrt(np.mean(b**2)))
    return float(np.mean(b**3) / sd**3) if sd > 0 else 0.0


def triad_angles(field: HeightField, wavelength: float, *, band: float = BAND, bins: int = 18):
    """Where the triad skewness comes from: (bin edges [degrees], share of it per bin) over the angle
    between k1 and k2 of the triads k1 + k2 + k3 = 0 whose three wave vectors lie in the band
    (|k| within ``band`` k0 of k0 = 1 / ``wavelength``). Each triad adds Re(F1 F2 F3); the shares
    are normalised by the sum of their sizes (1 in all for hexagons, all of it at 120 degrees; near
    0 for random phases). The band is a hard cut here (the skewness weighs it with a Gaussian), and
    it admits angles of about 50-150 degrees. A field without triads has only rounding left, which
    this normalisation blows up: read the shares only where the skewness is significant. The pairs
    take memory as the square of the band's modes (boxes of up to about 15 wavelengths)."""
    _check(wavelength, 1.0, band, field)
    z = detrended(field, 0 if all(field.periodic) else 2)
    ny, nx = z.shape
    F = np.fft.fft2(z - z.mean())
    a, b = np.meshgrid(np.rint(np.fft.fftfreq(nx) * nx).astype(int), np.rint(np.fft.fftfreq(ny) * ny).astype(int))
    k = np.hypot(a / field.lengths[0], b / field.lengths[1])
    inside = np.abs(k - 1.0 / wavelength) < band / wavelength
    index = np.full(z.shape, -1)
    index[inside] = np.arange(int(inside.sum()))
    a, b, amplitude = a[inside], b[inside], F[inside]
    third = index[(-(b[:, None] + b[None, :])) % ny, (-(a[:, None] + a[None, :])) % nx]  # k3 = -(k1 + k2)
    i, j = np.nonzero(third >= 0)
    value = np.real(amplitude[i] * amplitude[j] * amplitude[third[i, j]])
    kx, ky = a / field.lengths[0], b / field.lengths[1]
    cos = (kx[i] * kx[j] + ky[i] * ky[j]) / (np.hypot(kx[i], ky[i]) * np.hypot(kx[j], ky[j]))
    angle = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    edges = np.linspace(0.0, 180.0, bins + 1)
    share, _ = np.histogram(angle, bins=edges, weights=value)
    total = float(np.abs(value).sum())
    return edges, share / total if total > 0 else share


@dataclass(frozen=True)
class Surrogates:
    """Statistics of phase-randomised copies of one field: median coherence and triad skewness, one
    entry per copy."""

    coherence: np.ndarray
    skewness: np.ndarray


def surrogates(field: HeightField, wavelength: float, *, draws: int = 8, seed: int = 0,
               window: float = WINDOW_WAVELENGTHS, band: float = BAND) -> Surrogates:
    """:func:`local_order` medians and :func:`triad_skewness` of ``draws`` phase-randomised copies of
    ``field`` (the same power spectrum, random phases; Hermitian, so each copy is real): what the
    spectrum alone gives."""
    _check(wavelength, window, band, field)
    if int(draws) < 2:
        raise ValueError(f"draws must be at least 2 (a spread needs two), got {draws!r}")
    z = detrended(field, 0 if all(field.periodic) else 2)
    amplitude = np.abs(np.fft.fft2(z))
    rng = np.random.default_rng(seed)
    inner = _interior(field, z.shape, wavelength, window)
    coherence, skewness = [], []
    for _ in range(int(draws)):
        # the phases of a real white-noise field are Hermitian: the copy stays real
        phase = np.angle(np.fft.fft2(rng.standard_normal(z.shape)))
        copy = HeightField(z=np.fft.ifft2(amplitude * np.exp(1j * phase)).real, spacing=field.spacing,
                           lengths=field.lengths, periodic=field.periodic, diameter=field.diameter)
        c, _, _ = _coherence(copy.z, copy, wavelength, window, band)
        coherence.append(float(np.median(c[inner])))
        skewness.append(triad_skewness(copy, wavelength, band=band))
    return Surrogates(coherence=np.array(coherence), skewness=np.array(skewness))


@dataclass(frozen=True)
class FieldOrder:
    """:func:`field_order` of one height field. ``wavelength`` [m]: the spectrum's peak;
    ``coherence``: the median structure-tensor coherence; ``ratio``: it over the surrogates' mean;
    ``skewness``: the triad skewness; ``skewness_z``: it in standard deviations of the surrogates'
    (about the surrogates' mean; NaN if they do not spread). With ``draws`` surrogates z is
    sqrt(1 + 1/draws) times a Student t of draws - 1 degrees of freedom for a random field: |z| >= 3
    in 2.5% of fields at 8 draws, 0.4% at 64. ``band_fraction``: see :class:`LocalOrder`;
    ``verdict`` (``none`` for a field with nothing in the band)."""

    wavelength: float
    coherence: float
    surrogate_coherence: float
    ratio: float
    skewness: float
    skewness_z: float
    band_fraction: float
    verdict: str


def field_order(field: HeightField, wavelength: float | None = None, *, draws: int = 8, seed: int = 0) -> FieldOrder:
    """Local order of one field at ``wavelength`` [m] (default: the spectrum's peak), against
    ``draws`` phase-randomised surrogates. In a walled box the verdict leaves out the ratio test
    (docs/analysis.md "Local order", walled boxes)."""
    from .spectrum import radial_spectrum

    if wavelength is None:
        wavelength = radial_spectrum(field).wavelength
    order = local_order(field, wavelength)
    skew = triad_skewness(field, wavelength)
    null = surrogates(field, wavelength, draws=draws, seed=seed)
    spread = float(np.std(null.skewness, ddof=1))
    z = (skew - float(np.mean(null.skewness))) / spread if spread > 0 else math.nan
    mean_coherence = float(np.mean(null.coherence))
    ratio = order.median / mean_coherence if mean_coherence > 0 else math.nan
    # a field with nothing in the band (flat) has no local order to measure. In a walled box the
    # surrogates' coherence spreads (random fields' ratio 0.55-1.36 against 0.94-1.26 periodic,
    # tools/local_order_calibration.py --walled), so there the ratio is reported, not tested
    tested_ratio = ratio if all(field.periodic) else math.nan
    judged = verdict(order.median, tested_ratio, skew, z) if order.band_fraction > 0 else "none"
    return FieldOrder(wavelength=float(wavelength), coherence=order.median,
                      surrogate_coherence=float(np.mean(null.coherence)), ratio=ratio, skewness=skew, skewness_z=z,
                      band_fraction=order.band_fraction, verdict=judged)
