"""The benchmark's protocol on a CPU-sized layer: settled before timing, cycle pieces in order."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from warpdem.bench import D1, LAYERS, MIXED, _mixed_particles, default_edge, measure


def test_bench_settles_the_layer_and_times_cycle_pieces():
    row = measure("mono", 0.0012, "cpu", warmup=10, steps=20, settle=2.0e-3, cycles=0.05, chunks=40)
    n = row["particles"]
    assert n == 7 * 7 * 7
    # settled: each column-stacked sphere rests on the one below (6 contacts per 7-sphere column)
    assert row["contacts_per_particle"] == pytest.approx(2 * 6 / 7, abs=0.15)
    assert 1 <= row["list_row_max"] <= row["capacity"] and row["spill_slots"] == 0  # the lattice's rows fit 8
    assert row["particle_steps_per_s"] == pytest.approx(n * 20 / row["seconds"])
    pieces = row["cycle"]
    assert len(pieces) == 2
    assert 0 < pieces[0]["phase"] < pieces[1]["phase"] < 0.06
    assert row["cycle_particle_steps_per_s"] > 0


def test_dense_case_presses_every_lattice_neighbour():
    row = measure("dense", 0.0016, "cpu", warmup=10, steps=20, settle=0.0)
    assert row["particles"] == 10 * 10 * 7
    # periodic sides: 4 lateral contacts each, plus 6 vertical contacts per 7-sphere column
    assert row["contacts_per_particle"] == pytest.approx(4 + 2 * 6 / 7, abs=0.01)


def _contacting_pairs(positions, diameters, width):
    """Index pairs (i < j) of overlapping spheres, lateral sides periodic with period ``width``."""
    y = positions.copy()
    y[:, :2] = np.mod(y[:, :2], width)
    y[:, 2] -= y[:, 2].min()
    tree = cKDTree(y, boxsize=[width, width, 3 * y[:, 2].max() + 1])
    pairs = tree.query_pairs(diameters.max(), output_type="ndarray")
    dx = y[pairs[:, 0]] - y[pairs[:, 1]]
    dx[:, :2] -= width * np.round(dx[:, :2] / width)
    reach = 0.5 * (diameters[pairs[:, 0]] + diameters[pairs[:, 1]])
    return pairs[np.einsum("ij,ij->i", dx, dx) < reach**2]


@pytest.mark.parametrize("case, edge", [("mixed", 0.0012), ("binary_mixed", 0.0008), ("pattern_mixed", 0.0012)])
def test_mixed_case_is_a_contact_dense_bed_in_scrambled_order(case, edge):
    positions, diameters, species, width = _mixed_particles(case, edge)
    pairs = _contacting_pairs(positions, diameters, width)
    n = len(diameters)
    # scrambled: partners are random gathers. The mean index distance of contacting pairs is n/3
    # for a random order; a spatially ordered set (the lattice cases) gives a few rows of a layer
    assert np.abs(pairs[:, 0] - pairs[:, 1]).mean() > 0.25 * n
    if case == "binary_mixed":  # both species, mixed through the bed (not in layers)
        assert set(np.unique(species)) == {0, 1}
        top = positions[:, 2] > np.median(positions[:, 2])
        assert 0.5 < np.mean(species[top] == 1) / np.mean(species[~top] == 1) < 2.0
    # the bench protocol (settled at rest, vibration on, timed): at least 4 closed contacts per particle
    row = measure(case, edge, "cpu", warmup=10, steps=20, settle=2.0e-4)
    assert row["particles"] == n
    layers = sum(spec["count"] for spec in LAYERS[MIXED[case]] if spec["diameter"] == D1)
    large = np.sum(diameters == D1)
    assert abs(large / (width / D1) ** 2 - layers) < 0.05 * layers, "the recipe's layers of large spheres per area"
    assert row["contacts_per_particle"] >= 4.0
    assert 2 * len(pairs) / n >= 4.0  # already in the built packing


def test_mixed_bed_is_sorted_in_memory_when_asked():
    """The mixed bed's particles are scrambled; the "sorted" variant sorts them by cell, the default
    keeps them scrambled. Listed pairs sit about N/3 apart in memory when scrambled and, sorted,
    within about one row of cell columns (1/15 of N on this box of 15 x 15 columns: measured 0.066 N)."""
    rows = {v: measure("mixed", 0.0025, "cpu", warmup=5, steps=5, settle=0.0, variant=v) for v in ("sorted", "graph")}
    assert rows["graph"]["pair_index_gap"] > 0.25  # the default: never reordered
    assert rows["sorted"]["pair_index_gap"] < 0.3 * rows["graph"]["pair_index_gap"]
    assert rows["sorted"]["contacts_per_particle"] == pytest.approx(rows["graph"]["contacts_per_particle"], rel=1e-6)


def test_reference_variant_times_the_reference_engine():
    """The "reference" variant times warpdem.reference_engine on the same settled, warmed-up layer: a finite
    rate, the layer's contacts (counted in its own full rows), one grid build a step."""
    row = measure("dense", 0.0012, "cpu", warmup=10, steps=20, settle=0.0, variant="reference")
    assert row["variant"] == "reference" and row["particles"] == 7 * 7 * 7
    assert np.isfinite(row["particle_steps_per_s"]) and row["particle_steps_per_s"] > 0
    assert row["contacts_per_particle"] == pytest.approx(4 + 2 * 6 / 7, abs=0.01)
    assert row["rebuilds"] == 20 and row["list_row_max"] <= row["capacity"]


def test_cases_default_to_their_own_box():
    """Without --edge the paper's layers run in its 2 cm box and the pattern layers in a 100 d box."""
    assert default_edge("mono") == default_edge("binary_mixed") == 0.02
    assert default_edge("pattern") == default_edge("pattern_mixed") == pytest.approx(100 * D1)
