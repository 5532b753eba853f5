"""Run configuration as frozen dataclasses, loaded from a plain mapping (e.g. parsed YAML).

Every section has defaults from the paper (Tables 1-4); unknown keys are rejected with
the closest valid key suggested. SI units everywhere. Sections and keys::

    container:    size [m] (3 floats), periodic (2 bools: x, y), lid (bool)
    vibration:    gamma or amplitude [m], frequency [Hz], phase [rad], ramp_cycles
    gravity:      magnitude [m/s^2] along -z
    materials:    particle / wall: density [kg/m^3], youngs_modulus [Pa], poisson_ratio
    interactions: particle_particle / particle_wall: model, restitution,
                  static_friction, dynamic_friction, tangential_stiffness_ratio,
                  rolling_resistance (mu_r, 0 = off)
    time:         dt [s] (null = automatic), dt_fraction (of the shortest contact time)
    neighbors:    skin [m] (null = 0.2 x smallest diameter), capacity (null = automatic),
                  sort_interval [steps] (spatial reordering, 0 = off)
    guard:        check_interval [steps], speed_limit [m/s], penetration_limit [radii]
    precision:    history (storage of the contact history: float32 or float64)
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Mapping
from dataclasses import dataclass, field

from .checks import check_value, number, reject_unknown, show, string
from .container import Box, Vibration
from .errors import ConfigError
from .layers import validate_particles_section
from .schema import KEYS, lookup
from .yaml_loader import parse_yaml, read_yaml_file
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
    dt: float | None = None  # [s]; None = dt_fraction x shortest contact time
    dt_fraction: float = DEFAULT_DT_FRACTION
    duration: float | None = None  # [s] of vibration (exclusive with cycles)
    cycles: float | None = None  # drive periods of vibration (exclusive with duration)
    settle_time: float = 0.0  # [s] with the container at rest and the settling drag on
    settle_damping: float = 3000.0  # settling drag rate [1/s] (force -rate m v)


@dataclass(frozen=True)
class OutputConfig:
    snapshots_per_cycle: int = 8  # frames at equally spaced phases of every cycle (0 = none)
    snapshot_every_cycles: int = 1  # take the phase frames every n-th cycle
    landing_snapshots: bool = True  # a frame when the falling layer first touches the floor again
    observables_per_cycle: int = 32  # samples of the time series per cycle
    compression: str = "gzip"  # "gzip", "lzf" or "none"
    checkpoint_every_cycles: float = 5.0  # 0 = only at the end
    velocities: bool = False  # write velocity and angular_velocity with every frame (3x the frame data)


@dataclass(frozen=True)
class NeighborConfig:
    skin: float | None = None  # [m]; None = 0.2 * smallest diameter
    capacity: int | None = None  # pair slots per row; None = INITIAL_CAPACITY (longer rows spill into a pool)
    sort_interval: int = 0  # steps between spatial reorderings of the particles in memory; 0 = never (docs/model.md)
    bucket_capacity: int | None = None  # no effect since the cell list is sorted (kept so old configs load)


@dataclass(frozen=True)
class GuardConfig:
    check_interval: int = 200  # steps between host reads of the device error flags
    speed_limit: float = 20.0  # [m/s]
    penetration_limit: float = 0.25  # wall overlap, in radii


#: Default storage precision of the contact history (docs/model.md, "Precision", has the measurements).
DEFAULT_HISTORY_PRECISION = "float32"


@dataclass(frozen=True)
class PrecisionConfig:
    history: str = DEFAULT_HISTORY_PRECISION  # storage of F_n, S_prev, F_t, M_r: "float32" or "float64"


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
    precision: PrecisionConfig = field(default_factory=PrecisionConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    particles: Mapping | None = None  # validated particles section (warpdem.layers)
    name: str = "run"
    device: str | None = None  # None: Warp's default device
    seed: int = 0
    statistics: bool = False

    @classmethod
    def from_mapping(cls, mapping: Mapping | None) -> "SimulationConfig":
        """Build and validate a config from nested mappings; raises ConfigError."""
        if mapping is None:
            mapping = {}
        if not isinstance(mapping, Mapping):
            raise ConfigError(f"a config must be a mapping of sections, got {type(mapping).__name__}")
        mapping = dict(mapping)
        reject_unknown(mapping, _TOP_KEYS, "")
        gravity = check_value("gravity", mapping.get("gravity", 9.81))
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
            precision=_dataclass(PrecisionConfig, mapping.get("precision"), PrecisionConfig(), "precision"),
            output=_dataclass(OutputConfig, mapping.get("output"), OutputConfig(), "output"),
            particles=validate_particles_section(mapping.get("particles")),
            name=_name(mapping.get("name", "run")),
            device=_device(mapping.get("device")),
            seed=check_value("seed", mapping.get("seed", 0)),
            statistics=check_value("statistics", mapping.get("statistics", False)),
        )
        _check_ranges(config)
        return config


_TOP_KEYS = {
    "container", "vibration", "gravity", "materials", "interactions", "time", "neighbors", "guard", "precision",
    "output", "particles", "name", "device", "seed", "statistics",
}
#: Run names: a folder name under runs/, never a path.
_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9._-]{0,127}$")
_DEVICE = re.compile(r"^(cpu|cuda|cuda:\d{1,3})$")
#: Lowest non-zero drive frequency [Hz]: below it the derived amplitude and period overflow.
MIN_FREQUENCY = 1.0e-3


def _section(mapping, name, allowed):
    value = mapping.get(name, {}) or {}
    if not isinstance(value, Mapping):
        raise ConfigError(f"'{name}' must be a mapping, got {type(value).__name__}")
    reject_unknown(value, allowed, name)
    return value


def _dataclass(cls, value, default, path):
    if value is None:
        return default
    if not isinstance(value, Mapping):
        raise ConfigError(f"'{path}' must be a mapping, got {type(value).__name__}")
    names = {f.name for f in dataclasses.fields(cls)}
    reject_unknown(value, names, path)
    kwargs = {key: check_value(f"{path}.{key}", item) for key, item in value.items()}
    return dataclasses.replace(default, **kwargs)


def _name(name):
    name = string(name, "name")
    if not _NAME.match(name):
        raise ConfigError(f"'name' = {show(name)}: a run name is a folder name (letters, digits, '.', '_', '-', "
                          f"at most 128, not starting with '.' or '-'), never a path")
    return name


def _device(device):
    if device is None:
        return None
    if not isinstance(device, str) or not _DEVICE.match(device):
        raise ConfigError(f"'device' = {show(device)}: must be 'cpu', 'cuda' or 'cuda:N'")
    return device


def _interaction(value, default, path):
    interaction = _dataclass(Interaction, value, default, path)
    assert interaction.model in NORMAL_MODELS  # the schema's choices
    if interaction.dynamic_friction > interaction.static_friction:
        raise ConfigError(
            f"'{path}.dynamic_friction' = {interaction.dynamic_friction} exceeds "
            f"static_friction = {interaction.static_friction}"
        )
    return interaction


def _box(value):
    if not isinstance(value, Mapping):
        raise ConfigError(f"'container' must be a mapping, got {type(value).__name__}")
    reject_unknown(value, {"size", "periodic", "lid"}, "container")
    default = Box()
    size = value.get("size", default.lengths)
    if not isinstance(size, (list, tuple)) or len(size) != 3:
        raise ConfigError(f"'container.size' must be three lengths [m] (x, y, z), got {show(size)}")
    key = lookup("container.size")
    size = tuple(number(s, f"container.size[{k}]", minimum=key.minimum, maximum=key.maximum, open_minimum=True)
                 for k, s in enumerate(size))
    periodic = value.get("periodic", default.periodic)
    if not isinstance(periodic, (list, tuple)) or len(periodic) != 2 or not all(isinstance(p, bool) for p in periodic):
        raise ConfigError(f"'container.periodic' must be two booleans (x, y), got {show(periodic)}")
    lid = check_value("container.lid", value.get("lid", default.lid))
    return Box(lengths=size, periodic=tuple(periodic), lid=lid)


def _vibration(value, gravity):
    if not isinstance(value, Mapping):
        raise ConfigError(f"'vibration' must be a mapping, got {type(value).__name__}")
    reject_unknown(value, {"gamma", "amplitude", "frequency", "phase", "ramp_cycles"}, "vibration")
    if "gamma" in value and "amplitude" in value:
        raise ConfigError("'vibration.gamma' and 'vibration.amplitude' are exclusive: give one of them")
    frequency = check_value("vibration.frequency", value.get("frequency", 0.0))
    if 0 < frequency < MIN_FREQUENCY:
        raise ConfigError(f"'vibration.frequency' = {frequency!r} is out of range: must be 0 (at rest) or "
                          f">= {MIN_FREQUENCY} [Hz]")
    phase = check_value("vibration.phase", value.get("phase", 0.0))
    ramp = check_value("vibration.ramp_cycles", value.get("ramp_cycles", 0.0))
    if "gamma" in value:
        gamma = check_value("vibration.gamma", value["gamma"])
        if gamma > 0 and frequency <= 0:
            raise ConfigError("'vibration.gamma' > 0 needs 'vibration.frequency' > 0 [Hz]")
        if gamma > 0 and gravity <= 0:
            raise ConfigError("'vibration.gamma' needs gravity > 0 (Gamma = b Omega^2 / g)")
        if gamma == 0:
            return Vibration(0.0, frequency, phase, ramp)
        return Vibration.from_gamma(gamma, frequency, gravity=gravity, phase=phase, ramp_cycles=ramp)
    amplitude = check_value("vibration.amplitude", value.get("amplitude", 0.0))
    if amplitude > 0 and frequency <= 0:
        raise ConfigError("'vibration.amplitude' > 0 needs 'vibration.frequency' > 0 [Hz]")
    return Vibration(amplitude, frequency, phase, ramp)


def _check_ranges(config):
    """Combinations of keys (single values are checked against the schema as they are read)."""
    t = config.time
    if t.duration is not None and t.cycles is not None:
        raise ConfigError("'time.duration' [s] and 'time.cycles' are exclusive: give one of them")
    if t.cycles is not None and config.vibration.frequency <= 0:
        raise ConfigError("'time.cycles' needs 'vibration.frequency' > 0 [Hz]")
    out = config.output
    # frames a cycle: the phase frames and (typically) one landing, plus one spare
    frames = -(-out.snapshots_per_cycle // out.snapshot_every_cycles) + (1 if out.landing_snapshots else 0) + 1
    if out.observables_per_cycle < frames:
        raise ConfigError(
            f"'output.observables_per_cycle' = {out.observables_per_cycle} is below the {frames} frames a cycle "
            f"({out.snapshots_per_cycle} phase frames every {out.snapshot_every_cycles} cycle(s), "
            f"{'a landing, ' if out.landing_snapshots else ''}1 spare): MDAnalysis reads an observable per "
            f"frame and fails on fewer samples (docs/output.md); raise it to >= {frames}")


# ---------------------------------------------------------------- files and overrides
def resolved_mapping(config: SimulationConfig) -> dict:
    """The fully resolved config in the schema's layout (every default filled in, amplitude in m)."""
    def plain(obj):
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(obj).items()}

    vib = config.vibration
    return {
        "name": config.name,
        "device": config.device,
        "seed": config.seed,
        "statistics": config.statistics,
        "container": {"size": list(config.box.lengths), "periodic": list(config.box.periodic), "lid": config.box.lid},
        "vibration": {"amplitude": vib.amplitude, "frequency": vib.frequency, "phase": vib.phase,
                      "ramp_cycles": vib.ramp_cycles},
        "gravity": config.gravity,
        "materials": {"particle": plain(config.particle_material), "wall": plain(config.wall_material)},
        "interactions": {"particle_particle": plain(config.particle_particle),
                         "particle_wall": plain(config.particle_wall)},
        "time": plain(config.time),
        "neighbors": plain(config.neighbors),
        "guard": plain(config.guard),
        "precision": plain(config.precision),
        "output": plain(config.output),
        "particles": _plain_particles(config.particles),
    }


