"""Tangential law against closed forms: grazing impacts and sliding to rolling (validation.md A)."""

import numpy as np
import pytest

import warpdem

from impacts import wall_impacts
from util import D, config

MU_S, MU_D, E = 0.6, 0.55, 0.9  # the paper's particle-wall coefficients (Table 4)


@pytest.mark.parametrize("tangential_ratio", [5.0, 8.0])
def test_gross_sliding_impact(tangential_ratio, device):
    vn = np.array([0.05, 0.2])
    v_in, v_out, sim = wall_impacts(vn, e=E, phases=10, tangential=tangential_ratio * np.repeat(vn, 10),
                                    friction=(MU_S, MU_D), device=device)
    mu_d = sim.config.particle_wall.dynamic_friction
    assert mu_d == MU_D
    expected_dvt = mu_d * (1 + E) * (-v_in[:, 2])
    dvt = v_in[:, 0] - v_out[:, 0]
    np.testing.assert_allclose(dvt, expected_dvt, rtol=0.02)
    spin = sim.state()["angular_velocity"][:, 1]  # rolling sense about +y for motion along +x
    np.testing.assert_allclose(spin, 2.5 * mu_d * (1 + E) * (-v_in[:, 2]) / (0.5 * D), rtol=0.02)


def _resting_sphere(v0, *, duration, device="cpu"):
    cfg = config((20 * D, 4 * D, 4 * D), gravity=9.81, lid=False)
    probe = warpdem.Simulation.from_particles(cfg, positions=[[2 * D, 2 * D, D]], diameters=[D], device="cpu")
    m = probe.masses[0]
    k_wall = probe.model.wall_stiffness.numpy()[0]
    z = 0.5 * D - m * 9.81 / k_wall  # static overlap: the floor carries the weight from step 0
    sim = warpdem.Simulation.from_particles(cfg, positions=[[2 * D, 2 * D, z]], diameters=[D],
                                            velocities=[[v0, 0, 0]], device=device)
    times, vx, slip = [], [], []
    steps = int(duration / sim.dt)
    for _ in range(steps // 50):
        sim.step(50)
        s = sim.state()
        times.append(sim.time)
        vx.append(s["velocity"][0, 0])
        slip.append(s["velocity"][0, 0] - s["angular_velocity"][0, 1] * 0.5 * D)  # contact-point speed
    return sim, np.array(times), np.array(vx), np.array(slip)


def test_sliding_to_rolling(device):
    v0 = 0.02
    mu_d = warpdem.SimulationConfig().particle_wall.dynamic_friction
    t_roll = 2 * v0 / (7 * mu_d * 9.81)
    sim, t, vx, slip = _resting_sphere(v0, duration=1.6 * t_roll, device=device)
    # deceleration mu_d g while sliding
    sliding = t < 0.8 * t_roll
    decel = -np.polyfit(t[sliding], vx[sliding], 1)[0]
    assert decel == pytest.approx(mu_d * 9.81, rel=0.02)
    # rolling without slipping at 5/7 v0 from t = 2 v0 / (7 mu_d g)
    assert vx[-1] == pytest.approx(5 * v0 / 7, rel=0.02)
    t_stop = t[np.argmax(np.abs(slip) < 0.01 * v0)]
    assert t_stop == pytest.approx(t_roll, rel=0.02)
    assert np.abs(slip[t > 1.1 * t_roll]).max() < 0.01 * v0
