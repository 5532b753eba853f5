"""Driver: run folder, H5MD layout, landing snapshots, resume after a kill, CLI errors."""

import dataclasses
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from warpdem.cli import main

from util import quick_mapping, write_config

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "configs" / "quickstart.yaml"


def small_config(tmp_path, **time):
    """The quickstart cell with 5 lattice layers at Gamma 2.5, 400 Hz: ~30k steps a cycle."""
    mapping = quick_mapping(5, cycles=3.0, checkpoint_every_cycles=0.5)
    mapping["time"].update(time)
    return write_config(tmp_path, mapping, "small.yaml")


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("run")
    cfg = small_config(tmp)
    assert main(["run", str(cfg), "--out", str(tmp / "out"), "--quiet"]) == 0
    return tmp / "out"


def test_h5md_layout_and_units(finished_run):
    with h5py.File(finished_run / "trajectory.h5md") as f:
        assert list(f["h5md"].attrs["version"]) == [1, 1]
        assert f["h5md/creator"].attrs["name"] == "warpdem"
        pos = f["particles/all/position"]
        n = f["particles/all/diameter"].shape[0]
        assert pos["value"].shape == (len(pos["step"]), n, 3)
        assert pos["value"].attrs["unit"] == "nm" and pos["time"].attrs["unit"] == "s"  # nm: MDAnalysis reads it
        assert f["particles/all/diameter"].attrs["unit"] == "nm"
        assert list(f["particles/all/box"].attrs["boundary"]) == [b"periodic", b"periodic", b"none"]
        np.testing.assert_allclose(f["particles/all/box/edges/value"][-1], [1.6e6, 1.6e6, 6e6])  # [nm]
        # frames: 4 phases a cycle for 3 cycles plus t = 0, plus landings; steps strictly increase
        steps = pos["step"][()]
        kind = f["observables/frame_kind/value"][()]
        assert np.all(np.diff(steps) > 0)
        assert np.count_nonzero(kind == 0) == 1 + 4 * 3
        z = pos["value"][-1, :, 2]
        assert np.all(np.isfinite(z)) and 0 < z.min() and z.max() < 6e6  # [nm]
        obs = f["observables"]
        assert obs["com_height/value"].attrs["unit"] == "m"
        assert len(obs["com_height/value"]) == 1 + 16 * 3
        assert "statistics" not in obs
        cfg = yaml.safe_load(f["parameters"].attrs["config_yaml"])
        assert cfg["vibration"]["frequency"] == 400.0
    assert (finished_run / "config.yaml").exists() and (finished_run / "log.txt").stat().st_size > 0


def test_landing_snapshots_once_per_cycle_at_first_floor_contact(finished_run):
    """The layer flies for most of a cycle and lands; a frame is taken at the first contact."""
    with h5py.File(finished_run / "trajectory.h5md") as f:
        kind = f["observables/frame_kind/value"][()]
        time_ = f["particles/all/position/time"][()]
        obs_t = f["observables/floor_clearance/time"][()]
        clearance = f["observables/floor_clearance/value"][()]
        landing_z = 1e-9 * f["particles/all/position/value"][np.flatnonzero(kind == 1), :, 2]  # nm -> m
        d = 1e-9 * f["particles/all/diameter"][()]
    landings = np.flatnonzero(kind == 1)
    cycle = time_[landings] * 400.0
    assert 2 <= len(landings) <= 3 and np.all(np.diff(cycle) > 0.5), cycle  # measured: 0.90, 2.35, 2.85
    # at a landing frame the lowest particle touches the floor (overlaps are < 1e-6 m) ...
    assert np.all(np.abs(np.min(landing_z - 0.5 * d[None, :], axis=1)) < 1e-6)
    # ... and at the observable sample before it the whole layer was in the air
    for t in time_[landings]:
        before = np.flatnonzero(obs_t < t)[-1]
        assert clearance[before] > 0, (t, clearance[before])


def _landing_polls(detector, contacts):
    """Indices of the polls the detector calls landings."""
    return [k for k, c in enumerate(contacts) if detector.update(c)]


