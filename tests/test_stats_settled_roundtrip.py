"""A settled bed round-trips through state() and from_particles() with the default tolerance.

The floor contacts of a settled 7-layer column carry up to 7 weights and ring around them:
measured largest floor overlap 1.35e-10 m, above the old fixed default (1e-6 of the radius,
8e-11 m). The default tolerance is now the resting-overlap bound 2 W / K_l,min of the set
(warpdem.materials.default_overlap_tolerance): 6.5e-5 of the radius for these 112 spheres.
"""

import numpy as np
import pytest

import warpdem
from warpdem.errors import ParticleInputError

from util import D


def test_settled_bed_round_trips_and_stays_settled():
    edge = 5 * D - 1e-9  # 4 x 4 spheres per layer, periodic
    cfg = {"container": {"size": [edge, edge, 20 * D], "periodic": [True, True], "lid": False},
           "particles": {"layers": [{"diameter": D, "count": 7}], "delta": 0.005, "jitter": 0.002, "seed": 3}}
    sim = warpdem.Simulation(cfg, device="cpu")
    sim.settle(0.003, damping_rate=3000.0)
    s = sim.state()
    r = 0.5 * s["diameter"]
    floor_overlap = (r - s["position"][:, 2]).max()
    assert floor_overlap > 1e-6 * r.max(), "the bed presses into the floor deeper than round-off"
    with pytest.raises(ParticleInputError):  # the old fixed default rejected it
        warpdem.Simulation.from_particles(sim.config, positions=s["position"], diameters=s["diameter"],
                                          overlap_tolerance=1e-6, device="cpu")
    again = warpdem.Simulation.from_particles(sim.config, positions=s["position"], diameters=s["diameter"],
                                              velocities=s["velocity"], angular_velocities=s["angular_velocity"],
                                              species=s["species"], device="cpu")
    weight = float(again.masses.sum() * 9.81)
    floor = []
    for _ in range(4000):
        again.step(1)
        floor.append(-again.wall_forces()["floor"][2])
    # the restarted bed carries its weight and stays put (measured: 1.0011 and 9.6e-5 D)
    assert np.mean(floor) / weight == pytest.approx(1.0, abs=5e-3)
    assert np.abs(again.state()["position"] - s["position"]).max() < 1e-3 * D
    # a genuinely overlapping input is still refused
    bad = s["position"].copy()
    bad[5, 2] -= 1e-6
    with pytest.raises(ParticleInputError):
        warpdem.Simulation.from_particles(sim.config, positions=bad, diameters=s["diameter"], device="cpu")


def test_settled_bed_round_trips_through_a_particle_file(tmp_path):
    """The same default holds for a config's particles.file (one validator, one default)."""
    from warpdem.config import load_config

    edge = 5 * D - 1e-9
    cfg = {"container": {"size": [edge, edge, 20 * D], "periodic": [True, True], "lid": False},
           "particles": {"layers": [{"diameter": D, "count": 7}], "delta": 0.005, "jitter": 0.002, "seed": 3}}
    sim = warpdem.Simulation(cfg, device="cpu")
    sim.settle(0.003, damping_rate=3000.0)
    s = sim.state()
    assert (0.5 * s["diameter"] - s["position"][:, 2]).max() > 1e-6 * 0.5 * D  # deeper than the old default
    np.savez(tmp_path / "settled.npz", positions=s["position"], diameters=s["diameter"], species=s["species"])
    (tmp_path / "c.yaml").write_text(
        f"container: {{size: [{edge!r}, {edge!r}, {20 * D!r}], periodic: [true, true], lid: false}}\n"
        "particles: {file: settled.npz}\ntime: {duration: 1.0e-5}\n")
    again = warpdem.Simulation(load_config(tmp_path / "c.yaml"), device="cpu")
    np.testing.assert_array_equal(again.state()["position"], s["position"])
