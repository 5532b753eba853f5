"""Exception types of warpdem. Messages name the offending key path or particle index."""


class WarpdemError(Exception):
    """Base class of every error raised on purpose by warpdem."""


class ConfigError(WarpdemError, ValueError):
    """A configuration key is unknown, of the wrong type, or out of range."""


class ParticleInputError(WarpdemError, ValueError):
    """Explicit particle arrays are malformed (NaN, non-positive diameters, overlaps, outside the box)."""


class SimulationError(WarpdemError, RuntimeError):
    """The run reached an invalid state (blow-up, escape, wall penetration); the state is unusable."""


class ContactCapacityError(SimulationError):
    """A contact row needed more slots than the pair table can grow to (int32 addressing)."""

    def __init__(self, message, *, needed, capacity, particle=None):
        super().__init__(message)
        self.particle = particle
        self.needed = needed
        self.capacity = capacity


class MissingExtraError(WarpdemError, ImportError):
    """An optional dependency is not installed; the message names the pip extra that brings it."""

    def __init__(self, what: str, package: str, extra: str):
        super().__init__(f"{what} needs {package}, which is not installed: install the '{extra}' extra "
                         f"(python3 -m pip install \".[{extra}]\" in the warpdem source folder)")
        self.package = package
        self.extra = extra