def _plain_particles(section):
    if section is None:
        return None
    import copy

    return copy.deepcopy(dict(section))


#: Keys that change the physics: a run may only be resumed with these unchanged.
_NON_PHYSICS = {"name", "device", "output", "statistics"}


def physics_hash(config: SimulationConfig) -> str:
    """SHA-256 of the resolved config without output, device, name and run length."""
    import hashlib
    import json

    mapping = {k: v for k, v in resolved_mapping(config).items() if k not in _NON_PHYSICS}
    # the memory order of the particles changes only the order of floating-point sums
    mapping["neighbors"] = {k: v for k, v in mapping["neighbors"].items() if k != "sort_interval"}
    mapping["time"] = {k: v for k, v in mapping["time"].items() if k not in ("duration", "cycles")}
    # float64 history is what every version stored before the key existed: leaving it out keeps their hashes
    if mapping["precision"] == {"history": "float64"}:
        del mapping["precision"]
    return hashlib.sha256(json.dumps(mapping, sort_keys=True, default=str).encode()).hexdigest()


def apply_override(mapping: dict, assignment: str) -> dict:
    """Apply ``key.sub=value`` (value parsed as YAML, numbers such as 8e-5 as floats) in place."""
    if not isinstance(assignment, str) or "=" not in assignment:
        raise ConfigError(f"--set expects key.sub=value, got {assignment!r}")
    path, raw = assignment.split("=", 1)
    keys = [k for k in path.strip().split(".") if k]
    if not keys:
        raise ConfigError(f"--set expects key.sub=value, got {assignment!r}")
    value = parse_yaml(raw, f"--set {path}: the value {show(raw)}")
    node = mapping
    for key in keys[:-1]:
        child = node.get(key)
        if child is None:
            child = node[key] = {}
        if not isinstance(child, dict):
            raise ConfigError(f"--set {path}: '{key}' is not a section")
        node = child
    node[keys[-1]] = value
    return mapping


