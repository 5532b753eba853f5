"""Segregation metrics take their limiting values on constructed mixtures."""

import numpy as np
import pytest

from warpdem.analysis import lacey_index, segregation_profile

L = 0.01


def mixture(layered, n=4000, seed=0):
    rng = np.random.default_rng(seed)
    species = rng.integers(0, 2, n)
    x = rng.uniform(0, L, (n, 3))
    if layered:
        x[:, 2] = np.where(species == 1, rng.uniform(0, 0.5e-3, n), rng.uniform(0.5e-3, 1e-3, n))
    else:
        x[:, 2] = rng.uniform(0, 1e-3, n)
    d = np.where(species == 0, 1.6e-4, 8e-5)
    return x, d, species


def test_layered_mixture():
    x, d, s = mixture(True)
    prof = segregation_profile(x, d, s, bins=10, z_range=(0, 1e-3))
    np.testing.assert_allclose(prof.fraction[0, :5], 0.0)
    np.testing.assert_allclose(prof.fraction[0, 5:], 1.0)
    assert prof.com_ratio == pytest.approx(0.75 / 0.25, rel=0.05)
    assert lacey_index(x, d, s, (L, L), cells=(4, 4, 4), z_range=(0, 1e-3)) < 0.05


def test_random_mixture():
    x, d, s = mixture(False)
    prof = segregation_profile(x, d, s, bins=10, z_range=(0, 1e-3))
    assert prof.com_ratio == pytest.approx(1.0, abs=0.05)
    m = lacey_index(x, d, s, (L, L), cells=(4, 4, 4), z_range=(0, 1e-3))
    assert 0.8 < m < 1.2
