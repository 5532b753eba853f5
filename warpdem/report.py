"""``warpdem report RUN_DIR``: a self-contained HTML report (and a Markdown twin) of a run.

Writes ``RUN_DIR/report/report.html`` (images embedded, one file to attach or send) and
``report.md`` with the PNGs beside it: run parameters, a top and a side render of the last
landing (or last frame), the layer's height and floor clearance over time, the energy budget and
collision frequency (runs with statistics), the wavelength at each landing and the segregation
profile (runs with several species), plus the analysis summary. matplotlib is imported here only.
"""

from __future__ import annotations

import base64
import html
import json
import logging
from pathlib import Path

import h5py
import numpy as np
import yaml

from .errors import MissingExtraError
from .h5md import Trajectory, trajectory_path

log = logging.getLogger("warpdem")


def _plots(run_dir: Path, out: Path, analysis: dict) -> list[tuple[str, Path]]:
    try:
        import matplotlib
    except ImportError:
        raise MissingExtraError("the report's plots", "matplotlib", "report") from None

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figures = []
    with h5py.File(trajectory_path(run_dir), "r") as f:  # observables only: SI in either layout
        obs = f["observables"]
        t = obs["com_height/time"][()]
        fig, ax = plt.subplots(figsize=(7, 3.2))
        com = obs["com_height/value"][()]
        ax.plot(t * 1e3, (com - com[0]) * 1e6, label="centre of mass - initial")
        ax.plot(t * 1e3, obs["floor_clearance/value"][()] * 1e6, label="floor clearance")
        ax.plot(t * 1e3, obs["container_displacement/value"][()] * 1e6, label="container s(t) (lab)", alpha=0.6)
        ax.set_xlabel("t [ms]")
        ax.set_ylabel("height [um] (container frame)")
        ax.legend(fontsize=8)
        figures.append(("Layer height and clearance", _save(fig, out / "height.png")))
        if "statistics" in obs:
            st = obs["statistics"]
            ts = st["cumulative_input_work/time"][()]
            fig, ax = plt.subplots(figsize=(7, 3.2))
            for name in ("cumulative_input_work", "cumulative_dissipated_work", "cumulative_sliding_work",
                         "cumulative_shear_work", "energy_residual"):
                if name in st:  # runs before the sliding series existed lack it
                    ax.plot(ts * 1e3, st[f"{name}/value"][()], label=name.replace("_", " "))
            ax.set_xlabel("t [ms]")
            ax.set_ylabel("energy [J]")
            ax.legend(fontsize=8)
            figures.append(("Energy budget", _save(fig, out / "energy.png")))
            fig, ax = plt.subplots(figsize=(7, 3.2))
            ax.plot(ts * 1e3, st["pair_collision_frequency/value"][()], label="particle-particle")
            ax.plot(ts * 1e3, st["wall_collision_frequency/value"][()], label="particle-wall")
            ax.set_xlabel("t [ms]")
            ax.set_ylabel("collisions begun [1/s]")
            ax.legend(fontsize=8)
            figures.append(("Collision frequency", _save(fig, out / "collisions.png")))
    table = run_dir / "analysis" / "analysis.h5"
    if table.exists():
        with h5py.File(table, "r") as h:
            lam = h["landings/wavelength"][()]
            if len(lam):
                fig, ax = plt.subplots(figsize=(7, 3.2))
                ax.plot(h["landings/cycle"][()], lam * 1e3, "o-")
                ax.set_xlabel("cycle")
                ax.set_ylabel("wavelength [mm]")
                figures.append(("Wavelength at each landing", _save(fig, out / "wavelength.png")))
            if "segregation" in h:
                z = h["segregation/z_edges"][()]
                frac = h["segregation/fraction"][-1]
                fig, ax = plt.subplots(figsize=(4, 4))
                for k, row in enumerate(frac):
                    ax.plot(row, 0.5 * (z[1:] + z[:-1]) * 1e3, label=f"species {k}")
                ax.set_xlabel("volume fraction")
                ax.set_ylabel("z [mm]")
                ax.legend(fontsize=8)
                figures.append(("Segregation profile (last landing)", _save(fig, out / "segregation.png")))
    return figures


def _num(value):
    """summary.json writes NaN as null (strict JSON)."""
    return "-" if value is None else f"{value:.3f}"


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


