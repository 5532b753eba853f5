"""Sweeps: sweep files, point folders, executors (in-process, a 2-worker Dask cluster), robustness, results.

Tiny points: 2 lattice layers of 9 x 9 spheres of 0.16 mm in a 1.6 mm periodic cell at 400 Hz
for 0.1 cycles (about 1 s each on one core).
"""

import csv
import json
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

from warpdem.config import load_mapping
from warpdem.errors import ConfigError, ParticleInputError
from warpdem.sweep import expand, load_sweep, run_sweep
from warpdem.sweep.results import WALL_CLOCK, fit_inverse, plot_wavelength
from warpdem.sweep.worker import read_record, write_record

ROOT = Path(__file__).resolve().parents[1]

BASE = {
    "container": {"size": [1.6e-3, 1.6e-3, 6.0e-3], "periodic": [True, True], "lid": False},
    "vibration": {"gamma": 2.5, "frequency": 400.0},
    "particles": {"layers": [{"diameter": 1.6e-4, "count": 2, "species": 0}], "delta": 0.005, "jitter": 0.002,
                  "seed": 1},
    "time": {"cycles": 0.1},
    "statistics": True,
    "output": {"snapshots_per_cycle": 4, "observables_per_cycle": 16, "checkpoint_every_cycles": 0.05},
}


def sweep_file(tmp_path, name="tiny", **extra):
    data = {"name": name, "base": BASE, "axes": {"vibration.gamma": [2.0, 3.0]}, "repeats": 2,
            "points": [{"vibration.gamma": -1.0}]}  # fails validation: Gamma must be >= 0
    data.update(extra)
    data = {k: v for k, v in data.items() if v is not None}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def table(path):
    """CSV rows without the wall-clock columns, errors without their time stamps."""
    rows = list(csv.DictReader(open(path)))
    for r in rows:
        for c in list(r):
            if c.split(" ")[0].removesuffix("_mean").removesuffix("_std") in WALL_CLOCK:
                del r[c]
        if "error" in r:
            r["error"] = r["error"].split(" ", 1)[-1]
    return rows


# ---------------------------------------------------------------- sweep files
def test_sweep_file_expands_axes_ranges_points_repeats_and_f_star():
    sweep = expand({"base": BASE, "axes": {"vibration.gamma": {"start": 2.0, "stop": 3.0, "step": 0.5},
                                           "f_star": {"start": 1.0, "stop": 2.0, "num": 2}},
                    "points": [{"vibration.gamma": 4.0, "vibration.frequency": 100.0}], "seeds": [3, 4]})
    assert len(sweep.points) == (3 * 2 + 1) * 2
    names = [p.name for p in sweep.points]
    assert names[0] == "gamma-2__f_star-1__seed-3" and "gamma-4__frequency-100__seed-4" in names
    p = sweep.points[7]  # gamma 2.5, f* 2, seed 4 (the last axis and the seed vary fastest)
    assert p.params == {"vibration.gamma": 2.5, "f_star": 2.0} and p.seed == 4
    h = 2 * 1.6e-4
    assert p.mapping["vibration"]["frequency"] == pytest.approx(2.0 * math.sqrt(9.81 / h), rel=1e-12)
    assert p.mapping["particles"]["seed"] == 4 and p.mapping["seed"] == 4 and p.mapping["name"] == p.name
    assert BASE["particles"]["seed"] == 1  # the base is not modified
    assert sweep.axes == ["vibration.gamma", "f_star", "vibration.frequency"]
    log = expand({"base": BASE, "axes": {"vibration.frequency": {"start": 100, "stop": 400, "num": 3, "log": True}}})
    assert [p.params["vibration.frequency"] for p in log.points] == pytest.approx([100.0, 200.0, 400.0])


def test_chain_expands_up_then_down_per_other_axis_and_seed():
    sweep = expand({"base": BASE, "axes": {"vibration.gamma": [3.0, 2.0, 4.0], "vibration.frequency": [300.0, 400.0]},
                    "chain": {"axis": "vibration.gamma", "direction": "up_down"}})
    chain0 = [p for p in sweep.points if p.chain[0] == 0]
    assert [p.params["vibration.gamma"] for p in chain0] == [2.0, 3.0, 4.0, 3.0, 2.0]
    assert [p.branch for p in chain0] == ["up", "up", "up", "down", "down"]
    assert chain0[0].previous is None and all(b.previous == a.name for a, b in zip(chain0, chain0[1:]))
    assert len(sweep.points) == 10 and {p.params["vibration.frequency"] for p in chain0} == {300.0}


