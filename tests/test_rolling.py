"""Rolling resistance (elastic-plastic spring, off in the paper's setup) against closed forms.

A sphere rolling on the floor under a resisting moment M = mu_r r m g decelerates at
r M / (I + m r^2) = 5/7 mu_r g and stops; the kinetic energy it loses is the Eq. 16 work.
"""

import numpy as np
import pytest

import warpdem

from util import D, config

MU_R = 0.2
G = 9.81


def _rolling_sphere(v0, *, duration, mu_r=MU_R, device="cpu"):
    wall = {"restitution": 0.9, "static_friction": 0.6, "dynamic_friction": 0.55, "rolling_resistance": mu_r}
    cfg = config((20 * D, 4 * D, 4 * D), gravity=G, lid=False, pw=wall)
    probe = warpdem.Simulation.from_particles(cfg, positions=[[2 * D, 2 * D, D]], diameters=[D], device="cpu")
    m = probe.masses[0]
    k_wall = probe.model.wall_stiffness.numpy()[0]
    z = 0.5 * D - m * G / k_wall  # static overlap: the floor carries the weight from step 0
    sim = warpdem.Simulation.from_particles(
        cfg, positions=[[2 * D, 2 * D, z]], diameters=[D], velocities=[[v0, 0, 0]],
        angular_velocities=[[0, v0 / (0.5 * D), 0]], device=device, statistics=True,
    )
    ke0 = sum(sim.kinetic_energy())
    times, vx = [], []
    for _ in range(int(duration / sim.dt) // 50):
        sim.step(50)
        times.append(sim.time)
        vx.append(sim.state()["velocity"][0, 0])
    return sim, ke0, np.array(times), np.array(vx)


def test_rolling_sphere_decelerates_at_five_sevenths_mu_r_g_and_stops(device):
    v0 = 0.002
    t_stop = v0 / (5 / 7 * MU_R * G)
    sim, ke0, t, vx = _rolling_sphere(v0, duration=1.5 * t_stop, device=device)
    rolling = (t > 0.1 * t_stop) & (t < 0.8 * t_stop)
    decel = -np.polyfit(t[rolling], vx[rolling], 1)[0]
    assert decel == pytest.approx(5 / 7 * MU_R * G, rel=0.02)
    assert np.abs(vx[t > 1.1 * t_stop]).max() < 0.01 * v0, "the sphere must stop and stay stopped"
    # the kinetic energy lost is the rolling-resistance work (Eq. 16). The contact sticks, so the
    # shear work (Eq. 17, |F_t| |dS_t|, which also counts the elastic tangential jiggle) stays small
    sample = sim.statistics.sample()
    lost = ke0 - sum(sim.kinetic_energy())
    assert sample.rolling_work.sum() == pytest.approx(lost, rel=0.01)
    assert sample.shear_work.sum() < 1e-2 * lost
    assert sample.sliding_work.sum() == 0.0, "the contact never slips"
    budget = sim.statistics.energy_budget()
    assert abs(budget["energy_residual"]) < 1e-4 * lost


def test_without_rolling_resistance_the_sphere_keeps_rolling(device):
    v0 = 0.002
    sim, _, _, vx = _rolling_sphere(v0, duration=0.3 * v0 / (5 / 7 * MU_R * G), mu_r=0.0, device=device)
    assert np.abs(vx - v0).max() < 1e-3 * v0
    assert sim.statistics.sample().rolling_work.sum() == 0.0


def test_spinning_pair_conserves_angular_momentum_and_rolling_moment_acts(device):
    """Head-on pair with opposite spins: the rolling moments are an internal couple, and they brake
    the relative rotation (which a wrong sign on the partner's moment would not conserve)."""

    def run(mu_r):
        pp = {"restitution": 0.9, "static_friction": 0.5, "dynamic_friction": 0.45, "rolling_resistance": mu_r}
        cfg = config(pp=pp)
        x = 0.0025
        sim = warpdem.Simulation.from_particles(
            cfg, positions=[[x - 0.5 * D - 1e-7, x, x], [x + 0.5 * D + 1e-7, x, x]], diameters=[D, D],
            velocities=[[0.05, 0, 0], [-0.05, 0, 0]], angular_velocities=[[0, 300.0, 0], [0, -300.0, 0]],
            device=device,
        )
        m = sim.masses
        inertia = 0.4 * m * (0.5 * D) ** 2

        def angular_momentum():
            s = sim.state()
            orbital = np.cross(s["position"], m[:, None] * s["velocity"]).sum(axis=0)
            return orbital + (inertia[:, None] * s["angular_velocity"]).sum(axis=0)

        l0 = angular_momentum()
        touched = False
        for _ in range(20):
            sim.step(int(sim.contact_time / sim.dt))
            touched |= bool((sim.contacts.pairs.overlap.numpy() > 0).any())
        assert touched and (sim.contacts.pairs.overlap.numpy() == 0).all(), "the pair must collide and separate"
        spin_momentum = inertia[0] * 300.0  # one sphere's spin angular momentum: the scale
        return sim.state()["angular_velocity"], np.abs(angular_momentum() - l0).max(), spin_momentum

    spin_free, drift_free, _ = run(0.0)
    spin_roll, drift_roll, scale = run(0.3)
    assert drift_roll < 1e-10 * scale
    assert drift_free < 1e-10 * scale
    relative_free = np.linalg.norm(spin_free[0] - spin_free[1])
    relative_roll = np.linalg.norm(spin_roll[0] - spin_roll[1])
    assert relative_roll < 0.9 * relative_free
    print(f"relative spin after contact: {relative_free:.1f} rad/s without, {relative_roll:.1f} rad/s with mu_r = 0.3")
