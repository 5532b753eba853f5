"""Output that other tools read: MDAnalysis (H5MD), ParaView (XDMF, parsed with meshio), strict JSON,
layout-1 run folders, copies without frames/ and `warpdem export` (issue 9, items 15-18)."""

import json
import shutil
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

from warpdem.cli import main
from warpdem.h5md import Trajectory, TrajectoryError, TrajectoryWriter

from util import quick_mapping, write_config

# MDAnalysis warns that a topology-free universe has no types or masses to guess: expected here
pytestmark = pytest.mark.filterwarnings("ignore:there is no reference attributes:UserWarning")
EDGES = [1.6e-3, 1.6e-3, 6e-3]  # the quickstart cell [m]


def tiny_config(tmp_path, **output):
    """The quickstart cell with 3 lattice layers (243 spheres) at 400 Hz for one cycle: ~8 s on one core."""
    return write_config(tmp_path, quick_mapping(3, cycles=1.0, checkpoint_every_cycles=0.5, **output), "tiny.yaml")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("interop")
    assert main(["run", str(tiny_config(tmp, velocities=True)), "--out", str(tmp / "run"), "--quiet"]) == 0
    return tmp / "run"


# ---------------------------------------------------------------- item 15: H5MD that MDAnalysis reads
def test_layout_2_names_per_frame_scalars_as_observables_and_box_as_time_series(run):
    assert not (run / "trajectory.h5").exists()
    with h5py.File(run / "trajectory.h5md") as f:
        assert f.attrs["warpdem_layout"] == 2 and list(f["h5md"].attrs["version"]) == [1, 1]
        g = f["particles/all"]
        assert "frame_kind" not in g and "frame_phase" not in g
        frames = g["position/value"].shape[0]
        assert frames >= 3 and f["observables/frame_kind/value"].shape == (frames,)
        np.testing.assert_array_equal(f["observables/frame_kind/step"][()], g["position/step"][()])
        assert g["box/edges/value"].shape == (frames, 3) and g["box/edges/value"].attrs["unit"] == "nm"
        assert g["position/value"].attrs["unit"] == "nm" and g["diameter"].attrs["unit"] == "nm"
        assert g["velocity/value"].attrs["unit"] == "m s-1"
        np.testing.assert_allclose(g["box/edges/value"][-1], np.array(EDGES) * 1e9)


def test_mdanalysis_reads_positions_velocities_time_and_box_in_its_units(run):
    mda = pytest.importorskip("MDAnalysis")
    traj = Trajectory(run)
    u = mda.Universe(str(run / "trajectory.h5md"), n_atoms=traj.n_particles)
    assert u.atoms.n_atoms == traj.n_particles == 243
    assert len(u.trajectory) == traj.n_frames
    for k, ts in enumerate(u.trajectory):
        # MDAnalysis units: Angstrom, ps, Angstrom/ps; warpdem's reader: m, s, m/s
        np.testing.assert_allclose(ts.positions, traj.positions[k] * 1e10, rtol=1e-6)
        np.testing.assert_allclose(ts.velocities, traj.frame(k, "velocity") * 1e-2, rtol=1e-6, atol=1e-12)
        assert ts.time == pytest.approx(traj.time[k] * 1e12, rel=1e-9)
        np.testing.assert_allclose(ts.dimensions[:3], np.array(EDGES) * 1e10, rtol=1e-9)  # the config's box
        assert ts.data["frame_kind"] == traj.kind[k] and ts.data["step"] == traj.step[k]
        # the unit is right independently of warpdem's reader: every sphere centre is inside the box
        x = ts.positions
        assert np.all(x[:, :2] >= -1e5) and np.all(x[:, :2] <= 1.6e7 + 1e5)
        assert x[:, 2].min() > 0.7e6 and x[:, 2].max() < 6e7  # z >= ~radius (0.8e6 Angstrom)
    traj.close()


