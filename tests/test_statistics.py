"""Collision statistics and energy accounting (issue: statistics; paper Eqs. 15-21)."""

import numpy as np
import pytest

import warpdem
from warpdem.materials import hysteretic_restitution
from warpdem.stats import StatisticsRecorder

from impacts import pair_impacts
from util import D, config


def _pair(e, *, friction=(0.0, 0.0), tangential=0.0, ratio=1.0, device="cpu"):
    pp = {"restitution": e, "static_friction": friction[0], "dynamic_friction": friction[1]}
    cfg = config((8 * D, 8 * D, 8 * D), pp=pp)
    d2 = D / ratio
    pos = [[3 * D, 4 * D, 4 * D], [3 * D + 0.5 * (D + d2) + 1e-7, 4 * D, 4 * D]]
    vel = [[0.3, tangential, 0.0], [-0.1, -tangential, 0.0]]
    sim = warpdem.Simulation.from_particles(cfg, positions=pos, diameters=[D, d2], velocities=vel,
                                            species=[0, 1], device=device, statistics=True)
    return sim


def _ke(sim):
    return sum(sim.kinetic_energy())


@pytest.mark.parametrize("e", [0.5, 0.9])
def test_head_on_dissipation_equals_kinetic_energy_lost_over_onset_phases(e, device):
    """75 head-on pairs (large species 0, small species 1), each starting contact at its own phase of the step."""
    # float64 history: W_diss is checked against the loss to 1e-9; S_prev rounded to float32 enters every dS (8e-7)
    v_in, v_out, m, sim = pair_impacts([0.01, 0.1, 1.0], e=e, ratio=2.0, statistics=True, species=(0, 1),
                                       device=device, precision="float64")
    k = len(m) // 2
    sample = sim.statistics.sample()
    mu = m[:k] * m[k:] / (m[:k] + m[k:])
    ke_rel = 0.5 * mu * (v_in[:k, 0] - v_in[k:, 0]) ** 2
    lost = 0.5 * np.sum(m[:, None] * (v_in**2 - v_out**2), axis=1)
    w = sample.dissipated_work[:k] + sample.dissipated_work[k:]
    # the law's loss 1 - e_law^2, to the integrator's phase scatter (worst |e/e_law - 1| 5e-4: 1e-3 here)
    np.testing.assert_allclose(w / ke_rel, 1 - hysteretic_restitution(e) ** 2, atol=2e-3)
    np.testing.assert_allclose(w, lost[:k] + lost[k:], rtol=1e-9)  # and exactly the loss (test_stats_onset.py)
    assert sample.shear_work.sum() == 0.0 and sample.sliding_work.sum() == 0.0, "frictionless: no tangential work"
    assert sample.total_pair_collisions == k
    assert sample.pair_collisions_by_type == {(0, 0): 0, (0, 1): k, (1, 1): 0}


def test_sliding_impact_shear_work_equals_tangential_and_rotational_loss(device):
    e = 0.9
    sim = _pair(e, friction=(0.5, 0.45), tangential=1.0, device=device)  # v_t/v_n = 5: slides throughout
    m = sim.masses
    mu = m[0] * m[1] / m.sum()
    ke0 = _ke(sim)
    sim.step(400)
    sample = sim.statistics.sample()
    lost = ke0 - _ke(sim)
    normal_part = (1 - e**2) * 0.5 * mu * 0.4**2
    assert sample.shear_work.sum() == pytest.approx(lost - normal_part, rel=0.02)
    # sliding throughout: the friction loss is the sliding work, and Eq. 17 equals it up to the
    # elastic part of the tangential displacement
    assert sample.sliding_work.sum() == pytest.approx(lost - normal_part, rel=0.02)
    assert sample.shear_work.sum() == pytest.approx(sample.sliding_work.sum(), rel=1e-3)
    assert sample.dissipated_work.sum() == pytest.approx(lost, rel=1e-9)


def test_wall_collisions_are_counted_exactly_and_chatter_counts_each_closing(device):
    # N spheres fired one after another at the floor, gravity off
    n = 7
    cfg = config((30 * D, 4 * D, 6 * D), lid=False)
    x = np.column_stack([2 * D + 3.5 * D * np.arange(n), np.full(n, 2 * D), 0.5 * D + (1 + np.arange(n)) * 2e-6])
    v = np.zeros((n, 3))
    v[:, 2] = -0.05
    sim = warpdem.Simulation.from_particles(cfg, positions=x, diameters=np.full(n, D), velocities=v,
                                            device=device, statistics=True)
    sim.step(8000)  # the last sphere starts 14 um up at 0.05 m/s: ~4100 steps to arrive
    sample = sim.statistics.sample()
    assert np.all(sim.state()["velocity"][:, 2] > 0), "every sphere has bounced"
    assert int(sample.wall_collisions.sum()) == n
    # a sphere bouncing on the floor under gravity: every closing after a flight is a new collision
    cfg = config((6 * D,) * 3, gravity=9.81, lid=False)
    sim = warpdem.Simulation.from_particles(cfg, positions=[[3 * D, 3 * D, 0.5 * D + 2e-7]], diameters=[D],
                                            device=device, statistics=True)
    closings, was_open = 0, False
    for _ in range(20_000):  # counted from the position (floor overlap r - z > 0), not the kernel's table
        sim.step(1)
        now = bool(0.5 * D - sim.state()["position"][0, 2] > 0)
        closings += int(now and not was_open)
        was_open = now
    assert closings >= 3, "the sphere must bounce several times"
    assert int(sim.statistics.sample().wall_collisions.sum()) == closings


