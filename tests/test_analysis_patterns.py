"""Synthetic height fields of known wavelength and symmetry are measured correctly."""

import numpy as np
import pytest

from warpdem.analysis import (height_field, height_field_from_image, landing_interval, radial_spectrum, symmetry,
                              temporal_response)
from warpdem.analysis.heightfield import HeightField

L = 0.02
N = 256


def field(vectors, *, periodic=True, noise=0.0, seed=0, amplitude=1e-4, shift=(0.0, 0.0)):
    """Sum of cosines with wavevectors given in cycles per box, as a HeightField."""
    x = (np.arange(N) + 0.5) * L / N
    X, Y = np.meshgrid(x + shift[0], x + shift[1])
    z = sum(np.cos(2 * np.pi * (a * X + b * Y) / L) for a, b in vectors)
    z = amplitude * z / len(vectors)
    z = z + noise * amplitude * np.random.default_rng(seed).normal(size=z.shape)
    return HeightField(z=z + 1e-3, spacing=(L / N, L / N), lengths=(L, L), periodic=(periodic, periodic))


def measure(hf):
    spec = radial_spectrum(hf)
    return spec, symmetry(spec, rms=float(hf.z.std()), flat_rms=1e-9)


@pytest.mark.parametrize("a, b", [(8, 0), (7, 3), (5, 5), (3, 9)])
@pytest.mark.parametrize("kind", ["stripes", "squares"])
def test_grid_patterns_periodic(kind, a, b):
    vectors = [(a, b)] if kind == "stripes" else [(a, b), (-b, a)]
    spec, sym = measure(field(vectors, noise=0.3, seed=a + b))
    expected = L / np.hypot(a, b)
    assert spec.wavelength == pytest.approx(expected, rel=0.03)
    assert sym.label == kind, sym


@pytest.mark.parametrize("angle", [0.0, 17.0, 40.0])
@pytest.mark.parametrize("periodic", [True, False])
def test_hexagons_off_grid_with_ten_wavelengths(angle, periodic):
    n_waves = 10.5
    th = np.deg2rad(angle) + np.deg2rad([0, 120, 240])
    vectors = [(n_waves * np.cos(t), n_waves * np.sin(t)) for t in th]
    spec, sym = measure(field(vectors, periodic=periodic, noise=0.2))
    assert spec.wavelength == pytest.approx(L / n_waves, rel=0.03)
    assert sym.label == "hexagons", sym
    assert sym.q6 > 0.6 and sym.q2 < 0.4 and sym.q4 < 0.4


@pytest.mark.parametrize("kind", ["stripes", "squares"])
def test_walled_box_off_grid(kind):
    k = 9.3  # not on the Fourier grid: the Hann window keeps the leakage local
    vectors = [(k * np.cos(0.3), k * np.sin(0.3))]
    if kind == "squares":
        vectors.append((-k * np.sin(0.3), k * np.cos(0.3)))
    spec, sym = measure(field(vectors, periodic=False, noise=0.2))
    assert spec.wavelength == pytest.approx(L / k, rel=0.03)
    assert sym.label == kind


def test_flat_and_disordered():
    hf = field([(6, 0)], amplitude=0.0)
    _, sym = measure(hf)
    assert sym.label == "flat"
    noise = HeightField(z=np.random.default_rng(1).normal(size=(N, N)) * 1e-5, spacing=(L / N, L / N),
                        lengths=(L, L), periodic=(True, True))
    _, sym = measure(noise)
    assert sym.label in ("disordered", "mixed") and sym.label != "hexagons"


def test_quantisation_and_uncertainty():
    spec, _ = measure(field([(8, 0)]))
    assert spec.quantised_wavelength == pytest.approx(L / 8)
    assert 0 < spec.uncertainty < 0.1 * spec.wavelength


def test_height_field_of_known_spheres_and_image_roundtrip():
    d = 1e-3
    xs = (np.arange(4) + 0.5) * 2.5e-3
    pos = np.array([(x, y, 0.5 * d + (1e-3 if (i + j) % 2 else 0.0)) for i, x in enumerate(xs)
                    for j, y in enumerate(xs)])
    hf = height_field(pos, np.full(len(pos), d), (0.01, 0.01), 4)
    expected = np.array([[d + (1e-3 if (i + j) % 2 else 0) for i in range(4)] for j in range(4)])
    np.testing.assert_allclose(hf.z, expected)
    grey = (hf.z - hf.z.min()) / np.ptp(hf.z)
    back = height_field_from_image((grey * 255).astype(np.uint8), (0.01, 0.01), z_range=(hf.z.min(), hf.z.max()))
    np.testing.assert_allclose(back.z, hf.z, atol=np.ptp(hf.z) / 255)


def test_temporal_response_labels():
    base = field([(6, 0), (0, 6)]).z - 1e-3
    other = field([(4, 3), (-3, 4)]).z - 1e-3
    rng = np.random.default_rng(3)
    noisy = lambda z: z + 0.1 * z.std() * rng.normal(size=z.shape)  # noqa: E731
    f2 = [noisy(base * (-1) ** c) for c in range(8)]  # inverts every cycle
    assert temporal_response(f2).label == "f/2"
    f4 = [noisy([base, other, -base, -other][c % 4]) for c in range(9)]  # repeats after 4 cycles
    r = temporal_response(f4)
    assert r.label == "f/4" and r.lag4 > 0.8 and r.lag2 < -0.5
    same = [noisy(base) for _ in range(5)]
    assert temporal_response(same).label == "f"
    random = [noisy(rng.normal(size=base.shape)) for _ in range(6)]
    assert temporal_response(random).label == "none"
    # landings two cycles apart (flights of about 2T): periods in cycles are twice those in frames
    assert temporal_response(f2, cycles_per_frame=2).label == "f/4"  # inverts every landing
    assert temporal_response(same, cycles_per_frame=2).label == "f/2"  # the same at every landing
    assert temporal_response(f4, cycles_per_frame=2).label == "f/8"
    for bad in (1.5, 0, True, "2", float("nan")):
        with pytest.raises(ValueError, match="cycles_per_frame"):
            temporal_response(f2, cycles_per_frame=bad)


