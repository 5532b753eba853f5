"""Radially averaged power spectrum of a height field and its peak: the pattern wavelength."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .heightfield import HeightField


@dataclass(frozen=True)
class SpectrumResult:
    """Spectrum of a height field.

    k in cycles per metre (wavelength = 1/k). ``shell_k`` [1/m] and ``shell_power`` [m^2] are the
    radial average over shells of width dk = 1/L; the peak shell is the one of largest mean power,
    refined to the power-weighted mean |k| of the pixels within one shell width of it (exact for
    a mode on the Fourier grid, between shells otherwise); ``wavelength`` [m] = 1 / peak_k;
    ``quantised_wavelength`` [m] = L/n for the peak shell n is what a periodic box can hold;
    ``uncertainty`` [m] is the power-weighted spread of |k| in that neighbourhood (at least a
    tenth of a shell) propagated to the wavelength.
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


def _window(field: HeightField):
    ny, nx = field.z.shape
    wx = np.ones(nx) if field.periodic[0] else np.hanning(nx)
    wy = np.ones(ny) if field.periodic[1] else np.hanning(ny)
    return np.outer(wy, wx)


def radial_spectrum(field: HeightField, *, k_min_shells: int = 1) -> SpectrumResult:
    """Power spectrum of the mean-removed height field (Hann window on walled axes).

    ``k_min_shells``: shells below this index (the mean and box-scale modes) are ignored when
    looking for the peak.
    """
    z = field.z - field.z.mean()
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
    near = np.abs(K - p * dk) <= dk
    weights = power[near]
    peak_k = float(np.sum(weights * K[near]) / np.sum(weights)) if weights.sum() > 0 else p * dk
    spread = float(np.sqrt(np.sum(weights * (K[near] - peak_k) ** 2) / np.sum(weights))) if weights.sum() > 0 else dk
    wavelength = 1.0 / peak_k if peak_k > 0 else np.inf
    quantised = L / max(p, 1)
    uncertainty = max(spread, 0.1 * dk) / peak_k**2 if peak_k > 0 else np.inf
    return SpectrumResult(shell_k=shell_k, shell_power=shell_power, peak_k=peak_k, wavelength=wavelength,
                          quantised_wavelength=quantised, uncertainty=uncertainty, power=power, kx=kx, ky=ky)