@pytest.mark.parametrize("data, message", [
    ({"axes": {"vibration.gama": [1.0]}},
     "sweep.axes.vibration.gama: 'vibration.gama' is not a config key (did you mean 'vibration.gamma'?)"),
    ({"axis": {}}, "unknown key 'axis' (did you mean 'axes'?)"),
    ({"axes": {"vibration.gamma": {"start": 1.0}}},
     "sweep.axes.vibration.gamma: a range needs start and stop (missing stop)"),
    ({"axes": {"vibration.gamma": {"start": 1.0, "stop": 2.0}}}, "exactly one of num (points) or step"),
    ({"repeats": 0}, "sweep.repeats: must be an integer in [1, 10000]"),
    ({"axes": {"f_star": [0.3]}, "base": {**BASE, "particles": {"file": "x.npz"}}}, "f_star needs particles.layers"),
    ({"axes": {"vibration.gamma": [1.0]}, "chain": "vibration.frequency"},
     "sweep.chain.axis: 'vibration.frequency' is not one of the axes"),
    ({"axes": {"vibration.gamma": [1.0, 1.0]}}, "two points have the same parameters"),
    ({"analysis": []}, "sweep.analysis: must be a mapping (frames, from_cycle)"),
    ({"analysis": {"from_cycles": 3}}, "sweep.analysis.from_cycles: not an analysis setting (frames, from_cycle)"),
    ({"analysis": {"from_cycle": -1}}, "sweep.analysis.from_cycle: from_cycle must be a number of drive cycles >= 0"),
])
def test_bad_sweep_files_give_one_line_errors_naming_the_key(data, message):
    with pytest.raises(ConfigError) as err:
        expand({"base": BASE, **data})
    assert message in str(err.value) and "\n" not in str(err.value)


def test_sweep_file_base_path_is_relative_to_the_sweep_file(tmp_path):
    (tmp_path / "configs").mkdir()
    (tmp_path / "configs" / "base.yaml").write_text(yaml.safe_dump(BASE))
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({"base": "configs/base.yaml", "set": {"time.cycles": 0.2},
                                                     "axes": {"vibration.gamma": [2.0]}}))
    sweep = load_sweep(tmp_path / "s.yaml")
    assert sweep.name == "s" and sweep.points[0].mapping["time"]["cycles"] == 0.2


def test_configs_sweeps_expand():
    """The shipped sweeps: the mono pattern map (>= 30 points), the Fig. 5 scans, the nine cases."""
    mono = load_sweep(ROOT / "configs" / "sweeps" / "mono_pattern_map.yaml")
    assert len(mono.points) >= 30
    f_star = [p.mapping["vibration"]["frequency"] * math.sqrt(7 * 1.6e-4 / 9.81) for p in mono.points]
    assert min(f_star) == pytest.approx(0.2) and max(f_star) == pytest.approx(1.0)
    fig5 = load_sweep(ROOT / "configs" / "sweeps" / "fig5_wavelength_scans.yaml")
    assert {p.mapping["vibration"]["gamma"] for p in fig5.points} == {2.9, 4.0, 6.0}
    nine = load_sweep(ROOT / "configs" / "sweeps" / "paper_nine_cases.yaml")
    assert len(nine.points) == 9
    for p in nine.points:
        species = len(p.mapping["particles"]["layers"])
        kind = {1: "mono", 2: "binary", 3: "ternary"}[species]
        g, f = p.mapping["vibration"]["gamma"], p.mapping["vibration"]["frequency"]
        paper = load_mapping(ROOT / "configs" / f"paper_{kind}_g{g:g}_f{f:g}.yaml")  # 8e-05 as a number
        paper.pop("name")
        assert {k: v for k, v in p.mapping.items() if k != "name"} == paper and p.name == f"{kind}_g{g:g}_f{f:g}"


@pytest.mark.parametrize("path", sorted((ROOT / "configs" / "sweeps").glob("*.yaml")), ids=lambda p: p.name)
def test_every_shipped_sweep_expands_to_valid_configs(path):
    """Each sweep file loads, and each of its points is a config the engine accepts (f* resolved
    to a frequency, the axis value set)."""
    from warpdem.config import SimulationConfig

    sweep = load_sweep(path)
    assert sweep.points
    for p in sweep.points:
        config = SimulationConfig.from_mapping(p.mapping)
        assert config.vibration.frequency > 0, p.name


# ---------------------------------------------------------------- runs
@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """The same sweep on a 2-worker local Dask cluster and in this process."""
    from warpdem.sweep.executors import local_cpu

    tmp = tmp_path_factory.mktemp("sweep")
    sweep = load_sweep(sweep_file(tmp))
    cluster, client = local_cpu(2, dashboard=None)
    try:
        on_cluster = run_sweep(sweep, tmp / "cluster", client=client, device="cpu", quiet=True)
        killed = _sweep_with_a_worker_killed(tmp, client)
        # warpdem sweep --scheduler ADDRESS: a continuation chain on the existing scheduler
        from warpdem.cli import main

        chain = sweep_file(tmp, name="chain", axes={"vibration.gamma": [2.0, 3.0]}, repeats=None, points=None,
                           chain={"axis": "vibration.gamma", "direction": "up"})
        code = main(["-q", "sweep", str(chain), "--scheduler", cluster.scheduler_address, "--out", str(tmp / "chain"),
                     "--device", "cpu"])
    finally:
        client.close()
        cluster.close()
    in_process = run_sweep(sweep, tmp / "inprocess", device="cpu", quiet=True)
    return {"sweep": sweep, "cluster": on_cluster, "inprocess": in_process, "killed": killed,
            "chain": (code, tmp / "chain")}


