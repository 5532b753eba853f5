"""Sweep files: a base config plus axes, explicit points, repeats by seed and continuation chains.

A sweep file (YAML; docs/sweeps.md)::

    name: mono_map
    base: ../paper_mono_g4_f40.yaml          # a config file (relative to this file) or a mapping
    set: {time.cycles: 20}                   # overrides of the base, dotted keys (optional)
    axes:                                    # the product of these is swept
      vibration.gamma: [2.5, 3.0, 4.0]       # a list ...
      f_star: {start: 0.2, stop: 1.0, num: 5}   # ... or a range (num, or step; log: true)
    points:                                  # and/or explicit points (added to the product)
      - {vibration.gamma: 6.0, vibration.frequency: 60.0}
      - {folder: deep, particles.layers: [{diameter: 1.6e-4, count: 9}]}   # folder: its name
    repeats: 2                               # or seeds: [1, 2, 3]
    chain: vibration.gamma                   # or {axis: vibration.gamma, direction: up_down}
    retries: 1

``f_star`` is the dimensionless frequency f* = f sqrt(h / g); a point's frequency is
f = f* sqrt(g / h) with the layer depth h = sum N_i d_i of its ``particles.layers`` and its
``gravity``. A repeat sets both ``seed`` and ``particles.seed`` (the lattice jitter's seed: the
only random draw of a run) to the repeat's seed.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..config import apply_override, load_mapping
from ..errors import ConfigError
from ..schema import KEYS
from ..yaml_loader import read_yaml_file

#: Top-level keys of a sweep file.
SWEEP_KEYS = ("name", "base", "set", "axes", "points", "repeats", "seeds", "chain", "retries", "device",
              "analysis", "slurm", "description")
#: Pseudo config key: the dimensionless frequency f* = f sqrt(h/g), converted per point.
F_STAR = "f_star"
DIRECTIONS = ("up", "down", "up_down", "down_up")
_SAFE = re.compile(r"[^A-Za-z0-9._-]+")


@dataclass
class Point:
    """One run of a sweep: its folder name, parameters and the full config mapping it runs.

    params: axis key -> value as the sweep gives it (``f_star`` included); seed: the repeat's
    seed or None; chain: (chain index, position, branch "up"/"down") for continuation points.
    """

    name: str
    params: dict
    seed: int | None
    mapping: dict
    chain: tuple | None = None
    previous: str | None = None  # name of the point whose final state this one starts from

    @property
    def key(self) -> str:
        """sha256 of the point's mapping and continuation: a rerun's point must match it."""
        text = json.dumps({"mapping": self.mapping, "previous": self.previous}, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()

    @property
    def branch(self) -> str:
        return self.chain[2] if self.chain else ""


@dataclass
class Sweep:
    """A parsed sweep file: its points in run order and the settings of the run."""

    name: str
    points: list
    axes: list  # axis keys in order (the table's parameter columns)
    retries: int = 1
    device: str | None = None
    frames: str = "landing"
    from_cycle: float = 0.0  # drive cycles: the analysis summary takes the frames from this cycle on
    slurm: dict = field(default_factory=dict)
    source: str = ""  # the sweep file's text (copied into the sweep folder)
    path: Path | None = None


# ---------------------------------------------------------------- loading
def _analysis(analysis) -> tuple[str, float]:
    """The sweep file's ``analysis`` section: (frames, from_cycle)."""
    from ..analysis.run import check_from_cycle

    if not isinstance(analysis, dict):
        raise ConfigError("sweep.analysis: must be a mapping (frames, from_cycle)")
    unknown = sorted(set(analysis) - {"frames", "from_cycle"})
    if unknown:
        raise ConfigError(f"sweep.analysis.{unknown[0]}: not an analysis setting (frames, from_cycle)")
    frames = analysis.get("frames", "landing")
    if frames not in ("landing", "phase", "all"):
        raise ConfigError(f"sweep.analysis.frames: must be landing, phase or all, got {frames!r}")
    try:
        from_cycle = check_from_cycle(analysis.get("from_cycle", 0.0))
    except ValueError as exc:
        raise ConfigError(f"sweep.analysis.from_cycle: {exc}") from None
    return frames, from_cycle