def _renders(run_dir: Path, out: Path, pixels: int) -> list[tuple[str, Path]]:
    from .render import FrameRenderer

    with Trajectory(run_dir) as traj:
        kind = traj.kind
        landings = np.flatnonzero(kind == 1)
        k = int(landings[-1]) if len(landings) else len(kind) - 1
        x = traj.positions[k]
        t = float(traj.time[k])
        d, edges = traj.diameter, traj.edges
    renderer = FrameRenderer(pixels=pixels)
    what = "landing" if len(landings) else "frame"
    items = []
    for view, caption in (("top", "top view, coloured by height"), ("side", "side view, coloured by diameter")):
        path = out / f"{view}.png"
        renderer.render(x, d, edges, view=view, path=path)
        items.append((f"Last {what} (t = {t * 1e3:.3f} ms): {caption}", path))
    renderer.close()
    return items


def _config_of(run_dir: Path) -> dict:
    """The run's config: config.yaml, or (an exported trajectory folder) the trajectory's /parameters."""
    if (run_dir / "config.yaml").exists():
        return yaml.safe_load((run_dir / "config.yaml").read_text())
    from .h5md import Trajectory

    with Trajectory(run_dir) as traj:
        return yaml.safe_load(traj.config_yaml)


def write_report(run_dir, *, pixels=600) -> Path:
    """Write ``RUN_DIR/report/report.html`` and ``report.md``; returns the HTML path.

    A sweep folder (``warpdem sweep``) gets the sweep's report (:mod:`warpdem.sweep.report`).
    """
    from .analysis.run import analyze_run

    run_dir = Path(run_dir)
    from .sweep.report import is_sweep_folder, write_sweep_report

    if is_sweep_folder(run_dir):
        return write_sweep_report(run_dir)
    out = run_dir / "report"
    if not (run_dir / "analysis" / "summary.json").exists():
        analyze_run(run_dir)
    summary = json.loads((run_dir / "analysis" / "summary.json").read_text())
    config = _config_of(run_dir)
    out.mkdir(exist_ok=True)
    try:
        renders = _renders(run_dir, out, pixels)
    except MissingExtraError as exc:  # the plots need only matplotlib: write the report without renders
        log.warning("warpdem: report without renders: %s", exc)
        renders = []
    items = renders + _plots(run_dir, out, summary)
    particles = config.get("particles") or {}
    rows = [("name", config["name"]), ("vibration", f"b = {config['vibration']['amplitude'] * 1e3:.4g} mm, "
                                                     f"f = {config['vibration']['frequency']:g} Hz"),
            ("particles", json.dumps(particles.get("layers") or particles.get("file"))), ("landings analysed", summary["count"] if not summary.get("from_cycle") else
             f"{summary['count']} (from cycle {summary['from_cycle']:g}; {summary.get('frames_before', 0)} before)"),
            ("labels", json.dumps(summary["labels"]))]
    for name, value in summary["median"].items():
        if value is not None and np.isfinite(value):
            rows.append((f"median {name} [{summary['units'][name]}]", f"{value:.4g}"))
    md = [f"# warpdem report: {config['name']}", "", "| quantity | value |", "|---|---|"]
    md += [f"| {k} | {v} |" for k, v in rows]
    body = [f"<h1>warpdem report: {html.escape(config['name'])}</h1>", "<table>"]
    body += [f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(str(v))}</td></tr>" for k, v in rows]
    body.append("</table>")
    for caption, path in items:
        md += ["", f"## {caption}", "", f"![{caption}]({path.name})"]
        data = base64.b64encode(path.read_bytes()).decode()
        body += [f"<h2>{html.escape(caption)}</h2>", f'<img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">']
    temporal = summary.get("temporal_response_by_phase") or {}
    if temporal:
        md += ["", "## Temporal response (phase frames)", "", "| phase | lag 1 | lag 2 | lag 4 | label |", "|---|---|---|---|---|"]
        md += [f"| {p} | {_num(v['lag1'])} | {_num(v['lag2'])} | {_num(v['lag4'])} | {v['label']} |"
               for p, v in temporal.items()]
    (out / "report.md").write_text("\n".join(md) + "\n")
    page = ("<!doctype html><html><head><meta charset='utf-8'><title>warpdem report</title>"
            "<style>body{font-family:sans-serif;max-width:900px;margin:auto} img{max-width:100%}"
            "td{padding:2px 8px;border-bottom:1px solid #ddd}</style></head><body>"
            + "\n".join(body) + "</body></html>")
    path = out / "report.html"
    path.write_text(page)
    return path