def _write_layout_1(run_dir, positions, kind, phase, diameter, edges):
    """A run folder as warpdem wrote it before layout 2: trajectory.h5 over a (F, N, 3) segment in m."""
    frames = run_dir / "frames"
    frames.mkdir(parents=True)
    t, n = positions.shape[:2]
    with h5py.File(frames / "segment_0000.h5", "w") as s:
        s.create_dataset("position", data=positions.astype(np.float32))
    seg = {"file": "segment_0000.h5", "frames": t, "step": list(range(0, 10 * t, 10)),
           "time": [0.001 * k for k in range(t)], "kind": [int(v) for v in kind], "phase": [float(v) for v in phase]}
    (frames / "index.json").write_text(json.dumps({"segments": [seg]}))
    with h5py.File(run_dir / "trajectory.h5", "w") as f:
        f.create_group("h5md").attrs["version"] = np.array([1, 1])
        g = f.create_group("particles/all")
        box = g.create_group("box")
        box.attrs["dimension"] = 3
        box.attrs["boundary"] = np.array([b"periodic", b"periodic", b"none"])
        box.create_dataset("edges", data=edges).attrs["unit"] = "m"
        g.create_dataset("diameter", data=diameter).attrs["unit"] = "m"
        g.create_dataset("species", data=np.zeros(n, np.int32))
        layout = h5py.VirtualLayout(shape=(t, n, 3), dtype=np.float32)
        layout[0:t] = h5py.VirtualSource("frames/segment_0000.h5", "position", shape=(t, n, 3))
        pos = g.create_group("position")
        pos["step"], pos["time"] = np.array(seg["step"]), np.array(seg["time"])
        pos.create_virtual_dataset("value", layout, fillvalue=np.nan).attrs["unit"] = "m"
        for name, values in (("frame_kind", np.asarray(kind, np.int8)), ("frame_phase", np.asarray(phase))):
            g.create_group(name).create_dataset("value", data=values)
        f.create_group("observables")
        f.create_group("parameters").attrs["config_yaml"] = "name: old\n"
    return seg


def test_reader_accepts_a_layout_1_run_folder(tmp_path, rng):
    positions = rng.uniform(1e-4, 1e-3, (3, 5, 3))
    _write_layout_1(tmp_path, positions, [0, 1, 0], [0.0, 0.9, 0.5], np.full(5, 1.6e-4), np.array(EDGES))
    with Trajectory(tmp_path) as traj:
        assert traj.layout == 1 and traj.path.name == "trajectory.h5"
        np.testing.assert_array_equal(traj.kind, [0, 1, 0])
        np.testing.assert_allclose(traj.phase, [0.0, 0.9, 0.5])
        np.testing.assert_allclose(traj.positions[1], positions[1], rtol=1e-7)
        np.testing.assert_allclose(traj.edges, EDGES)
        np.testing.assert_allclose(traj.diameter, 1.6e-4)
        assert traj.periodic == (True, True, False)


def test_resuming_a_layout_1_run_folder_migrates_its_segments(tmp_path, rng):
    positions = rng.uniform(1e-4, 1e-3, (4, 6, 3))
    _write_layout_1(tmp_path, positions, [0, 0, 1, 0], [0.0, 0.25, 0.9, 0.5], np.full(6, 1.6e-4), np.array(EDGES))
    writer = TrajectoryWriter(tmp_path, diameter=np.full(6, 1.6e-4), species=np.zeros(6), box_edges=EDGES,
                              periodic=(True, True, False), config_yaml="name: old\n")
    writer.discard_uncommitted(1)
    new = rng.uniform(1e-4, 1e-3, (6, 3))
    writer.write_frame(step=100, time=0.01, kind=0, phase=0.0, position=new)
    writer.commit({})
    assert not (tmp_path / "trajectory.h5").exists()  # the stale layout-1 master is gone
    with Trajectory(tmp_path) as traj:
        assert traj.layout == 2 and traj.n_frames == 5
        for k in range(4):
            np.testing.assert_allclose(traj.positions[k], positions[k], rtol=1e-6)
        np.testing.assert_allclose(traj.positions[4], new, rtol=1e-6)
        np.testing.assert_array_equal(traj.kind, [0, 0, 1, 0, 0])


# ---------------------------------------------------------------- item 16: copies without frames/, export
def test_a_copy_without_frames_fails_with_one_line_naming_the_segments(run, tmp_path, capsys):
    copy = tmp_path / "copy"
    copy.mkdir()
    for name in ("trajectory.h5md", "config.yaml"):
        shutil.copy(run / name, copy / name)
    with pytest.raises(TrajectoryError, match=r"missing segment file.*frames/segment_0000\.h5.*warpdem export"):
        Trajectory(copy)
    assert main(["analyze", str(copy)]) == 1
    err = capsys.readouterr().err
    assert "frames/segment_0000.h5" in err and err.count("\n") == 1 and "Traceback" not in err


def test_export_is_self_contained_and_equal(run, tmp_path):
    assert main(["export", str(run), "--out", str(tmp_path / "exported")]) == 0
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    for name in ("trajectory.h5md", "trajectory.xdmf"):
        shutil.copy(tmp_path / "exported" / name, elsewhere / name)  # no frames/ folder
    with Trajectory(run) as a, Trajectory(elsewhere) as b:
        assert b.n_frames == a.n_frames and b.fields == a.fields
        for k in range(a.n_frames):
            for field in a.fields:
                np.testing.assert_array_equal(b.frame(k, field), a.frame(k, field))
        for name in ("step", "time", "kind", "phase", "diameter", "edges"):
            np.testing.assert_array_equal(getattr(b, name), getattr(a, name))
        assert b.observable_names() == a.observable_names()
        np.testing.assert_array_equal(b.observable("com_height")[2], a.observable("com_height")[2])
        for field in b.fields:  # virtual datasets into the same file only
            assert {m.file_name for m in b.file[f"particles/all/{field}/value"].virtual_sources()} == {"."}
    mda = pytest.importorskip("MDAnalysis")
    u = mda.Universe(str(elsewhere / "trajectory.h5md"), n_atoms=243)
    assert len(u.trajectory) == a.n_frames and np.all(np.isfinite(u.trajectory[-1].positions))
    meshio = pytest.importorskip("meshio")
    with meshio.xdmf.TimeSeriesReader(elsewhere / "trajectory.xdmf") as reader:
        points, _ = reader.read_points_cells()
        assert reader.num_steps == a.n_frames and points.shape == (243, 3)


