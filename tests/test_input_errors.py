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
        ({"interactions": {"particle_wall": {"restitution": 1.5}}}, r"restitution' = 1.5 is out of range: must be in \[0.01, 1\]"),
        ({"interactions": {"particle_particle": {"static_friction": 0.3, "dynamic_friction": 0.4}}}, "exceeds"),
        ({"time": {"dt_fractoin": 0.01}}, "did you mean 'time.dt_fraction'"),
        ({"container": {"size": [0.02, 0.02]}}, "three lengths"),
        ({"interactions": {"particle_particle": {"model": "hertz"}}}, "must be one of"),
        ({"interactions": {"particle_wall": {"rolling_resistance": -0.1}}}, r"rolling_resistance' = -0.1 is out of range"),
    ],
)
def test_config_errors(mapping, pattern):
    with pytest.raises(warpdem.ConfigError, match=pattern):
        warpdem.SimulationConfig.from_mapping(mapping)


def test_rejections_name_units():
    with pytest.raises(warpdem.ConfigError, match=r"'vibration.frequency' = -1.0 is out of range: must be in \[0, 100000\] \[Hz\]"):
        warpdem.SimulationConfig.from_mapping({"vibration": {"frequency": -1.0}})
    with pytest.raises(warpdem.ConfigError, match=r"'materials.particle.density' must be a finite number \[kg/m\^3\]"):
        warpdem.SimulationConfig.from_mapping({"materials": {"particle": {"density": "heavy"}}})


@pytest.mark.parametrize("particles, pattern", [
    ({"layer": []}, r"unknown key 'particles.layer'; did you mean 'particles.layers'"),
    ({"layers": [{"diameter": "big", "count": 1}]}, r"'particles.layers\[0\].diameter' must be a finite number \[m\]"),
    ({"layers": [{"diameter": 1e-4, "count": 0}]}, r"count' = 0: must be >= 1"),
    ({"layers": [{"diameter": 1e-4}]}, "keys diameter"),
    ({"layers": [{"diameter": 1e-4, "count": 1}], "file": "x.npz"}, "exactly one of"),
])
def test_particles_section_rejections(particles, pattern):
    with pytest.raises(warpdem.ConfigError, match=pattern):
        warpdem.SimulationConfig.from_mapping({"particles": particles})


def test_explicit_particle_file(tmp_path):
    from warpdem.config import load_config

    pos = np.array([[2 * D, 2 * D, 0.5 * D], [4 * D, 2 * D, 0.5 * D], [2 * D, 4 * D, 2 * D]])
    np.savez(tmp_path / "p.npz", positions=pos, diameters=np.full(3, D), species=np.array([0, 1, 0]),
             velocities=np.array([[0, 0, 0], [0, 0, 0], [0, 0, -0.01]]))
    (tmp_path / "c.yaml").write_text(
        "container: {size: [0.001, 0.001, 0.002]}\nparticles: {file: p.npz}\ntime: {duration: 1.0e-5}\n")
    cfg = load_config(tmp_path / "c.yaml")  # the relative path is resolved next to the config
    sim = warpdem.Simulation(cfg, device="cpu")
    s = sim.state()
    np.testing.assert_array_equal(s["position"], pos)
    assert list(s["species"]) == [0, 1, 0] and s["velocity"][2, 2] == -0.01
    np.savez(tmp_path / "p.npz", positions=np.array([pos[0], pos[0] + [0.5 * D, 0, 0]]), diameters=np.full(2, D))
    with pytest.raises(warpdem.ParticleInputError, match="particles 0 and 1 overlap"):
        warpdem.Simulation(cfg, device="cpu")
    np.savez(tmp_path / "p.npz", positions=pos)
    with pytest.raises(warpdem.ConfigError, match=r"lacks the array\(s\) \['diameters'\]"):
        warpdem.Simulation(cfg, device="cpu")