def test_loose_grains_at_take_off_and_in_flight_are_not_landings():
    """A synthetic floor-contact series for a detector of 64 polls a cycle (min airborne 2 polls,
    refractory 32), in flights of 59 polls: the layer presses 900 contacts for a quarter cycle, leaves the floor with a trickle of grains,
    flies with a loose grain touching down now and then, and lands. Only the rise is a landing,
    at the poll where the contacts pass 5% of the peak."""
    from warpdem.operations import LandingDetector

    def cycle():
        pressed = [900] * 16
        take_off = [400, 120, 30, 5, 3, 2, 0, 0]  # the last grains leave one by one
        flight = [0] * 12 + [2, 1, 0, 0, 3] + [0] * 14  # loose grains touch the floor mid-flight
        landing = [4, 71, 658, 905]  # first touch-down, then the impact
        return pressed + take_off + flight + landing
    polls = []
    for _ in range(6):
        polls += cycle()
    found = _landing_polls(LandingDetector(polls_per_cycle=64), polls)
    period = len(cycle())
    rises = [c * period + period - 3 for c in range(6)]  # the 71-contact poll of each cycle
    assert found == rises, (found, rises)


def test_a_flight_of_over_two_cycles_is_measured_against_its_landing_not_its_loose_grains():
    """Flights near 2.3 cycles (f/4 territory): the peak of the last two cycles would be the loose
    grains of the flight itself, and a stray contact would pass 5% of it; the peak of four
    cycles is the landing's."""
    from warpdem.operations import LandingDetector

    pressed, take_off, landing = [900] * 16, [400, 120, 30, 5, 3, 0], [4, 71, 658, 905]
    flight = ([0] * 20 + [3, 2, 0, 1]) * 6 + [0] * 8  # 152 polls (2.4 cycles of 64), loose grains all along
    one = pressed + take_off + flight + landing
    found = _landing_polls(LandingDetector(polls_per_cycle=64), one * 4)
    rises = [c * len(one) + len(one) - 3 for c in range(4)]
    assert found == rises, (found, rises)


def test_landing_detector_memory_is_bounded_and_its_state_resumes_exactly():
    """Over 40 cycles the detector keeps only its four-cycle peak window; a detector rebuilt from
    its state_dict at any poll calls the same later landings as the uninterrupted one."""
    from warpdem.operations import LANDING_PEAK_CYCLES, LandingDetector

    rng = np.random.default_rng(5)
    polls = []
    for _ in range(40):  # flights of random length, loose grains in flight
        flight = [int(rng.random() < 0.1) * 3 for _ in range(int(rng.integers(20, 60)))]
        polls += [900] * 16 + [400, 120, 30, 5, 0] + flight + [4, 71, 658, 905]
    whole = LandingDetector(polls_per_cycle=64)
    found = _landing_polls(whole, polls)
    assert len(found) == 40, len(found)
    assert len(whole.history) == LANDING_PEAK_CYCLES * 64
    for cut in (10, 500, 1777):
        first = LandingDetector(polls_per_cycle=64)
        before = _landing_polls(first, polls[:cut])
        second = LandingDetector(polls_per_cycle=64)
        second.load_state_dict(first.state_dict())
        after = [cut + k for k in _landing_polls(second, polls[cut:])]
        assert before + after == found, cut


def test_resume_after_sigkill_equals_uninterrupted(tmp_path, finished_run):
    cfg = small_config(tmp_path)
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "warpdem.cli", "run", str(cfg), "--out", str(out), "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.time() + 300
    while not (out / "checkpoint.npz").exists() and time.time() < deadline:
        time.sleep(0.2)
    time.sleep(1.0)  # kill it between checkpoints, while it writes frames
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL
    with h5py.File(out / "trajectory.h5md") as f:  # complete and readable after the kill
        assert f["particles/all/position/value"].shape[0] >= 1
    assert main(["run", "--resume", str(out), "--quiet"]) == 0
    with h5py.File(out / "trajectory.h5md") as a, h5py.File(finished_run / "trajectory.h5md") as b:
        for key in ("particles/all/position/step", "observables/frame_kind/value"):
            np.testing.assert_array_equal(a[key][()], b[key][()])
        np.testing.assert_array_equal(a["particles/all/position/value"][()], b["particles/all/position/value"][()])
        np.testing.assert_array_equal(a["observables/com_height/value"][()], b["observables/com_height/value"][()])


