"""The config schema: every key's type, unit, allowed range and meaning, declared once.

:mod:`warpdem.config` validates against this table, :mod:`warpdem.checks` takes units for its
messages from it, and ``docs/config.md``'s key table is generated from it together with the
defaults of the config dataclasses (:func:`warpdem.config.schema_markdown`; a test fails when
the two differ). Ranges are physical sanity bounds, wide enough for any granular experiment and
narrow enough that no accepted value overflows the derived quantities (dt, steps, memory).

Why a hand-written table rather than a schema library: the messages (key path, value, range,
unit, closest valid key) are more specific than a library's generic ones, and the table is a
plain data structure that the docs generator reads directly.
"""

from __future__ import annotations

from dataclasses import dataclass

from .kernels.ids import NORMAL_MODELS


@dataclass(frozen=True)
class Key:
    """One config key. ``kind``: "float", "int", "bool", "str", "choice" or a composite name.

    ``minimum`` / ``maximum`` bound numbers (``open_minimum``: the minimum itself is excluded);
    ``nullable``: null means "automatic" or "not given"; ``choices`` for kind "choice".
    """

    path: str
    kind: str
    unit: str = ""
    minimum: float | None = None
    maximum: float | None = None
    open_minimum: bool = False
    nullable: bool = False
    choices: tuple = ()
    doc: str = ""

    def allowed(self) -> str:
        """The allowed values as docs/config.md shows them."""
        if self.kind == "choice":
            return ", ".join(f"`{c}`" for c in self.choices)
        if self.minimum is None and self.maximum is None:
            return ""
        return range_text(self.minimum, self.maximum, self.open_minimum).removeprefix("in ")


def range_text(minimum, maximum, open_minimum=False) -> str:
    """'in (0, 1]', '>= 0', '<= 5' for messages and docs."""
    low, high = _number_text(minimum), _number_text(maximum)
    if minimum is not None and maximum is not None:
        return f"in {'(' if open_minimum else '['}{low}, {high}]"
    if minimum is not None:
        return f"{'>' if open_minimum else '>='} {low}"
    return f"<= {high}"


def _number_text(x):
    return f"{x:g}" if isinstance(x, float) else str(x)




#: Largest integer any counting key takes: int32 on the device.
INT32_MAX = 2**31 - 1

_MATERIAL = [
    ("density", "float", "kg/m^3", 1.0, 1.0e5, False, "bulk density"),
    ("youngs_modulus", "float", "Pa", 1.0e3, 1.0e13, False, "Young's modulus E (stiffness, Eqs. 10-12)"),
    ("poisson_ratio", "float", "-", -1.0, 0.5, True,
     "Poisson ratio, recorded from the paper's tables; the contact laws do not use it"),
]
_INTERACTION = [
    ("restitution", "float", "-", 0.01, 1.0, False,
     "coefficient of restitution e; below 0.01 the hysteretic law's unloading floor sets it (docs/model.md)"),
    ("static_friction", "float", "-", 0.0, 10.0, False, "static friction coefficient mu_s"),
    ("dynamic_friction", "float", "-", 0.0, 10.0, False, "dynamic friction coefficient mu_d (<= static)"),
    ("tangential_stiffness_ratio", "float", "-", 0.0, 10.0, False, "K_t / K_l"),
    ("rolling_resistance", "float", "-", 0.0, 10.0, False, "mu_r of the elastic-plastic rolling spring; 0 = off"),
]