# ---------------------------------------------------------------- item 17: strict JSON
def test_summary_json_is_strict_json_with_null_for_nan(run):
    assert main(["analyze", str(run)]) == 0
    text = (run / "analysis" / "summary.json").read_text()

    def reject(constant):
        raise ValueError(f"summary.json holds {constant}, which is not JSON")

    summary = json.loads(text, parse_constant=reject)
    assert summary["median"]["lacey_index"] is None  # one species: the Lacey index is undefined (NaN)


# ---------------------------------------------------------------- item 18: ParaView (XDMF)
def test_xdmf_beside_the_trajectory_opens_with_meshio(run):
    meshio = pytest.importorskip("meshio")
    with Trajectory(run) as traj, meshio.xdmf.TimeSeriesReader(run / "trajectory.xdmf") as reader:
        points, cells = reader.read_points_cells()
        assert reader.num_steps == traj.n_frames
        assert points.shape == (traj.n_particles, 3) and cells[0].type == "vertex" and len(cells[0].data) == 243
        np.testing.assert_allclose(points, traj.positions[0] * 1e9, rtol=1e-6)  # same unit as diameter (nm)
        for k in range(traj.n_frames):
            t, point_data, _ = reader.read_data(k)
            assert t == pytest.approx(traj.time[k], rel=1e-12, abs=0)
            np.testing.assert_allclose(point_data["diameter"], traj.diameter * 1e9)
            assert point_data["species"].shape == (243,)
            np.testing.assert_allclose(point_data["velocity"], traj.frame(k, "velocity"), rtol=1e-6)
        # every frame's geometry is its own frame, read from the segment file, not through the VDS
        grids = ET.parse(run / "trajectory.xdmf").getroot().find("Domain/Grid").findall("Grid")
        last = grids[-1].find("Geometry/DataItem").text
        file, name = last.split(":")
        assert file.startswith("frames/segment_")
        with h5py.File(run / file) as seg:
            np.testing.assert_allclose(seg[name][()], traj.positions[traj.n_frames - 1] * 1e9, rtol=1e-6)


def test_xdmf_of_a_copy_without_frames_fails_on_the_missing_segment(run, tmp_path):
    meshio = pytest.importorskip("meshio")
    for name in ("trajectory.h5md", "trajectory.xdmf"):
        shutil.copy(run / name, tmp_path / name)
    with meshio.xdmf.TimeSeriesReader(tmp_path / "trajectory.xdmf") as reader:
        with pytest.raises(OSError, match="segment_0000"):
            reader.read_points_cells()


def test_velocities_switched_on_at_resume_leave_earlier_frames_nan_and_a_valid_xdmf(tmp_path, rng):
    meshio = pytest.importorskip("meshio")
    common = dict(diameter=np.full(4, 1.6e-4), species=np.zeros(4), box_edges=EDGES, periodic=(True, True, False),
                  config_yaml="name: t\n")
    first = TrajectoryWriter(tmp_path, velocities=False, **common)
    x = rng.uniform(1e-4, 1e-3, (3, 4, 3))
    v = rng.normal(0, 0.01, (4, 3))
    for k in range(2):
        first.write_frame(step=k, time=1e-3 * k, kind=0, phase=0.0, position=x[k])
    first.commit({})
    resumed = TrajectoryWriter(tmp_path, velocities=True, **common)
    resumed.discard_uncommitted(1)
    resumed.write_frame(step=2, time=2e-3, kind=1, phase=0.5, position=x[2], velocity=v, angular_velocity=v)
    resumed.commit({})
    with Trajectory(tmp_path) as traj:
        assert traj.fields == ["position", "velocity", "angular_velocity"] and traj.n_frames == 3
        assert np.all(np.isnan(traj.frame(0, "velocity")))
        np.testing.assert_allclose(traj.frame(2, "velocity"), v, rtol=1e-6)
        np.testing.assert_allclose(traj.positions[1], x[1], rtol=1e-6)
    with meshio.xdmf.TimeSeriesReader(tmp_path / "trajectory.xdmf") as reader:
        reader.read_points_cells()
        assert reader.num_steps == 3
        assert "velocity" not in reader.read_data(0)[1]
        np.testing.assert_allclose(reader.read_data(2)[1]["velocity"], v, rtol=1e-6)
