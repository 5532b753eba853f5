"""Mutated real configs: every one loads, or is refused with a warpdem error, never anything else.

The mutations are those that found escapes before: values far out of range (1e400, 1e-300,
2**63, 400-digit integers), wrong types, deep nesting, deleted and unknown keys, applied to the
configs the project ships. Each mutated document goes the way ``warpdem check`` takes it: YAML
text, the loader, validation, the size estimate and (for small layers) the lattice itself.
"""

import re
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from warpdem.budget import estimate
from warpdem.config import SimulationConfig
from warpdem.errors import WarpdemError
from warpdem.layers import particles_from_config
from warpdem.yaml_loader import parse_yaml

ROOT = Path(__file__).resolve().parents[1]
BASES = [yaml.safe_load(p.read_text()) for p in sorted((ROOT / "configs").glob("*.yaml"))]


def leaf_paths(node, prefix=()):
    """Paths to every value (sections included) of a nested mapping/list."""
    out = []
    if isinstance(node, dict):
        for key, value in node.items():
            out.append(prefix + (key,))
            out += leaf_paths(value, prefix + (key,))
    elif isinstance(node, list):
        for k, value in enumerate(node):
            out.append(prefix + (k,))
            out += leaf_paths(value, prefix + (k,))
    return out


extreme_numbers = st.sampled_from([0, -1, 1e400, -1e400, 1e-300, 1e300, 1.8e308, 2**63, 2**64 + 1, 10**400,
                                   10**12, -(2**63), 5e-324, 1e-12, 1e12, 0.5, 1.0, 2.0, 255, 256])
values = st.one_of(
    extreme_numbers,
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.none(), st.booleans(),
    st.text(max_size=12),
    st.sampled_from(["hysteretic", "spring_dashpot", "gzip", "cpu", "cuda:0", "tpu:0", "../../x", "1e8", "8e-05"]),
    st.lists(extreme_numbers, max_size=4),
    st.dictionaries(st.sampled_from(["diameter", "count", "species", "gamma", "typo", "size"]), extreme_numbers,
                    max_size=3),
    st.integers(1, 5000).map(lambda depth: f"NESTED{depth}NESTED"),  # a list nested this deep, see _dump
)


@st.composite
def mutated(draw):
    doc = yaml.safe_load(yaml.safe_dump(draw(st.sampled_from(BASES))))  # a deep copy
    for _ in range(draw(st.integers(1, 3))):
        paths = leaf_paths(doc)
        path = draw(st.sampled_from(paths))
        parent = doc
        for key in path[:-1]:
            parent = parent[key]
        action = draw(st.sampled_from(["replace", "replace", "replace", "delete", "unknown"]))
        if action == "delete" and isinstance(parent, dict):
            del parent[path[-1]]
        elif action == "unknown" and isinstance(parent, dict):
            parent[draw(st.sampled_from(["vibraton", "typo", "sizes", "gama"]))] = draw(values)
        else:
            parent[path[-1]] = draw(values)
    return doc


def _dump(doc):
    """YAML text of the document, each NESTEDnNESTED placeholder written as a list nested n deep."""
    return re.sub(r"'?NESTED(\d+)NESTED'?", lambda m: "[" * int(m.group(1)) + "]" * int(m.group(1)),
                  yaml.safe_dump(doc, width=10**9))


@settings(max_examples=2000, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutated())
def test_mutated_configs_load_or_raise_warpdem_errors(doc):
    text = _dump(doc)
    try:
        mapping = parse_yaml(text, "fuzz")
        config = SimulationConfig.from_mapping(mapping)
        est = estimate(config)
        if est.particles <= 20_000:
            particles_from_config(config)
    except WarpdemError as exc:
        assert str(exc) and "\n" not in str(exc)


def test_escapes_found_by_fuzzing_stay_fixed():
    """Each found a non-warpdem exception once (a newer hypothesis drew it): now one ConfigError each."""
    import pytest

    from warpdem.config import load_mapping

    base = load_mapping(ROOT / "configs" / "paper_mono_g4_f40.yaml")
    for key, value in (("restitution", 5e-324), ("restitution", 1e-300)):
        doc = yaml.safe_load(yaml.safe_dump(base))
        doc["interactions"] = {"particle_wall": {key: value}}
        with pytest.raises(WarpdemError):
            estimate(SimulationConfig.from_mapping(doc))
