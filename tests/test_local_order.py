"""Local order (warpdem.analysis.local_order): the structure-tensor coherence finds ridges (stripes,
labyrinths), the triad skewness hexagons, each against random fields of the same spectrum; the
calibration of docs/analysis.md "Local order"."""

import sys
from pathlib import Path

import numpy as np
import pytest

from warpdem.analysis.heightfield import HeightField
from warpdem.analysis.local_order import (alternating_mean, field_order, local_order, surrogates, triad_angles,
                                          triad_skewness, verdict)
from warpdem.analysis.run import run_argument, run_name
from warpdem.analysis.spectrum import radial_spectrum

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from local_order_calibration import N, WAVELENGTH, random_ring, swift_hohenberg  # noqa: E402


def _field(z, periodic=True):
    return HeightField.from_array(z, (z.shape[1] * 1.0, z.shape[0] * 1.0), periodic)


def _measure(z, periodic=True, seed=0):
    return field_order(_field(z, periodic), draws=8, seed=seed)


def _near_hexagons(n=N):
    """Three waves of wave vectors (6, 0), (-3, 5), (-3, -5) cycles per box: a resonant triad (they
    sum to zero), 120 +- 2 degrees apart, lengths 6 and 5.83: hexagons that fit the periodic box."""
    x, y = np.meshgrid(np.arange(n) + 0.5, np.arange(n) + 0.5)
    return sum(np.cos(2 * np.pi * (a * x + b * y) / n) for a, b in ((6, 0), (-3, 5), (-3, -5)))


def test_straight_stripes_are_coherent_along_their_wave_vector():
    x, y = np.meshgrid(np.arange(N) + 0.5, np.arange(N) + 0.5)
    noise = 0.3 * np.random.default_rng(0).standard_normal((N, N))
    z = np.cos(2 * np.pi * (4 * x + 4 * y) / N) + noise  # wave vector at 45 degrees, wavelength N / 5.66
    order = local_order(_field(z), N / np.hypot(4, 4))
    assert order.median > 0.95
    assert np.degrees(np.median(order.orientation)) == pytest.approx(45.0, abs=2.0)
    assert order.band_fraction > 0.8  # the noise is broadband: most of it is filtered out


def test_squares_are_incoherent_and_without_triads():
    x, y = np.meshgrid(np.arange(N) + 0.5, np.arange(N) + 0.5)
    squares = np.cos(2 * np.pi * 5 * x / N) + np.cos(2 * np.pi * 5 * y / N)
    assert local_order(_field(squares), N / 5).median < 0.05
    assert abs(triad_skewness(_field(squares), N / 5)) < 0.01
    assert _measure(squares).verdict == "as its spectrum"  # squares are the spectrum's Q4 to find


def test_hexagons_are_skewed_by_their_triads():
    """Hexagons of peaks skew the band-passed surface positive, of cells negative (an f/2 hexagon
    pattern alternates between the two); stripes have no triads."""
    hexagons = _near_hexagons()
    assert triad_skewness(_field(hexagons), N / 6) == pytest.approx(0.8, abs=0.05)
    for noise, least in ((2.0, 0.6), (4.0, 0.5)):  # 20% and 7% of the variance in the band
        rng = np.random.default_rng(7)
        for seed in (1, 2, 3):
            sh = swift_hohenberg(0.1, 1.0, 300.0, seed) + noise * rng.standard_normal((N, N))
            order = _measure(sh, seed=seed)
            assert order.skewness > least, order
            assert order.verdict == "hexagonal"
    stripes = swift_hohenberg(0.3, 0.0, 100.0, 1)
    assert abs(triad_skewness(_field(stripes), WAVELENGTH)) < 0.02


def test_triads_of_hexagons_sit_at_120_degrees():
    """The triad skewness resolved by the angle between k1 and k2: hexagons put all of it in the bins
    of 110-130 degrees; a random field's triads cancel; straight stripes have none."""
    edges, share = triad_angles(_field(_near_hexagons()), N / 6)
    centre = 0.5 * (edges[1:] + edges[:-1])
    assert share.sum() == pytest.approx(1.0, abs=1e-9)
    assert share[(centre > 110) & (centre < 130)].sum() == pytest.approx(1.0, abs=1e-9)
    _, noise = triad_angles(_field(random_ring(1, n=N, width=0.2)), WAVELENGTH)
    assert abs(noise.sum()) < 0.2
    x, _ = np.meshgrid(np.arange(N) + 0.5, np.arange(N) + 0.5)
    _, stripes = triad_angles(_field(np.cos(2 * np.pi * 5 * x / N)), N / 5)
    assert not stripes.any()


@pytest.mark.parametrize("time, noise", [(100.0, 0.0), (100.0, 2.0), (100.0, 4.0), (30.0, 0.0), (30.0, 2.0)])
def test_labyrinths_read_as_ridges_even_in_grain_noise(time, noise):
    """Swift-Hohenberg stripes in a 5-wavelength box, nearly straight domains at t = 100 and a young
    labyrinth at t = 30, with white noise of ``noise`` times their rms: coherence above 0.45, where
    random fields of a ring spectrum 0.2 k0 wide stay below 0.36 in 99 of 100."""
    rng = np.random.default_rng(7)
    for seed in (1, 2):
        order = _measure(swift_hohenberg(0.3, 0.0, time, seed) + noise * rng.standard_normal((N, N)))
        assert order.coherence > 0.45, order
        assert order.verdict == "ridges"