def test_sigterm_stops_cleanly_with_a_resume_hint_and_the_run_resumes(tmp_path, finished_run):
    """A batch system's SIGTERM at the end of a job: exit status 143, the files closed, the log
    and stderr say where it stopped and how to continue, and --resume finishes the same run."""
    cfg = small_config(tmp_path)
    out = tmp_path / "terminated"
    cmd = [sys.executable, "-m", "warpdem.cli", "run", str(cfg), "--out", str(out), "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while not (out / "checkpoint.npz").exists() and time.time() < deadline:
        time.sleep(0.2)
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert "terminated (SIGTERM)" in err and f"warpdem run --resume {out}" in err
    assert "interrupted at step" in (out / "log.txt").read_text()
    assert main(["run", "--resume", str(out), "--quiet"]) == 0
    with h5py.File(out / "trajectory.h5md") as a, h5py.File(finished_run / "trajectory.h5md") as b:
        np.testing.assert_array_equal(a["particles/all/position/step"][()], b["particles/all/position/step"][()])


def test_resume_refuses_changed_physics(finished_run, capsys):
    assert main(["run", "--resume", str(finished_run), "--set", "gravity=5.0", "--quiet"]) == 1
    assert "physics config differs" in capsys.readouterr().err


@pytest.mark.parametrize(
    "content, message",
    [
        (None, "config file not found"),
        ("container: [1, 2\n", "is not valid YAML"),
        ("vibraton: {gamma: 2}\n", "did you mean 'vibration'"),
    ],
)
def test_cli_errors_are_one_line_with_exit_code_2(tmp_path, capsys, content, message):
    path = tmp_path / "c.yaml"
    if content is not None:
        path.write_text(content)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and err.count("\n") == 1


def test_check_prints_derived_quantities(capsys):
    assert main(["check", str(ROOT / "configs" / "paper_mono_g2.9_f20.yaml")]) == 0
    out = capsys.readouterr().out
    assert "107632" in out and "f* = f sqrt(h/g) 0.2137" in out and "amplitude b      1.802 mm" in out
    assert "contact time pp 3.41e-06 s, wall 3.41e-06 s" in out  # model.md: t_c = 3.4e-6 s for 0.16 mm


def test_analyze_writes_one_row_per_landing_with_units(finished_run):
    import csv
    import json

    assert main(["analyze", str(finished_run)]) == 0
    out = finished_run / "analysis"
    with h5py.File(finished_run / "trajectory.h5md") as f:
        landings = int(np.count_nonzero(f["observables/frame_kind/value"][()] == 1))
    with open(out / "landings.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:5] == ["step [1]", "time [s]", "cycle [1]", "phase [1]", "wavelength [m]"]
    assert len(rows) - 1 == landings
    with h5py.File(out / "analysis.h5") as h:
        assert h["landings/wavelength"].attrs["unit"] == "m" and len(h["landings/wavelength"]) == landings
        ext = h["landings/vertical_extension"][()]
        assert np.all(ext > 0) and np.all(ext >= h["landings/peak_to_valley"][()])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["count"] == landings and sum(summary["labels"].values()) == landings
    # 3 cycles of 4 phase frames (+ t = 0): every phase has >= 3 cycles for the temporal response
    assert len(summary["temporal_response_by_phase"]) == 4
    # landing to landing: no earlier landing for the first row, a correlation in [-1, 1] after it
    with h5py.File(out / "analysis.h5") as h:
        lag1 = h["landings/correlation_lag1"][()]
    assert np.isnan(lag1[0]) and np.all(np.abs(lag1[1:]) <= 1.0 + 1e-12)
    response = summary["temporal_response_of_landings"]
    assert (response is None) == (landings < 3)
    # --from-cycle: the summary over the landings from that cycle on, the table unchanged
    cycles = np.array([float(r[2]) for r in rows[1:]])
    assert main(["analyze", str(finished_run), "--from-cycle", "1.5"]) == 0
    later = json.loads((out / "summary.json").read_text())
    assert later["count"] == np.count_nonzero(cycles >= 1.5) < landings and later["from_cycle"] == 1.5
    with open(out / "landings.csv") as fh:
        assert list(csv.reader(fh)) == rows
    with pytest.raises(SystemExit) as bad:
        main(["analyze", str(finished_run), "--from-cycle", "-1"])
    assert bad.value.code == 2
    assert main(["analyze", str(finished_run)]) == 0  # the module's run as the other tests expect it


def test_report_is_self_contained_html_with_plots_and_renders(finished_run):
    assert main(["report", str(finished_run), "--pixels", "200"]) == 0
    page = (finished_run / "report" / "report.html").read_text()
    assert page.count('src="data:image/png;base64,') >= 4  # top, side, height, wavelength
    assert "landings analysed" in page and "http" not in page.split("<body>")[1]
    md = (finished_run / "report" / "report.md").read_text()
    for name in ("top.png", "side.png", "height.png"):
        assert f"]({name})" in md and (finished_run / "report" / name).stat().st_size > 1000


def test_statistics_series_continue_across_resume(tmp_path):
    cfg = small_config(tmp_path)
    out = tmp_path / "stats"
    assert main(["run", str(cfg), "--out", str(out), "--quiet", "--set", "statistics=true",
                 "--set", "time.cycles=1.0"]) == 0
    assert main(["run", "--resume", str(out), "--quiet", "--set", "time.cycles=1.5"]) == 0
    with h5py.File(out / "trajectory.h5md") as f:
        st = f["observables/statistics"]
        steps = st["energy_residual/step"][()]
        work = st["cumulative_input_work/value"][()]
        residual = st["energy_residual/value"][()]
        assert st["dissipated_power/value"].attrs["unit"] == "W"
    assert len(steps) == 16 * 1.5 and np.all(np.diff(steps) > 0)  # no sample lost or repeated
    assert work[-1] > 0 and abs(residual[-1]) < 0.005 * work[-1]


def test_local_order_tool_reads_a_run_folder(finished_run, tmp_path):
    """tools/local_order.py on a finished run: one row, its landings measured, every number in range."""
    import csv

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
    from local_order import main as local_order_main

    out = tmp_path / "order.csv"
    assert local_order_main([f"{finished_run}@0", "--draws", "3", "--csv", str(out), "--png", str(tmp_path / "o.png"),
                             "--cycles", str(tmp_path / "c.png")]) == 0
    (row,) = list(csv.DictReader(out.open()))
    landings = int(np.count_nonzero(h5py.File(finished_run / "trajectory.h5md")["observables/frame_kind/value"][()] == 1))
    assert int(row["fields"]) == landings > 0
    assert 0.0 <= float(row["coherence"]) <= 1.0 and 0.0 < float(row["band_fraction"]) <= 1.0
    assert row["verdict"] in ("ridges", "hexagonal", "as its spectrum")
    assert (tmp_path / "o.png").stat().st_size > 0 and (tmp_path / "c.png").stat().st_size > 0


def test_local_order_tool_skips_fields_without_a_resolved_pattern(finished_run, tmp_path, monkeypatch):
    """A layer without a pattern peaks at the grain scale: the tool skips and counts such fields
    (it stopped with a ValueError) and reads the run ``none``."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
    import local_order as tool

    from warpdem.analysis.spectrum import radial_spectrum

    def grain_scale(field):
        return dataclasses.replace(radial_spectrum(field), wavelength=2.0 * max(field.spacing))

    monkeypatch.setattr(tool, "radial_spectrum", grain_scale)
    row, example, series = tool.measure(finished_run, 0.0, draws=3)
    landings = int(np.count_nonzero(h5py.File(finished_run / "trajectory.h5md")["observables/frame_kind/value"][()] == 1))
    assert row["unresolved_fields"] == landings > 0
    assert row["fields"] == 0 and row["verdict"] == "none" and example is None and series == []
    assert math.isnan(row["wavelength_mm"])
    # every other field unresolved: the rest are measured, and no sign alternation is counted
    # across a skipped landing
    calls = []

    def every_other(field):
        calls.append(None)
        result = radial_spectrum(field)
        return result if len(calls) % 2 else dataclasses.replace(result, wavelength=float("nan"))

    monkeypatch.setattr(tool, "radial_spectrum", every_other)
    row, _, _ = tool.measure(finished_run, 0.0, draws=3)
    assert row["unresolved_fields"] == landings // 2 and row["fields"] == landings - landings // 2
    assert math.isnan(row["sign_alternation"])


def test_runs_table_reads_a_run_folder(finished_run, tmp_path):
    """tools/runs_table.py on a finished run: one row with the run's own Gamma, frequency, lattice
    seed and landings from the cycle asked for."""
    import csv

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
    from runs_table import main as runs_table_main

    from warpdem.config import load_config

    config = load_config(finished_run / "config.yaml")
    out = tmp_path / "runs.csv"
    assert runs_table_main([f"{finished_run}@1", "--csv", str(out)]) == 0
    (row,) = list(csv.DictReader(out.open()))
    assert int(row["seed [1]"]) == config.particles["seed"]
    assert float(row["frequency [Hz]"]) == pytest.approx(config.vibration.frequency)
    assert float(row["from_cycle"]) == 1.0
    with h5py.File(finished_run / "trajectory.h5md") as f:
        kind = f["observables/frame_kind/value"][()]
        cycles = f["particles/all/position/time"][()] * config.vibration.frequency
    assert int(row["landings [1]"]) == np.count_nonzero((kind == 1) & (cycles >= 1.0)) > 0
    # a table written before joins as it is (its run folder may be gone): the same table again,
    # and beside the run, two repeats of one (Gamma, f)
    again = tmp_path / "again.csv"
    assert runs_table_main(["--tables", str(out), "--csv", str(again)]) == 0
    assert again.read_text() == out.read_text()
    both = tmp_path / "both.csv"
    assert runs_table_main([f"{finished_run}@1", "--tables", str(out), "--csv", str(both)]) == 0
    assert list(csv.DictReader(both.open())) == [row, row]
    with pytest.raises(SystemExit):
        runs_table_main(["--csv", str(again)])


def test_stiffness_check_measures_a_run_folder(finished_run):
    """tools/stiffness_check.py's measure() on a finished run: its step, counts and overlaps match the
    run; compared with itself, every criterion that the sampling can resolve passes."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
    from stiffness_check import compare, measure

    m = measure(finished_run, 0.0, 0.05)
    with h5py.File(finished_run / "trajectory.h5md") as f:
        kind = f["observables/frame_kind/value"][()]
        position = f["particles/all/position"]
        dt = float(position["time"][-1] / position["step"][-1])  # the run's own step [s] (dt: auto)
    assert m["dt"] == pytest.approx(dt, rel=1e-6)
    assert m["landings"] == np.count_nonzero(kind == 1) and m["phase_frames"] == np.count_nonzero(kind == 0)
    assert m["sampling"] == pytest.approx(1.0 / 16, rel=1e-3)  # 16 observables a cycle
    assert 0 <= m["contacts_per_particle_median"] < 12 and 0 < m["overlap_max"] < 0.05  # a layer mostly in flight
    verdict = compare(m, m)
    assert verdict["same pattern"][1] and verdict["wavelength within 5%"] == ("0.000", True)
    value, passed = verdict["take-off within 0.02 T"]
    assert not passed and "unresolved" in value  # 1/16 T sampling cannot resolve 0.02 T, even against itself
