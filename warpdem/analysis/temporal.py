"""Temporal response of a pattern from snapshots at the same phase of successive cycles."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: A correlation above this counts as "repeats", below minus this as "inverts".
THRESHOLD = 0.5


@dataclass(frozen=True)
class TemporalResponse:
    """Mean normalised correlation of mean-removed height fields 1, 2 and 4 cycles apart, and a label.

    label: "f/2" (lag 1 inverts or fails to repeat, lag 2 repeats), "f/4" (lags 1 and 2 do not
    repeat, lag 4 repeats), "f" (lag 1 repeats), "none" otherwise or with too few snapshots.
    """

    lag1: float
    lag2: float
    lag4: float
    label: str


def _corr(a, b):
    a = a - a.mean()
    b = b - b.mean()
    denom = np.sqrt(np.sum(a * a) * np.sum(b * b))
    return float(np.sum(a * b) / denom) if denom > 0 else 0.0


def temporal_response(fields) -> TemporalResponse:
    """``fields``: sequence of (ny, nx) height arrays [m], one per cycle, all at the same phase."""
    z = [np.asarray(f, float) for f in fields]

    def lag(n):
        values = [_corr(z[i], z[i + n]) for i in range(len(z) - n)]
        return float(np.mean(values)) if values else float("nan")

    c1, c2, c4 = lag(1), lag(2), lag(4)
    if np.isfinite(c1) and c1 >= THRESHOLD:
        label = "f"
    elif np.isfinite(c2) and c2 >= THRESHOLD:
        label = "f/2"
    elif np.isfinite(c4) and c4 >= THRESHOLD and c2 < THRESHOLD:
        label = "f/4"
    else:
        label = "none"
    return TemporalResponse(lag1=c1, lag2=c2, lag4=c4, label=label)
