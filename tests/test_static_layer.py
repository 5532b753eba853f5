"""A settled layer carries its weight on the floor and gains no energy (validation.md A)."""

import numpy as np
import pytest

import warpdem

from energy import mechanical_energy, stored_elastic_energy
from util import D


def test_settled_layer_floor_force_equals_weight_and_no_energy_gain():
    edge = 5 * D - 1e-9  # 4 spheres per row, periodic
    cfg = {"container": {"size": [edge, edge, 20 * D], "periodic": [True, True], "lid": False},
           "particles": {"layers": [{"diameter": D, "count": 3}], "delta": 0.005, "jitter": 0.002, "seed": 3}}
    sim = warpdem.Simulation(cfg, device="cpu")
    sim.settle(0.003, damping_rate=3000.0)
    assert sim.time == 0.0, "settling restarts the clock"
    weight = float(sim.masses.sum() * 9.81)
    reservoir = sum(sim.kinetic_energy()) + stored_elastic_energy(sim)
    e0 = mechanical_energy(sim)
    floor, gain = [], []
    for step in range(10_000):
        sim.step(1)
        floor.append(sim.wall_forces()["floor"][2])
        if step % 250 == 0:
            gain.append(mechanical_energy(sim) - e0)
    # the particles push the floor down with their weight (time average of a ringing layer)
    assert -np.mean(floor) / weight == pytest.approx(1.0, rel=0.005)
    # the undamped hysteretic law rings below its envelope: it must not pump energy in
    assert max(gain) < 1e-3 * reservoir, f"energy gain {max(gain):.3e} J vs reservoir {reservoir:.3e} J"

