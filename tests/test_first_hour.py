"""What a new user meets in the first hour: configs as people write them, one-line errors for bad
input with nothing written, a locked run folder, resume that records what ran, CLI flags."""

import logging
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import warpdem
from warpdem import ConfigError
from warpdem.cli import main
from warpdem.config import load_config, schema_markdown
from warpdem.rundir import CONFIG_HEADER, FolderLock, history_of

from util import quick_mapping, write_config

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "configs" / "quickstart.yaml"


def tiny_config(tmp_path, name="tiny.yaml", cycles=0.3, **output):
    """162 spheres (2 lattice layers of 9 x 9) at 400 Hz: about 10k steps a cycle."""
    return write_config(tmp_path, quick_mapping(2, cycles=cycles, **output), name)


def one_line_error(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    err = [line for line in err if not line.startswith("Warp CUDA warning")]
    assert len(err) == 1 and err[0].startswith("warpdem: error: "), err
    assert "Traceback" not in err[0]
    return err[0]


# ------------------------------------------------------------------ configs as people write them
@pytest.mark.parametrize("path", sorted([*(ROOT / "configs").glob("*.yaml"), *(ROOT / "configs" / "studies").glob("*.yaml")]), ids=lambda p: p.name)
def test_every_shipped_config_passes_check(path, capsys):
    assert main(["check", str(path)]) == 0, capsys.readouterr().err
    assert f"config {path}: valid" in capsys.readouterr().out


@pytest.mark.parametrize("key, text, value", [
    ("time.dt", "8e-5", 8e-5), ("materials.particle.youngs_modulus", "1e8", 1e8),
    ("materials.particle.youngs_modulus", "1.0e+8", 1e8), ("time.dt", "2E-4", 2e-4),
    ("vibration.phase", "-3e2", -300.0), ("time.dt", ".5e-3", 5e-4)])
def test_exponent_numbers_read_as_floats_in_files_and_set(tmp_path, key, text, value):
    section, *middle, leaf = key.split(".")
    inner = f"{{{leaf}: {text}}}"
    for part in reversed(middle):
        inner = f"{{{part}: {inner}}}"
    cfg = tmp_path / "c.yaml"
    cfg.write_text(f"{section}: {inner}\n")

    def get(config):
        node = {"time": config.time, "vibration": config.vibration,
                "materials": {"particle": config.particle_material}}[section]
        for part in middle:
            node = node[part]
        return getattr(node, leaf)

    got = get(load_config(cfg))
    assert isinstance(got, float) and got == pytest.approx(value, rel=1e-15)
    (tmp_path / "empty.yaml").write_text("{}\n")
    assert get(load_config(tmp_path / "empty.yaml", [f"{key}={text}"])) == got


def test_duplicate_keys_are_rejected(tmp_path):
    cfg = tmp_path / "dup.yaml"
    cfg.write_text("vibration:\n  gamma: 2.0\n  frequency: 20.0\n  gamma: 4.0\n")
    with pytest.raises(ConfigError, match=r"duplicate key 'gamma' at line 4 \(first given at line 2\)"):
        load_config(cfg)


def test_docs_config_table_is_generated_from_the_schema():
    text = (ROOT / "docs" / "config.md").read_text()
    begin = "<!-- begin generated key table: python tools/make_config_docs.py -->\n"
    table = text.split(begin, 1)[1].split("<!-- end generated key table -->", 1)[0]
    assert table == schema_markdown(), "docs/config.md is stale: run python tools/make_config_docs.py"
    assert "| `output.velocities` | false |" in table  # the documented default is the code's


# ------------------------------------------------------------------ bad input: one line, nothing written
BAD_CONFIGS = {
    "device_tpu": "device: 'tpu:0'\n",
    "digits_400": "gravity: " + "9" * 400 + "\n",
    "nested_5000": "gravity: " + "[" * 5000 + "]" * 5000 + "\n",
    "count_1e12": "particles: {layers: [{diameter: 1.6e-4, count: 1000000000000}]}\n",
    "count_2_63": "particles: {layers: [{diameter: 1.6e-4, count: 9223372036854775808}]}\n",
    "gamma_1e400": "vibration: {gamma: 1e400, frequency: 20}\n",
    "frequency_1e-300": "vibration: {gamma: 2, frequency: 1e-300}\n",
    "frequency_1e300": "vibration: {gamma: 2, frequency: 1e300}\n",
    "box_2_63": "container: {size: [9223372036854775808, 0.02, 0.12]}\n",
    "box_1e12": "container: {size: [1.0e12, 1.0e12, 0.12]}\n",
    "density_1.8e308": "materials: {particle: {density: 1.8e308}}\n",
    "density_1e300": "materials: {particle: {density: 1e300}}\n",
    "poisson_5": "materials: {particle: {poisson_ratio: 5.0}}\n",
    "name_escapes": "name: ../../x\n",
    "duplicate": "gravity: 9.81\ngravity: 1.0\n",
    "tiny_spheres": "container: {size: [10.0, 10.0, 0.12]}\nparticles: {layers: [{diameter: 1.0e-6, count: 1}]}\n",
    "not_a_mapping": "- 1\n- 2\n",
    "observables_below_frames": "output: {observables_per_cycle: 1, snapshots_per_cycle: 8}\n",
    "dt_1e-300": "time: {dt: 1.0e-300, cycles: 3}\n",
    "dt_longer_than_run": "time: {dt: 1.0, cycles: 3}\n",
    "jitter_above_delta": "particles: {layers: [{diameter: 1.6e-4, count: 7}], delta: 0.005, jitter: 0.25}\n",
    "box_narrower_than_sphere": "container: {size: [1.0e-4, 1.0e-4, 1.0e-3]}\n",
    "layers_above_box": "container: {size: [1.6e-3, 1.6e-3, 2.0e-4]}\n",
}


@pytest.mark.parametrize("name", sorted(BAD_CONFIGS))
def test_bad_configs_give_one_line_and_write_nothing(tmp_path, capsys, name):
    base = yaml.safe_load(QUICK.read_text())
    text = BAD_CONFIGS[name]
    extra = yaml.safe_load(text) if name not in ("digits_400", "nested_5000", "duplicate", "gamma_1e400") else None
    if isinstance(extra, dict):  # merge into a runnable config, so that only the bad key is wrong
        for key, value in extra.items():
            base[key] = {**base[key], **value} if isinstance(value, dict) and isinstance(base.get(key), dict) \
                else value
        text = yaml.safe_dump(base)
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(text)
    assert main(["check", str(cfg)]) == 2
    one_line_error(capsys)
    out = tmp_path / "out"
    assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 2
    one_line_error(capsys)
    assert not out.exists(), "a rejected run leaves no folder behind"


def test_binary_file_as_config(tmp_path, capsys):
    cfg = tmp_path / "binary.yaml"
    cfg.write_bytes(bytes(range(256)) * 4)
    assert main(["check", str(cfg)]) == 2
    assert "binary file" in one_line_error(capsys)


def test_particle_file_of_strings(tmp_path, capsys):
    np.savez(tmp_path / "p.npz", positions=np.array([["a", "b", "c"]]), diameters=np.array(["1e-4"]))
    cfg = tmp_path / "c.yaml"
    cfg.write_text("container: {size: [0.001, 0.001, 0.002]}\nparticles: {file: p.npz}\ntime: {duration: 1.0e-5}\n")
    assert main(["check", str(cfg)]) == 2
    assert "holds <U" in one_line_error(capsys)


def test_missing_run_length_is_caught_by_check_and_run_writes_nothing(tmp_path, capsys):
    mapping = yaml.safe_load(QUICK.read_text())
    del mapping["time"]
    cfg = tmp_path / "nolength.yaml"
    cfg.write_text(yaml.safe_dump(mapping))
    assert main(["check", str(cfg)]) == 2
    assert "no run length" in one_line_error(capsys)
    out = tmp_path / "out"
    out.mkdir()
    assert main(["run", str(cfg), "--out", str(out)]) == 2
    one_line_error(capsys)
    assert list(out.iterdir()) == [], "a run that does not start leaves nothing (not even its lock)"


def test_gpu_config_without_gpu_suggests_cpu_with_an_estimate(tmp_path, capsys):
    import warp as wp

    if wp.is_cuda_available():
        pytest.skip("this machine has a GPU")
    cfg = tiny_config(tmp_path)
    assert main(["run", str(cfg), "--out", str(tmp_path / "out"), "--device", "cuda:0"]) == 2
    line = one_line_error(capsys)
    assert "no CUDA GPU" in line and "--device cpu" in line and "estimated" in line
    assert not (tmp_path / "out").exists()
    assert main(["check", str(cfg), "--device", "cuda:0"]) == 0  # a config for another machine is valid
    assert "not here" in capsys.readouterr().out


def test_analyze_names_the_missing_run_folder(tmp_path, capsys):
    missing = tmp_path / "nonexistent"
    assert main(["analyze", str(missing)]) == 2
    line = one_line_error(capsys)
    assert f"run folder not found: {missing}" in line and "analysis" not in line.split(str(missing))[1]


# ------------------------------------------------------------------ CLI flags
def test_version(capsys):
    from warpdem import __version__

    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0 and capsys.readouterr().out.strip() == f"warpdem {__version__}"


@pytest.mark.parametrize("argv", [["--quiet", "check", "{cfg}"], ["check", "{cfg}", "--quiet"],
                                  ["-q", "check", "{cfg}"], ["--debug", "check", "{cfg}", "-q"]])
def test_flags_before_and_after_the_subcommand(tmp_path, argv):
    from warpdem.cli import _parser

    args = _parser().parse_args([a.format(cfg=tmp_path) for a in argv])
    assert args.quiet is True and args.debug is ("--debug" in argv)


# ------------------------------------------------------------------ runs: lock, restart, resume, progress
@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("first_hour")
    cfg = tiny_config(tmp)
    out = tmp / "out"
    assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 0
    return cfg, out


def test_quiet_run_prints_no_info_lines(tmp_path, capfd):
    cfg = tiny_config(tmp_path, cycles=0.05)
    assert main(["--quiet", "run", str(cfg), "--out", str(tmp_path / "q")]) == 0
    err = capfd.readouterr().err
    assert "%" not in err and "run tiny" not in err and "finished" not in err, err
    log_text = (tmp_path / "q" / "log.txt").read_text()
    assert "finished" in log_text and "%" in log_text  # the log file still gets INFO and progress


def test_progress_off_a_terminal_starts_at_once_and_comes_every_few_percent(tmp_path, caplog):
    # no output event between the start and the end: progress must still come every few percent
    cfg = tiny_config(tmp_path, cycles=0.2, checkpoint_every_cycles=0, observables_per_cycle=1,
                      snapshots_per_cycle=0, landing_snapshots=False)
    with caplog.at_level(logging.INFO, logger="warpdem"):
        assert main(["run", str(cfg), "--out", str(tmp_path / "p")]) == 0
    percents = [float(r.getMessage().split("%")[0]) for r in caplog.records if "particle-steps/s" in r.getMessage()]
    assert percents[0] == 0.0, "a first line at once"
    assert percents[-1] == 100.0
    assert len(percents) >= 6 and max(np.diff(percents)) <= 15.0, percents


def test_second_writer_is_refused(finished, capsys):
    cfg, out = finished
    lock = FolderLock(out)  # another run holds the folder
    try:
        assert main(["run", "--resume", str(out), "--set", "time.cycles=0.4", "--quiet"]) == 1
        assert "in use by another warpdem run" in one_line_error(capsys)
        assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 1
        assert "in use" in one_line_error(capsys)
    finally:
        lock.release()


def test_run_killed_before_first_checkpoint_restarts_with_the_same_command(tmp_path, capsys):
    cfg = tiny_config(tmp_path, cycles=0.05)
    out = tmp_path / "killed"
    (out / "frames").mkdir(parents=True)  # what a run killed before its first checkpoint leaves
    (out / "frames" / "segment_0000.h5").write_bytes(b"partial")
    (out / "config.yaml").write_text(CONFIG_HEADER + "name: tiny\n")
    (out / "log.txt").write_text("old log\n")
    assert main(["run", "--resume", str(out)]) == 1
    line = one_line_error(capsys)
    assert "cannot be resumed" in line and f"warpdem run CONFIG --out {out}" in line
    assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 0
    assert "old log" not in (out / "log.txt").read_text()


def test_resume_records_the_config_that_ran_with_its_history(finished, tmp_path, capsys):
    import shutil

    import h5py

    cfg, done = finished
    out = tmp_path / "resumed"
    shutil.copytree(done, out)
    assert main(["run", "--resume", str(out), "--set", "time.cycles=0.4", "--quiet"]) == 0
    text = (out / "config.yaml").read_text()
    assert yaml.safe_load(text)["time"]["cycles"] == 0.4
    history = history_of(text)
    assert len(history) == 2 and "started at step 0" in history[0]
    assert "resumed at step" in history[1] and "--set time.cycles=0.4" in history[1]
    trajectory = next(p for p in out.iterdir() if p.name.startswith("trajectory.h5"))
    with h5py.File(trajectory) as f:
        assert yaml.safe_load(f["parameters"].attrs["config_yaml"])["time"]["cycles"] == 0.4
    capsys.readouterr()
    assert main(["run", "--resume", str(out)]) == 2  # finished: nothing to run, and no 133 %
    assert "nothing to run" in one_line_error(capsys)


def test_truncated_checkpoint_and_damaged_config_on_resume(finished, tmp_path, capsys):
    import shutil

    cfg, done = finished
    for damage in ("checkpoint", "config", "config_binary"):
        out = tmp_path / damage
        shutil.copytree(done, out)
        if damage == "checkpoint":
            data = (out / "checkpoint.npz").read_bytes()
            (out / "checkpoint.npz").write_bytes(data[: len(data) // 2])
        elif damage == "config":
            (out / "config.yaml").write_text("time: {cycles: [unclosed\n")
        else:
            (out / "config.yaml").write_bytes(b"\xff\xfe\x00garbage")
        code = main(["run", "--resume", str(out), "--set", "time.cycles=0.4", "--quiet"])
        assert code in (1, 2), damage
        one_line_error(capsys)


def test_render_and_report_without_pyvista(finished, monkeypatch, capsys):
    _, out = finished
    monkeypatch.setitem(sys.modules, "pyvista", None)  # import pyvista now raises ImportError
    assert main(["render", str(out)]) == 2
    line = one_line_error(capsys)
    assert "pyvista" in line and "'render' extra" in line and ".[render]" in line
    assert main(["report", str(out)]) == 0
    report = (out / "report" / "report.md").read_text()
    assert "height.png" in report and "top.png" not in report  # plots without renders


def test_headless_render_prints_no_vtk_display_warning(finished, capfd):
    pytest.importorskip("pyvista")
    _, out = finished
    capfd.readouterr()
    assert main(["render", str(out), "--pixels", "64"]) == 0
    captured = capfd.readouterr()
    assert "bad X server" not in captured.err and "vtkXOpenGLRenderWindow" not in captured.err, captured.err
    assert list((out / "renders").glob("*_top.png"))


def test_check_prints_the_time_step_the_run_uses(tmp_path, capsys):
    """check and Simulation size dt by one rule (small hysteretic e shortens it)."""
    import warpdem

    mapping = yaml.safe_load(QUICK.read_text())
    mapping["interactions"] = {"particle_particle": {"restitution": 0.1}}
    cfg = tmp_path / "low_e.yaml"
    cfg.write_text(yaml.safe_dump(mapping))
    assert main(["check", str(cfg)]) == 0
    line = next(l for l in capsys.readouterr().out.splitlines() if l.startswith("time step dt"))
    sim = warpdem.Simulation(load_config(cfg), device="cpu")
    assert float(line.split()[3]) == pytest.approx(sim.dt, rel=1e-3)
    assert sim.dt == pytest.approx(0.02 * sim.contact_time * 0.1 / 0.5, rel=1e-12)


def test_a_folder_of_other_files_is_never_cleared(tmp_path, capsys):
    """--out on a folder whose config.yaml, log.txt or frames/ no warpdem run wrote: refused, files intact."""
    cfg = tiny_config(tmp_path, cycles=0.05)
    out = tmp_path / "project"
    (out / "frames").mkdir(parents=True)
    (out / "frames" / "data.txt").write_text("my data")
    (out / "config.yaml").write_text(cfg.read_text())  # the user's own config, no warpdem header
    (out / "log.txt").write_text("my notes")
    assert main(["run", str(out / "config.yaml"), "--out", str(out), "--quiet"]) == 1
    assert "no warpdem run wrote" in one_line_error(capsys)
    assert (out / "frames" / "data.txt").read_text() == "my data" and (out / "log.txt").read_text() == "my notes"
    assert sorted(p.name for p in out.iterdir()) == ["config.yaml", "frames", "log.txt"]


def test_out_that_is_a_file_and_out_with_resume(tmp_path, capsys):
    cfg = tiny_config(tmp_path, cycles=0.05)
    (tmp_path / "afile").write_text("x")
    assert main(["run", str(cfg), "--out", str(tmp_path / "afile")]) == 2
    assert "is a file, not a folder" in one_line_error(capsys)
    with pytest.raises(SystemExit):
        main(["run", "--resume", str(tmp_path), "--out", str(tmp_path / "x")])
    assert "--out does not apply to --resume" in capsys.readouterr().err


def test_rejected_run_removes_the_folders_it_created(tmp_path, capsys):
    mapping = yaml.safe_load(QUICK.read_text())
    del mapping["time"]
    cfg = tmp_path / "nolength.yaml"
    cfg.write_text(yaml.safe_dump(mapping))
    assert main(["run", str(cfg), "--out", str(tmp_path / "a" / "b" / "c")]) == 2
    assert not (tmp_path / "a").exists()


def test_bench_takes_the_global_flags_anywhere(monkeypatch):
    import warpdem.bench

    seen = []
    monkeypatch.setattr(warpdem.bench, "main", lambda args: seen.append(list(args)))
    for argv in (["--quiet", "bench", "--device", "cpu"], ["bench", "--device", "cpu", "-q"], ["--debug", "bench"]):
        assert main(argv) == 0
    assert seen == [["--device", "cpu"], ["--device", "cpu"], []]


def test_interrupt_gives_one_line_and_the_resume_command(tmp_path, capsys, monkeypatch):
    from warpdem import driver

    cfg = tiny_config(tmp_path, cycles=0.3)
    real = driver.Simulation.step

    def interrupted(self, n=1):  # Ctrl-C after the first checkpoint
        if self.steps > 0.15 * self.config.vibration.period / self.dt:
            raise KeyboardInterrupt
        return real(self, n)

    monkeypatch.setattr(driver.Simulation, "step", interrupted)
    out = tmp_path / "ctrl_c"
    assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 130
    err = [l for l in capsys.readouterr().err.splitlines() if not l.startswith("Warp CUDA warning")]
    assert err == [f"warpdem: interrupted; continue from the last checkpoint with: warpdem run --resume {out}"]
    assert "interrupted at step" in (out / "log.txt").read_text()
    monkeypatch.setattr(driver.Simulation, "step", real)
    assert main(["run", "--resume", str(out), "--quiet"]) == 0


def test_config_yaml_records_the_device_that_ran(tmp_path):
    cfg = tiny_config(tmp_path, cycles=0.05)
    text = cfg.read_text().replace("device: null", "device: cuda:0")
    cfg.write_text(text if "device: cuda:0" in text else text + "device: cuda:0\n")
    out = tmp_path / "r"
    assert main(["run", str(cfg), "--out", str(out), "--device", "cpu", "--quiet"]) == 0
    written = (out / "config.yaml").read_text()
    assert yaml.safe_load(written)["device"] == "cpu" and " on cpu" in history_of(written)[0]


@pytest.mark.parametrize("where", ["host", "gpu"])
def test_memory_beyond_the_machine_is_refused_before_allocation(tmp_path, capsys, monkeypatch, where):
    import warpdem.budget as budget

    cfg = tiny_config(tmp_path)
    if where == "host":  # a machine with 1 MiB available: the ~1 MiB run does not fit
        monkeypatch.setattr(budget, "host_available_bytes", lambda: 2**18)
    else:  # a GPU with 256 KiB free
        monkeypatch.setattr(budget, "device_free_bytes", lambda device: 2**18)
    assert main(["check", str(cfg)]) == 2
    line = one_line_error(capsys)
    assert ("GiB available" if where == "host" else "MiB free") in line
    assert main(["run", str(cfg), "--out", str(tmp_path / "out")]) == 2
    one_line_error(capsys)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("kind", ["empty", "npy", "text"])
def test_bad_particle_files_give_one_line(tmp_path, capsys, kind):
    path = tmp_path / "p.npz"
    if kind == "empty":
        np.savez(path, positions=np.zeros((0, 3)), diameters=np.zeros(0))
    elif kind == "npy":
        with open(path, "wb") as fh:
            np.save(fh, np.zeros((3, 3)))
    else:
        path.write_text("positions: 1 2 3\n")
    cfg = tmp_path / "c.yaml"
    cfg.write_text("container: {size: [0.001, 0.001, 0.002]}\nparticles: {file: p.npz}\ntime: {duration: 1.0e-5}\n")
    assert main(["check", str(cfg)]) == 2
    line = one_line_error(capsys)
    assert {"empty": "holds no particles", "npy": "single array (.npy)", "text": "is not a .npz"}[kind] in line


def test_yaml_12_integers_and_null_as_not_given(tmp_path):
    from warpdem.yaml_loader import parse_yaml

    assert parse_yaml("a: 010\nb: 1:30\nc: 0x10\nd: 0o17\ne: 1_000\n", "t") == \
        {"a": 10, "b": "1:30", "c": 16, "d": 15, "e": "1_000"}
    np.savez(tmp_path / "p.npz", positions=[[5e-4, 5e-4, 1e-4]], diameters=[1.6e-4])
    cfg = tiny_config(tmp_path)
    config = load_config(cfg, ["particles.layers=null", f"particles.file={tmp_path / 'p.npz'}"])
    assert config.particles == {"file": str(tmp_path / "p.npz")}


def test_damaged_frame_index_on_resume(finished, tmp_path, capsys):
    import shutil

    _, done = finished
    out = tmp_path / "damaged_index"
    shutil.copytree(done, out)
    (out / "frames" / "index.json").write_text("garbage")
    assert main(["run", "--resume", str(out), "--set", "time.cycles=0.4", "--quiet"]) == 1
    assert "index.json is damaged" in one_line_error(capsys)


def test_commands_on_a_broken_copy_leave_no_empty_folders(finished, tmp_path, capsys):
    import shutil

    _, done = finished
    copy = tmp_path / "copy"
    copy.mkdir()
    shutil.copy(done / "trajectory.h5md", copy)  # without frames/
    for command in (["analyze", str(copy)], ["render", str(copy)], ["export", str(copy)], ["report", str(copy)]):
        assert main(command) == 1, command
        assert "frames" in one_line_error(capsys)
    assert sorted(p.name for p in copy.iterdir()) == ["trajectory.h5md"]


def test_render_without_the_requested_frames_and_movie_without_imageio(finished, capsys, monkeypatch):
    _, out = finished
    from warpdem.h5md import Trajectory

    with Trajectory(out) as traj:
        has_landing = bool(np.any(np.asarray(traj.kind) == 1))
    if not has_landing:
        assert main(["render", str(out), "--frames", "landing"]) == 2
        assert "no landing frames" in one_line_error(capsys)
    monkeypatch.setitem(sys.modules, "imageio", None)
    monkeypatch.setitem(sys.modules, "imageio.v2", None)
    assert main(["render", str(out), "--movie"]) == 2
    line = one_line_error(capsys)
    assert "imageio" in line and "'render' extra" in line


def test_report_of_an_exported_folder(finished, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    _, out = finished
    assert main(["export", str(out), "--out", str(tmp_path / "exported")]) == 0
    assert main(["report", str(tmp_path / "exported")]) == 0
    assert (tmp_path / "exported" / "report" / "report.html").exists()


def test_report_of_a_statistics_run_plots_the_energy_budget_with_sliding(tmp_path):
    pytest.importorskip("matplotlib")
    import h5py

    mapping = quick_mapping(2, cycles=0.2)
    mapping["statistics"] = True
    out = tmp_path / "stats"
    assert main(["run", str(write_config(tmp_path, mapping)), "--out", str(out), "--quiet"]) == 0
    with h5py.File(out / "trajectory.h5md") as f:
        slide = f["observables/statistics/cumulative_sliding_work/value"][()]
        diss = f["observables/statistics/cumulative_dissipated_work/value"][()]
    assert np.all(slide >= 0) and np.all(slide <= diss * (1 + 1e-9) + 1e-30)  # sliding is a part of W_diss
    assert main(["report", str(out), "--pixels", "64"]) == 0
    assert "energy.png" in (out / "report" / "report.md").read_text()


def test_python_dash_m_warpdem_is_the_command_line(tmp_path):
    """``python -m warpdem`` runs the same CLI as the console script (a checkout on PYTHONPATH has no
    script on PATH): `check` of the quickstart config succeeds and prints its derived quantities."""
    import os
    import subprocess

    # the warpdem this test imported (installed or a checkout on PYTHONPATH), also in the child process
    root = str(Path(warpdem.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [root, os.environ.get("PYTHONPATH")]))}
    out = subprocess.run([sys.executable, "-m", "warpdem", "check", str(QUICK)], capture_output=True, text=True,
                         cwd=tmp_path, timeout=300, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "particles" in out.stdout
