"""Stratified lattice layers reproduce the paper's particle counts (model.md section 6)."""

import numpy as np
import pytest

from warpdem.layers import Layer, spheres_per_row, stratified_layers

L = 0.02
D1, D2, D3 = 1.6e-4, 8.0e-5, 1.2e-4
PAPER = {
    "mono": ([Layer(D1, 7)], 107_632, 7 * D1),
    "binary": ([Layer(D1, 5), Layer(D2, 4, 1)], 324_884, 5 * D1 + 4 * D2),
    "ternary": ([Layer(D1, 3), Layer(D3, 3, 2), Layer(D2, 3, 1)], 314_799, 3 * (D1 + D2 + D3)),
}


def test_spheres_per_row():
    assert (spheres_per_row(L, D1), spheres_per_row(L, D2), spheres_per_row(L, D3)) == (124, 249, 166)


@pytest.mark.parametrize("case", sorted(PAPER))
def test_paper_layers(case):
    layers, count, h = PAPER[case]
    x, d, species = stratified_layers((L, L, 0.12), (False, False), layers, delta=0.002, jitter=0.0008, seed=1)
    assert len(d) == count
    assert h == pytest.approx({"mono": 1.12e-3, "binary": 1.12e-3, "ternary": 1.08e-3}[case], rel=1e-12)
    # inside the walls, no overlaps between neighbouring lattice sites
    r = 0.5 * d
    assert np.all(x[:, :2] - r[:, None] > 0) and np.all(x[:, :2] + r[:, None] < L)
    assert np.all(x[:, 2] - r > 0)
    from scipy.spatial import cKDTree

    tree = cKDTree(x)
    pairs = tree.query_pairs(r=1.1 * D1, output_type="ndarray")
    gap = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1) - r[pairs[:, 0]] - r[pairs[:, 1]]
    assert gap.min() > 0
    # stacking order: sizes bottom to top as listed, one z level per lattice layer
    sizes = [layer.diameter for layer in layers for _ in range(layer.count)]
    levels = np.unique(np.round(x[:, 2] / 1e-5))  # jitter is 0.1 um, level spacing >= 80 um
    assert len(levels) == len(sizes)
    for level, size in zip(levels, sizes):
        assert np.all(d[np.round(x[:, 2] / 1e-5) == level] == size)


def test_periodic_spacing_and_bad_layers():
    x, d, _ = stratified_layers((1e-3, 1e-3, 1e-2), (True, True), [Layer(D1, 1)])
    n = spheres_per_row(1e-3, D1)
    assert len(d) == n * n and np.allclose(np.diff(np.unique(x[:, 0])), 1e-3 / n)
    from warpdem import ConfigError

    with pytest.raises(ConfigError, match="jitter"):
        stratified_layers((L, L, 0.12), (False, False), [Layer(D1, 1)], delta=0.002, jitter=0.001)
    with pytest.raises(ConfigError, match="lower particles.delta"):
        stratified_layers((L, L, 0.12), (False, False), [Layer(D1, 1)], delta=0.01)
    with pytest.raises(ConfigError, match="does not fit the box edge"):
        stratified_layers((1.5e-4, L, 0.12), (False, False), [Layer(D1, 1)])  # box narrower than a sphere
    with pytest.raises(ConfigError, match="above the box height"):
        stratified_layers((L, L, 1e-3), (False, False), [Layer(D1, 7)])
