"""Radially averaged power spectrum of a height field and its peak: the pattern wavelength."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .heightfield import HeightField

#: Effective number of independent Fourier pixels per pixel, per windowed (walled) axis: the Hann
#: window's equivalent noise bandwidth is 1.5 bins.
HANN_ENBW = 1.5
#: Refinement of the peak: the power-weighted mean |k| within one shell width, recentred this many
#: times (a spot between shells, widened by the window, pulls the first estimate to its shell).
REFINE_STEPS = 4


@dataclass(frozen=True)
class SpectrumResult:
    """Spectrum of a height field.

    k in cycles per metre (wavelength = 1/k). ``shell_k`` [1/m] and ``shell_power`` [m^2] are the
    radial average over shells of width dk = 1/L; the peak shell is the one of largest mean power
    (at or above shell ``k_min_shells``), refined to the power-weighted mean |k| of the pixels
    within one shell width of it, the neighbourhood recentred on the estimate ``REFINE_STEPS``
    times (exact for a mode on the Fourier grid, between shells otherwise); ``wavelength`` [m] = 1 / peak_k; ``quantised_wavelength`` [m] = L/n for the peak
    shell n is what a periodic box can hold; ``uncertainty`` [m] is the power-weighted spread of
    |k| in that neighbourhood (at least a tenth of a shell) propagated to the wavelength.
    ``rms`` [m]: of the detrended field; ``independent_pairs``: the number of statistically
    independent +-k pixel pairs in the peak neighbourhood (used by the significance test);
    ``diameter`` [m] and ``periodic``: copied from the height field.
    """

    shell_k: np.ndarray
    shell_power: np.ndarray
    peak_k: float
    wavelength: float
    quantised_wavelength: float
    uncertainty: float
    power: np.ndarray  # 2D power spectrum, fft-shifted, (ny, nx)
    kx: np.ndarray  # (nx,) [1/m], shifted
    ky: np.ndarray  # (ny,) [1/m], shifted
    rms: float = float("nan")
    independent_pairs: float = float("nan")
    lengths: tuple = (float("nan"), float("nan"))
    periodic: tuple = (True, True)
    diameter: float | None = None

    @property
    def wavelengths_across(self) -> float:
        """Pattern wavelengths across the shorter side of the box."""
        return float(min(self.lengths) / self.wavelength) if np.isfinite(self.wavelength) else float("nan")


def _window(field: HeightField):
    ny, nx = field.z.shape
    wx = np.ones(nx) if field.periodic[0] else np.hanning(nx)
    wy = np.ones(ny) if field.periodic[1] else np.hanning(ny)
    return np.outer(wy, wx)


def detrended(field: HeightField, order: int = 2) -> np.ndarray:
    """The height field minus its least-squares polynomial of ``order`` in the walled coordinates
    (uneven lighting of a photograph, heaping at walls); periodic axes carry no trend."""
    z = np.asarray(field.z, float)
    ny, nx = z.shape
    u = np.linspace(-1, 1, nx) if not field.periodic[0] else None
    v = np.linspace(-1, 1, ny) if not field.periodic[1] else None
    if order <= 0 or (u is None and v is None):
        return z - z.mean()
    U, V = np.meshgrid(u if u is not None else np.zeros(nx), v if v is not None else np.zeros(ny))
    terms = []
    for i in range(order + 1):
        for j in range(order + 1 - i):
            if (i and u is None) or (j and v is None):
                continue
            terms.append((U**i * V**j).ravel())
    A = np.array(terms).T
    coef, *_ = np.linalg.lstsq(A, z.ravel(), rcond=None)
    return z - (A @ coef).reshape(z.shape)


def radial_spectrum(field: HeightField, *, k_min_shells: int | None = None, detrend: int | None = None) -> SpectrumResult:
    """Power spectrum of the detrended height field (Hann window on walled axes).

    ``detrend``: order of the polynomial removed in the walled coordinates before the transform
    (default: 2 when an axis is walled, i.e. a plane and a paraboloid: a brightness ramp and
    vignette of a photograph; 0, the mean only, for a periodic box). ``k_min_shells``: shells
    below this index are ignored when looking for the peak (default 1 on a periodic box, the mean
    only; 2 with a walled axis, where the window spreads the residual box-scale trend into
    shell 1).
    """
    walled = not all(field.periodic)
    if detrend is None:
        detrend = 2 if walled else 0
    if k_min_shells is None:
        k_min_shells = 2 if walled else 1
    z = detrended(field, detrend)
    w = _window(field)
    f = np.fft.fftshift(np.fft.fft2(z * w))
    power = np.abs(f) ** 2 / np.sum(w**2)
    ny, nx = z.shape
    kx = np.fft.fftshift(np.fft.fftfreq(nx, d=field.spacing[0]))
    ky = np.fft.fftshift(np.fft.fftfreq(ny, d=field.spacing[1]))
    K = np.hypot(*np.meshgrid(kx, ky))
    L = min(field.lengths)
    dk = 1.0 / L
    shell = np.rint(K / dk).astype(int)
    n_shells = int(min(nx, ny) // 2)
    sums = np.bincount(shell.ravel(), weights=power.ravel(), minlength=n_shells + 1)[: n_shells + 1]
    counts = np.bincount(shell.ravel(), minlength=n_shells + 1)[: n_shells + 1]
    shell_power = np.where(counts > 0, sums / np.maximum(counts, 1), 0.0)
    shell_k = np.arange(n_shells + 1) * dk
    search = shell_power.copy()
    search[:k_min_shells] = -np.inf
    p = int(np.argmax(search))
    peak_k = p * dk
    for _ in range(REFINE_STEPS):  # recentre the one-shell neighbourhood on its power-weighted |k|
        near = np.abs(K - peak_k) <= dk
        weights = power[near]
        if weights.sum() <= 0:
            break
        peak_k = float(np.sum(weights * K[near]) / np.sum(weights))
    spread = float(np.sqrt(np.sum(weights * (K[near] - peak_k) ** 2) / np.sum(weights))) if weights.sum() > 0 else dk
    wavelength = 1.0 / peak_k if peak_k > 0 else np.inf
    quantised = L / max(p, 1)
    uncertainty = max(spread, 0.1 * dk) / peak_k**2 if peak_k > 0 else np.inf
    shell_near = np.abs(K - peak_k) <= dk  # the neighbourhood symmetry() uses
    enbw = (1.0 if field.periodic[0] else HANN_ENBW) * (1.0 if field.periodic[1] else HANN_ENBW)
    pairs = 0.5 * np.count_nonzero(shell_near) / enbw
    return SpectrumResult(shell_k=shell_k, shell_power=shell_power, peak_k=peak_k, wavelength=wavelength,
                          quantised_wavelength=quantised, uncertainty=uncertainty, power=power, kx=kx, ky=ky,
                          rms=float(np.sqrt(np.mean(z**2))), independent_pairs=float(pairs),
                          lengths=tuple(float(v) for v in field.lengths), periodic=tuple(field.periodic),
                          diameter=getattr(field, "diameter", None))
