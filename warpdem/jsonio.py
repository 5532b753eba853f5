"""Strict JSON for files other tools read: NaN and infinities become null, numpy scalars plain numbers.

Python's ``json`` writes bare ``NaN``/``Infinity``, which is not JSON (``JSON.parse`` and most
parsers reject it). :func:`dumps` converts first and then serialises with ``allow_nan=False``.
"""

from __future__ import annotations

import json
import math

import numpy as np


def jsonable(obj, *, nan_to_null: bool = True):
    """``obj`` with numpy values as Python ones and (``nan_to_null``) non-finite floats as None.

    ``nan_to_null=False`` keeps NaN for Python's own json, which reads it back (checkpoints).
    """
    if isinstance(obj, dict):
        return {str(k) if isinstance(k, np.generic) else k: jsonable(v, nan_to_null=nan_to_null)
                for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v, nan_to_null=nan_to_null) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist(), nan_to_null=nan_to_null)
    if isinstance(obj, np.generic):
        obj = obj.item()
    if nan_to_null and isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def dumps(obj, **kwargs) -> str:
    """Strict JSON text of ``obj`` (see the module docstring)."""
    return json.dumps(jsonable(obj), allow_nan=False, **kwargs)
