"""Eq. 15 work per collision against the kinetic energy lost, over many contact-onset phases.

Each sphere (or pair) starts its contact at a random phase of the time step (tests/impacts.py,
25 phases x 3 speeds). The booked W_diss of a completed collision must equal the kinetic
energy it lost, computed from the velocities before and after: an independent path through
the integrator. Before the onset step was booked on its real normal displacement (-v_n dt,
the rest of the gap included), W_diss fell short by 0.34% mean / 0.52% worst (hysteretic,
e = 0.9, walls) and 1.45% / 2.2% (spring-dashpot): docs/statistics.md.
"""

import numpy as np
import pytest

import warpdem
from warpdem.materials import hysteretic_restitution

from impacts import pair_impacts, wall_impacts
from util import D, config

SPEEDS = [0.01, 0.1, 1.0]
# measured worst |W_diss - lost| / KE_in over all cases below: 1.5e-10 (pairs), 1.1e-11 (walls),
# round-off of the kinetic-energy difference; the missing onset work was 5.2e-3 (hysteretic)
LIMIT = 1e-9
# float64 history: with S_prev stored as float32 its rounding enters every dS, and W_diss misses the loss by
# 2.5e-7 to 7.8e-7 of KE_in (measured), above LIMIT
PRECISION = "float64"


def _ke(m, v):
    return 0.5 * m * np.sum(v**2, axis=1)


@pytest.mark.parametrize("model", ["hysteretic", "spring_dashpot"])
@pytest.mark.parametrize("e", [0.5, 0.9, 1.0])
def test_wall_collision_work_equals_kinetic_energy_lost_at_every_onset_phase(model, e, device):
    v_in, v_out, sim = wall_impacts(SPEEDS, e=e, model=model, statistics=True, device=device, precision=PRECISION)
    m = sim.masses
    ke_in = _ke(m, v_in)
    lost = ke_in - _ke(m, v_out)
    w = sim.statistics.sample().dissipated_work  # one wall contact per sphere: all of it on the sphere
    mismatch = np.abs(w - lost) / ke_in
    assert len(w) >= 75
    assert mismatch.max() < LIMIT, f"worst {mismatch.max():.2e}"
    if model == "hysteretic":  # and it is the law's loss 1 - e_law^2 (floor branch included), to the
        # integrator's phase scatter (worst |e/e_law - 1| 5.4e-4 at e = 0.5, 4.9e-4 at 0.9: 8e-4 here)
        np.testing.assert_allclose(w / ke_in, 1 - hysteretic_restitution(e) ** 2, atol=2e-3)
    print(f"{model} e={e} walls: worst |W_diss - lost|/KE_in {mismatch.max():.2e}")


@pytest.mark.parametrize("model", ["hysteretic", "spring_dashpot"])
@pytest.mark.parametrize("e", [0.5, 0.9, 1.0])
def test_pair_collision_work_equals_kinetic_energy_lost_at_every_onset_phase(model, e, device):
    v_in, v_out, m, sim = pair_impacts(SPEEDS, e=e, ratio=2.0, model=model, statistics=True, device=device,
                                       precision=PRECISION)
    k = len(m) // 2
    lost_each = _ke(m, v_in) - _ke(m, v_out)
    lost = lost_each[:k] + lost_each[k:]
    mu = m[:k] * m[k:] / (m[:k] + m[k:])
    ke_rel = 0.5 * mu * (v_in[:k, 0] - v_in[k:, 0]) ** 2
    w = sim.statistics.sample().dissipated_work
    mismatch = np.abs(w[:k] + w[k:] - lost) / ke_rel
    assert mismatch.max() < LIMIT, f"worst {mismatch.max():.2e}"
    print(f"{model} e={e} pairs: worst |W_diss - lost|/KE_rel {mismatch.max():.2e}")