KEYS: tuple[Key, ...] = (
    Key("name", "str", doc="run name: letters, digits, `.`, `_`, `-`; default run folder `runs/<name>`"),
    Key("device", "str", nullable=True, doc="`cpu`, `cuda` or `cuda:N` (null = Warp's default); `--device` overrides"),
    Key("seed", "int", minimum=0, maximum=2**63 - 1, doc="recorded seed (the lattice jitter has its own `particles.seed`)"),
    Key("statistics", "bool", doc="collision and energy statistics (docs/statistics.md)"),
    Key("gravity", "float", "m/s^2", 0.0, 1.0e4, doc="g along -z"),
    Key("container.size", "lengths", "m", 0.0, 10.0, open_minimum=True, doc="box edges x, y, z"),
    Key("container.periodic", "bools", doc="periodic x, y instead of side walls; edge >= 2 (2 r_max + skin)"),
    Key("container.lid", "bool", doc="a lid at z = size[2]"),
    Key("vibration.gamma", "float", "-", 0.0, 1.0e3, doc="Gamma = b Omega^2 / g; exclusive with `amplitude`"),
    Key("vibration.amplitude", "float", "m", 0.0, 1.0, doc="b"),
    Key("vibration.frequency", "float", "Hz", 0.0, 1.0e5,
        doc="f; 0 (at rest) or >= 0.001; > 0 when the amplitude or Gamma is"),
    Key("vibration.phase", "float", "rad", -1.0e3, 1.0e3, doc="phi in s(t) = b [sin(2 pi f t + phi) - sin(phi)]"),
    Key("vibration.ramp_cycles", "float", "cycles", 0.0, 1.0e6, doc="amplitude ramp (1 - cos)/2 over this many cycles"),
    *(Key(f"materials.{owner}.{name}", kind, unit, lo, hi, open_minimum=open_lo, doc=doc)
      for owner in ("particle", "wall") for name, kind, unit, lo, hi, open_lo, doc in _MATERIAL),
    *(Key(f"interactions.{owner}.{name}", kind, unit, lo, hi, open_minimum=open_lo, doc=doc)
      for owner in ("particle_particle", "particle_wall") for name, kind, unit, lo, hi, open_lo, doc in _INTERACTION),
    *(Key(f"interactions.{owner}.model", "choice", choices=tuple(NORMAL_MODELS),
          doc="normal contact law (docs/model.md)") for owner in ("particle_particle", "particle_wall")),
    Key("particles.layers", "layers", doc="one of `layers` / `file`: list, bottom to top, of "
        "`{diameter [m], count (lattice layers), species}`"),
    Key("particles.layers[].diameter", "float", "m", 0.0, 1.0, open_minimum=True, doc="sphere diameter d"),
    Key("particles.layers[].count", "int", "layers", 1, 100_000, doc="lattice layers of this size"),
    Key("particles.layers[].species", "int", "-", 0, 255, doc="species label (default: the layer's index)"),
    Key("particles.file", "str", doc="one of `layers` / `file`: a `.npz` with `positions` [m] (N, 3), `diameters` "
        "[m] (N,), optional `velocities` [m/s], `angular_velocities` [rad/s], `species` (container frame); "
        "relative to the config file; checked like `Simulation.from_particles`"),
    Key("particles.delta", "float", "-", 0.0, 0.5, doc="lattice spacing d (1 + delta) on walled axes"),
    Key("particles.jitter", "float", "of d", 0.0, 0.25, doc="uniform jitter amplitude / d, below delta / 2"),
    Key("particles.seed", "int", minimum=0, maximum=2**63 - 1, doc="jitter seed"),
    Key("time.dt", "float", "s", 0.0, 1.0, open_minimum=True, nullable=True,
        doc="time step; null = `dt_fraction` x shortest contact time"),
    Key("time.dt_fraction", "float", "of the contact time", 0.0, 0.2, open_minimum=True,
        doc="see docs/model.md for the measured justification"),
    Key("time.duration", "float", "s", 0.0, 1.0e6, open_minimum=True, nullable=True,
        doc="run length of the vibration (exclusive with `cycles`; `run` needs one of them)"),
    Key("time.cycles", "float", "drive periods", 0.0, 1.0e9, open_minimum=True, nullable=True,
        doc="run length in drive periods (exclusive with `duration`)"),
    Key("time.settle_time", "float", "s", 0.0, 1.0e3, doc="settling with the container at rest before the vibration"),
    Key("time.settle_damping", "float", "1/s", 0.0, 1.0e9, doc="settling drag rate (force -rate m v), off afterwards"),
    Key("neighbors.skin", "float", "m", 0.0, 1.0, open_minimum=True, nullable=True,
        doc="Verlet skin; null = 0.2 d_min"),
    Key("neighbors.capacity", "int", "partners", 1, 4096, nullable=True,
        doc="contact slots per particle in the rows; longer rows continue in a spill pool grown as needed; null = 8 (docs/model.md)"),
    Key("neighbors.sort_interval", "int", "steps", 0, INT32_MAX,
        doc="steps between spatial reorderings of the particles in memory, e.g. 1000; 0 = never (the default: no gain measured on an H100, docs/performance.md)"),
    Key("neighbors.bucket_capacity", "int", "particles", 1, 65536, nullable=True,
        doc="no effect (the cell list is sorted and has no per-cell capacity); accepted so that old configs load"),
    Key("guard.check_interval", "int", "steps", 1, INT32_MAX, doc="steps between reads of the device error flags"),
    Key("guard.speed_limit", "float", "m/s", 0.0, 1.0e6, open_minimum=True, doc="speed above which the run stops"),
    Key("guard.penetration_limit", "float", "radii", 0.0, 1.0, open_minimum=True,
        doc="wall overlap above which the run stops"),
    Key("precision.history", "choice", choices=("float32", "float64"),
        doc="storage of the contact history (F_n, S_prev, F_t, M_r) in both contact tables; the kernels compute "
        "in float64 either way, positions and velocities stay float64 (docs/model.md, Precision)"),
    Key("output.snapshots_per_cycle", "int", "frames", 0, 10_000, doc="frames at phases j/P of a cycle (0 = none)"),
    Key("output.snapshot_every_cycles", "int", "cycles", 1, INT32_MAX, doc="phase frames every n-th cycle"),
    Key("output.landing_snapshots", "bool", doc="a frame at each landing (docs/output.md)"),
    Key("output.observables_per_cycle", "int", "samples", 1, 100_000, doc="time-series samples per cycle"),
    Key("output.compression", "choice", choices=("gzip", "lzf", "none"), doc="compression of the frame datasets"),
    Key("output.checkpoint_every_cycles", "float", "cycles", 0.0, 1.0e9,
        doc="checkpoint (and publish the trajectory) every n cycles; 0 = at the end only"),
    Key("output.velocities", "bool", doc="also write velocity and angular velocity with every frame (about 3x "
        "the frame data)"),
)

BY_PATH = {key.path: key for key in KEYS}
#: Units by the last component of a key path, for messages (:func:`warpdem.checks.unit`).
UNITS = {key.path.rsplit(".", 1)[-1]: key.unit for key in KEYS if key.unit and key.unit != "-"}


def lookup(path: str) -> Key | None:
    """The Key of a concrete path (``particles.layers[3].count`` -> ``particles.layers[].count``)."""
    import re

    return BY_PATH.get(re.sub(r"\[\d+\]", "[]", path))
