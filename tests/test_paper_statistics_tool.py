"""tools/paper_statistics.py (issue 15 part 4): the collision and dissipation peaks of layers with
statistics against a reference, and the species' heights at the last landing."""

import csv
import sys
from pathlib import Path

import numpy as np
import pytest

from warpdem.cli import main
from warpdem.h5md import Trajectory

from util import D, quick_mapping, write_config

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
import paper_statistics  # noqa: E402


@pytest.fixture(scope="module")
def layers(tmp_path_factory):
    """A mono layer (2 x 81 spheres of 0.16 mm) and a stratified ternary one (the paper's order
    and species ids: 81 spheres of 0.16 mm, species 0, under 169 of 0.12 mm, species 2, under 361
    of 0.08 mm, species 1) in the quickstart cell, soft (E = 1e6 Pa), 4.1 cycles at Gamma 2.5,
    400 Hz, with statistics."""
    tmp = tmp_path_factory.mktemp("paper_statistics")
    runs = {}
    for name, recipe in (("mono", [{"diameter": D, "count": 2, "species": 0}]),
                         ("ternary", [{"diameter": D, "count": 1, "species": 0},
                                      {"diameter": 0.75 * D, "count": 1, "species": 2},
                                      {"diameter": D / 2, "count": 1, "species": 1}])):
        m = quick_mapping(2, cycles=4.1, name=name, observables_per_cycle=64, checkpoint_every_cycles=1.0)
        m["particles"]["layers"] = recipe
        m["statistics"] = True
        m.setdefault("materials", {})["particle"] = {"density": 8770.0, "youngs_modulus": 1.0e6, "poisson_ratio": 0.3}
        assert main(["run", str(write_config(tmp, m, f"{name}.yaml")), "--out", str(tmp / name), "--quiet"]) == 0
        runs[name] = tmp / name
    return runs