def test_per_particle_and_per_species_work_match_kinetic_energy_lost_by_each(device):
    """Attribution against states: wall impacts put all of their work on their sphere, a pair
    half on each; per species, the booked sums equal the kinetic energy each group lost."""
    rng = np.random.default_rng(7)
    n_wall, n_pair = 12, 10
    edge = 40 * D
    cfg = config((edge, edge, 12 * D), lid=False, pp={"restitution": 0.7, "static_friction": 0.5,
                                                      "dynamic_friction": 0.45},
                 pw={"restitution": 0.8, "static_friction": 0.6, "dynamic_friction": 0.55},
                 precision={"history": PRECISION})
    dt = warpdem.Simulation.from_particles(cfg, positions=[[edge / 2, edge / 2, D]], diameters=[D], device="cpu").dt
    # species 0: spheres falling onto the floor with a random onset phase and some spin
    xw = np.column_stack([(2 + 3 * np.arange(n_wall)) * D, np.full(n_wall, 2 * D),
                          0.5 * D + (1 + rng.random(n_wall)) * 0.1 * dt])
    vw = np.column_stack([rng.normal(0, 0.05, n_wall), np.zeros(n_wall), np.full(n_wall, -0.1)])
    # pairs in mid-air: (a) species 1 with species 1, (b) species 0 with species 1, oblique
    xa = np.column_stack([(2 + 3.5 * np.arange(n_pair)) * D, np.full(n_pair, 10 * D), np.full(n_pair, 6 * D)])
    gap = (1 + rng.random(n_pair)) * 0.2 * dt  # one to two steps of travel at the closing speed 0.2 m/s
    tilt = rng.uniform(-0.3, 0.3, n_pair)  # oblique: the line of centres off the relative velocity
    xb = xa + (D + gap / np.cos(tilt))[:, None] * np.column_stack([np.cos(tilt), np.sin(tilt), np.zeros(n_pair)])
    va = np.column_stack([np.full(n_pair, 0.1), rng.normal(0, 0.02, (n_pair, 2))])
    vb = np.column_stack([np.full(n_pair, -0.1), rng.normal(0, 0.02, (n_pair, 2))])
    pos = np.concatenate([xw, xa, xb])
    vel = np.concatenate([vw, va, vb])
    species = np.concatenate([np.zeros(n_wall), np.r_[np.ones(n_pair // 2), np.zeros(n_pair // 2)],
                              np.ones(n_pair)]).astype(int)
    sim = warpdem.Simulation.from_particles(cfg, positions=pos, diameters=np.full(len(pos), D), velocities=vel,
                                            species=species, device=device, statistics=True)
    m = sim.masses
    inertia = 0.4 * m * (0.5 * D) ** 2

    def energy(s):
        return _ke(m, s["velocity"]) + 0.5 * inertia * np.sum(s["angular_velocity"] ** 2, axis=1)

    e0 = energy(sim.state())
    sim.step(int(4 * sim.contact_time / sim.dt))
    assert not (sim.contacts.walls.overlap.numpy() > 0).any() and not (sim.contacts.pairs.overlap.numpy() > 0).any()
    assert (sim.state()["velocity"][:n_wall, 2] > 0).all(), "every sphere has bounced"
    lost = e0 - energy(sim.state())
    sample = sim.statistics.sample()
    w = sample.dissipated_work
    # a wall impact's work is its sphere's own loss (measured: 8e-13 of it, round-off)
    np.testing.assert_allclose(w[:n_wall], lost[:n_wall], rtol=1e-11)
    # a pair's two halves add up to the pair's loss (and are equal halves). Oblique frictional pairs
    # turn during contact; the law rotates F_t into each new tangent plane, so W_diss and the
    # integrator's work differ at second order: measured 1.5e-5 of the pair's loss
    a, b = np.arange(n_wall, n_wall + n_pair), np.arange(n_wall + n_pair, n_wall + 2 * n_pair)
    np.testing.assert_allclose(w[a] + w[b], lost[a] + lost[b], rtol=5e-5)
    np.testing.assert_array_equal(w[a], w[b])  # on every device: one contact per sphere, no atomic ordering
    assert np.all(lost[a] + lost[b] > 0) and np.all(sample.sliding_work >= 0)
    # per species: the booked species sums against the species' loss, halves of mixed pairs split
    expected = np.zeros(2)
    np.add.at(expected, species[:n_wall], lost[:n_wall])
    for i, j in zip(a, b):
        pair_loss = lost[i] + lost[j]
        expected[species[i]] += 0.5 * pair_loss
        expected[species[j]] += 0.5 * pair_loss
    total, _ = sample.by_species(w)
    np.testing.assert_allclose(total, expected, rtol=1e-5)  # measured 3.6e-6 (the oblique pairs)
    pair_err = np.abs((w[a] + w[b]) / (lost[a] + lost[b]) - 1).max()
    print(f"attribution: wall impacts {np.abs(w[:n_wall] / lost[:n_wall] - 1).max():.1e}, pairs {pair_err:.1e}, "
          f"species {np.abs(total / expected - 1).max():.1e}")
