"""A render of a known pattern goes back through the analysis (issue 13, item 8)."""

import numpy as np
import pytest

pytest.importorskip("pyvista")

from warpdem.analysis import analyze_field, height_field_from_image  # noqa: E402
from warpdem.render import FrameRenderer  # noqa: E402

D = 1e-3


def squares_layer(n=64, waves=10, seed=0):
    """Two layers of spheres on a jittered grid of one diameter; the top layer carries a square
    pattern of amplitude 1 d with ``waves`` wavelengths across the box."""
    rng = np.random.default_rng(seed)
    g = (np.arange(n) + 0.5) * D
    X, Y = (v.ravel() for v in np.meshgrid(g, g))
    bottom = np.column_stack([X, Y, np.full(n * n, 0.5 * D)])
    Xt, Yt = X + 0.1 * D * rng.normal(size=n * n), Y + 0.1 * D * rng.normal(size=n * n)
    k = 2 * np.pi * waves / (n * D)
    top = np.column_stack([Xt, Yt, 1.5 * D + 0.5 * D * (np.cos(k * Xt) + np.cos(k * Yt))])
    return np.concatenate([bottom, top]), np.full(2 * n * n, D), (n * D, n * D, 0.01)


def test_render_of_a_known_pattern_round_trips():
    pos, d, box = squares_layer()
    renderer = FrameRenderer(pixels=512, cmap="gray", lighting=False, background="black")
    try:
        out = renderer.render(pos, d, box)
    finally:
        renderer.close()
    image = out.image
    assert image.shape[:2] == (512, 512)
    # binned to one cell per grain diameter (8 x 8 px each): the grains average out
    hf = height_field_from_image(image, box[:2], z_range=out.clim, origin="upper", resolution=64, diameter=D)
    assert hf.z.shape == (64, 64)
    r = analyze_field(hf)
    assert r.label == "squares", r.symmetry
    assert r.spectrum.wavelength == pytest.approx(6.4 * D, rel=0.03)
    lam = 6.4 * D
    inner = r.nodes[np.all((r.nodes > 0.5 * lam) & (r.nodes < 64 * D - 0.5 * lam), axis=1)]
    assert len(inner) == 81  # the 9 x 9 peaks inside the box (the rest sit on the walls)
    period = (inner / lam) % 1.0
    assert np.all(np.minimum(period, 1 - period) < 0.1)  # on the pattern's lattice


def test_binning_is_the_block_mean():
    img = np.arange(64, dtype=float).reshape(8, 8) / 63
    hf = height_field_from_image(img, (8e-3, 8e-3), z_range=(0, 1), resolution=4)
    expected = img.reshape(4, 2, 4, 2).mean(axis=(1, 3))
    np.testing.assert_allclose(hf.z, expected)
    assert hf.spacing == (2e-3, 2e-3)