def test_a_random_field_reads_as_its_spectrum():
    """Random phases on a ring: coherence and triad skewness are those of the field's own
    phase-randomised copies."""
    measured = [_measure(random_ring(seed, n=N, width=0.2), seed=seed) for seed in range(6)]
    for order in measured:
        assert order.verdict == "as its spectrum", order
        assert order.coherence < 0.36 and abs(order.skewness_z) < 3.0  # 99th percentiles of 100 such fields
    assert np.mean([m.ratio for m in measured]) == pytest.approx(1.0, abs=0.15)
    assert np.mean([abs(m.skewness_z) for m in measured]) < 1.5  # |N(0, 1)| has mean 0.8


def test_walled_stripes_are_coherent_in_the_interior():
    x, y = np.meshgrid(np.arange(N) + 0.5, np.arange(N) + 0.5)
    z = np.cos(2 * np.pi * x / 13.0) + 0.002 * (x - N / 2) ** 2 / N  # not periodic in the box; a heap
    order = local_order(_field(z, periodic=False), 13.0)
    assert order.median > 0.9
    with pytest.raises(ValueError, match="too small"):
        local_order(_field(z[:30, :30], periodic=False), 13.0, window=1.5)


def test_a_walled_random_field_is_not_ridges_by_its_surrogate_ratio(monkeypatch):
    """A random field cut by walls whose surrogates are less coherent than it (ratio 1.36, over
    the 1.3 that marks labyrinths in periodic boxes) with a random field's coherence (0.20): in a
    walled box the ratio is reported, not tested, so it reads as its spectrum (it read ridges)."""
    from local_order_calibration import walled

    lo = sys.modules[field_order.__module__]  # the module (warpdem.analysis exports a function of its name)
    order = field_order(walled(random_ring(3, n=112, width=0.2)), seed=3)
    assert order.ratio > 1.3 and order.coherence < 0.3
    assert order.verdict == "as its spectrum"
    # what the verdict is given: the ratio in a periodic box, NaN with any walled axis
    seen = []

    def spy(coherence, ratio, skewness, skewness_z):
        seen.append(ratio)
        return verdict(coherence, ratio, skewness, skewness_z)

    monkeypatch.setattr(lo, "verdict", spy)
    z = random_ring(3, n=112, width=0.2)
    for periodic in ((True, True), (True, False), (False, False)):
        field_order(_field(z, periodic), seed=3)
    assert np.isfinite(seen[0]) and np.isnan(seen[1]) and np.isnan(seen[2])


def test_alternating_mean_recovers_an_f2_pattern_from_rough_landings():
    """Landings alternate +p, -p (f/2) under fresh grain-scale roughness: the alternating mean of four
    halves the roughness and keeps the pattern, and the first landing's triad sign."""
    rng = np.random.default_rng(3)
    hexagons = [_field((-1) ** i * _near_hexagons() + 1.0 * rng.standard_normal((N, N))) for i in range(2)]
    assert triad_skewness(alternating_mean(hexagons), N / 6) > 0.6
    assert triad_skewness(hexagons[1], N / 6) < -0.3
    pattern = swift_hohenberg(0.3, 0.0, 100.0, 1)
    landings = [_field((-1) ** i * pattern + 3.0 * rng.standard_normal((N, N)) + 5.0) for i in range(4)]
    mean = alternating_mean(landings)
    rough = np.std(mean.z - pattern)
    assert rough == pytest.approx(1.5, rel=0.05)
    one = local_order(landings[0], WAVELENGTH)
    four = local_order(mean, WAVELENGTH)
    assert four.band_fraction > 2 * one.band_fraction
    assert four.median > one.median
    with pytest.raises(ValueError, match="one grid"):
        alternating_mean([landings[0], _field(pattern[:40, :40])])
    with pytest.raises(ValueError, match="at least one"):
        alternating_mean([])


def test_bad_arguments_say_what_is_wrong():
    field = _field(random_ring(0, n=64))
    with pytest.raises(ValueError, match="under 4 grid cells"):
        local_order(field, 3.0)
    with pytest.raises(ValueError, match="positive length"):
        local_order(field, float("nan"))
    with pytest.raises(ValueError, match="positive"):
        local_order(field, 16.0, window=0.0)
    with pytest.raises(ValueError, match="non-finite"):
        local_order(_field(np.where(np.arange(64 * 64).reshape(64, 64) == 7, np.nan, random_ring(0, n=64))), 16.0)
    flat = field_order(_field(np.zeros((64, 64))), 16.0)
    assert flat.verdict == "none" and flat.band_fraction == 0.0
    with pytest.raises(ValueError, match="draws"):
        surrogates(field, 16.0, draws=1)
    assert verdict(float("nan"), 1.0, 0.0, 0.0) == "none"


def test_resolves_takes_wavelengths_of_four_grid_cells_and_more():
    from warpdem.analysis.local_order import MIN_WAVELENGTH_CELLS, resolves

    field = _field(random_ring(0, n=64))  # 1 m cells
    assert resolves(field, MIN_WAVELENGTH_CELLS * 1.0) and resolves(field, 16.0)
    assert not resolves(field, MIN_WAVELENGTH_CELLS * 1.0 - 1e-9)
    assert not any(resolves(field, w) for w in (float("nan"), float("inf"), -8.0))


def test_run_arguments_and_names(tmp_path):
    assert run_argument("a/b@12.5", 10.0) == (tmp_path.__class__("a/b"), 12.5)
    assert run_argument("a/b", 10.0)[1] == 10.0
    with pytest.raises(ValueError):
        run_argument("a/b@-1", 10.0)
    (tmp_path / "sweep" / "points" / "p1").mkdir(parents=True)
    assert run_name(tmp_path / "sweep" / "points" / "p1") == "sweep/p1"
    (tmp_path / "studies" / "r1").mkdir(parents=True)
    assert run_name(tmp_path / "studies" / "r1") == "studies/r1"
