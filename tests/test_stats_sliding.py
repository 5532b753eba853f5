"""Sliding-friction dissipation (W_slide, a part of W_diss) against Eq. 17's shear work (W_shear).

W_slide books 1/2 (F_t,old + F_t) . dS_slip with dS_slip = (trial - F_t)/K_t the slip of a
sliding step (zero while sticking); W_shear (Eq. 17, 1/2 (|F_t,old| + |F_t|) |dS_t|) also counts
the reversible work of a sticking tangential spring, so it is not a part of W_diss.
"""

import numpy as np
import pytest

import warpdem

from impacts import wall_impacts
from util import D, config


def test_sliding_work_is_the_whole_loss_of_elastic_grazing_impacts(device):
    """e = 1: the normal law returns its energy, so friction is the only loss of each impact."""
    vn = np.array([0.05, 0.2])
    phases = 13
    # v_t / v_n = 0.5 sticks part of the time, 8 slides throughout
    for ratio in (0.5, 8.0):
        # float64 history: W_diss is checked against the loss to 1e-9 (float32 S_prev: 7.9e-6 at e = 1)
        v_in, v_out, sim = wall_impacts(vn, e=1.0, phases=phases, tangential=ratio * np.repeat(vn, phases),
                                        friction=(0.6, 0.55), statistics=True, device=device, precision="float64")
        m = sim.masses
        inertia = 0.4 * m * (0.5 * D) ** 2
        s = sim.state()
        ke_in = 0.5 * m * np.sum(v_in**2, axis=1)
        lost = ke_in - 0.5 * m * np.sum(v_out**2, axis=1) - 0.5 * inertia * np.sum(s["angular_velocity"] ** 2, axis=1)
        sample = sim.statistics.sample()
        slide, diss, shear = sample.sliding_work, sample.dissipated_work, sample.shear_work
        assert np.all(lost > 1e-3 * ke_in), "friction takes energy out of every impact"
        assert np.all(slide > 0)
        # W_slide is the loss, up to the normal integrator's error at e = 1 (worst 6e-5 of KE_in, measured)
        np.testing.assert_allclose(slide, lost, rtol=0, atol=2e-4 * ke_in.max())
        np.testing.assert_allclose(diss, lost, rtol=1e-9)  # Eq. 15 is the loss (tests/test_stats_onset.py)
        print(f"v_t/v_n {ratio}: worst |W_slide - lost| / KE_in {np.abs(slide - lost).max() / ke_in.max():.1e}, "
              f"W_shear / W_slide {np.min(shear / slide):.3f}..{np.max(shear / slide):.3f}")


def test_sliding_to_rolling_sliding_work_is_the_loss_and_eq17_keeps_counting_after(device):
    """A sphere launched sliding on the floor loses 2/7 of its kinetic energy to friction, all of it
    while sliding; once it rolls the contact sticks: W_slide stops, W_diss stays flat, but Eq. 17
    keeps accumulating the ringing of the sticking spring."""
    g, v0 = 9.81, 0.02
    cfg = config((20 * D, 4 * D, 4 * D), gravity=g, lid=False)
    probe = warpdem.Simulation.from_particles(cfg, positions=[[2 * D, 2 * D, D]], diameters=[D], device="cpu")
    m = probe.masses[0]
    z = 0.5 * D - m * g / probe.model.wall_stiffness.numpy()[0]  # static overlap: rests from step 0
    sim = warpdem.Simulation.from_particles(cfg, positions=[[2 * D, 2 * D, z]], diameters=[D],
                                            velocities=[[v0, 0, 0]], device=device, statistics=True)
    mu_d = sim.config.particle_wall.dynamic_friction
    t_roll = 2 * v0 / (7 * mu_d * g)
    ke0 = sum(sim.kinetic_energy())
    sim.step(int(1.2 * t_roll / sim.dt))
    at_roll = sim.statistics.sample()
    ke_roll = sum(sim.kinetic_energy())
    sim.step(int(0.6 * t_roll / sim.dt))
    rolling = sim.statistics.sample()
    budget = sim.statistics.energy_budget()
    lost = ke0 - ke_roll
    assert lost == pytest.approx(2 / 7 * ke0, rel=1e-3), "sliding to rolling loses 2/7 of the kinetic energy"
    w_slide = at_roll.sliding_work.sum()
    assert w_slide == pytest.approx(lost, rel=1e-6)  # measured 1.0e-7
    assert at_roll.dissipated_work.sum() == pytest.approx(lost, rel=1e-6)
    assert w_slide <= at_roll.dissipated_work.sum() + 1e-6 * lost, "W_slide is a part of W_diss"
    # rolling: nothing slides, nothing is dissipated, yet Eq. 17 grows
    assert rolling.sliding_work.sum() == 0.0
    assert abs(rolling.dissipated_work.sum()) < 1e-4 * lost
    assert rolling.shear_work.sum() > 100 * abs(rolling.dissipated_work.sum())
    assert abs(budget["energy_residual"]) < 1e-6 * ke0
    print(f"sliding to rolling: lost/KE0 {lost / ke0:.5f} (2/7 = {2 / 7:.5f}), "
          f"W_slide/lost - 1 = {w_slide / lost - 1:.1e}, "
          f"W_diss/lost - 1 = {at_roll.dissipated_work.sum() / lost - 1:.1e}; rolling phase "
          f"({int(0.6 * t_roll / sim.dt)} steps): W_shear {rolling.shear_work.sum():.2e} J, "
          f"W_diss {rolling.dissipated_work.sum():.2e} J, W_slide 0, KE {sum(sim.kinetic_energy()):.2e} J")
