"""Blow-ups stop the run with a clear error; nothing ever leaves the container."""

import numpy as np
import pytest

import warpdem
from warpdem.kernels.ids import Wall

from util import D, config


def test_too_large_time_step_is_reported():
    cfg = config((8 * D,) * 3, time={"dt": 2e-6}, guard={"check_interval": 50})
    sim = warpdem.Simulation.from_particles(
        cfg, positions=[[3 * D, 4 * D, 4 * D], [4.05 * D, 4 * D, 4 * D]], diameters=[D, D],
        velocities=[[1.0, 0, 0], [-1.0, 0, 0]], device="cpu")
    with pytest.raises(warpdem.SimulationError, match=r"at step \d+ \(t = .* s\), particle \d.*time step") as info:
        sim.step(2000)
    assert "dt = 2e-06 s" in str(info.value)
    with pytest.raises(warpdem.SimulationError, match="invalid"):
        sim.step(1)


def test_wall_penetration_is_reported():
    cfg = config((8 * D,) * 3, time={"dt": 5e-7}, guard={"check_interval": 10, "speed_limit": 1e3})
    sim = warpdem.Simulation.from_particles(cfg, positions=[[4 * D, 4 * D, 1.0 * D]], diameters=[D],
                                            velocities=[[0, 0, -20.0]], device="cpu")
    with pytest.raises(warpdem.SimulationError, match=r"wall penetration .* particle 0: overlap .* radii"):
        sim.step(200)


def test_hard_vibration_layer_hits_lid_and_stays_inside():
    edge = 5 * D - 1e-9
    lid = 2.2 * D  # 0.19 D above the layer, which is thrown ~0.3 D at Gamma 8, 400 Hz
    cfg = {"container": {"size": [edge, edge, lid], "periodic": [True, True], "lid": True},
           "vibration": {"gamma": 8.0, "frequency": 400.0},
           "particles": {"layers": [{"diameter": D, "count": 2}], "delta": 0.005, "jitter": 0.002, "seed": 5}}
    sim = warpdem.Simulation(cfg, device="cpu")
    n0 = sim.n
    lid_hits, inside = 0, True
    for _ in range(int(2 * sim.config.vibration.period / sim.dt) // 100):
        sim.step(100)
        s = sim.state()
        z, r = s["position"][:, 2], 0.5 * s["diameter"]
        inside &= bool(np.all(z - r > -0.01 * r) and np.all(z + r < lid + 0.01 * r))
        lid_hits += int(np.any(sim.contacts.wall_view()["overlap"][:, Wall.LID] > 0))
    assert sim.n == n0 == len(s["position"])
    assert lid_hits > 0, "the box must be short enough for the layer to hit the lid"
    assert inside
    assert np.all((s["position"][:, :2] >= 0) & (s["position"][:, :2] < edge))


def test_cpu_runs_are_bitwise_deterministic():
    cfg = {"container": {"size": [6 * D, 6 * D, 10 * D]}, "vibration": {"gamma": 3.0, "frequency": 300.0},
           "particles": {"layers": [{"diameter": D, "count": 2}, {"diameter": 0.5 * D, "count": 1}],
                         "delta": 0.01, "jitter": 0.004, "seed": 9}}
    a, b = warpdem.Simulation(cfg, device="cpu"), warpdem.Simulation(cfg, device="cpu")
    a.step(3000)
    b.step(3000)
    sa, sb = a.state(), b.state()
    for key in sa:
        assert np.array_equal(sa[key], sb[key]), key


def test_error_report_is_one_real_event_with_a_64_bit_step():
    """Two particles exceed the speed limit: the report names one of them with its own speed, and a
    step beyond int32 (2.1e9) is reported as it is."""
    cfg = config((8 * D,) * 3, guard={"check_interval": 1, "speed_limit": 5.0})
    sim = warpdem.Simulation.from_particles(
        cfg, positions=[[2 * D, 2 * D, 4 * D], [6 * D, 6 * D, 4 * D]], diameters=[D, D],
        velocities=[[6.0, 0, 0], [0, 9.0, 0]], device="cpu")
    sim.clock.fill_(3_000_000_000)  # as after 3e9 steps
    with pytest.raises(warpdem.SimulationError) as info:
        sim.step(1)
    text = str(info.value)
    assert "at step 3000000001" in text, text
    # the CPU runs threads in order: particle 0 raises first, with its own speed (not particle 1's 9 m/s)
    assert "particle 0" in text and "speed 6 m/s" in text, text
