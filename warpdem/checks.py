"""Value checks shared by the config loader and the particles section; every message names the
key path, the value, the allowed range and, where the key has one, its unit."""

from __future__ import annotations

import difflib
import math

from .errors import ConfigError

#: Units named in error messages, by the last component of a key path.
KEY_UNITS = {
    "size": "m", "amplitude": "m", "frequency": "Hz", "phase": "rad", "ramp_cycles": "cycles", "gamma": "-",
    "gravity": "m/s^2", "density": "kg/m^3", "youngs_modulus": "Pa", "poisson_ratio": "-", "restitution": "-",
    "static_friction": "-", "dynamic_friction": "-", "tangential_stiffness_ratio": "-", "dt": "s",
    "dt_fraction": "of the contact time", "duration": "s", "cycles": "drive periods", "settle_time": "s",
    "settle_damping": "1/s", "skin": "m", "speed_limit": "m/s", "penetration_limit": "radii",
    "checkpoint_every_cycles": "cycles", "diameter": "m", "delta": "-", "jitter": "of d",
}


def unit(path):
    key = path.split(".")[-1].split("[")[0]
    return f" [{KEY_UNITS[key]}]" if key in KEY_UNITS else ""


def number(value, path, *, minimum=None, maximum=None, open_minimum=False):
    suffix = unit(path)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"'{path}' must be a finite number{suffix}, got {value!r}")
    if minimum is not None and (value < minimum or (open_minimum and value == minimum)):
        bound = ">" if open_minimum else ">="
        raise ConfigError(f"'{path}' = {value!r} is out of range: must be {bound} {minimum}{suffix}")
    if maximum is not None and value > maximum:
        raise ConfigError(f"'{path}' = {value!r} is out of range: must be <= {maximum}{suffix}")
    return float(value)


def string(value, path):
    if not isinstance(value, str) or not value:
        raise ConfigError(f"'{path}' must be a non-empty string, got {value!r}")
    return value


def integer(value, path, minimum=0):
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f"'{path}' must be an integer >= {minimum}, got {value!r}")
    return value


def boolean(value, path):
    if not isinstance(value, bool):
        raise ConfigError(f"'{path}' must be true or false, got {value!r}")
    return value


def reject_unknown(mapping, allowed, path):
    for key in mapping:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), sorted(allowed), n=1)
            hint = f"; did you mean '{join(path, close[0])}'?" if close else ""
            raise ConfigError(f"unknown key '{join(path, key)}'{hint} (allowed: {', '.join(sorted(allowed))})")


def join(path, key):
    return f"{path}.{key}" if path else str(key)


