"""Pattern symmetry from the angular distribution of spectral power in the peak shell."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spectrum import SpectrumResult

#: Label thresholds (docs/analysis.md).
STRIPES_Q2 = 0.7
SQUARES_Q4 = 0.6
HEXAGONS_Q6 = 0.6
LOW = 0.4


@dataclass(frozen=True)
class SymmetryResult:
    """Q_m = |sum P exp(i m theta)| / sum P over the peak shell (|k - k_peak| <= dk), and a label.

    label: "stripes" (Q2 >= 0.7), "squares" (Q4 >= 0.6, Q2 < 0.4), "hexagons" (Q6 >= 0.6,
    Q2 < 0.4, Q4 < 0.4), "mixed" (one of Q2, Q4, Q6 >= 0.4 otherwise), "disordered" (all < 0.4),
    or "flat" when the surface rms is below ``flat_rms`` [m].
    """

    q2: float
    q4: float
    q6: float
    label: str
    rms: float  # surface roughness [m]


def symmetry(spectrum: SpectrumResult, *, rms: float, flat_rms: float = 0.0) -> SymmetryResult:
    KX, KY = np.meshgrid(spectrum.kx, spectrum.ky)
    K = np.hypot(KX, KY)
    dk = spectrum.shell_k[1] - spectrum.shell_k[0]
    shell = np.abs(K - spectrum.peak_k) <= dk
    theta = np.arctan2(KY[shell], KX[shell])
    P = spectrum.power[shell]
    total = P.sum()
    q = {m: float(np.abs(np.sum(P * np.exp(1j * m * theta))) / total) if total > 0 else 0.0 for m in (2, 4, 6)}
    if rms <= flat_rms:
        label = "flat"
    elif q[2] >= STRIPES_Q2:
        label = "stripes"
    elif q[4] >= SQUARES_Q4 and q[2] < LOW:
        label = "squares"
    elif q[6] >= HEXAGONS_Q6 and q[2] < LOW and q[4] < LOW:
        label = "hexagons"
    elif max(q.values()) >= LOW:
        label = "mixed"
    else:
        label = "disordered"
    return SymmetryResult(q2=q[2], q4=q[4], q6=q[6], label=label, rms=float(rms))
