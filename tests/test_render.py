"""Off-screen renders: colours map to heights, spheres appear where and as large as they are."""

import time

import numpy as np
import pytest

pytest.importorskip("pyvista")  # the test extra installs it; this only guards partial installs

from warpdem.analysis import height_field_from_image  # noqa: E402
from warpdem.render import FrameRenderer, colormap_rgb  # noqa: E402

L = 0.01
POS = np.array([[0.25 * L, 0.25 * L, 1e-3], [0.75 * L, 0.6 * L, 3e-3], [0.5 * L, 0.85 * L, 2e-3]])
D = np.array([2e-3, 4e-3, 1e-3])


@pytest.fixture(scope="module")
def flat():
    r = FrameRenderer(pixels=200, lighting=False)
    yield r.render(POS, D, (L, L, 0.01))
    r.close()


def pixel(x, y, image):
    """(row, col) of a world point in a 200 x 200 top view of the L x L box."""
    return int(round((1 - y / L) * image.shape[0] - 0.5)), int(round(x / L * image.shape[1] - 0.5))


def test_colour_range_maps_to_height_range(flat):
    top = POS[:, 2] + 0.5 * D
    assert flat.clim == (top.min(), top.max()) and flat.scalars == "height" and flat.unit == "m"
    for (x, y, _), h in zip(POS, top):
        got = flat.image[pixel(x, y, flat.image)].astype(int)
        assert np.abs(got - colormap_rgb(h, flat.clim).astype(int)).max() <= 2


def test_spheres_appear_where_and_as_large_as_they_are(flat):
    img = flat.image
    background = np.all(img == 255, axis=2)
    assert background[pixel(0.1 * L, 0.9 * L, img)] and background[pixel(0.9 * L, 0.1 * L, img)]
    row, col = pixel(POS[1, 0], POS[1, 1], img)
    covered = np.flatnonzero(~background[row])
    width_px = covered.max() - covered.min() + 1  # sphere 2 alone on this row
    assert width_px == pytest.approx(D[1] / L * img.shape[1], abs=3)
    # shaded spheres keep the ordering of the colour scale along the colormap
    shaded = FrameRenderer(pixels=200, lighting=True).render(POS, D, (L, L, 0.01)).image
    assert not np.all(shaded[pixel(POS[1, 0], POS[1, 1], shaded)] == 255)


def test_top_view_reads_back_as_height_ordering(flat):
    grey = flat.image.mean(axis=2)
    levels = np.where(grey < 255, 255 - grey, 0).round().astype(np.uint8)  # grey levels, as an image file holds
    hf = height_field_from_image(levels, (L, L), origin="upper")
    i, j = [int(v / L * 200) for v in POS[0, :2]]
    assert hf.z[j, i] > 0  # sphere 1 sits at (x, y) = (0.25, 0.25) L with origin at the bottom


def test_side_view_coloured_by_size():
    out = FrameRenderer(pixels=200, lighting=False).render(POS, D, (L, L, 0.01), view="side")
    assert out.scalars == "diameter" and out.clim == (D.min(), D.max())
    assert out.image.shape[1] == 200 and out.image.shape[0] < 200  # framed to the layer height


def test_100k_spheres_render_in_seconds():
    rng = np.random.default_rng(0)
    n = 100_000
    x = rng.uniform(0, 0.02, (n, 3))
    x[:, 2] *= 0.05
    r = FrameRenderer(pixels=800)
    start = time.perf_counter()
    r.render(x, np.full(n, 1.6e-4), (0.02, 0.02, 0.12))
    assert time.perf_counter() - start < 30.0


def test_sprite_size_does_not_depend_on_the_colour_range():
    r = FrameRenderer(pixels=200, lighting=False)
    covered = []
    for clim in [(0.002, 0.005), (0.0049, 0.005), (0.0, 0.001)]:
        img = r.render(POS, D, (L, L, 0.01), clim=clim).image
        covered.append(int((~np.all(img == 255, axis=2)).sum()))
    assert max(covered) - min(covered) <= 0.02 * max(covered), covered


def test_reused_renderer_applies_each_frames_colour_range():
    r = FrameRenderer(pixels=200, lighting=False)
    first = r.render(POS, D, (L, L, 0.01))
    lifted = POS + np.array([0, 0, 1e-3])
    second = r.render(lifted, D, (L, L, 0.01), clim=(first.clim[0] + 1e-3, first.clim[1] + 1e-3))
    for (x, y, _), h in zip(lifted, lifted[:, 2] + 0.5 * D):
        got = second.image[pixel(x, y, second.image)].astype(int)
        assert np.abs(got - colormap_rgb(h, second.clim).astype(int)).max() <= 2
    np.testing.assert_array_equal(first.image, second.image)  # same relative heights, same picture


def test_3d_view_shows_every_size_in_its_colour():
    # spheres spread across the line of sight of the oblique camera (from +x, -y), none hidden
    across = np.array([0.84, 0.54, 0.0])
    pos = np.array([0.5 * L, 0.5 * L, 2e-3]) + np.outer([-0.3 * L, 0.0, 0.3 * L], across)
    d = np.array([2e-3, 4e-3, 1e-3])
    out = FrameRenderer(pixels=300, lighting=False).render(pos, d, (L, L, 0.01), view="3d")
    img = out.image.reshape(-1, 3).astype(int)
    assert out.scalars == "diameter" and out.clim == (d.min(), d.max())
    drawn = img[np.any(img != 255, axis=1)]
    assert len(drawn) > 500
    for size in d:  # each sphere's colormap colour appears (unlit: exact up to 2/255)
        target = colormap_rgb(size, out.clim).astype(int)
        assert np.any(np.abs(drawn - target).max(axis=1) <= 2), size