def load_sweep(path) -> Sweep:
    """Parse and expand a sweep file; raises ConfigError naming the sweep key path."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"sweep file not found: {path}")
    data = read_yaml_file(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a sweep file is a mapping (name, base, axes, points, ...)")
    sweep = expand(data, base_dir=path.parent, default_name=path.stem)
    sweep.source = path.read_text(encoding="utf-8")
    sweep.path = path.resolve()
    return sweep


def expand(data: dict, base_dir=".", default_name="sweep") -> Sweep:
    """The points of a sweep mapping (see the module docstring), in run order."""
    for key in data:
        if key not in SWEEP_KEYS:
            close = difflib.get_close_matches(str(key), SWEEP_KEYS, n=1)
            raise ConfigError(f"sweep: unknown key '{key}'" + (f" (did you mean '{close[0]}'?)" if close else "")
                              + f"; allowed: {', '.join(SWEEP_KEYS)}")
    name = _safe(str(data.get("name", default_name)))
    base = _base(data.get("base"), Path(base_dir))
    sets = data.get("set") or {}
    if not isinstance(sets, dict):
        raise ConfigError("sweep.set: must be a mapping of dotted config keys to values")
    for key, value in sets.items():
        _check_key(str(key), f"set.{key}")
        _assign(base, str(key), value, f"set.{key}")
    axes = data.get("axes") or {}
    if not isinstance(axes, dict):
        raise ConfigError("sweep.axes: must be a mapping of config keys to lists or ranges")
    axis_values = {}
    for key, spec in axes.items():
        key = str(key)
        _check_key(key, f"axes.{key}")
        axis_values[key] = _values(spec, f"axes.{key}")
    explicit = data.get("points") or []
    if not isinstance(explicit, list) or not all(isinstance(p, dict) and p for p in explicit):
        raise ConfigError("sweep.points: must be a list of mappings {config key: value}")
    folders = {}
    explicit = list(explicit)
    for i, p in enumerate(explicit):
        p = dict(p)
        if "folder" in p:  # the point's folder name instead of one made of its parameters
            folder = p.pop("folder")
            if not isinstance(folder, str) or _safe(folder) != folder:
                raise ConfigError(f"sweep.points[{i}].folder: letters, digits, '.', '_', '-' only, got {folder!r}")
            folders[i] = folder
        for key in p:
            _check_key(str(key), f"points[{i}].{key}")
        explicit[i] = p
    seeds = _seeds(data)
    retries = data.get("retries", 1)
    if not isinstance(retries, int) or isinstance(retries, bool) or not 0 <= retries <= 100:
        raise ConfigError(f"sweep.retries: must be an integer in [0, 100], got {retries!r}")
    frames, from_cycle = _analysis({} if data.get("analysis") is None else data["analysis"])
    slurm = data.get("slurm") or {}
    if not isinstance(slurm, dict):
        raise ConfigError("sweep.slurm: must be a mapping (docs/sweeps.md)")
    device = data.get("device")
    if device is not None and not isinstance(device, str):
        raise ConfigError(f"sweep.device: must be a device name such as cpu or cuda:0, got {device!r}")

    order = list(axis_values) + [k for p in explicit for k in p if k not in axis_values]
    order = list(dict.fromkeys(order))
    labels = _labels(order)
    points = []
    chain = data.get("chain")
    if chain is not None:
        if explicit:
            raise ConfigError("sweep.chain: a continuation sweep takes its points from the axes only, "
                              "not from 'points'")
        axis, direction = _chain(chain, axis_values)
        others = [k for k in axis_values if k != axis]
        values = axis_values[axis]
        legs = {"up": [("up", sorted(values))], "down": [("down", sorted(values, reverse=True))],
                "up_down": [("up", sorted(values)), ("down", sorted(values, reverse=True)[1:])],
                "down_up": [("down", sorted(values, reverse=True)), ("up", sorted(values)[1:])]}[direction]
        for c, combo in enumerate(_product([axis_values[k] for k in others])):
            for seed in seeds:
                previous, pos = None, 0
                for branch, leg in legs:
                    for v in leg:
                        params = dict(zip(others, combo))
                        params[axis] = v
                        params = {k: params[k] for k in order}
                        prefix = f"chain{c}-{pos:02d}-{branch}"
                        pt = _point(base, params, seed, labels, prefix, (c, pos, branch), previous)
                        points.append(pt)
                        previous, pos = pt.name, pos + 1
    else:
        combos = [dict(zip(axis_values, combo)) for combo in _product(list(axis_values.values()))]
        if not axis_values:
            combos = [] if explicit else [{}]  # no axes and no points: the base itself, once
        n_axes = len(combos)
        combos += [{str(k): v for k, v in p.items()} for p in explicit]
        for i, params in enumerate(combos):
            for seed in seeds:
                points.append(_point(base, params, seed, labels, "", None, None, folders.get(i - n_axes)))
    names = [p.name for p in points]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(f"sweep: two points have the same parameters ({dup[0]}): remove the duplicate")
    return Sweep(name=name, points=points, axes=order, retries=retries, device=device, frames=frames,
                 from_cycle=from_cycle, slurm=slurm)


def _base(base, base_dir: Path) -> dict:
    if base is None:
        raise ConfigError("sweep.base: missing: give a config file (relative to the sweep file) or a config mapping")
    if isinstance(base, str):
        path = (base_dir / base) if not Path(base).is_absolute() else Path(base)
        if not path.is_file():
            raise ConfigError(f"sweep.base: config file not found: {path}")
        return load_mapping(path)
    if isinstance(base, dict):
        mapping = copy.deepcopy(base)
        particles = mapping.get("particles")
        if isinstance(particles, dict) and isinstance(particles.get("file"), str):
            particles["file"] = str((base_dir / particles["file"]).resolve())
        return mapping
    raise ConfigError(f"sweep.base: must be a config file name or a mapping, got {type(base).__name__}")


def _check_key(key: str, where: str):
    """An axis or override key must be a config key (or section) of docs/config.md, or f_star."""
    if key == F_STAR:
        return
    paths = [k.path.replace("[]", "") for k in KEYS]
    if key in paths or any(p.startswith(key + ".") for p in paths):
        return
    close = difflib.get_close_matches(key, paths + [F_STAR], n=1)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    raise ConfigError(f"sweep.{where}: '{key}' is not a config key{hint}; see docs/config.md")


def _values(spec, where) -> list:
    """A list as given, or a range {start, stop, num | step, log}; stop included."""
    if isinstance(spec, list):
        if not spec:
            raise ConfigError(f"sweep.{where}: the list is empty")
        return list(spec)
    if isinstance(spec, dict):
        unknown = set(spec) - {"start", "stop", "num", "step", "log"}
        if unknown:
            raise ConfigError(f"sweep.{where}: unknown range key '{sorted(unknown)[0]}' "
                              f"(start, stop, num or step, log)")
        try:
            start, stop = float(spec["start"]), float(spec["stop"])
        except KeyError as exc:
            raise ConfigError(f"sweep.{where}: a range needs start and stop (missing {exc.args[0]})") from None
        except (TypeError, ValueError):
            raise ConfigError(f"sweep.{where}: start and stop must be numbers") from None
        if ("num" in spec) == ("step" in spec):
            raise ConfigError(f"sweep.{where}: a range needs exactly one of num (points) or step")
        if "num" in spec:
            num = spec["num"]
            if not isinstance(num, int) or isinstance(num, bool) or not 1 <= num <= 100000:
                raise ConfigError(f"sweep.{where}.num: must be an integer in [1, 100000], got {num!r}")
            if spec.get("log"):
                if start <= 0 or stop <= 0:
                    raise ConfigError(f"sweep.{where}: a log range needs start and stop > 0")
                values = np.geomspace(start, stop, num)
            else:
                values = np.linspace(start, stop, num)
        else:
            step = spec["step"]
            if not isinstance(step, (int, float)) or isinstance(step, bool) or step == 0 or (stop - start) / step < 0:
                raise ConfigError(f"sweep.{where}.step: must be a number leading from start to stop, got {step!r}")
            n = int(math.floor((stop - start) / step + 1e-9)) + 1
            if n > 100000:
                raise ConfigError(f"sweep.{where}: the range has {n} points, more than 100000")
            values = start + step * np.arange(n)
        return [float(f"{v:.12g}") for v in values]  # 0.1 + 2 * 0.1 -> 0.3, names stay short
    if isinstance(spec, (int, float, str, bool)):
        return [spec]
    raise ConfigError(f"sweep.{where}: must be a list of values or a range mapping, got {type(spec).__name__}")


def _seeds(data) -> list:
    if "repeats" in data and "seeds" in data:
        raise ConfigError("sweep: give either repeats (seeds 1 .. repeats) or seeds, not both")
    if "seeds" in data:
        seeds = data["seeds"]
        if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) and not isinstance(s, bool)
                                                                and s >= 0 for s in seeds):
            raise ConfigError(f"sweep.seeds: must be a list of integers >= 0, got {seeds!r}")
        if len(set(seeds)) != len(seeds):
            raise ConfigError("sweep.seeds: a seed is given twice")
        return list(seeds)
    if "repeats" in data:
        n = data["repeats"]
        if not isinstance(n, int) or isinstance(n, bool) or not 1 <= n <= 10000:
            raise ConfigError(f"sweep.repeats: must be an integer in [1, 10000], got {n!r}")
        return list(range(1, n + 1))
    return [None]


def _chain(chain, axis_values):
    if isinstance(chain, str):
        axis, direction = chain, "up_down"
    elif isinstance(chain, dict):
        axis, direction = chain.get("axis"), chain.get("direction", "up_down")
        unknown = set(chain) - {"axis", "direction"}
        if unknown:
            raise ConfigError(f"sweep.chain: unknown key '{sorted(unknown)[0]}' (axis, direction)")
    else:
        raise ConfigError("sweep.chain: give the axis key, or {axis: KEY, direction: up_down}")
    if axis not in axis_values:
        raise ConfigError(f"sweep.chain.axis: '{axis}' is not one of the axes ({', '.join(axis_values) or 'none'})")
    if direction not in DIRECTIONS:
        raise ConfigError(f"sweep.chain.direction: must be one of {', '.join(DIRECTIONS)}, got {direction!r}")
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in axis_values[axis]):
        raise ConfigError(f"sweep.chain: the chain axis '{axis}' must have numbers")
    return axis, direction


def _product(lists):
    import itertools

    return list(itertools.product(*lists))


def _labels(keys):
    """Short names of the axis keys for folder names: the last component where it is unique."""
    last = [k.rsplit(".", 1)[-1] for k in keys]
    return {k: (s if last.count(s) == 1 else k.replace(".", "_")) for k, s in zip(keys, last)}


def _safe(text: str) -> str:
    return _SAFE.sub("_", text).strip("_") or "sweep"


def _fmt(value) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (list, tuple)):
        return "x".join(_fmt(v) for v in value)
    if isinstance(value, dict):
        return hashlib.sha256(json.dumps(value, sort_keys=True, default=str).encode()).hexdigest()[:8]
    return str(value)


def _point(base, params, seed, labels, prefix, chain, previous, folder=None) -> Point:
    mapping = copy.deepcopy(base)
    parts = [prefix] if prefix else []
    if folder:
        parts.append(folder)
    else:
        for key, value in params.items():
            parts.append(f"{labels.get(key, key)}-{_fmt(value)}")
    if seed is not None:
        parts.append(f"seed-{seed}")
    name = _safe("__".join(parts)) if parts else "base"
    for key, value in params.items():
        if key != F_STAR:
            _assign(mapping, key, value, f"axes.{key}")
    if F_STAR in params:
        set_f_star(mapping, params[F_STAR])
    if seed is not None:
        mapping["seed"] = int(seed)
        mapping.setdefault("particles", {})
        if isinstance(mapping["particles"], dict):
            mapping["particles"]["seed"] = int(seed)
    mapping["name"] = name[:200]
    return Point(name=name, params=dict(params), seed=seed, mapping=mapping, chain=chain, previous=previous)


def _assign(mapping, key, value, where):
    try:
        apply_override(mapping, f"{key}={json.dumps(value)}")
    except ConfigError as exc:
        raise ConfigError(f"sweep.{where}: {exc}") from None


def layer_depth(mapping) -> float:
    """Layer depth h = sum N_i d_i [m] of a config mapping's ``particles.layers``."""
    layers = (mapping.get("particles") or {}).get("layers")
    try:
        return float(sum(float(item["diameter"]) * float(item["count"]) for item in layers))
    except (TypeError, KeyError, ValueError):
        raise ConfigError("sweep: f_star needs particles.layers with diameter and count "
                          "(layer depth h = sum N_i d_i) in the base config") from None


def set_f_star(mapping, f_star):
    """Set vibration.frequency = f* sqrt(g / h) [Hz] in a config mapping."""
    if not isinstance(f_star, (int, float)) or isinstance(f_star, bool) or f_star <= 0:
        raise ConfigError(f"sweep: f_star must be a number > 0, got {f_star!r}")
    g = float(mapping.get("gravity", 9.81))
    h = layer_depth(mapping)
    if g <= 0 or h <= 0:
        raise ConfigError("sweep: f_star needs gravity > 0 and a layer depth > 0")
    mapping.setdefault("vibration", {})["frequency"] = float(f_star) * math.sqrt(g / h)
