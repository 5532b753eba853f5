"""`warpdem render RUN_DIR --movie`: one movie frame per trajectory frame, fixed colours, time stamps."""

from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("pyvista")
imageio = pytest.importorskip("imageio.v2")

from warpdem.cli import main  # noqa: E402
from warpdem.config import load_mapping  # noqa: E402
from warpdem.h5md import Trajectory  # noqa: E402

QUICK = Path(__file__).resolve().parents[1] / "configs" / "quickstart.yaml"


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("movie")
    mapping = load_mapping(QUICK)
    mapping["vibration"] = {"gamma": 2.5, "frequency": 400.0}
    mapping["particles"]["layers"] = [{"diameter": 1.6e-4, "count": 5, "species": 0}]
    mapping["time"] = {"cycles": 1.0}
    mapping["output"] = {"snapshots_per_cycle": 6, "observables_per_cycle": 8, "checkpoint_every_cycles": 0.5}
    cfg = tmp / "tiny.yaml"
    cfg.write_text(yaml.safe_dump(mapping))
    assert main(["run", str(cfg), "--out", str(tmp / "out"), "--quiet"]) == 0
    return tmp / "out"


def test_movie_has_one_frame_per_trajectory_frame(tiny_run, capsys):
    assert main(["render", str(tiny_run), "--movie", "--pixels", "160"]) == 0
    path = tiny_run / "renders" / "movie.mp4"
    assert str(path) in capsys.readouterr().out and path.stat().st_size > 1000
    with Trajectory(tiny_run) as traj:
        n = traj.n_frames
        top = [float(np.max(traj.positions[k][:, 2])) for k in range(n)]
    frames = [np.asarray(f) for f in imageio.get_reader(path, format="FFMPEG")]
    assert n >= 7 and len(frames) == n
    assert frames[0].shape[:2] == (160, 160)
    band = 160 // 28 + 10  # the time stamp along the top edge
    body = [f[band:].astype(int) for f in frames]
    # on the fixed colour scale the layer's flight (a few um here) changes the picture: the
    # frames where the layer is highest and lowest differ by much more than the codec's noise
    high, low = int(np.argmax(top)), int(np.argmin(top))
    assert np.abs(body[high] - body[low]).mean() > 10 * np.abs(body[1] - body[0]).mean() + 5
    stamps = [f[:band].astype(int) for f in frames]
    assert np.abs(stamps[0] - stamps[-1]).max() > 50  # the time stamp changes


def test_gif_fallback_with_a_fixed_colour_scale(tiny_run):
    from warpdem.movie import surface_range, write_movie

    path = write_movie(tiny_run, tiny_run / "phase.gif", frames="phase", pixels=120, fmt="gif")
    frames = imageio.mimread(path)
    with Trajectory(tiny_run) as traj:
        phase = np.flatnonzero(np.asarray(traj.kind) == 0)
        lo, hi = surface_range(traj, phase)
        per_frame = [surface_range(traj, [k]) for k in phase]
    assert len(frames) == len(phase)
    # one colour scale for the whole movie: the union of the frames' own ranges
    assert lo == min(r[0] for r in per_frame) and hi == max(r[1] for r in per_frame)
    assert any(r != (lo, hi) for r in per_frame)


def test_a_reused_renderer_draws_each_frame():
    """Movies reuse one renderer: its second picture must be that of the second frame (before,
    pyvista's render() did nothing until show() and the colours stayed those mapped first)."""
    from warpdem.render import FrameRenderer

    L = 0.01
    pos = np.array([[0.25 * L, 0.25 * L, 1e-3], [0.75 * L, 0.6 * L, 3e-3], [0.5 * L, 0.85 * L, 2e-3]])
    d = np.array([2e-3, 4e-3, 1e-3])
    moved, clim = pos + np.array([0.1 * L, 0.0, 0.0]), (0.0, 5e-3)
    reused = FrameRenderer(pixels=100, lighting=False)
    first = reused.render(pos, d, (L, L, 0.01)).image
    second = reused.render(moved, d, (L, L, 0.01), clim=clim).image
    fresh = FrameRenderer(pixels=100, lighting=False).render(moved, d, (L, L, 0.01), clim=clim).image
    assert np.abs(first.astype(int) - second).mean() > 5
    np.testing.assert_array_equal(second, fresh)
