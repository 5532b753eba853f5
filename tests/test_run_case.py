"""The headless entry point: runs in memory, independent of each other, equal to folder runs."""

import json
import shutil

import numpy as np
import pytest

import warpdem
from warpdem.analysis.overlaps import position_noise
from warpdem.checkpoint import CHECKPOINT_FORMAT, CheckpointError, read_meta
from warpdem.contacts import convert_layout
from warpdem.kernels.ids import WALL_NAMES
from warpdem.driver import Run
from warpdem.h5md import Trajectory

from util import quick_mapping



def mapping(gamma=2.5, cycles=0.3, name="case"):
    """162 spheres (2 lattice layers of 9 x 9) at 400 Hz: about 10k steps a cycle."""
    return quick_mapping(2, gamma=gamma, cycles=cycles, name=name)


@pytest.fixture(scope="module")
def two_cases():
    a = warpdem.run_case(mapping(gamma=2.0, cycles=1.2, name="a"), device="cpu")  # one flight and landing
    b = warpdem.run_case(mapping(gamma=3.5, cycles=1.2, name="b"), device="cpu")
    return a, b


def test_two_cases_in_one_process_are_independent(two_cases):
    a, b = two_cases
    assert a.run_dir is None and b.run_dir is None  # in memory
    assert a.config.vibration.gamma(9.81) == pytest.approx(2.0) and b.config.vibration.gamma(9.81) == pytest.approx(3.5)
    # the drives differ, so do the container displacements sampled at the same steps
    assert np.array_equal(a.observables["step"], b.observables["step"])
    ratio = np.max(np.abs(b.observables["container_displacement"])) / np.max(np.abs(a.observables["container_displacement"]))
    assert ratio == pytest.approx(3.5 / 2.0, rel=1e-6)
    # each log holds its own run only
    assert any(line.startswith("run a:") for line in a.log) and not any("run b:" in line for line in a.log)
    assert any(line.startswith("run b:") for line in b.log) and not any("run a:" in line for line in b.log)
    assert a.log[-1].startswith("finished a") and b.log[-1].startswith("finished b")


def test_in_memory_results_hold_frames_observables_and_state(two_cases):
    a, _ = two_cases
    n = len(a.state["diameter"])
    assert n == 162 and a.steps == a.observables["step"][-1]
    # frames: the initial state plus 4 phases a cycle for 1.2 cycles (0.25, 0.5, 0.75, 1), plus landings
    kinds = np.array(a.frames.kind)
    assert np.count_nonzero(kinds == 0) == 5 and len(a.frames.positions) == len(kinds)
    assert len(a.landings) == np.count_nonzero(kinds == 1) >= 1, "the layer took off and landed"
    assert a.frames.positions[0].shape == (n, 3)
    np.testing.assert_array_equal(a.frames.positions[-1] if a.frames.step[-1] == a.steps else a.state["position"],
                                  a.state["position"])


def test_in_memory_run_equals_the_folder_run(tmp_path, two_cases):
    a, _ = two_cases
    folder = warpdem.run_case(mapping(gamma=2.0, cycles=1.2, name="a"), device="cpu", run_dir=tmp_path / "a")
    # the analysis summary: from the frames in memory, or from the folder's analysis/ (same numbers
    # up to the float32 frames of the trajectory file)
    assert a.summary is not None and folder.summary is not None and (tmp_path / "a" / "analysis").is_dir()
    assert a.summary["count"] == folder.summary["count"] == int(np.count_nonzero(np.array(a.frames.kind) == 1)) >= 1
    assert a.summary["labels"] == folder.summary["labels"]
    # overlaps are differences of nearly equal positions: float32 frames move them by up to their
    # rounding (warpdem.analysis.overlaps.position_noise), relative to the smallest contact distance
    rounding = position_noise(np.asarray(a.frames.positions[-1])) / float(np.min(a.state["diameter"]))
    overlap_columns = {"overlap_mean", "overlap_p99", "overlap_max", "floor_overlap_max"}
    for name, value in a.summary["median"].items():
        other = folder.summary["median"][name]
        if value is None or other is None or not np.isfinite(value):
            assert (other is None or not np.isfinite(other)) == (value is None or not np.isfinite(value)), name
        elif name in overlap_columns:
            assert other == pytest.approx(value, abs=rounding), name
        else:
            assert other == pytest.approx(value, rel=1e-4, abs=1e-9), name
    assert folder.frames is None and folder.run_dir == tmp_path / "a"
    for key, values in a.observables.items():
        np.testing.assert_array_equal(folder.observables[key], values)  # bitwise, CPU
    np.testing.assert_array_equal(folder.state["position"], a.state["position"])
    with Trajectory(tmp_path / "a") as traj:
        assert list(traj.step) == a.frames.step
        np.testing.assert_allclose(traj.positions[len(a.frames.step) - 1], a.frames.positions[-1], atol=2e-9)


