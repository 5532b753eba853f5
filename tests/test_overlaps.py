"""Contact overlaps of a frame (warpdem.analysis.overlaps) against hand-made and brute-force cases."""

import numpy as np
import pytest

from warpdem.analysis.overlaps import contact_overlaps

D = 1e-3  # m


def test_a_pair_overlapping_by_a_known_amount():
    pos = np.array([[2 * D, 2 * D, 3 * D], [2.97 * D, 2 * D, 3 * D], [6 * D, 6 * D, 3 * D]])
    s = contact_overlaps(pos, np.full(3, D), (10 * D, 10 * D, 10 * D), periodic=(False, False))
    assert s.mean == pytest.approx(0.03, rel=1e-9) and s.max == pytest.approx(0.03, rel=1e-9)
    assert s.contacts_per_particle == pytest.approx(2 / 3) and s.floor_max == 0.0


def test_pairs_meet_across_periodic_sides_only():
    L = 10 * D
    pos = np.array([[0.1 * D, 5 * D, 3 * D], [L - 0.85 * D, 5 * D, 3 * D]])  # 0.95 D apart through x = 0
    periodic = contact_overlaps(pos, np.full(2, D), (L, L, L), periodic=(True, False))
    assert periodic.max == pytest.approx(0.05, rel=1e-9)
    walled = contact_overlaps(pos, np.full(2, D), (L, L, L), periodic=(False, True))
    assert walled.contacts_per_particle == 0.0 and np.isnan(walled.mean)


def test_unequal_spheres_and_the_floor():
    pos = np.array([[3 * D, 3 * D, 0.45 * D], [3.7 * D, 3 * D, 0.45 * D]])
    s = contact_overlaps(pos, np.array([D, 0.5 * D]), (8 * D, 8 * D, 8 * D))
    assert s.max == pytest.approx((0.75 - 0.7) / 0.75, rel=1e-9)
    assert s.floor_max == pytest.approx(0.05, rel=1e-9)  # the large one: (0.5 - 0.45) / 1 of its diameter


def test_overlaps_within_float32_rounding_are_not_counted():
    """A square lattice (4 contacts a grain) with overlaps of 6e-8 d: the exact geometry has them,
    float32 positions (the trajectory's frames) cannot resolve them, so by default neither counts
    them, and the stats say so instead of reporting rounding noise."""
    n, L = 50, 50 * D * (1 - 6e-8)
    g = (np.arange(n) + 0.5) * L / n
    X, Y = np.meshgrid(g, g)
    pos = np.column_stack([X.ravel(), Y.ravel(), np.full(n * n, 3 * D)])
    exact = contact_overlaps(pos, np.full(n * n, D), (L, L, 10 * D), noise=0.0)
    assert exact.contacts_per_particle == pytest.approx(4.0) and exact.mean == pytest.approx(6e-8, rel=1e-3)
    for positions in (pos, pos.astype(np.float32)):
        s = contact_overlaps(positions, np.full(n * n, D), (L, L, 10 * D))
        assert s.noise > 1e-10 and s.contacts_per_particle == 0.0 and np.isnan(s.mean)


def test_a_random_bed_matches_brute_force():
    rng = np.random.default_rng(3)
    L = 8 * D
    n = 400
    pos = np.column_stack([rng.uniform(0, L, n), rng.uniform(0, L, n), rng.uniform(0.4 * D, 4 * D, n)])
    d = rng.uniform(0.5 * D, D, n)
    s = contact_overlaps(pos, d, (L, L, L), periodic=(True, True))
    sep = pos[:, None, :] - pos[None, :, :]
    sep[..., :2] -= L * np.round(sep[..., :2] / L)
    reach = 0.5 * (d[:, None] + d[None, :])
    rel = (reach - np.linalg.norm(sep, axis=2)) / reach
    rel = rel[np.triu_indices(n, 1)]
    rel = rel[rel > 0]
    assert len(rel) > 100
    assert s.contacts_per_particle == pytest.approx(2 * len(rel) / n)
    assert s.mean == pytest.approx(rel.mean(), rel=1e-12) and s.max == pytest.approx(rel.max(), rel=1e-12)
    assert s.p99 == pytest.approx(np.percentile(rel, 99), rel=1e-12)
    assert s.floor_max == pytest.approx(max(0.0, ((0.5 * d - pos[:, 2]) / d).max()), rel=1e-12)


def test_the_engine_s_stored_overlaps_match_the_geometry_of_a_settled_layer():
    """Simulation.contact_overlaps (the stored float64 overlaps, observables overlap_mean/_max) against
    the overlaps of the float64 positions: a settled layer barely moves in a step, so they agree."""
    import warpdem

    edge = 5 * D - 1e-9  # 4 spheres per row, periodic
    cfg = {"container": {"size": [edge, edge, 20 * D], "periodic": [True, True], "lid": False},
           "particles": {"layers": [{"diameter": D, "count": 3}], "delta": 0.005, "jitter": 0.002, "seed": 3}}
    sim = warpdem.Simulation(cfg, device="cpu")
    sim.settle(0.003, damping_rate=3000.0)
    sim.step(200)
    engine = sim.contact_overlaps()
    state = sim.state()
    geometry = contact_overlaps(state["position"], state["diameter"], (edge, edge, 20 * D), periodic=(True, True))
    assert engine["pairs"] > 0 and engine["pairs"] == round(geometry.contacts_per_particle * sim.n / 2)
    assert engine["mean"] == pytest.approx(geometry.mean, rel=1e-4)
    assert engine["max"] == pytest.approx(geometry.max, rel=1e-4)
    assert engine["floor_max"] == pytest.approx(geometry.floor_max, rel=1e-4) and engine["floor_max"] > 0


def test_a_checkpoint_from_before_the_overlap_observables_resumes_with_nan_before_it():
    from warpdem.operations import OBSERVABLE_UNITS, Observables

    obs = Observables(steps_per_cycle=100.0, samples_per_cycle=4)
    old = {k: [0.0, 1.0] for k in OBSERVABLE_UNITS if not k.startswith(("overlap", "floor_overlap"))}
    obs.load_state_dict({"series": {"step": [0, 25], "time": [0.0, 0.01], **old}})
    written = obs.for_writer()
    for key in ("overlap_mean", "overlap_max", "floor_overlap_max"):
        steps, _, values, unit = written[key]
        assert len(values) == len(steps) == 2 and np.all(np.isnan(values)) and unit == "1"
