"""The analysis on what real data looks like (issue 13): flat, noisy, random and disordered
fields, lit photographs, few wavelengths in walled boxes, saltating grains, stratified layers."""

import numpy as np
import pytest

from warpdem.analysis import (HeightField, find_nodes, height_field, height_field_from_image, network_metrics,
                              radial_spectrum, symmetry, temporal_response, vertical_amplitude)

D = 1e-3  # grain diameter [m]


def cosines(n, vectors, *, phases=None):
    """Sum of unit cosines with wavevectors in cycles per box on an n x n grid, peak 1."""
    x = np.arange(n) + 0.5
    X, Y = np.meshgrid(x, x)
    phases = np.zeros(len(vectors)) if phases is None else phases
    return sum(np.cos(2 * np.pi * (a * X + b * Y) / n + p) for (a, b), p in zip(vectors, phases)) / len(vectors)


def pattern(kind, n, waves, angle=0.0):
    angles = {"stripes": [0], "squares": [0, 90], "hexagons": [0, 120, 240]}[kind]
    th = np.deg2rad(angle + np.array(angles))
    return cosines(n, [(waves * np.cos(t), waves * np.sin(t)) for t in th])


def as_field(z, n, periodic, amplitude=D):
    return HeightField.from_array(3 * D + amplitude * z, (n * D, n * D), periodic, diameter=D)


def lighting(n, ramp=0.3, vignette=0.15):
    x = np.linspace(-1, 1, n)
    X, Y = np.meshgrid(x, x)
    return (1 + 0.5 * ramp * X) * (1 - vignette * (X**2 + Y**2) / 2)


def flat_layer(n=32, roughness=0.03, seed=0):
    """Spheres on a square grid of one diameter, two layers, tops rough by ``roughness`` d."""
    rng = np.random.default_rng(seed)
    g = (np.arange(n) + 0.5) * D
    X, Y = np.meshgrid(g, g)
    pos = [np.column_stack([X.ravel(), Y.ravel(), np.full(n * n, (0.5 + k) * D)]) for k in range(2)]
    pos[1][:, 2] += roughness * D * rng.normal(size=n * n)
    return np.concatenate(pos), np.full(2 * n * n, D), (n * D, n * D)


# ---------------------------------------------------------------- 1, 2: flat and disordered frames
def test_flat_layer_is_flat_for_a_direct_caller():
    pos, d, box = flat_layer(roughness=0.03)
    hf = height_field(pos, d, box, 32, periodic=(True, True))
    sym = symmetry(radial_spectrum(hf), rms=float(hf.z.std()))  # no flat_rms given: 0.05 d default
    assert sym.label == "flat", sym
    exact = HeightField.from_array(np.full((64, 64), 2e-3), (0.02, 0.02), True)  # no diameter known
    assert symmetry(radial_spectrum(exact), rms=float(exact.z.std())).label == "flat"


def _info(d, box, periodic=(True, True), species=None):
    return {"diameter": d, "species": np.zeros(len(d), int) if species is None else species,
            "edges": np.array([box[0], box[1], 0.02]), "periodic": periodic}


@pytest.mark.parametrize("roughness", [0.03, 0.2])
def test_flat_frames_have_no_wavelength_or_network(roughness):
    from warpdem.analysis.run import analyze_frame

    pos, d, box = flat_layer(roughness=roughness, seed=3)
    row, _, _ = analyze_frame(pos, _info(d, box), 32)
    assert row["label"] == "flat", row
    for name in ("wavelength", "wavelength_quantised", "nodes", "total_angles", "mean_angle", "p_max",
                 "complete_cells", "node_coordination"):
        assert np.isnan(row[name]), (name, row[name])
    assert np.nanmedian([row["wavelength"], 2e-3, 4e-3]) == pytest.approx(3e-3)  # medians skip them


def test_disordered_frame_has_no_wavelength():
    from warpdem.analysis.run import analyze_frame

    rng = np.random.default_rng(4)
    pos, d, box = flat_layer(roughness=0.0)
    pos[1024:, 2] += 1.5 * D * rng.normal(size=1024)  # rough, random surface: no pattern
    row, _, _ = analyze_frame(pos, _info(d, box), 32)
    assert row["label"] == "disordered", row
    assert np.isnan(row["wavelength"]) and np.isnan(row["nodes"]) and np.isnan(row["p_max"])


