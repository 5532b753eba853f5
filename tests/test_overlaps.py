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
