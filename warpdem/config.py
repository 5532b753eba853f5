"""Run configuration as frozen dataclasses, loaded from a plain mapping (e.g. parsed YAML).

Every section has defaults from the paper (Tables 1-4); unknown keys are rejected with
the closest valid key suggested. SI units everywhere. Sections and keys::

    container:    size [m] (3 floats), periodic (2 bools: x, y), lid (bool)
    vibration:    gamma or amplitude [m], frequency [Hz], phase [rad], ramp_cycles
    gravity:      magnitude [m/s^2] along -z
    materials:    particle / wall: density [kg/m^3], youngs_modulus [Pa], poisson_ratio
    interactions: particle_particle / particle_wall: model, restitution,
                  static_friction, dynamic_friction, tangential_stiffness_ratio
    time:         dt [s] (null = automatic), dt_fraction (of the shortest contact time)
    neighbors:    skin [m] (null = 0.2 x smallest diameter), capacity (null = automatic)
    guard:        check_interval [steps], speed_limit [m/s], penetration_limit [radii]
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from .container import Box, Vibration
from .errors import ConfigError
from .materials import (
    BRONZE,
    NORMAL_MODELS,
    PAPER_PARTICLE_PARTICLE,
    PAPER_PARTICLE_WALL,
    STEEL,
    Interaction,
    Material,
)

#: Default time step as a fraction of the shortest loading contact time t_c (docs/model.md).
DEFAULT_DT_FRACTION = 1.0 / 50.0


@dataclass(frozen=True)
class TimeConfig:
    dt: float | None = None
    dt_fraction: float = DEFAULT_DT_FRACTION


@dataclass(frozen=True)
class NeighborConfig:
    skin: float | None = None  # [m]; None = 0.2 * smallest diameter
    capacity: int | None = None  # partners per particle; None = from the size distribution


@dataclass(frozen=True)
class GuardConfig:
    check_interval: int = 200  # steps between host reads of the device error flags
    speed_limit: float = 20.0  # [m/s]
    penetration_limit: float = 0.25  # wall overlap, in radii


@dataclass(frozen=True)
class SimulationConfig:
    box: Box = field(default_factory=Box)
    vibration: Vibration = field(default_factory=Vibration)
    gravity: float = 9.81
    particle_material: Material = BRONZE
    wall_material: Material = STEEL
    particle_particle: Interaction = PAPER_PARTICLE_PARTICLE
    particle_wall: Interaction = PAPER_PARTICLE_WALL
    time: TimeConfig = field(default_factory=TimeConfig)
    neighbors: NeighborConfig = field(default_factory=NeighborConfig)
    guard: GuardConfig = field(default_factory=GuardConfig)
    particles: Mapping | None = None  # particle generator section (warpdem.layers)

    @classmethod
    def from_mapping(cls, mapping: Mapping | None) -> "SimulationConfig":
        """Build and validate a config from nested mappings; raises ConfigError."""
        mapping = dict(mapping or {})
        _reject_unknown(mapping, _TOP_KEYS, "")
        gravity = _number(mapping.get("gravity", 9.81), "gravity", minimum=0.0)
        box = _box(mapping.get("container", {}))
        vibration = _vibration(mapping.get("vibration", {}), gravity)
        materials = _section(mapping, "materials", {"particle", "wall"})
        interactions = _section(mapping, "interactions", {"particle_particle", "particle_wall"})
        config = cls(
            box=box,
            vibration=vibration,
            gravity=gravity,
            particle_material=_dataclass(Material, materials.get("particle"), BRONZE, "materials.particle"),
            wall_material=_dataclass(Material, materials.get("wall"), STEEL, "materials.wall"),
            particle_particle=_interaction(
                interactions.get("particle_particle"), PAPER_PARTICLE_PARTICLE, "interactions.particle_particle"
            ),
            particle_wall=_interaction(
                interactions.get("particle_wall"), PAPER_PARTICLE_WALL, "interactions.particle_wall"
            ),
            time=_dataclass(TimeConfig, mapping.get("time"), TimeConfig(), "time"),
            neighbors=_dataclass(NeighborConfig, mapping.get("neighbors"), NeighborConfig(), "neighbors"),
            guard=_dataclass(GuardConfig, mapping.get("guard"), GuardConfig(), "guard"),
            particles=mapping.get("particles"),
        )
        _check_ranges(config)
        return config


_INTEGER_KEYS = {"check_interval", "capacity"}
_OPTIONAL_KEYS = {"dt", "skin", "capacity"}  # null means "choose automatically"
_TOP_KEYS = {
    "container", "vibration", "gravity", "materials", "interactions", "time", "neighbors", "guard", "particles",
}


def _reject_unknown(mapping, allowed, path):
    for key in mapping:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), sorted(allowed), n=1)
            hint = f"; did you mean '{_join(path, close[0])}'?" if close else ""
            raise ConfigError(f"unknown key '{_join(path, key)}'{hint} (allowed: {', '.join(sorted(allowed))})")


def _join(path, key):
    return f"{path}.{key}" if path else str(key)


def _section(mapping, name, allowed):
    value = mapping.get(name, {}) or {}
    if not isinstance(value, Mapping):
        raise ConfigError(f"'{name}' must be a mapping, got {type(value).__name__}")
    _reject_unknown(value, allowed, name)
    return value


def _number(value, path, *, minimum=None, maximum=None, open_minimum=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"'{path}' must be a finite number, got {value!r}")
    if minimum is not None and (value < minimum or (open_minimum and value == minimum)):
        bound = ">" if open_minimum else ">="
        raise ConfigError(f"'{path}' = {value!r} is out of range: must be {bound} {minimum}")
    if maximum is not None and value > maximum:
        raise ConfigError(f"'{path}' = {value!r} is out of range: must be <= {maximum}")
    return float(value)


def _dataclass(cls, value, default, path):
    if value is None:
        return default
    if not isinstance(value, Mapping):
        raise ConfigError(f"'{path}' must be a mapping, got {type(value).__name__}")
    names = {f.name for f in dataclasses.fields(cls)}
    _reject_unknown(value, names, path)
    kwargs = {}
    for key, item in value.items():
        current = getattr(default, key)
        if key in _INTEGER_KEYS:
            if item is None and key in _OPTIONAL_KEYS:
                kwargs[key] = None
            elif isinstance(item, bool) or not isinstance(item, int) or item < 1:
                raise ConfigError(f"'{path}.{key}' must be a positive integer, got {item!r}")
            else:
                kwargs[key] = item
        elif isinstance(current, str):
            if not isinstance(item, str):
                raise ConfigError(f"'{path}.{key}' must be a string, got {item!r}")
            kwargs[key] = item
        elif item is None and key in _OPTIONAL_KEYS:
            kwargs[key] = None
        else:
            kwargs[key] = _number(item, f"{path}.{key}", minimum=0.0)
    return dataclasses.replace(default, **kwargs)


def _interaction(value, default, path):
    interaction = _dataclass(Interaction, value, default, path)
    if interaction.model not in NORMAL_MODELS:
        raise ConfigError(f"'{path}.model' = {interaction.model!r}: must be one of {sorted(NORMAL_MODELS)}")
    if not 0.0 < interaction.restitution <= 1.0:
        raise ConfigError(f"'{path}.restitution' = {interaction.restitution}: must be in (0, 1]")
    if interaction.dynamic_friction > interaction.static_friction:
        raise ConfigError(
            f"'{path}.dynamic_friction' = {interaction.dynamic_friction} exceeds "
            f"static_friction = {interaction.static_friction}"
        )
    return interaction


def _box(value):
    if not isinstance(value, Mapping):
        raise ConfigError(f"'container' must be a mapping, got {type(value).__name__}")
    _reject_unknown(value, {"size", "periodic", "lid"}, "container")
    default = Box()
    size = value.get("size", default.lengths)
    if not isinstance(size, (list, tuple)) or len(size) != 3:
        raise ConfigError(f"'container.size' must be three lengths [m] (x, y, z), got {size!r}")
    size = tuple(_number(s, f"container.size[{k}]", minimum=0.0, open_minimum=True) for k, s in enumerate(size))
    periodic = value.get("periodic", default.periodic)
    if not isinstance(periodic, (list, tuple)) or len(periodic) != 2 or not all(isinstance(p, bool) for p in periodic):
        raise ConfigError(f"'container.periodic' must be two booleans (x, y), got {periodic!r}")
    lid = value.get("lid", default.lid)
    if not isinstance(lid, bool):
        raise ConfigError(f"'container.lid' must be a boolean, got {lid!r}")
    return Box(lengths=size, periodic=tuple(periodic), lid=lid)


def _vibration(value, gravity):
    if not isinstance(value, Mapping):
        raise ConfigError(f"'vibration' must be a mapping, got {type(value).__name__}")
    _reject_unknown(value, {"gamma", "amplitude", "frequency", "phase", "ramp_cycles"}, "vibration")
    if "gamma" in value and "amplitude" in value:
        raise ConfigError("'vibration.gamma' and 'vibration.amplitude' are exclusive: give one of them")
    frequency = _number(value.get("frequency", 0.0), "vibration.frequency", minimum=0.0)
    phase = _number(value.get("phase", 0.0), "vibration.phase")
    ramp = _number(value.get("ramp_cycles", 0.0), "vibration.ramp_cycles", minimum=0.0)
    if "gamma" in value:
        gamma = _number(value["gamma"], "vibration.gamma", minimum=0.0)
        if gamma > 0 and frequency <= 0:
            raise ConfigError("'vibration.gamma' > 0 needs 'vibration.frequency' > 0 [Hz]")
        if gamma > 0 and gravity <= 0:
            raise ConfigError("'vibration.gamma' needs gravity > 0 (Gamma = b Omega^2 / g)")
        if gamma == 0:
            return Vibration(0.0, frequency, phase, ramp)
        return Vibration.from_gamma(gamma, frequency, gravity=gravity, phase=phase, ramp_cycles=ramp)
    amplitude = _number(value.get("amplitude", 0.0), "vibration.amplitude", minimum=0.0)
    if amplitude > 0 and frequency <= 0:
        raise ConfigError("'vibration.amplitude' > 0 needs 'vibration.frequency' > 0 [Hz]")
    return Vibration(amplitude, frequency, phase, ramp)


def _check_ranges(config):
    for path, material in (("materials.particle", config.particle_material), ("materials.wall", config.wall_material)):
        if material.density <= 0 or material.youngs_modulus <= 0:
            raise ConfigError(f"'{path}': density and youngs_modulus must be > 0")
    if config.time.dt is not None and config.time.dt <= 0:
        raise ConfigError(f"'time.dt' = {config.time.dt}: must be > 0 [s]")
    if not 0 < config.time.dt_fraction <= 0.2:
        raise ConfigError(f"'time.dt_fraction' = {config.time.dt_fraction}: must be in (0, 0.2]")
    if config.neighbors.skin is not None and config.neighbors.skin <= 0:
        raise ConfigError(f"'neighbors.skin' = {config.neighbors.skin}: must be > 0 [m]")
    if config.guard.penetration_limit <= 0 or config.guard.speed_limit <= 0:
        raise ConfigError("'guard.penetration_limit' and 'guard.speed_limit' must be > 0")
