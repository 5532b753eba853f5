"""Generated YAML documents either load or are rejected with ConfigError, never anything else."""

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from warpdem import ConfigError, SimulationConfig

KEYS = ["container", "vibration", "gravity", "materials", "interactions", "time", "neighbors", "guard", "output",
        "particles", "name", "device", "seed", "statistics", "size", "periodic", "lid", "gamma", "amplitude",
        "frequency", "phase", "ramp_cycles", "particle", "wall", "density", "youngs_modulus", "restitution",
        "static_friction", "dynamic_friction", "model", "dt", "dt_fraction", "cycles", "duration", "skin",
        "capacity", "compression", "vibraton", "typo"]

scalars = st.one_of(st.none(), st.booleans(), st.integers(-5, 10**6), st.floats(allow_nan=True, allow_infinity=True),
                    st.text(max_size=8), st.sampled_from(["hysteretic", "spring_dashpot", "gzip", "cpu"]))
documents = st.recursive(
    scalars,
    lambda children: st.one_of(st.lists(children, max_size=4),
                               st.dictionaries(st.sampled_from(KEYS), children, max_size=5)),
    max_leaves=20,
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(documents)
def test_generated_documents_load_or_raise_config_error(doc):
    text = yaml.safe_dump(doc)
    mapping = yaml.safe_load(text)
    try:
        config = SimulationConfig.from_mapping(mapping)
    except ConfigError as exc:
        assert str(exc)
    else:
        assert isinstance(config, SimulationConfig)
