"""Value checks shared by the config loader and the particles section; every message names the
key path, the value, the allowed range and, where the key has one, its unit."""

from __future__ import annotations

import difflib
import math
import reprlib

from .errors import ConfigError
from .schema import UNITS, lookup, range_text

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxstring, _REPR.maxother, _REPR.maxlong = 3, 40, 40, 40


def show(value) -> str:
    """A short repr for messages: long strings, huge integers and deep nesting are abbreviated."""
    return _REPR.repr(value)


def unit(path):
    key = lookup(path)
    name = path.split(".")[-1].split("[")[0]
    text = key.unit if key is not None else UNITS.get(name, "")
    return f" [{text}]" if text and text != "-" else ""


def number(value, path, *, minimum=None, maximum=None, open_minimum=False):
    """``value`` as a float, checked finite and within [minimum, maximum]; raises ConfigError."""
    suffix = unit(path)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"'{path}' must be a finite number{suffix}, got {show(value)}")
    try:
        as_float = float(value)
    except OverflowError:  # an integer beyond 1.8e308
        raise ConfigError(f"'{path}' must be a finite number{suffix}, got an integer of "
                          f"{len(str(abs(value)))} digits") from None
    if not math.isfinite(as_float):
        raise ConfigError(f"'{path}' must be a finite number{suffix}, got {show(value)}")
    low_ok = minimum is None or as_float > minimum or (as_float == minimum and not open_minimum)
    if not low_ok or (maximum is not None and as_float > maximum):
        raise ConfigError(f"'{path}' = {show(value)} is out of range: must be "
                          f"{range_text(minimum, maximum, open_minimum)}{suffix}")
    return as_float


def string(value, path):
    if not isinstance(value, str) or not value:
        raise ConfigError(f"'{path}' must be a non-empty string, got {show(value)}")
    return value


def integer(value, path, minimum=0, maximum=2**31 - 1):
    if isinstance(value, bool) or not isinstance(value, int) or not minimum <= value <= maximum:
        raise ConfigError(f"'{path}' must be an integer in [{minimum}, {maximum}], got {show(value)}")
    return value


def whole_number(value, minimum=1) -> bool:
    """Whether ``value`` is a number with a whole value >= ``minimum`` (2 and 2.0, not True, "2",
    2.5 or inf): the test of run-time counts such as steps per graph."""
    try:
        return not isinstance(value, (bool, str)) and int(value) == value >= minimum
    except (TypeError, ValueError, OverflowError):
        return False


def boolean(value, path):
    if not isinstance(value, bool):
        raise ConfigError(f"'{path}' must be true or false, got {show(value)}")
    return value


def reject_unknown(mapping, allowed, path):
    for key in mapping:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), sorted(allowed), n=1)
            hint = f"; did you mean '{join(path, close[0])}'?" if close else ""
            raise ConfigError(f"unknown key '{join(path, key)}'{hint} (allowed: {', '.join(sorted(allowed))})")


def join(path, key):
    key = show(key) if not isinstance(key, str) else (key if len(key) <= 40 else key[:37] + "...")
    return f"{path}.{key}" if path else key




def check_value(path: str, item):
    """Check one leaf value against its schema entry (:mod:`warpdem.schema`); raises ConfigError."""
    key = lookup(path)
    if item is None and key.nullable:
        return None
    if key.kind == "float":
        return number(item, path, minimum=key.minimum, maximum=key.maximum, open_minimum=key.open_minimum)
    if key.kind == "int":
        return integer(item, path, minimum=key.minimum, maximum=key.maximum)
    if key.kind == "bool":
        return boolean(item, path)
    if key.kind == "choice":
        if not isinstance(item, str) or item not in key.choices:
            raise ConfigError(f"'{path}' = {show(item)}: must be one of {', '.join(key.choices)}")
        return item
    return string(item, path)
