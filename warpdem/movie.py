"""Movies of a run: the top view through the run, to watch a pattern form and alternate.

``write_movie(run_dir)`` renders the top view of the selected frames with one fixed colour scale
(height above the floor: the range of the visible surface over all of them, so that an f/2 or
f/4 alternation shows as a change of colour, not a rescaled picture), stamps each frame with its
time, drive cycle and kind, and writes ``RUN_DIR/renders/movie.mp4`` (imageio with its ffmpeg
plugin) or, without ffmpeg, ``movie.gif``. ``warpdem render RUN_DIR --movie`` calls it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import ConfigError, MissingExtraError

KINDS = {0: "phase", 1: "landing"}


def surface_range(traj, frames) -> tuple[float, float]:
    """Lowest and highest top-surface height [m] over ``frames`` (cells of two largest diameters,
    as the renderer's own colour range of one frame)."""
    from .analysis.heightfield import height_field

    d, edges = traj.diameter, traj.edges
    cells = max(2, int(edges[0] / (2.0 * float(d.max()))))
    lo, hi = np.inf, -np.inf
    for k in frames:
        z = height_field(traj.positions[k], d, edges[:2], cells).z
        lo, hi = min(lo, float(z.min())), max(hi, float(z.max()))
    return lo, (hi if hi > lo else lo + 1e-12)


def stamp(image, text) -> np.ndarray:
    """``image`` (h, w, 3) uint8 with ``text`` in a band along its top edge."""
    from PIL import Image, ImageDraw, ImageFont

    pil = Image.fromarray(np.ascontiguousarray(image))
    draw = ImageDraw.Draw(pil)
    size = max(10, image.shape[0] // 28)
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        font = ImageFont.load_default()
    box = draw.textbbox((0, 0), text, font=font)
    draw.rectangle((0, 0, box[2] + 8, box[3] + 6), fill=(255, 255, 255))
    draw.text((4, 2), text, fill=(0, 0, 0), font=font)
    return np.asarray(pil)


def _frequency(traj):
    import yaml

    try:
        return float(yaml.safe_load(traj.config_yaml)["vibration"]["frequency"])
    except (KeyError, TypeError, ValueError, yaml.YAMLError):
        return float("nan")


def write_movie(run_dir, path=None, *, frames="all", pixels=512, fps=8.0, cmap="viridis", fmt=None) -> Path:
    """Write the movie of ``run_dir``'s top view; returns its path.

    ``frames``: "all", "phase" (the snapshots at fixed drive phases) or "landing"; ``fmt``:
    "mp4", "gif" or None (mp4 if imageio's ffmpeg plugin is there, else gif).
    """
    try:
        import imageio.v2 as imageio
    except ImportError:
        raise MissingExtraError("movies", "imageio", "render") from None

    from .h5md import Trajectory
    from .render import FrameRenderer

    run_dir = Path(run_dir)
    if fmt is None:
        try:
            import imageio_ffmpeg  # noqa: F401

            fmt = "mp4"
        except ImportError:
            fmt = "gif"
    with Trajectory(run_dir) as traj:
        kind = np.asarray(traj.kind)
        select = {"all": np.arange(len(kind)), "phase": np.flatnonzero(kind == 0),
                  "landing": np.flatnonzero(kind == 1)}[frames]
        if len(select) == 0:
            raise ConfigError(f"{run_dir} has no {frames} frames to make a movie of (--frames all, phase or landing)")
        if path is None:
            (run_dir / "renders").mkdir(exist_ok=True)
            path = run_dir / "renders" / f"movie.{fmt}"
        path = Path(path)
        clim = surface_range(traj, select)
        frequency = _frequency(traj)
        renderer = FrameRenderer(pixels=pixels, cmap=cmap)
        images = []
        try:
            for k in select:
                out = renderer.render(traj.positions[k], traj.diameter, traj.edges, view="top", clim=clim)
                t = float(traj.time[k])
                text = f"t = {t * 1e3:.2f} ms" + (f"  cycle {t * frequency:.2f}" if np.isfinite(frequency) else "")
                text += f"  {KINDS.get(int(kind[k]), '')}  z {clim[0] * 1e3:.2f}-{clim[1] * 1e3:.2f} mm"
                image = stamp(out.image, text)
                h, w = image.shape[:2]
                images.append(np.pad(image, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge"))  # even sizes for yuv420p
        finally:
            renderer.close()
    if fmt == "mp4":
        with imageio.get_writer(path, format="FFMPEG", fps=fps, codec="libx264", quality=8,
                                macro_block_size=1, pixelformat="yuv420p") as writer:
            for image in images:
                writer.append_data(image)
    elif fmt == "gif":
        imageio.mimsave(path, images, format="GIF", duration=1.0 / fps, loop=0)
    else:
        raise ValueError(f"fmt must be 'mp4' or 'gif', got {fmt!r}")
    return path
