"""Bad particle arrays and configs are rejected with messages that name the culprit."""

import numpy as np
import pytest

import warpdem

from util import D, config

CFG = config((6 * D,) * 3)


def make(**kw):
    base = {"positions": [[2 * D, 2 * D, 2 * D], [4 * D, 2 * D, 2 * D], [2 * D, 4 * D, 2 * D]],
            "diameters": [D, D, D]}
    base.update(kw)
    return warpdem.Simulation.from_particles(CFG, device="cpu", **base)


def test_nan_position_names_index():
    pos = np.array([[2 * D, 2 * D, 2 * D], [4 * D, 2 * D, 2 * D], [np.nan, 4 * D, 2 * D]])
    with pytest.raises(warpdem.ParticleInputError, match=r"positions has non-finite entries at particles \[2\]"):
        make(positions=pos)


@pytest.mark.parametrize("bad", [0.0, -D])
def test_nonpositive_diameter_names_index(bad):
    with pytest.raises(warpdem.ParticleInputError, match=r"particles \[1\] are not"):
        make(diameters=[D, bad, D])


def test_outside_container_names_index_and_wall():
    with pytest.raises(warpdem.ParticleInputError, match=r"particles \[0\].*x=Lx"):
        make(positions=[[5.9 * D, 2 * D, 2 * D], [4 * D, 2 * D, 2 * D], [2 * D, 4 * D, 2 * D]])


def test_initial_overlap_names_pair():
    with pytest.raises(warpdem.ParticleInputError, match=r"particles 0 and 1 overlap"):
        make(positions=[[2 * D, 2 * D, 2 * D], [2.9 * D, 2 * D, 2 * D], [2 * D, 4 * D, 2 * D]])


def test_wrong_shape_and_species():
    with pytest.raises(warpdem.ParticleInputError, match=r"shape \(3, 3\)"):
        make(velocities=np.zeros((2, 3)))
    with pytest.raises(warpdem.ParticleInputError, match="species"):
        make(species=[0, -1, 0])


def test_periodic_box_too_narrow():
    cfg = config((2.2 * D, 6 * D, 6 * D), periodic=(True, False))  # needs 2 (2 r + skin) = 2.4 D
    with pytest.raises(warpdem.ParticleInputError, match="narrower than"):
        warpdem.Simulation.from_particles(cfg, positions=[[D, 3 * D, 3 * D]], diameters=[D], device="cpu")


@pytest.mark.parametrize(
    "mapping, pattern",
    [
        ({"vibraton": {}}, r"unknown key 'vibraton'; did you mean 'vibration'"),
        ({"vibration": {"gamma": 2, "amplitude": 1e-3, "frequency": 20}}, "exclusive"),
        ({"interactions": {"particle_wall": {"restitution": 1.5}}}, r"restitution' = 1.5: must be in \(0, 1\]"),
        ({"interactions": {"particle_particle": {"static_friction": 0.3, "dynamic_friction": 0.4}}}, "exceeds"),
        ({"time": {"dt_fractoin": 0.01}}, "did you mean 'time.dt_fraction'"),
        ({"container": {"size": [0.02, 0.02]}}, "three lengths"),
        ({"interactions": {"particle_particle": {"model": "hertz"}}}, "must be one of"),
    ],
)
def test_config_errors(mapping, pattern):
    with pytest.raises(warpdem.ConfigError, match=pattern):
        warpdem.SimulationConfig.from_mapping(mapping)