def load_mapping(path, overrides=()) -> dict:
    """Parse a YAML config file and apply ``--set`` overrides; raises ConfigError."""
    mapping = read_yaml_file(path)
    if mapping is None:
        mapping = {}
    if not isinstance(mapping, dict):
        raise ConfigError(f"{path}: the top level must be a mapping of sections, got {type(mapping).__name__}")
    for assignment in overrides:
        apply_override(mapping, assignment)
    particles = mapping.get("particles")
    if isinstance(particles, dict) and isinstance(particles.get("file"), str):
        import os

        # a relative particle file is relative to the config file; store it absolute
        particles["file"] = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(path)), particles["file"]))
    return mapping


def load_config(path, overrides=()) -> SimulationConfig:
    """Load, override and validate a YAML config file."""
    return SimulationConfig.from_mapping(load_mapping(path, overrides))


# ---------------------------------------------------------------- docs
def schema_markdown() -> str:
    """The key table of docs/config.md: schema (warpdem.schema) plus the dataclass defaults."""
    from .layers import PARTICLE_DEFAULTS

    defaults = resolved_mapping(SimulationConfig())
    defaults["particles"] = dict(PARTICLE_DEFAULTS)

    def default_of(path):
        node = defaults
        for part in path.replace("[]", "").split("."):
            if not isinstance(node, dict) or part not in node:
                return "-"
            node = node[part]
        return _yaml_text(node)

    rows = ["| key | default | allowed | unit | meaning |", "|---|---|---|---|---|"]
    for key in KEYS:
        unit = "" if key.unit in ("", "-") else key.unit
        allowed = key.allowed() + (" or null" if key.nullable and key.allowed() else "")
        rows.append(f"| `{key.path}` | {default_of(key.path)} | {allowed} | {unit} | {key.doc} |")
    return "\n".join(rows) + "\n"


def _yaml_text(value):
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_yaml_text(v) for v in value) + "]"
    return str(value)
