"""tools/paper_statistics.py (issue 15 part 4): the collision and dissipation peaks of layers with
statistics against a reference, and the species' heights at the last landing."""

import csv
import sys
from pathlib import Path

import numpy as np
import pytest

from warpdem.cli import main
from warpdem.h5md import Trajectory
from warpdem.sweep.results import cycle_maxima

from util import D, quick_mapping, write_config

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
import paper_statistics  # noqa: E402


@pytest.fixture(scope="module")
def layers(tmp_path_factory):
    """A mono layer (2 x 81 spheres of 0.16 mm) and a stratified binary one (81 large spheres
    under 2 x 361 of half the size) in the quickstart cell, soft (E = 1e6 Pa), 2.1 cycles at
    Gamma 2.5, 400 Hz, with statistics."""
    tmp = tmp_path_factory.mktemp("paper_statistics")
    runs = {}
    for name, recipe in (("mono", [{"diameter": D, "count": 2, "species": 0}]),
                         ("binary", [{"diameter": D, "count": 1, "species": 0},
                                     {"diameter": D / 2, "count": 2, "species": 1}])):
        m = quick_mapping(2, cycles=2.1, name=name, observables_per_cycle=64, checkpoint_every_cycles=1.0)
        m["particles"]["layers"] = recipe
        m["statistics"] = True
        m.setdefault("materials", {})["particle"] = {"density": 8770.0, "youngs_modulus": 1.0e6, "poisson_ratio": 0.3}
        assert main(["run", str(write_config(tmp, m, f"{name}.yaml")), "--out", str(tmp / name), "--quiet"]) == 0
        runs[name] = tmp / name
    return runs


def test_peaks_deltas_and_species_heights(layers, tmp_path):
    out = tmp_path / "peaks.csv"
    assert paper_statistics.main([str(layers["mono"]), str(layers["binary"]), "--from-cycle", "0", "--csv", str(out),
                                  "--png", str(tmp_path / "p.png")]) == 0
    mono, binary = list(csv.DictReader(out.open()))
    assert int(mono["particles"]) == 162 and int(binary["particles"]) == 81 + 2 * 361
    assert float(mono["collision_delta_pct"]) == 0.0 and float(mono["power_delta_pct"]) == 0.0
    for row, run in ((mono, layers["mono"]), (binary, layers["binary"])):
        with Trajectory(run) as traj:
            _, t, v, _ = traj.observable("statistics/pair_collision_frequency")
        maxima = cycle_maxima(t, v, 400.0, 0)
        assert len(maxima) == int(row["cycles"]) == 2
        peak = float(row["collision_peak_per_s"])
        assert peak == pytest.approx(np.median(maxima), rel=1e-5)
        assert float(row["collision_peak_min"]) <= peak <= float(row["collision_peak_max"])
        assert float(row["collision_peak_per_particle_per_s"]) == pytest.approx(peak / int(row["particles"]), rel=1e-5)
        assert float(row["power_peak_w"]) > 0
    delta = 100 * (float(binary["collision_peak_per_s"]) / float(mono["collision_peak_per_s"]) - 1)
    assert float(binary["collision_delta_pct"]) == pytest.approx(delta, abs=1e-3)
    # the binary layer starts stratified, small grains on top: after two cycles they are still
    # higher on average, and the mixing index is well short of a random mixture's 1
    heights = dict(item.split(":") for item in binary["com_height_mm_by_species"].split())
    assert float(heights["1"]) > float(heights["0"]) > 0
    assert -0.1 < float(binary["lacey_index"]) < 0.8
    assert (tmp_path / "p.png").stat().st_size > 0


def test_a_run_without_statistics_is_refused(layers, tmp_path):
    m = quick_mapping(2, cycles=0.05, name="plain")
    assert main(["run", str(write_config(tmp_path, m)), "--out", str(tmp_path / "plain"), "--quiet"]) == 0
    with pytest.raises(ValueError, match="statistics: true"):
        paper_statistics.main([str(layers["mono"]), str(tmp_path / "plain"), "--from-cycle", "0"])