# Vibrated bidisperse layer, 3 cycles at default dt. Measured energy residual / input work (CPU):
# hysteretic 7.7e-7, with rolling resistance 6.0e-7, spring-dashpot 7.9e-7, e = 1 with friction 1.3e-6
# (before the onset fix: -4.9e-4 and -5.3e-3; the targets are 3e-4 and 1e-3)
LAYER_CASES = {
    "hysteretic": {},
    "rolling": {"rolling_resistance": 0.1},
    "spring_dashpot": {"model": "spring_dashpot"},
    "elastic_frictional": {"restitution": 1.0},
}
RESIDUAL_LIMIT = 5e-6


@pytest.mark.parametrize("case", LAYER_CASES)
def test_vibrated_layer_energy_balance_closes_and_series_add_up(case, device):
    edge = 5 * D - 1e-9
    cfg = {"container": {"size": [edge, edge, 12 * D], "periodic": [True, True], "lid": False},
           "vibration": {"gamma": 3.0, "frequency": 400.0},
           "interactions": {name: dict(LAYER_CASES[case]) for name in ("particle_particle", "particle_wall")},
           "particles": {"layers": [{"diameter": D, "count": 2}, {"diameter": 0.5 * D, "count": 2, "species": 1}],
                         "delta": 0.004, "jitter": 0.0015, "seed": 4}}
    if case == "elastic_frictional":  # float64 history: the e = 1 normal law's loss is checked to 1e-6 of W_in
        cfg["precision"] = {"history": "float64"}  # (float32 history books 8.5e-6: S_prev's rounding in each dS)
    sim = warpdem.Simulation(cfg, device=device, statistics=True)
    recorder = StatisticsRecorder(sim.statistics)
    per_cycle = 16
    stored0 = sim.stored_elastic_energy()
    steps = int(sim.config.vibration.period / sim.dt / per_cycle)
    counts = np.bincount(sim.model.species.numpy())
    for _ in range(3 * per_cycle):
        sim.step(steps)
        s = recorder.record()
        # per species (Eqs. 18-21): the species sum to the total (attribution itself is checked
        # against energies from the states in tests/test_stats_onset.py)
        row = recorder.rows[-1]
        for name, work in (("dissipated_power", s.dissipated_work), ("shear_power", s.shear_work),
                           ("sliding_power", s.sliding_work)):
            species_total = row[f"{name}_species_0"] + row[f"{name}_species_1"]
            magnitude = np.abs(work).sum() / s.interval  # e = 1: the net power can cancel
            assert species_total == pytest.approx(row[name], rel=0, abs=1e-12 * magnitude + 1e-30)
            assert row[f"mean_{name}_species_1"] * counts[1] == pytest.approx(row[f"{name}_species_1"], rel=1e-12)
        assert s.sliding_work.min() >= 0.0
    budget = sim.statistics.energy_budget()
    work = budget["cumulative_input_work"]
    diss = budget["cumulative_dissipated_work"]
    slide = budget["cumulative_sliding_work"]
    roll = budget["cumulative_rolling_work"]
    lost = diss + roll
    assert work > 0 and lost > 0.2 * work
    assert abs(budget["energy_residual"]) < RESIDUAL_LIMIT * work, budget
    # sliding friction is a part of W_diss; the rest of W_diss is the normal law's loss plus the
    # change of stored energy (normal and tangential springs)
    assert slide > 0.05 * diss
    dissipated = diss - (budget["stored_elastic"] - stored0)
    if case == "elastic_frictional":  # e = 1: sliding is the only loss, up to the normal integrator error
        assert abs(dissipated - slide) < 1e-6 * work  # measured 1.6e-8
    else:
        assert slide < diss
        assert dissipated - slide > 0.1 * work, "the normal law dissipates too"
    if case == "rolling":  # Eq. 16 work is booked beside Eq. 15 and closes the budget with it
        assert roll > 1e-3 * diss
    else:
        assert roll == 0.0
    series = recorder.series
    assert series["dissipated_power_species_0"].sum() > 0 and series["dissipated_power_species_1"].sum() > 0
    assert series["sliding_power_species_0"].sum() > 0 and series["sliding_power_species_1"].sum() > 0
    assert series["pair_collisions"].sum() > 100 and series["wall_collisions"].sum() > 10
    peaks = recorder.cycle_peaks(sim.config.vibration.period)
    assert len(peaks["cycle"]) == 3 and np.all(peaks["peak_pair_collision_frequency"] > 0)
    print(f"{case}: energy residual {budget['energy_residual'] / work:.2e} of the input work {work:.3e} J; "
          f"W_diss {diss / work:.3f}, W_slide {slide / work:.3f}, "
          f"W_shear {budget['cumulative_shear_work'] / work:.3f}, "
          f"W_roll {roll / work:.3f} of it; (W_diss - dE_stored - W_slide) / W_in {(dissipated - slide) / work:.2e}")


def test_observables_published_with_units():
    """The series a run publishes as H5MD observables (operations.StatisticsSeries) carry their units."""
    from warpdem.operations import Never, StatisticsSeries

    sim = _pair(0.9)
    rec = StatisticsRecorder(sim.statistics)
    for _ in range(4):
        sim.step(100)
        rec.record()
    published = StatisticsSeries(Never(), rec).for_writer()
    steps, times, values, unit = published["statistics/dissipated_power"]
    assert unit == "W" and len(values) == 4 and np.all(np.diff(steps) == 100)
    assert published["statistics/energy_residual"][3] == "J"
    assert published["statistics/mean_dissipated_power_species_1"][3] == "W"
    assert published["statistics/sliding_power_species_1"][3] == "W"
    assert published["statistics/cumulative_sliding_work"][3] == "J"