def _six_wall_columns(values, n, walls):
    """A slot-major wall-table array of the columns ``walls`` (names) as the six columns of formats <= 5."""
    full = np.zeros((len(WALL_NAMES), n, *values.shape[1:]), dtype=values.dtype)
    full[[WALL_NAMES.index(w) for w in walls]] = values.reshape(len(walls), n, *values.shape[1:])
    return full.reshape(len(WALL_NAMES) * n, *values.shape[1:])


def test_checkpoint_of_the_older_driver_format_resumes(tmp_path):
    """A checkpoint of format 1 (fixed driver keys, row-major contact tables, six wall columns of which the
    periodic box has one) resumes as the current one does."""
    settled = mapping(cycles=0.05)
    settled["time"]["settle_time"] = 0.001  # the layer rests on the floor: its wall history is not empty
    Run(warpdem.SimulationConfig.from_mapping(settled), tmp_path / "new", device="cpu", quiet=True).execute()
    shutil.copytree(tmp_path / "new", tmp_path / "old")
    ckpt = tmp_path / "old" / "checkpoint.npz"
    with np.load(ckpt) as data:
        arrays = dict(data)
    meta = json.loads(bytes(arrays["meta"]).decode())
    ops = meta["extra"]["operations"]
    meta.pop("format")  # checkpoint format 1 had no version
    meta.pop("contact_layout")  # ... and row-major contact tables
    walls = meta.pop("walls")  # ... with all six wall columns
    assert walls == ["floor"], "the quickstart cell is periodic without a lid: one wall column"
    n = len(arrays["pair_count"])
    for name, values in arrays.items():
        if name.startswith("wall_") and not name.endswith("_count") and len(values) == n:
            values = _six_wall_columns(values, n, walls)
        if name.startswith(("pair_", "wall_")) and not name.endswith("_count") and len(values) % n == 0:
            arrays[name] = convert_layout(values, n, len(values) // n, "slot-major", "row-major")
    assert arrays["wall_overlap"].shape == (6 * n,) and (arrays["wall_overlap"] > 0).any(), "spheres on the floor"
    meta["extra"] = {"segments": meta["extra"]["segments"], "observables": ops["observables"]["series"],
                     "detector": ops["landing"]["detector"]}
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(ckpt, **arrays)
    assert "format" not in read_meta(ckpt)
    results = [Run.resume(tmp_path / name, device="cpu", quiet=True, overrides=["time.cycles=0.3"]).execute()
               for name in ("new", "old")]
    assert results[0].steps == results[1].steps > 0
    for key, values in results[0].observables.items():
        np.testing.assert_array_equal(results[1].observables[key], values)
    np.testing.assert_array_equal(results[1].state["position"], results[0].state["position"])


def test_checkpoint_of_a_newer_format_is_refused_naming_both(tmp_path):
    run = Run(warpdem.SimulationConfig.from_mapping(mapping(cycles=0.05)), tmp_path / "r", device="cpu", quiet=True)
    run.execute()
    ckpt = tmp_path / "r" / "checkpoint.npz"
    with np.load(ckpt) as data:
        arrays = dict(data)
    meta = json.loads(bytes(arrays["meta"]).decode())
    meta["format"] = CHECKPOINT_FORMAT + 1
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(ckpt, **arrays)
    with pytest.raises(CheckpointError, match=rf"format {CHECKPOINT_FORMAT + 1}.*formats 1 to {CHECKPOINT_FORMAT}"):
        read_meta(ckpt)


def test_statistics_switched_on_at_resume_is_refused_up_front(tmp_path):
    from warpdem.errors import ConfigError

    Run(warpdem.SimulationConfig.from_mapping(mapping(cycles=0.05)), tmp_path / "r", device="cpu", quiet=True).execute()
    with pytest.raises(ConfigError, match="cannot be switched on at a resume"):
        Run.resume(tmp_path / "r", device="cpu", quiet=True, overrides=["statistics=true", "time.cycles=0.1"])
    assert not (tmp_path / "r" / "log.txt").read_text().count("resumed")
