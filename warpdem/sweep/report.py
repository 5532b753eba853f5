"""``warpdem report SWEEP_DIR``: a self-contained HTML report (and a Markdown twin) of a sweep folder.

Rebuilds the tables and figures from the point folders (so it also reports a sweep that is still
running or was interrupted: unfinished points are ``missing`` or ``running``), then writes
``SWEEP_DIR/report/report.html`` (figures embedded) and ``report.md`` (figures beside it): the
counts, the pattern map, the wavelength figure with its lambda = c / f fits, the aggregated table
and the failed points with their errors.
"""

from __future__ import annotations

import base64
import html
import json
import math
import shutil
from pathlib import Path

from .spec import Point, Sweep


def is_sweep_folder(path) -> bool:
    """A folder written by ``warpdem sweep`` (it has plan.json and points/)."""
    path = Path(path)
    return (path / "plan.json").is_file() and (path / "points").is_dir()


def sweep_of_folder(folder) -> Sweep:
    """The Sweep (names, parameters, seeds, branches, axes) recorded in a sweep folder's plan.json."""
    plan = json.loads((Path(folder) / "plan.json").read_text(encoding="utf-8"))
    points = [Point(name=p["name"], params=p["params"], seed=p["seed"], mapping={},
                    chain=(0, 0, p["branch"]) if p.get("branch") else None, previous=p.get("previous"))
              for p in plan["points"]]
    return Sweep(name=plan["sweep"], points=points, axes=plan["axes"])


def _fmt(v):
    if isinstance(v, float):
        return "-" if math.isnan(v) else f"{v:.4g}"
    return html.escape(str(v)) if v not in (None, "") else "-"


def write_sweep_report(folder) -> Path:
    """Write ``SWEEP_DIR/report/report.html`` and ``report.md``; returns the HTML path."""
    from .results import write_results

    folder = Path(folder)
    sweep = sweep_of_folder(folder)
    res = write_results(folder, sweep)
    out = folder / "report"
    out.mkdir(exist_ok=True)
    rows, agg = res["rows"], res["aggregated"]
    counts = {s: sum(r["status"] == s for r in rows) for s in ("finished", "failed", "running", "missing")}
    fits = json.loads((folder / "fits.json").read_text()) if (folder / "fits.json").exists() else {}
    title = f"warpdem sweep report: {sweep.name}"
    summary = (f"{len(rows)} points: {counts['finished']} finished, {counts['failed']} failed, "
               f"{counts['running']} running or interrupted, {counts['missing']} not started; "
               f"axes {', '.join(sweep.axes) or '(none)'}")
    md = [f"# {title}", "", summary, ""]
    body = [f"<h1>{html.escape(title)}</h1>", f"<p>{html.escape(summary)}</p>"]
    captions = {"pattern_map.png": "Pattern map in the (f*, Gamma) plane (bands: validation.md section C)",
                "wavelength_vs_frequency.png": "Wavelength and amplitude against f, with lambda = c / f fits"}
    for path in res["figures"]:
        caption = captions.get(path.name, path.name)
        shutil.copyfile(path, out / path.name)
        md += [f"## {caption}", "", f"![{caption}]({path.name})", ""]
        data = base64.b64encode(path.read_bytes()).decode()
        body += [f"<h2>{html.escape(caption)}</h2>",
                 f'<img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">']
    if fits:
        md += ["## Fits lambda = c / f", "", "| Gamma | c [mm Hz] | points | rms residual [mm] |", "|---|---|---|---|"]
        body += ["<h2>Fits lambda = c / f</h2>", "<table><tr><th>Gamma</th><th>c [mm Hz]</th><th>points</th>"
                 "<th>rms residual [mm]</th></tr>"]
        for v in fits.values():
            c = v["c"] * 1e3 if v["c"] is not None else math.nan
            rms = v["rms_residual"] * 1e3 if v["rms_residual"] is not None else math.nan
            md.append(f"| {v['gamma']:g} | {_fmt(c)} | {v['points']} | {_fmt(rms)} |")
            body.append(f"<tr><td>{v['gamma']:g}</td><td>{_fmt(c)}</td><td>{v['points']}</td><td>{_fmt(rms)}</td></tr>")
        body.append("</table>")
    cols = [a for a in sweep.axes if a not in ("f_star",)] + ["branch", "repeats", "finished", "failed", "label",
                                                              "label_counts", "temporal", "f_star_mean", "gamma_mean",
                                                              "wavelength_mean", "wavelength_std", "amplitude_mean"]
    md += ["", "## Results (repeats aggregated; lengths in m)", "", "| " + " | ".join(cols) + " |",
           "|" + "---|" * len(cols)]
    md += ["| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |" for r in agg]
    body += ["<h2>Results (repeats aggregated; lengths in m)</h2>", "<table><tr>"
             + "".join(f"<th>{html.escape(c)}</th>" for c in cols) + "</tr>"]
    body += ["<tr>" + "".join(f"<td>{_fmt(r.get(c))}</td>" for c in cols) + "</tr>" for r in agg]
    body.append("</table>")
    failed = [r for r in rows if r["status"] == "failed"]
    if failed:
        md += ["", "## Failed points", ""] + [f"- `{r['name']}`: {r['error']}" for r in failed]
        body += ["<h2>Failed points</h2>", "<ul>"]
        body += [f"<li><code>{html.escape(r['name'])}</code>: {html.escape(str(r['error']))}</li>" for r in failed]
        body.append("</ul>")
    md += ["", "Tables: `results.csv`, `results_aggregated.csv`, `results.h5` in the sweep folder (docs/sweeps.md)."]
    (out / "report.md").write_text("\n".join(md) + "\n", encoding="utf-8")
    page = ("<!doctype html><html><head><meta charset='utf-8'><title>warpdem sweep report</title>"
            "<style>body{font-family:sans-serif;max-width:1100px;margin:auto} img{max-width:100%}"
            "td,th{padding:2px 6px;border-bottom:1px solid #ddd;font-size:90%}</style></head><body>"
            + "\n".join(body) + "</body></html>")
    path = out / "report.html"
    path.write_text(page, encoding="utf-8")
    return path