def _landings_of(surfaces):
    """Frames of a 2-layer grid layer (64 x 64 grains of D) whose top grains sit at ``surfaces``
    [in D], one landing a cycle at 40 Hz: (positions, info) for ``analyze_frames``."""
    n = surfaces[0].shape[0]
    g = (np.arange(n) + 0.5) * D
    X, Y = np.meshgrid(g, g)
    bottom = np.column_stack([X.ravel(), Y.ravel(), np.full(n * n, 0.5 * D)])
    positions = [np.concatenate([bottom, np.column_stack([X.ravel(), Y.ravel(), (1.5 + 0.5 * z.ravel()) * D])])
                 for z in surfaces]
    info = _info(np.full(2 * n * n, D), (n * D, n * D))
    c = np.arange(len(surfaces))
    info.update(step=1000 * c, time=(c + 0.7) / 40.0, kind=np.ones(len(c), int), phase=np.full(len(c), 0.7))
    return positions, info


def test_a_disordered_surface_that_inverts_at_each_landing_is_an_isotropic_pattern():
    """As in the simulated 5-layer layers (docs/analysis.md): a ring-shaped spectrum (an isotropic
    band-limited field, 6 wavelengths across) inverting at each landing under fresh grain noise of
    4x its variance. One frame cannot tell it from noise ("disordered"); with its neighbours it is
    "isotropic", with the ring's wavelength. The same frames without the persistence stay
    disordered, with no wavelength."""
    from warpdem.analysis.run import analyze_frames

    rng = np.random.default_rng(8)
    n, k0 = 64, 6.0
    ring = _bandlimited(n, rng, k0, 1.0)
    pattern = [0.5 * ring * (-1) ** c + rng.normal(size=(n, n)) for c in range(8)]
    positions, info = _landings_of(pattern)
    rows, _, summary = analyze_frames(positions, info, frequency=40.0)
    labels = [r["label"] for r in rows]
    assert labels.count("isotropic") >= 7, labels  # the first too: it inverts against the next
    lam = [r["wavelength"] for r in rows if r["label"] == "isotropic"]
    assert np.median(lam) == pytest.approx(n * D / k0, rel=0.1), lam
    assert all(r["few_wavelengths"] == 0.0 for r in rows if r["label"] == "isotropic")
    assert summary["temporal_response_of_landings"]["label"] == "f/2"
    noise = [0.5 * _bandlimited(n, rng, k0, 1.0) + rng.normal(size=(n, n)) for _ in range(8)]
    rows, _, summary = analyze_frames(*_landings_of(noise), frequency=40.0)
    assert [r["label"] for r in rows].count("isotropic") == 0 and all(np.isnan(r["wavelength"]) for r in rows)
    assert summary["temporal_response_of_landings"]["label"] == "none"


def test_landings_every_other_cycle_that_invert_are_an_f4_response():
    """A layer whose flights last about two periods (Gamma 6.2 in docs/validation.md) lands every
    other cycle. Stripes that invert at each such landing repeat after four cycles: f/4, not the
    f/2 that a count in landings would give. The same landings one cycle apart stay f/2."""
    from warpdem.analysis.run import analyze_frames

    n = 64
    stripes = [0.6 * pattern("stripes", n, 8) * (-1) ** c for c in range(8)]
    positions, info = _landings_of(stripes)  # landing c at cycle c + 0.7
    _, _, each_cycle = analyze_frames(positions, info, frequency=40.0)
    assert each_cycle["temporal_response_of_landings"]["label"] == "f/2"
    assert each_cycle["temporal_response_of_landings"]["cycles_per_frame"] == 1
    c = np.arange(len(stripes))
    info.update(time=(2 * c + 0.7) / 40.0)  # landing c at cycle 2 c + 0.7
    _, _, every_other = analyze_frames(positions, info, frequency=40.0)
    response = every_other["temporal_response_of_landings"]
    assert response["cycles_per_frame"] == 2 and response["label"] == "f/4"
    assert response["lag1"] < -0.8 and response["lag2"] > 0.8