def test_peaks_deltas_and_species_heights(layers, tmp_path, monkeypatch):
    out = tmp_path / "peaks.csv"
    assert paper_statistics.main([str(layers["mono"]), str(layers["ternary"]), "--from-cycle", "0", "--csv", str(out),
                                  "--png", str(tmp_path / "p.png")]) == 0
    mono, ternary = list(csv.DictReader(out.open()))
    assert int(mono["particles"]) == 162 and int(ternary["particles"]) == 81 + 169 + 361
    assert float(mono["collision_delta_pct"]) == 0.0 and float(mono["power_delta_pct"]) == 0.0
    for row, run in ((mono, layers["mono"]), (ternary, layers["ternary"])):
        with Trajectory(run) as traj:
            _, t, v, _ = traj.observable("statistics/pair_collision_frequency")
        # cycles 1-3 are whole and counted (--from-cycle 0 still leaves out cycle 0, the drop; 4 is
        # partial); a sample (its time: its interval's end) belongs to the cycle of its interval's midpoint
        cycle = np.floor((t - 0.5 * np.median(np.diff(t))) * 400.0)
        maxima = [v[cycle == c].max() for c in (1, 2, 3)]
        assert int(row["windows"]) == 3 and int(row["window"]) == 1 and row["until_cycle"] == ""
        peak = float(row["collision_peak_per_s"])
        assert peak == pytest.approx(np.median(maxima), rel=1e-5) and peak > 0
        assert float(row["collision_peak_min"]) == pytest.approx(min(maxima), rel=1e-5)
        assert float(row["collision_peak_per_particle_per_s"]) == pytest.approx(peak / int(row["particles"]), rel=1e-5)
        assert float(row["power_peak_w"]) > 0
    delta = 100 * (float(ternary["collision_delta_pct"]) / 100 + 1) * float(mono["collision_peak_per_s"])
    assert delta == pytest.approx(float(ternary["collision_peak_per_s"]) * 100, rel=1e-4)
    # species by diameter, whatever their ids; the layer starts stratified, the smaller grains
    # higher: after three cycles their mean heights still rank by size, and it is far from mixed
    sizes = {k: float(v) for k, v in (item.split(":") for item in ternary["species_mm"].split())}
    assert sizes == pytest.approx({"0": 0.16, "1": 0.08, "2": 0.12})
    heights = {k: float(v) for k, v in (item.split(":") for item in ternary["com_height_mm_by_species"].split())}
    assert heights["1"] > heights["2"] > heights["0"] > 0
    assert -0.1 < float(ternary["lacey_index"]) < 0.8
    assert float(ternary["last_landing_cycle"]) > 1.0
    # lofted spheres: at Gamma 2.5 the layers hold together at their landings (none above 3 h);
    # the share is the median over the landings counted, recomputed here from the frames
    depths = {"mono": 2 * D, "ternary": 2.25 * D}
    heights, species_of = {}, {}
    for name in depths:
        with Trajectory(layers[name]) as traj:
            kind, time = np.asarray(traj.kind), np.asarray(traj.time)
            frames = [i for i in np.flatnonzero(kind == 1) if 1.0 <= time[i] * 400.0 < 4.0]  # whole cycles 1-3
            heights[name] = [np.asarray(traj.positions[i])[:, 2] for i in frames]
            species_of[name] = np.asarray(traj.species)
    for row, name in ((mono, "mono"), (ternary, "ternary")):
        shares = [np.mean(z > 3.0 * depths[name]) for z in heights[name]]
        assert int(row["landings_counted"]) == len(heights[name]) >= 1
        assert float(row["lofted_pct"]) == pytest.approx(100 * np.median(shares), abs=1e-9) and float(row["lofted_pct"]) < 1.0
    assert sorted(item.split(":")[0] for item in ternary["lofted_pct_by_species"].split()) == ["0", "1", "2"]
    # at half a depth the upper half of the layer counts: each species' share, recomputed
    monkeypatch.setattr(paper_statistics, "LOFT_DEPTHS", 0.5)
    for name, depth in depths.items():
        row, _ = paper_statistics.measure(layers[name], 0.0)
        z, species = heights[name], species_of[name]
        assert row["lofted_pct"] == pytest.approx(100 * np.median([np.mean(h > 0.5 * depth) for h in z]), abs=1e-9)
        assert 10 < row["lofted_pct"] < 90  # about the upper half
        by_species = {k: float(v) for k, v in (item.split(":") for item in row["lofted_pct_by_species"].split())}
        for k in np.unique(species):
            expected = 100 * np.median([np.mean(h[species == k] > 0.5 * depth) for h in z])
            assert by_species[str(k)] == pytest.approx(expected, abs=0.06)  # printed to 0.1
    assert by_species["1"] > 90 and by_species["0"] < 10  # ternary: the small grains on top, the large ones at the floor
    # the most compact frame of each whole cycle: its share at half a depth, the median over the
    # cycles, recomputed from every frame of the cycle (frames fall on steps, so one at a cycle's
    # start may sit a step before it). --until-cycle 3 reads the run as if it had ended at cycle 3:
    # cycles 1-2, their landings, and the last landing before cycle 3; until 2 leaves one cycle
    for name, depth in depths.items():
        with Trajectory(layers[name]) as traj:
            c, kind = np.asarray(traj.time) * 400.0, np.asarray(traj.kind)
            smallest = [min(np.mean(np.asarray(traj.positions[i])[:, 2] > 0.5 * depth)
                            for i in np.flatnonzero((c >= k - 1e-3) & (c < k + 1 - 1e-3))) for k in (1, 2, 3)]
            landed = c[(kind == 1) & (c >= 1.0) & (c < 3.0)]
            _, t, v, _ = traj.observable("statistics/pair_collision_frequency")
        row, _ = paper_statistics.measure(layers[name], 0.0)
        assert row["compact_cycles"] == 3
        assert row["compact_lofted_pct"] == pytest.approx(100 * np.median(smallest), abs=1e-9)
        cut, _ = paper_statistics.measure(layers[name], 0.0, until_cycle=3)
        cycle = np.floor((t - 0.5 * np.median(np.diff(t))) * 400.0)
        assert cut["windows"] == 2 and cut["until_cycle"] == 3
        assert cut["collision_peak_per_s"] == pytest.approx(np.median([v[cycle == k].max() for k in (1, 2)]), rel=1e-6)
        assert cut["compact_cycles"] == 2
        assert cut["compact_lofted_pct"] == pytest.approx(100 * np.median(smallest[:2]), abs=1e-9)
        assert cut["landings_counted"] == len(landed) >= 1 and cut["last_landing_cycle"] == pytest.approx(landed[-1])
        assert row["landings_counted"] > cut["landings_counted"] or name == "mono"  # the ternary layer lands in cycle 3 too
        with pytest.raises(ValueError, match="fewer than two whole windows of 1 cycles from cycle 1 on before cycle 2"):
            paper_statistics.measure(layers[name], 0.0, until_cycle=2)
    with pytest.raises(ValueError, match="fewer than two whole windows of 2 cycles"):  # cycles 1-3: one window
        paper_statistics.main([str(layers["mono"]), str(layers["ternary"]), "--from-cycle", "0", "--window", "2"])
    assert paper_statistics.window_maxima([1.0, 5.0, 2.0, 4.0, 9.0], 2).tolist() == [5.0, 4.0]
    assert paper_statistics.window_maxima([1.0, 5.0, 2.0], 1).tolist() == [1.0, 5.0, 2.0]
    assert (tmp_path / "p.png").stat().st_size > 0


def test_a_run_without_statistics_is_refused(layers, tmp_path):
    m = quick_mapping(2, cycles=0.05, name="plain")
    assert main(["run", str(write_config(tmp_path, m)), "--out", str(tmp_path / "plain"), "--quiet"]) == 0
    with pytest.raises(ValueError, match="statistics: true"):
        paper_statistics.main([str(layers["mono"]), str(tmp_path / "plain"), "--from-cycle", "0"])


def test_frame_cycles_and_the_most_compact_frame():
    # frames a step (0.01 cycle here) or less before a cycle's start open that cycle; later ones do not
    index = paper_statistics.frame_cycles([0.0, 0.5, 0.995, 1.25, 1.98, 1.9999, 2.5, 3.0], 0.01)
    assert index.tolist() == [0, 0, 1, 1, 1, 2, 2, 3]
    shares = [0.9, 0.5, 0.4, 0.1, 0.3, 0.2, 0.6, 0.7]
    # cycle 1: frames 0.995-1.98 (smallest 0.1); cycle 2: 0.2; cycle 3 not counted (end 3)
    assert paper_statistics.compact_share(shares, index, 1, 3) == [0.1, 0.2]
    assert paper_statistics.compact_share(shares, index, 2, 5) == [0.2, 0.7]  # cycle 4 has no frame
    assert paper_statistics.compact_share(shares, index, 3, 3) == []