def test_landing_interval_counts_whole_cycles_between_landings():
    # every other cycle (Gamma 6.2, f* 0.8: landings measured at cycles 12.79, 14.75, ...)
    assert landing_interval([12.79, 14.75, 16.77, 18.76, 20.76]) == 2
    # period-doubled flights of 1.28 and 0.72 periods: a landing about once a cycle
    assert landing_interval([6.0, 7.28, 8.0, 9.28, 10.0, 11.28]) == 1
    assert landing_interval([6.0, 7.5, 8.0, 9.5, 10.0, 11.5, 12.0]) == 1  # 1.5 and 0.5
    assert landing_interval([3.0]) == 1 and landing_interval([]) == 1
    assert landing_interval([3.0, 5.1]) == 2  # two landings: their one interval
    assert landing_interval([1.0, np.nan, 3.0, 5.0, 7.0]) == 2  # a frame without a time is left out
    # flights of 1 and 2 periods in turn: 1.5 cycles a landing, no whole number, no label
    assert landing_interval([0.0, 1.0, 3.0, 4.0, 6.0, 7.0, 9.0]) is None
    inverting = [np.full((4, 4), (-1.0) ** c) + np.eye(4) for c in range(6)]
    assert temporal_response(inverting, cycles_per_frame=None).label == "none"


# ------------------------------------------------------------------ network metrics
from warpdem.analysis.network import find_nodes, network_metrics  # noqa: E402


def lattice(kind, spacing=1e-3, n=12, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    if kind == "square":
        pts = np.array([(i, j) for i in range(n) for j in range(n)], float) * spacing
    elif kind == "triangular":
        pts = np.array([(i + 0.5 * (j % 2), j * np.sqrt(3) / 2) for i in range(n) for j in range(n)]) * spacing
    else:  # honeycomb: triangular lattice with two nodes per cell
        a1, a2 = np.array([1.0, 0.0]), np.array([0.5, np.sqrt(3) / 2])
        base = [np.zeros(2), (a1 + a2) / 3]
        pts = np.array([i * a1 + j * a2 + b for i in range(-n, 2 * n) for j in range(n) for b in base]) * spacing
        pts = pts[(pts[:, 0] >= 0) & (pts[:, 0] < n * spacing)]
    pts = pts + 2 * spacing + noise * spacing * rng.normal(size=pts.shape)
    box = (pts[:, 0].max() + 2 * spacing, pts[:, 1].max() + 2 * spacing)
    return pts, box


@pytest.mark.parametrize("kind, degree, angle, sides, p", [
    ("square", 4, 90.0, 4, 4), ("triangular", 6, 60.0, 6, 3), ("honeycomb", 3, 120.0, 3, 6)])
@pytest.mark.parametrize("noise", [0.0, 0.03])
def test_perfect_lattices_give_textbook_metrics(kind, degree, angle, sides, p, noise):
    pts, box = lattice(kind, noise=noise, seed=7)
    m = network_metrics(pts, box)
    assert m.mean_angle == pytest.approx(angle, rel=0.02)
    assert np.median(m.edges_per_cell) == sides and np.mean(m.edges_per_cell == sides) > 0.9
    assert m.complete_cells > 20 and m.total_angles > 20 * degree
    assert m.p_max == p and np.median(m.vertex_degree) == p
    assert np.median(m.coordination) == degree and np.mean(m.coordination == degree) > 0.9


@pytest.mark.parametrize("shift", [0.0, L / 16])
def test_nodes_found_on_a_square_pattern(shift):
    # shift 0: every peak row and column sits on the periodic seam and must be merged across it
    hf = field([(8, 0), (0, 8)], amplitude=1e-4, shift=(shift, shift))
    nodes = find_nodes(hf, min_separation=0.5 * L / 8, prominence=0.5)
    assert len(nodes) == 64  # one peak per period cell
    # every node within one pixel of the period lattice (seam nodes included): phase of x and y
    period, pixel = L / 8, L / N
    for axis in range(2):
        phase = (nodes[:, axis] / period) % 1.0
        ref = phase[0]
        off = np.abs(((phase - ref + 0.5) % 1.0) - 0.5) * period
        assert off.max() <= pixel, off.max() / pixel
    m = network_metrics(nodes, hf.lengths, margin=0.5 * L / 8)
    assert m.p_max == 4 and m.mean_angle == pytest.approx(90.0, rel=0.02)


def test_vertical_amplitude_names_two_measures():
    from warpdem.analysis import vertical_amplitude

    pos = np.array([[1e-3, 1e-3, 0.5e-3], [3e-3, 1e-3, 2.0e-3], [1e-3, 3e-3, 0.8e-3]])
    d = np.full(3, 1e-3)
    hf = height_field(pos, d, (4e-3, 4e-3), 2)
    amp = vertical_amplitude(pos, d, hf)
    assert amp.extension == pytest.approx(2.5e-3 - 0.0)
    assert amp.peak_to_valley == pytest.approx(np.ptp(hf.z)) and amp.peak_to_valley < amp.extension