@pytest.mark.parametrize("spacing, label", [(1, "f/2"), (2, "f/4")])
def test_landing_correlation_tool_labels_in_drive_cycles(tmp_path, capsys, spacing, label):
    """tools/landing_correlation.py on exported height fields (tools/export_heightfields.py's
    layout): stripes inverting at each landing read f/2 when the landings are one cycle apart and
    f/4 when they are two (it counted in landings, so read f/2 for both)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
    from landing_correlation import main

    n, frequency = 64, 40.0
    rng = np.random.default_rng(3)
    z = np.array([3 * D + 0.6 * D * pattern("stripes", n, 8) * (-1) ** c + 0.05 * D * rng.normal(size=(n, n))
                  for c in range(10)])
    path = tmp_path / "hf.npz"
    np.savez(path, z_robust=z, kind=np.ones(len(z), int), time=(spacing * np.arange(len(z)) + 0.7) / frequency,
             lengths=np.array([n * D, n * D]), periodic=np.array([True, True]), diameter=D, frequency=frequency)
    main([str(path)])
    out = capsys.readouterr().out
    assert f"({label}; landings {spacing} cycles apart" in out, out


def test_from_cycle_takes_the_summary_over_the_settled_pattern_and_keeps_every_row():
    """Six landings of the start's square lattice (16 waves across), then six of an f/2 stripe
    pattern (8 waves): from cycle 6 on, the summary sees only the stripes, their wavelength and
    their inversion; the table keeps all twelve landings."""
    from warpdem.analysis.run import analyze_frames

    n = 64
    start = [0.6 * pattern("squares", n, 16) for _ in range(6)]
    stripes = [0.6 * pattern("stripes", n, 8) * (-1) ** c for c in range(6)]
    positions, info = _landings_of(start + stripes)  # landing c at cycle c + 0.7
    rows, _, every = analyze_frames(positions, info, frequency=40.0)
    assert every["labels"] == {"squares": 6, "stripes": 6} and every["from_cycle"] == 0.0
    assert every["median"]["wavelength"] < 0.9 * n * D / 8  # the lattice pulls the median down
    rows, _, settled = analyze_frames(positions, info, frequency=40.0, from_cycle=6)
    assert len(rows) == 12 and settled["count"] == 6 and settled["frames_before"] == 6
    assert settled["labels"] == {"stripes": 6}
    assert settled["median"]["wavelength"] == pytest.approx(n * D / 8, rel=0.02)
    assert settled["temporal_response_of_landings"]["label"] == "f/2"
    assert settled["temporal_response_of_landings"]["frames"] == 6
    _, _, none = analyze_frames(positions, info, frequency=40.0, from_cycle=12)
    assert none["count"] == 0 and none["labels"] == {} and none["temporal_response_of_landings"] is None
    with pytest.raises(ValueError, match="from_cycle must be a number of drive cycles >= 0, got -1"):
        analyze_frames(positions, info, frequency=40.0, from_cycle=-1)


def test_from_cycle_keeps_frames_from_that_cycle_on_within_half_a_step():
    """A frame half a time step before cycle C (1e-4 of a cycle) counts from C on; one 0.01 of a
    cycle before does not."""
    from warpdem.analysis.run import analyze_frames

    n = 32
    surfaces = [0.6 * pattern("stripes", n, 4) * (-1) ** c for c in range(5)]
    positions, info = _landings_of(surfaces)
    cycles = np.array([0.5, 1.99, 2.0 - 1e-4, 2.5, 3.5])
    info["time"] = cycles / 40.0
    _, _, summary = analyze_frames(positions, info, frequency=40.0, from_cycle=2)
    assert summary["count"] == 3 and summary["frames_before"] == 2


def test_from_cycle_also_selects_the_phase_frames_of_the_per_phase_response():
    """Phase frames at one phase: four cycles of noise, then four of an inverting stripe pattern.
    From cycle 4 on the per-phase response is f/2 over 4 cycles; over all 8 it is not."""
    from warpdem.analysis.run import analyze_frames

    rng = np.random.default_rng(11)
    n = 32
    noise = [rng.normal(size=(n, n)) for _ in range(4)]
    stripes = [0.6 * pattern("stripes", n, 4) * (-1) ** c for c in range(4)]
    positions, info = _landings_of(noise + stripes)
    c = np.arange(8)
    info.update(time=(c + 0.25) / 40.0, kind=np.zeros(8, int), phase=np.full(8, 0.25))
    _, _, every = analyze_frames(positions, info, frequency=40.0, frames="phase")
    _, _, settled = analyze_frames(positions, info, frequency=40.0, frames="phase", from_cycle=4)
    (phase, response), = settled["temporal_response_by_phase"].items()
    assert response["cycles"] == 4 and response["label"] == "f/2"
    assert every["temporal_response_by_phase"][phase]["cycles"] == 8
    assert every["temporal_response_by_phase"][phase]["label"] != "f/2"
    with pytest.raises(ValueError, match="no cycles"):
        analyze_frames(positions, info, frequency=0.0, from_cycle=4)


# ---------------------------------------------------------------- 3, 4: node finding
def test_find_nodes_enforces_its_separation():
    n = 40
    x = np.arange(n) + 0.5
    X, Y = np.meshgrid(x, x)
    z = np.exp(-((X - 18.5) ** 2 + (Y - 20.5) ** 2) / 2) + 0.9 * np.exp(-((X - 22.5) ** 2 + (Y - 20.5) ** 2) / 2)
    hf = HeightField.from_array(z, (n * D, n * D), False)
    assert len(find_nodes(hf, min_separation=6 * D, smooth=0.0)) == 1  # 4 px apart, separation 6 px
    assert len(find_nodes(hf, min_separation=6 * D)) == 1
    assert len(find_nodes(hf, min_separation=2.5 * D, smooth=0.0)) == 2


@pytest.mark.parametrize("waves", [9, 11, 13])  # wavelengths 7.1, 5.8 and 4.9 d
def test_square_lattice_nodes_at_grain_scale_wavelengths(waves):
    from warpdem.analysis.pattern import analyze_field

    n = 64
    rng = np.random.default_rng(waves)
    z = cosines(n, [(waves, 0), (0, waves)]) + 0.2 * rng.normal(size=(n, n))
    r = analyze_field(as_field(z, n, True))
    assert r.label == "squares"
    assert len(r.nodes) == waves**2  # one per period cell, none split
    assert r.network.p_max == 4 and np.median(r.network.coordination) == 4


@pytest.mark.parametrize("kind", ["squares", "hexagons"])
@pytest.mark.parametrize("periodic", [True, False])
def test_noisy_nodes_recovered(kind, periodic):
    from warpdem.analysis.pattern import nodes_of

    n, waves = 64, 10.3
    clean = pattern(kind, n, waves, angle=7.0)
    lam = n / waves * D
    true = find_nodes(as_field(clean, n, periodic), min_separation=0.5 * lam, smooth=0.0, prominence=0.5)
    inner = lambda p: p[np.all((p > 0.5 * lam) & (p < n * D - 0.5 * lam), axis=1)]  # noqa: E731
    for seed in range(3):
        noisy = clean + 0.3 * np.random.default_rng(seed).normal(size=clean.shape)
        found = nodes_of(as_field(noisy, n, periodic), lam)
        assert 0.93 <= len(inner(found)) / len(inner(true)) <= 1.07  # before: up to 1.9x
        dist = np.linalg.norm(inner(true)[:, None] - found[None], axis=2).min(axis=1)
        assert np.mean(dist < 0.25 * lam) >= 0.9


# ---------------------------------------------------------------- 5: significance
def _bandlimited(n, rng, k0, width):
    f = np.fft.fftfreq(n) * n
    K = np.hypot(*np.meshgrid(f, f))
    z = np.real(np.fft.ifft2(np.fft.fft2(rng.normal(size=(n, n))) * np.exp(-0.5 * ((K - k0) / width) ** 2)))
    return z / z.std()


def test_random_fields_are_not_patterns():
    rng = np.random.default_rng(11)
    n, labels = 64, []
    for periodic in (True, False):
        for i in range(40):
            z = rng.normal(size=(n, n)) if i % 2 else _bandlimited(n, rng, rng.uniform(5, 12), 1.5)
            hf = as_field(z, n, periodic)
            sym = symmetry(radial_spectrum(hf), rms=float(hf.z.std()))
            labels.append(sym.label)
            assert sym.label in ("disordered", "stripes", "squares", "hexagons", "mixed")
    patterns = sum(lab != "disordered" for lab in labels)
    assert patterns <= 1, labels  # <= 2% (before: 10-30% mixed)


# ---------------------------------------------------------------- 6: photographs with uneven lighting
def photo(z, n, noise, rng):
    grey = (0.5 + 0.25 * (z + noise * rng.normal(size=z.shape))) * lighting(n)
    return (np.clip(grey, 0, 1) * 255).round().astype(np.uint8)


def test_lit_photographs():
    from warpdem.analysis.pattern import analyze_field

    rng = np.random.default_rng(21)
    n, errors, right = 96, [], 0
    cases = [(kind, rng.uniform(9, 16), rng.uniform(0, 180)) for kind in ("stripes", "squares", "hexagons")
             for _ in range(4)]
    for kind, waves, angle in cases:
        img = photo(pattern(kind, n, waves, angle), n, 0.05, rng)
        r = analyze_field(height_field_from_image(img, (n * D, n * D), z_range=(0, 2 * D), diameter=D))
        errors.append(abs(r.spectrum.wavelength * waves / (n * D) - 1))
        right += r.label == kind
    assert np.median(errors) < 0.05 and max(errors) < 0.10, errors  # before: up to 30x
    assert right >= 0.9 * len(cases)
    flat = photo(np.zeros((n, n)), n, 0.05, rng)
    assert analyze_field(height_field_from_image(flat, (n * D, n * D), z_range=(0, 2 * D), diameter=D)).label == "flat"


# ---------------------------------------------------------------- 7: image scaling by dtype
def test_image_scaled_by_dtype():
    box = (0.01, 0.01)
    levels = np.linspace(0, 1, 16).reshape(4, 4)
    for img in ((levels * 255).round().astype(np.uint8), (levels * 65535).round().astype(np.uint16), levels,
                levels.astype(np.float32)):
        hf = height_field_from_image(img, box, z_range=(1e-3, 3e-3))
        np.testing.assert_allclose(hf.z, 1e-3 + 2e-3 * levels, atol=2e-3 / 255)
    small = np.array([[0, 1], [1, 0]], np.uint8)  # a uint8 image whose maximum is 1: 1/255, not 1
    np.testing.assert_allclose(height_field_from_image(small, box, z_range=(0, 1)).z, small / 255)
    np.testing.assert_allclose(height_field_from_image(small.astype(bool), box, z_range=(0, 1)).z, small)


# ---------------------------------------------------------------- 9: Lacey index through analyze
def _binary_layer(stratified, seed, n=6000, L=0.01):
    rng = np.random.default_rng(seed)
    s = (rng.random(n) > 0.5).astype(int)
    d = np.where(s == 0, 1.6e-4, 8e-5)
    x = rng.uniform(0, L, (n, 3))
    interface = rng.uniform(0.3, 0.7) * 1.3e-3
    x[:, 2] = np.where(s == 0, rng.uniform(interface, 1.3e-3, n), rng.uniform(0, interface, n)) if stratified \
        else rng.uniform(0, 1.3e-3, n)
    return x, d, s, (L, L)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lacey_extremes_through_analyze(seed):
    from warpdem.analysis.run import analyze_frame

    x, d, s, box = _binary_layer(True, seed)
    row, _, _ = analyze_frame(x, _info(d, box, species=s), 32)
    assert row["lacey_index"] < 0.05  # before: 0.24-0.33 on the (8, 8, 4) grid
    x, d, s, box = _binary_layer(False, seed)
    row, _, _ = analyze_frame(x, _info(d, box, species=s), 32)
    assert 0.85 < row["lacey_index"] < 1.15


# ---------------------------------------------------------------- 10: few wavelengths in walled boxes
def test_few_wavelengths_flagged():
    n = 28
    sym = symmetry(radial_spectrum(as_field(pattern("hexagons", n, 4.5, 10.0), n, False)))
    assert sym.wavelengths_across == pytest.approx(4.5, rel=0.12) and sym.few_wavelengths
    n = 64
    sym = symmetry(radial_spectrum(as_field(pattern("hexagons", n, 10.3, 10.0), n, False)))
    assert sym.label == "hexagons" and sym.wavelengths_across == pytest.approx(10.3, rel=0.03)
    assert not sym.few_wavelengths


# ---------------------------------------------------------------- 11: wavy stripes, continuous measures
def test_wavy_stripes_with_defects_are_stripes():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
    from analysis_accuracy import wavy_stripes

    rng = np.random.default_rng(31)
    n, labels = 64, []
    for i in range(20):
        z, _ = wavy_stripes(n, rng.uniform(4.5, 8.0), rng, roughness=0.2, cross=0.3, phase_noise=1.0,
                            dislocations=i % 3)
        sym = symmetry(radial_spectrum(as_field(z, n, i % 2 == 0)))
        labels.append(sym.label)
        assert sym.significance > 1 and 0 <= sym.margin <= 1
    assert labels.count("stripes") >= 18, labels  # before: about half "mixed"
    # the margin says how near a threshold a frame is: squares of unequal amplitude near the boundary
    near = symmetry(radial_spectrum(as_field(cosines(n, [(9, 0), (0, 9)]) + 0.15 * cosines(n, [(0, 9)]), n, True)))
    far = symmetry(radial_spectrum(as_field(cosines(n, [(9, 0), (0, 9)]), n, True)))
    assert near.label == far.label == "squares" and near.margin < 0.2 < far.margin


# ---------------------------------------------------------------- 12: saltating grains
def test_saltating_grains_do_not_set_the_robust_amplitude():
    rng = np.random.default_rng(41)
    n, layers = 32, 5
    g = (np.arange(n) + 0.5) * D
    X, Y = np.meshgrid(g, g)
    bump = 1.0 * D * np.cos(2 * np.pi * X / (8 * D)) * np.cos(2 * np.pi * Y / (8 * D))
    pos = np.concatenate([np.column_stack([X.ravel(), Y.ravel(), ((0.5 + 0.9 * k) * D + k / layers * bump).ravel()])
                          for k in range(layers)])
    pos[:, 2] += 0.05 * D * rng.normal(size=len(pos))
    d = np.full(len(pos), D)
    dense = vertical_amplitude(pos, d, height_field(pos, d, (n * D, n * D), n, periodic=(True, True)))
    high = pos[n * n * (layers - 1) + rng.choice(n * n, 15, replace=False)]  # grains of the top layer
    high[:, 2] += rng.uniform(5 * D, 12 * D, len(high))
    salted = np.concatenate([pos, high])
    ds = np.full(len(salted), D)
    amp = vertical_amplitude(salted, ds, height_field(salted, ds, (n * D, n * D), n, periodic=(True, True)))
    assert amp.extension > dense.extension + 4 * D  # the paper's definition: the highest grain
    assert amp.extension_robust == pytest.approx(dense.extension, abs=0.3 * D)
    assert amp.peak_to_valley_robust == pytest.approx(dense.peak_to_valley, abs=0.3 * D)
    robust = height_field(salted, ds, (n * D, n * D), n, periodic=(True, True), surface="robust")
    top = height_field(pos, d, (n * D, n * D), n, periodic=(True, True))
    assert np.abs(robust.z - top.z).max() < 0.5 * D


# ---------------------------------------------------------------- Also
def test_height_field_from_array():
    z = np.arange(12.0).reshape(3, 4) * 1e-4
    hf = HeightField.from_array(z, (4e-3, 3e-3), True)
    assert hf.spacing == (1e-3, 1e-3) and hf.periodic == (True, True) and hf.diameter is None
    np.testing.assert_array_equal(hf.z, z)
    with pytest.raises(ValueError):
        HeightField.from_array(np.zeros(5), (1, 1))


def test_vertex_degree_at_walls():
    from warpdem.analysis.pattern import nodes_of

    n, waves = 60, 9.6  # walled box: nodes stop at the walls, cells there are open
    hf = as_field(pattern("squares", n, waves, angle=4.0), n, False)
    lam = n / waves * D
    nodes = nodes_of(hf, lam)
    m = network_metrics(nodes, hf.lengths)
    assert len(m.vertex_degree) > 20 and set(m.vertex_degree) == {4}  # before: degrees 2-5 near walls


def test_temporal_classification_under_noise():
    n = 48
    base = cosines(n, [(6, 0), (0, 6)])
    other = cosines(n, [(4, 3), (-3, 4)])
    rng = np.random.default_rng(51)
    right = 0
    for trial in range(40):
        noisy = lambda z: z + 0.3 * rng.normal(size=z.shape)  # noqa: E731
        kind = ("f", "f/2", "f/4")[trial % 3]
        seq = {"f": lambda c: base, "f/2": lambda c: base * (-1) ** c,
               "f/4": lambda c: [base, other, -base, -other][c % 4]}[kind]
        right += temporal_response([noisy(seq(c)) for c in range(9)]).label == kind
    assert right == 40


def test_temporal_response_on_the_pattern_scale_sees_f2_under_grain_noise():
    """As on a simulated 5-layer layer (docs/analysis.md): an f/2 pattern of 4 wavelengths
    across 64 cells whose variance is a quarter of that of fresh grain-scale noise at each landing.
    Unsmoothed, that noise hides it (median |correlation| < 0.3, label "none"); on the pattern's
    scale (a Gaussian of lambda / 8) it is f/2, and noise alone stays "none"."""
    from warpdem.analysis.heightfield import HeightField
    from warpdem.analysis.temporal import pattern_smoothing

    n = 64
    base = cosines(n, [(4, 0), (0, 4)])
    base = base / base.std()
    rng = np.random.default_rng(7)
    grains = lambda: 2.0 * rng.normal(size=base.shape)  # noqa: E731  (variance 4 against the pattern's 1)
    landings = [base * (-1) ** c + grains() for c in range(12)]
    raw = temporal_response(landings)
    assert raw.label == "none" and abs(raw.lag1) < 0.3 and abs(raw.lag2) < 0.3, raw
    fields = [HeightField.from_array(z, (1.0, 1.0), True) for z in landings]
    sigma = pattern_smoothing(fields)
    assert abs(sigma - n / 4 / 8) < 0.5, sigma  # lambda / 8 = 2 cells: the peak is found under the noise
    r = temporal_response(landings, smooth=sigma)
    assert r.label == "f/2" and r.lag1 < -0.7 and r.lag2 > 0.7, r
    noise = [grains() for _ in range(12)]
    fields = [HeightField.from_array(z, (1.0, 1.0), True) for z in noise]
    assert temporal_response(noise, smooth=pattern_smoothing(fields)).label == "none"


def test_worked_example_photograph():
    """The worked example of docs/analysis.md: a lit, noisy photograph of hexagons."""
    from warpdem.analysis.pattern import analyze_field

    rng = np.random.default_rng(61)
    n, waves, d = 400, 16.0, 1e-3  # 400 px over 80 grains: 5 px per grain
    hexagons = pattern("hexagons", n, waves, angle=12.0)
    grains = np.kron(rng.normal(size=(80, 80)), np.ones((5, 5)))  # grain-scale texture
    grey = (0.5 + 0.25 * (hexagons + 0.3 * grains)) * lighting(n) + 0.02 * rng.normal(size=(n, n))
    image = (np.clip(grey, 0, 1) * 255).round().astype(np.uint8)
    hf = height_field_from_image(image, (0.08, 0.08), z_range=(0.0, 2 * d), resolution=80, diameter=d)
    r = analyze_field(hf)
    assert r.label == "hexagons" and r.symmetry.significance > 1 and not r.symmetry.few_wavelengths
    assert r.wavelength == pytest.approx(0.08 / waves, rel=0.05)
    assert np.median(r.network.coordination) == 6