def _sweep_with_a_worker_killed(tmp, client):
    """A second sweep on the cluster; the worker of the first point to checkpoint is killed (SIGKILL)."""
    import threading

    path = sweep_file(tmp, name="wk", axes={"vibration.gamma": [2.0, 3.0]}, repeats=None, points=None,
                      set={"time.cycles": 0.2})
    out = tmp / "worker_killed"
    victim = {}
    stop = threading.Event()

    def killer():
        while not stop.is_set() and not victim:
            for n in ("gamma-2", "gamma-3"):
                record = read_record(out / "points" / n) or {}
                if record.get("status") == "running" and (out / "points" / n / "checkpoint.npz").exists():
                    victim.update(name=n, pid=record["provenance"]["pid"])
                    os.kill(victim["pid"], signal.SIGKILL)
                    break
            time.sleep(0.01)

    thread = threading.Thread(target=killer, daemon=True)
    thread.start()
    try:
        result = run_sweep(load_sweep(path), out, client=client, device="cpu", quiet=True)
    finally:
        stop.set()
        thread.join()
    return {"result": result, "victim": victim, "folder": out}


def test_two_worker_cluster_runs_the_sweep_end_to_end(swept):
    res = swept["cluster"]
    out = res.folder
    assert (res.finished, res.failed) == (4, 2)
    for name in ("results.csv", "results_aggregated.csv", "results.h5", "sweep.yaml", "plan.json", "fits.json"):
        assert (out / name).stat().st_size > 0, name
    for png in ("pattern_map.png", "wavelength_vs_frequency.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and (out / png).stat().st_size > 10_000
    rows = {r["name"]: r for r in csv.DictReader(open(out / "results.csv"))}
    ok = rows["gamma-3__seed-2"]
    assert ok["status"] == "finished" and float(ok["gamma [1]"]) == pytest.approx(3.0)
    assert float(ok["frequency [Hz]"]) == 400.0
    assert float(ok["f_star [1]"]) == pytest.approx(400 * math.sqrt(3.2e-4 / 9.81))
    assert int(ok["steps [1]"]) > 3000 and float(ok["dissipated_power_peak [W]"]) > 0
    # each point is an ordinary run folder, analysed, with its provenance
    folder = out / "points" / "gamma-3__seed-2"
    for name in ("config.yaml", "trajectory.h5md", "checkpoint.npz", "analysis/summary.json", "final_state.npz"):
        assert (folder / name).exists(), name
    record = read_record(folder)
    prov = record["provenance"]
    assert prov["device"] == "cpu" and prov["seed"] == 2 and prov["particles_seed"] == 2
    assert prov["warpdem_version"] and prov["warp_version"] and len(prov["physics_hash"]) == 64
    workers = {read_record(p)["provenance"]["dask_worker"] for p in (out / "points").iterdir()}
    assert len(workers) == 2 and None not in workers  # both workers ran points
    # repeats aggregated: one row per Gamma, two repeats each
    agg = {r["vibration.gamma"]: r for r in csv.DictReader(open(out / "results_aggregated.csv"))}
    assert agg["3.0"]["repeats"] == "2" and agg["3.0"]["finished"] == "2" and agg["-1.0"]["failed"] == "2"
    assert sum(int(c.split(":")[1]) for c in agg["3.0"]["label_counts"].split(";")) == 2
    seeds = [rows[f"gamma-3__seed-{s}"] for s in (1, 2)]
    peaks = [float(r["dissipated_power_peak [W]"]) for r in seeds]
    assert peaks[0] != peaks[1]  # the seeds jitter the lattice differently
    assert float(agg["3.0"]["dissipated_power_peak_mean [W]"]) == pytest.approx(np.mean(peaks), rel=1e-12)
    assert float(agg["3.0"]["dissipated_power_peak_std [W]"]) == pytest.approx(np.std(peaks, ddof=1), rel=1e-9)
    with h5py.File(out / "results.h5") as h:
        np.testing.assert_array_equal(h["points/gamma"][()], [float(r["gamma [1]"]) for r in rows.values()])
        assert h["points/wavelength"].attrs["unit"] == "m" and len(h["aggregated/repeats"]) == 3


def test_a_point_failing_validation_is_recorded_failed_while_the_rest_complete(swept):
    out = swept["cluster"].folder
    rows = {r["name"]: r for r in csv.DictReader(open(out / "results.csv"))}
    bad = rows["gamma--1__seed-1"]
    assert bad["status"] == "failed" and "ConfigError: 'vibration.gamma' = -1.0 is out of range" in bad["error"]
    record = read_record(out / "points" / "gamma--1__seed-1")
    assert record["status"] == "failed" and record["attempts"] == 1  # a config error is not retried
    assert [r["status"] for n, r in rows.items() if not n.startswith("gamma--1")] == ["finished"] * 4


def test_in_process_and_cluster_give_identical_tables(swept):
    a, b = swept["cluster"].folder, swept["inprocess"].folder
    assert table(a / "results.csv") == table(b / "results.csv")
    assert table(a / "results_aggregated.csv") == table(b / "results_aggregated.csv")
    assert "wall_time_mean [s]" not in table(a / "results_aggregated.csv")[0]
    with h5py.File(a / "results.h5") as ha, h5py.File(b / "results.h5") as hb:
        for name in ("gamma", "wavelength", "collision_frequency_peak", "dissipated_power_peak", "steps"):
            np.testing.assert_array_equal(ha[f"points/{name}"][()], hb[f"points/{name}"][()])
    # bitwise: the final states of the same point
    for p in ("gamma-2__seed-1", "gamma-3__seed-2"):
        with np.load(a / "points" / p / "final_state.npz") as x, np.load(b / "points" / p / "final_state.npz") as y:
            np.testing.assert_array_equal(x["positions"], y["positions"])


def test_rerun_skips_finished_points_and_refuses_a_changed_sweep(swept, tmp_path):
    out = swept["inprocess"].folder
    before = {p.name: (p / "point.json").read_bytes() for p in (out / "points").iterdir()
              if read_record(p)["status"] == "finished"}
    again = run_sweep(swept["sweep"], out, device="cpu", quiet=True)
    assert again.skipped == 4 and again.finished == 4
    assert {n: (out / "points" / n / "point.json").read_bytes() for n in before} == before
    changed = load_sweep(sweep_file(tmp_path, set={"time.cycles": 0.2}))
    with pytest.raises(ConfigError, match="holds a point of another sweep"):
        run_sweep(changed, out, device="cpu", quiet=True)


def test_a_killed_worker_s_point_is_rescheduled_and_resumes_from_its_checkpoint(swept):
    killed = swept["killed"]
    victim = killed["victim"]
    assert victim, "no worker was killed: the points finished before a checkpoint was seen"
    assert killed["result"].finished == 2 and killed["result"].failed == 0
    record = read_record(killed["folder"] / "points" / victim["name"])
    assert record["status"] == "finished" and record["resumed"] is True
    assert record["provenance"]["pid"] != victim["pid"]  # finished by another worker process
    assert "resumed at step" in (killed["folder"] / "points" / victim["name"] / "config.yaml").read_text()


def test_a_point_that_ran_to_its_end_but_lost_its_record_is_only_analysed(swept):
    out = swept["inprocess"].folder
    folder = out / "points" / "gamma-2__seed-2"
    with np.load(folder / "final_state.npz") as z:
        final = {k: z[k] for k in z.files}
    config_before = (folder / "config.yaml").read_text()
    (folder / "point.json").unlink()
    (folder / "final_state.npz").unlink()
    again = run_sweep(swept["sweep"], out, device="cpu", quiet=True)
    record = read_record(folder)
    assert again.finished == 4 and record["status"] == "finished" and record["resumed"] is False
    assert (folder / "config.yaml").read_text() == config_before  # not run again
    with np.load(folder / "final_state.npz") as z:  # rebuilt from the end checkpoint and the trajectory
        for k in ("positions", "velocities", "angular_velocities", "diameters", "species"):
            np.testing.assert_array_equal(z[k], final[k])
    assert table(out / "results.csv") == table(swept["cluster"].folder / "results.csv")


def test_changed_analysis_settings_reanalyse_a_finished_point_without_running_it_again(tmp_path):
    """A sweep file whose analysis.from_cycle changes: the rerun analyses the finished point again
    (its summary now over the frames from that cycle on) and leaves its run alone."""
    def point(from_cycle):
        return load_sweep(sweep_file(tmp_path, name="settle", axes={"vibration.gamma": [2.0]}, repeats=None,
                                     points=None, set={"output.snapshots_per_cycle": 40, "output.observables_per_cycle": 64},
                                     analysis={"frames": "phase", "from_cycle": from_cycle}))

    out = tmp_path / "out"
    first = run_sweep(point(0), out, device="cpu", quiet=True)
    folder = out / "points" / "gamma-2"
    record = read_record(folder)
    assert first.finished == 1 and record["analysis"] == {"frames": "phase", "from_cycle": 0.0}
    every = record["row"]["landings"]
    assert every >= 4, every  # phase frames at 0, 0.025, ... cycles
    run_bytes = {name: (folder / name).read_bytes() for name in ("trajectory.h5md", "config.yaml", "checkpoint.npz")}

    later = run_sweep(point(0.05), out, device="cpu", quiet=True)
    record = read_record(folder)
    summary = json.loads((folder / "analysis" / "summary.json").read_text())
    assert later.skipped == 0 and later.finished == 1 and record["analysis"]["from_cycle"] == 0.05
    assert summary["from_cycle"] == 0.05 and summary["count"] + summary["frames_before"] == every
    assert 0 < record["row"]["landings"] == summary["count"] < every
    assert {name: (folder / name).read_bytes() for name in run_bytes} == run_bytes  # not run again
    with open(folder / "analysis" / "landings.csv") as fh:
        assert sum(1 for _ in fh) - 1 == every  # the table keeps every frame
    assert run_sweep(point(0.05), out, device="cpu", quiet=True).skipped == 1
    # a record from before the analysis settings were kept is analysed again, once
    record.pop("analysis")
    write_record(folder, record)
    assert run_sweep(point(0.05), out, device="cpu", quiet=True).skipped == 0
    assert read_record(folder)["analysis"]["from_cycle"] == 0.05


def test_a_point_analysed_by_an_older_analysis_revision_is_analysed_again_not_run(tmp_path, monkeypatch):
    """An analysis fix raises warpdem.analysis.revision.REVISION: the same sweep command then
    re-analyses the finished point (its run untouched) once, and skips it after that."""
    import warpdem.analysis.revision as revision

    spec = load_sweep(sweep_file(tmp_path, name="revision", axes={"vibration.gamma": [2.0]}, repeats=None,
                                 points=None, analysis={"frames": "landing", "from_cycle": 0.0}))
    out = tmp_path / "out"
    assert run_sweep(spec, out, device="cpu", quiet=True).finished == 1
    folder = out / "points" / "gamma-2"
    record = read_record(folder)
    assert record["analysis_revision"] == revision.REVISION and "reanalysed_at" not in record
    run_bytes = {name: (folder / name).read_bytes() for name in ("trajectory.h5md", "config.yaml", "checkpoint.npz")}
    assert run_sweep(spec, out, device="cpu", quiet=True).skipped == 1

    monkeypatch.setattr(revision, "REVISION", revision.REVISION + 1)
    again = run_sweep(spec, out, device="cpu", quiet=True)
    record = read_record(folder)
    assert again.skipped == 0 and again.finished == 1
    assert record["analysis_revision"] == revision.REVISION and "reanalysed_at" in record
    assert {name: (folder / name).read_bytes() for name in run_bytes} == run_bytes  # not run again
    assert run_sweep(spec, out, device="cpu", quiet=True).skipped == 1
    # a record from before revisions were kept counts as revision 1
    monkeypatch.undo()
    record.pop("analysis_revision")
    write_record(folder, record)
    assert revision.REVISION > 1 and run_sweep(spec, out, device="cpu", quiet=True).skipped == 0


def test_a_failing_reanalysis_keeps_the_point_finished_with_its_earlier_row(tmp_path, monkeypatch):
    import warpdem.analysis.run as analysis_run

    def point(from_cycle):
        return load_sweep(sweep_file(tmp_path, name="keep", axes={"vibration.gamma": [2.0]}, repeats=None,
                                     points=None, analysis={"frames": "landing", "from_cycle": from_cycle}))

    out = tmp_path / "out"
    assert run_sweep(point(0), out, device="cpu", quiet=True).finished == 1
    folder = out / "points" / "gamma-2"
    before = read_record(folder)

    def broken(*args, **kwargs):
        raise OSError("frames archived")

    monkeypatch.setattr(analysis_run, "analyze_run", broken)
    again = run_sweep(point(0.05), out, device="cpu", quiet=True)
    record = read_record(folder)
    assert again.finished == 1 and again.failed == 0 and record["status"] == "finished"
    assert record["row"] == before["row"] and record["analysis"] == before["analysis"]
    assert "OSError: frames archived" in record["reanalysis_error"]
    monkeypatch.undo()
    run_sweep(point(0.05), out, device="cpu", quiet=True)  # the next rerun tries again, and succeeds
    record = read_record(folder)
    assert record["analysis"]["from_cycle"] == 0.05 and "reanalysis_error" not in record


def test_killing_the_driver_loses_no_finished_point_and_the_rerun_resumes(tmp_path):
    path = sweep_file(tmp_path, name="kill", axes={"vibration.gamma": [2.0, 2.5, 3.0]}, repeats=None, points=None,
                      set={"time.cycles": 0.2})
    out = tmp_path / "out"
    driver = subprocess.Popen([sys.executable, "-m", "warpdem.cli", "-q", "sweep", str(path), "--out", str(out),
                               "--device", "cpu"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    names = ["gamma-2", "gamma-2.5", "gamma-3"]
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline and driver.poll() is None:
            records = {n: read_record(out / "points" / n) or {} for n in names}
            done = [n for n in names if records[n].get("status") == "finished"]
            busy = [n for n in names if records[n].get("status") == "running"
                    and (out / "points" / n / "checkpoint.npz").exists()]
            if done and busy:
                break
            time.sleep(0.01)
        assert driver.poll() is None, driver.stderr.read().decode()[-2000:]
        os.kill(driver.pid, signal.SIGKILL)  # the driver and, in-process, the point it runs
        driver.wait()
    finally:
        if driver.poll() is None:
            driver.kill()
    finished = {n: (out / "points" / n / "point.json").read_bytes() for n in done}
    from warpdem.cli import main

    assert main(["-q", "sweep", str(path), "--out", str(out), "--device", "cpu"]) == 0
    for n in names:
        assert read_record(out / "points" / n)["status"] == "finished"
    assert {n: (out / "points" / n / "point.json").read_bytes() for n in done} == finished  # not redone
    resumed = read_record(out / "points" / busy[0])
    assert resumed["resumed"] is True
    assert "resumed at step" in (out / "points" / busy[0] / "config.yaml").read_text()
    assert len(list(csv.DictReader(open(out / "results.csv")))) == 3


def test_a_failing_point_is_retried_then_recorded(tmp_path, monkeypatch):
    import warpdem.sweep.worker as worker

    real = worker._run_folder
    calls = []

    def flaky(folder, config, device):
        calls.append(folder.name)
        if folder.name == "gamma-2" and calls.count("gamma-2") == 1:
            raise RuntimeError("transient trouble")
        if folder.name == "gamma-3":
            raise RuntimeError("always broken")
        return real(folder, config, device)

    monkeypatch.setattr(worker, "_run_folder", flaky)
    path = sweep_file(tmp_path, name="retry", axes={"vibration.gamma": [2.0, 3.0]}, repeats=None, points=None,
                      retries=2)
    res = run_sweep(load_sweep(path), tmp_path / "out", device="cpu", quiet=True)
    assert (res.finished, res.failed) == (1, 1)
    ok = read_record(tmp_path / "out" / "points" / "gamma-2")
    assert ok["status"] == "finished" and ok["attempts"] == 2 and "transient trouble" in ok["errors"][0]
    bad = read_record(tmp_path / "out" / "points" / "gamma-3")
    assert bad["status"] == "failed" and bad["attempts"] == 3 and len(bad["errors"]) == 3
    assert all("RuntimeError: always broken" in e for e in bad["errors"])


def test_continuation_chain_starts_each_point_from_the_previous_final_state(tmp_path):
    from warpdem.h5md import Trajectory

    path = sweep_file(tmp_path, name="chain", axes={"vibration.gamma": [2.0, 3.0]}, repeats=None, points=None,
                      chain="vibration.gamma")
    res = run_sweep(load_sweep(path), tmp_path / "out", device="cpu", quiet=True)
    names = ["chain0-00-up__gamma-2", "chain0-01-up__gamma-3", "chain0-02-down__gamma-2"]
    assert res.finished == 3 and [r["name"] for r in res.rows] == names
    assert [r["branch"] for r in res.rows] == ["up", "up", "down"]
    for prev, cur in zip(names, names[1:]):
        folder = tmp_path / "out" / "points" / cur
        config = yaml.safe_load((folder / "config.yaml").read_text())
        assert config["particles"] == {"file": str(folder / "initial_state.npz")}
        record = read_record(folder)
        assert record["continuation"]["from"] == prev and 0 <= record["continuation"]["max_shift"] < 1e-7
        with np.load(tmp_path / "out" / "points" / prev / "final_state.npz") as a, \
                np.load(folder / "initial_state.npz") as b:
            np.testing.assert_allclose(b["positions"], a["positions"], rtol=0, atol=1e-7)
            np.testing.assert_array_equal(b["velocities"], a["velocities"])
            with Trajectory(folder) as traj:  # the point's first frame is that state
                np.testing.assert_allclose(traj.positions[0], b["positions"], rtol=0, atol=2e-9)


def test_a_chain_on_an_existing_scheduler_runs_its_points_in_order(swept):
    code, out = swept["chain"]
    assert code == 0
    first, second = (read_record(out / "points" / n) for n in ("chain0-00-up__gamma-2", "chain0-01-up__gamma-3"))
    assert first["status"] == second["status"] == "finished"
    assert second["continuation"]["from"] == "chain0-00-up__gamma-2"
    assert second["started_at"] >= first["finished_at"]  # the Dask dependency: after its predecessor
    assert first["provenance"]["dask_worker"] and second["provenance"]["dask_worker"]


def test_overlaps_of_a_final_state_are_separated_to_within_the_particle_file_tolerance():
    from warpdem.config import SimulationConfig
    from warpdem.sweep.continuation import separate_overlaps
    from warpdem.validation import validate_particles

    config = SimulationConfig.from_mapping(BASE)
    d = np.full(4, 1.6e-4)
    x = np.array([[4e-4, 4e-4, 8e-5 - 2e-8],               # 2e-8 m into the floor
                  [8e-4, 8e-4, 3e-4], [8e-4, 8e-4 + 1.6e-4 - 1e-8, 3e-4],   # a pair 1e-8 m deep
                  [1.6e-3 - 5e-5, 1e-3, 3e-4]])             # resting clear, near the periodic edge
    with pytest.raises(ParticleInputError):
        validate_particles(config, positions=x, diameters=d, velocities=0 * x, angular_velocities=0 * x, species=None)
    y, shift = separate_overlaps(x, d, config.box)
    validate_particles(config, positions=y, diameters=d, velocities=0 * x, angular_velocities=0 * x, species=None)
    assert shift == pytest.approx(2e-8 - 2.5e-7 * 8e-5, rel=1e-6)  # the floor overlap less what the tolerance leaves
    np.testing.assert_allclose(np.linalg.norm(y[1] - y[2]), 1.6e-4 * (1 - 2.5e-7), rtol=0, atol=1e-13)
    np.testing.assert_array_equal(y[3], x[3])  # untouched
    np.testing.assert_allclose(y[1] + y[2], x[1] + x[2], atol=1e-15)  # pushed apart symmetrically


# ---------------------------------------------------------------- executors, fits, CLI
def test_slurm_job_script_asks_one_gpu_one_thread_and_retires_before_the_walltime():
    from warpdem.sweep.executors import job_script

    script = job_script({"queue": "gpu", "account": "proj42", "walltime": "02:00:00", "memory": "64GB", "cores": 8,
                         "job_script_prologue": ["module load cuda"]})
    lines = script.splitlines()
    for wanted in ("#SBATCH -p gpu", "#SBATCH -A proj42", "#SBATCH -t 02:00:00", "#SBATCH --gres=gpu:1",
                   "#SBATCH --cpus-per-task=8", "module load cuda"):
        assert wanted in lines, wanted
    worker = next(line for line in lines if "dask_worker" in line or "dask-worker" in line)
    assert "--nthreads 1 " in worker and worker.count("--nthreads") == 1
    assert "--lifetime 6900s" in worker  # 2 h minus 5 min: the point checkpoints and resumes elsewhere


def test_local_gpu_workers_are_pinned_one_gpu_each():
    """Without dask-cuda: a SpecCluster, worker i with CUDA_VISIBLE_DEVICES=i and one thread (no GPU needed)."""
    from warpdem.sweep.executors import gpu_worker_specs, local_gpu

    specs = gpu_worker_specs(3)
    assert [s["options"]["env"]["CUDA_VISIBLE_DEVICES"] for s in specs.values()] == ["0", "1", "2"]
    pytest.importorskip("distributed")
    try:
        import dask_cuda  # noqa: F401
        pytest.skip("dask-cuda is installed: LocalCUDACluster needs GPUs")
    except ImportError:
        pass
    cluster, client = local_gpu(2, dashboard=None)
    try:
        seen = client.run(lambda: os.environ.get("CUDA_VISIBLE_DEVICES"))
        assert sorted(seen.values()) == ["0", "1"] and set(client.nthreads().values()) == {1}
    finally:
        client.close()
        cluster.close()


def test_inverse_frequency_fit_and_wavelength_figure(tmp_path):
    f = np.array([20.0, 30.0, 40.0, 60.0])
    lam = 0.12 / f * (1 + np.array([0.01, -0.01, 0.005, 0.0]))
    c, n, rms = fit_inverse(f, np.append(lam[:-1], np.nan))
    assert n == 3 and c == pytest.approx(0.12, rel=0.01) and rms < 1e-4
    assert fit_inverse(f, lam * 0 + 0.12 / f)[0] == pytest.approx(0.12, rel=1e-12)
    agg = [{"gamma_mean": g, "frequency_mean": ff, "wavelength_mean": c0 / ff, "wavelength_std": math.nan,
            "amplitude_mean": 4e-3 / ff, "amplitude_std": 1e-5, "layer_depth_mean": 1.12e-3,
            "f_star_mean": ff * math.sqrt(1.12e-3 / 9.81), "label": "squares"} for g, c0 in ((2.9, 0.1), (4.0, 0.15))
           for ff in f]
    # a point without a pattern (its wavelength from a minority of frames, here the box) is drawn, not fitted
    agg.append({**agg[0], "frequency_mean": 50.0, "wavelength_mean": 0.0128, "amplitude_mean": 1e-3,
                "label": "disordered"})
    fits = plot_wavelength(agg, tmp_path / "w.png", tmp_path / "fits.json")
    assert fits["4"]["c"] == pytest.approx(0.15, rel=1e-12) and fits["2.9"]["points"] == 4
    assert fits["2.9"]["c"] == pytest.approx(0.1, rel=1e-12)
    assert fits["2.9"]["excluded"] == [{"frequency": 50.0, "label": "disordered"}] and fits["4"]["excluded"] == []
    assert fits["2.9"]["amplitude_c"] == pytest.approx(4e-3, rel=1e-12) and fits["2.9"]["amplitude_points"] == 4
    assert json.loads((tmp_path / "fits.json").read_text())["2.9"]["c"] == pytest.approx(0.1)
    assert (tmp_path / "w.png").stat().st_size > 10_000


def test_cli_dry_run_lists_the_points(tmp_path, capsys):
    from warpdem.cli import main

    assert main(["sweep", str(sweep_file(tmp_path)), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "sweep tiny: 6 points, axes vibration.gamma" in out and "gamma-2__seed-1" in out
    assert main(["sweep", str(tmp_path / "missing.yaml")]) == 2
    assert "sweep file not found" in capsys.readouterr().err


def test_report_of_a_sweep_folder_has_both_figures_the_table_and_the_failures(swept):
    from warpdem.cli import main

    out = swept["cluster"].folder
    assert main(["-q", "report", str(out)]) == 0
    page = (out / "report" / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 2 and "gamma--1__seed-1" in page and "out of range" in page
    md = (out / "report" / "report.md").read_text()
    assert "4 finished, 2 failed" in md and "![Pattern map" in md and (out / "report" / "pattern_map.png").exists()
    assert "| 3 | - | 2 | 2 | 0 |" in md  # Gamma 3: two repeats, both finished


def test_cycle_peak_skips_the_first_cycle_and_takes_the_median_of_the_cycles_peaks():
    from warpdem.sweep.results import cycle_maxima, cycle_peak, temporal_majority, whole_cycles_end

    f = 40.0
    t = np.arange(1, 4.5 * 32 + 1) / (32 * f)  # 4.5 cycles, 32 samples a cycle, each at its interval's end
    v = np.ones_like(t)
    v[3] = 100.0                               # the initial drop, cycle 0
    v[32 + 5], v[64 + 7], v[96 + 1] = 3.0, 5.0, 4.0   # peaks of the whole cycles 1-3
    v[-1] = 50.0                               # the partial last cycle is left out
    v[31] = 60.0                               # the interval that ends at cycle 1 belongs to cycle 0
    assert cycle_peak(t, v, f) == 4.0
    # a run that ends at a cycle's end: its last cycle is whole, whether the last sample's time is
    # a rounding error before or after the end
    for late in (-1e-9, 0.0, 1e-9):
        whole = np.arange(1, 4 * 32 + 1) / (32 * f)
        whole[-1] += late / f
        assert len(cycle_maxima(whole, np.ones_like(whole), f, 0)) == 4
        assert whole_cycles_end(whole, f) == 4
    # t runs to cycle 4.5; t[:-16] ends at cycle 4 exactly, t[:-17] one sample (1/32 cycle) short of it
    assert whole_cycles_end(t, f) == 4 and whole_cycles_end(t[:-16], f) == 4 and whole_cycles_end(t[:-17], f) == 3
    assert whole_cycles_end([], f) == 0
    assert cycle_peak(t[:80], v[:80], f) == 100.0  # under two whole cycles after the first: the largest sample
    # a series that starts late: the cycles before its first sample are left out, and so is a cycle
    # it covers only in part (here cycle 1 from its middle on)
    assert cycle_maxima(t[64:], v[64:], f, 1).tolist() == [5.0, 4.0]  # cycles 2 and 3
    assert cycle_maxima(t[48:], v[48:], f, 1).tolist() == [5.0, 4.0]
    assert cycle_maxima(t[32:], v[32:], f, 1).tolist() == [3.0, 5.0, 4.0]  # cycle 1 from its start
    with pytest.raises(ValueError, match="starts in drive cycle 1, after the start of cycle 1"):
        cycle_maxima(t[48:], v[48:], f, 1, contiguous=True)
    # a gap (cycle 2 missing): left out, or refused where windows of several cycles would shift
    gap = (t < 2 / f) | (t > 3 / f)
    assert cycle_maxima(t[gap], v[gap], f, 1).tolist() == [3.0, 4.0]
    with pytest.raises(ValueError, match="no sample in drive cycle 2"):
        cycle_maxima(t[gap], v[gap], f, 1, contiguous=True)
    assert cycle_maxima(t, v, f, 1, contiguous=True).tolist() == [3.0, 5.0, 4.0]
    sparse = np.arange(1, 9) * 1.5 / f  # samples sparser than one a cycle
    with pytest.raises(ValueError, match="no sample in drive cycle 1"):
        cycle_maxima(sparse, np.ones_like(sparse), f, 1, contiguous=True)
    assert cycle_peak(t, v, f, first=2) == 4.5  # cycles 2 and 3 only
    from warpdem.sweep.results import peak_cycles_from
    assert [peak_cycles_from(c) for c in (0.0, 0.5, 1.0, 4.0, 4.2)] == [1, 1, 1, 4, 5]
    assert temporal_majority({"0.0": {"label": "none"}, "0.5": {"label": "none"}, "0.75": {"label": "f/2"}}) == "f/2"
    assert temporal_majority({"0.0": {"label": "none"}}) == "none" and temporal_majority({}) == "none"


def test_a_point_without_phase_frames_takes_the_landings_temporal_response():
    from warpdem.sweep.results import temporal_label

    landings = {"lag1": -0.9, "lag2": 0.9, "lag4": 0.9, "label": "f/2", "frames": 30}
    assert temporal_label({"temporal_response_by_phase": {}, "temporal_response_of_landings": landings}) == "f/2"
    by_phase = {"0.5": {"label": "f"}}
    assert temporal_label({"temporal_response_by_phase": by_phase, "temporal_response_of_landings": landings}) == "f"
    assert temporal_label({"temporal_response_by_phase": {}, "temporal_response_of_landings": None}) == "none"
    assert temporal_label({}) == "none"  # summaries written before the landings' response existed
