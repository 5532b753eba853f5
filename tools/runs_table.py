"""The sweep table, wavelength figure and pattern map of run folders from several sweeps and studies
(issue 15: the reduced pattern map of part 2, the paper's Fig. 5 analogue of part 3).

    python tools/runs_table.py RUN_DIR[@C] [RUN_DIR[@C] ...] --from-cycle 10 \
        [--csv OUT.csv] [--png OUT.png] [--fits OUT.json] [--map MAP.png] [--cycles CYCLES.png]

Each RUN_DIR (a run folder or a sweep's point folder) is analysed in memory as ``warpdem analyze
--from-cycle`` would (the summary over the settled landings; nothing is written into the run
folder) and becomes one row of the sweep table, named ``PARENT/RUN`` (a sweep point: its sweep's
folder and its own)
(``warpdem.sweep.results.point_row``: label, temporal response, median wavelength and surface
peak-to-valley, f, f*, Gamma, h), with the label counts, the median wavelengths across the box,
Q2/Q4/Q6, significance and the landing-to-landing correlations beside it. Runs at the same
(Gamma, f) are folded as repeats. The figure and the lambda = c / f fits per Gamma are the sweep's
(``plot_wavelength``): wavelength and amplitude against f, and lambda / h against f*; ``--map``
draws the sweep's pattern map (``plot_pattern_map``: the majority label at each (f*, Gamma) over
the boundaries of validation.md section C); ``--cycles`` the label against cycle number: each
landing's label and its surface's correlation with the landing before (``correlation_lag1``: -1
for an f/2 pattern), one panel per run. This is how runs made outside one sweep (an earlier study
at one of the frequencies, points of other sweeps) join one table. ``--tables`` adds the rows
of tables this tool wrote before (``--csv``) as they are, for runs whose folders are gone: they
join the table, the fits, the figure and the map, not the label-against-cycle figure.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from warpdem.analysis.run import from_cycle_on, run_argument, run_name, summarize_run
from warpdem.config import load_config
from warpdem.sweep.results import (MARKERS, aggregate, as_float, plot_pattern_map, plot_wavelength, point_columns,
                                   point_row, read_csv, write_csv)

EXTRA = ["from_cycle", "label_counts", "wavelength_p25", "wavelength_p75", "wavelengths_across", "q2", "q4", "q6", "significance",
         "lag1", "lag2"]


def scan_row(run_dir: Path, from_cycle: float) -> tuple[dict, list[dict]]:
    """One run's table row (with its ``from_cycle``), its analysis summary taken from ``from_cycle``
    on, and its landings' rows."""
    landings, _, summary = summarize_run(run_dir, from_cycle=from_cycle)
    config = load_config(run_dir / "config.yaml")
    # runs from several sweeps and studies: every row names its lattice seed (-1: particles from a
    # file, as a chain point's, whose lattice, if any, was seeded elsewhere)
    particles = config.particles if isinstance(config.particles, dict) else {}
    seed = -1 if "file" in particles else particles.get("seed", config.seed)
    task = {"name": run_name(run_dir), "params": {}, "seed": seed}
    record = run_dir / "point.json"  # a sweep point: its layer depth (a chain point's config has a particle file)
    if record.is_file():
        task["layer_depth"] = (json.loads(record.read_text(encoding="utf-8")).get("row") or {}).get("layer_depth")
    row = point_row(run_dir, config, task, summary=summary)
    median = summary.get("median") or {}
    response = summary.get("temporal_response_of_landings") or {}
    row.update({
        "from_cycle": from_cycle,
        "label_counts": ";".join(f"{k}:{v}" for k, v in sorted((summary.get("labels") or {}).items())),
        **{name: median.get(name) for name in ("wavelengths_across", "q2", "q4", "q6", "significance")},
        "lag1": response.get("lag1"), "lag2": response.get("lag2"),
    })
    on = from_cycle_on([r["cycle"] for r in landings], from_cycle)
    kept = [r["wavelength"] for r, keep in zip(landings, on) if keep and np.isfinite(r["wavelength"])]
    row["wavelength_p25"], row["wavelength_p75"] = ([float(q) for q in np.percentile(kept, [25, 75])] if kept
                                                    else (math.nan, math.nan))
    return row, landings


def tabled_row(row: dict) -> dict:
    """A row read from an earlier table, with this tool's extra columns where that table lacks them."""
    for name in EXTRA:
        row.setdefault(name, "" if name == "label_counts" else math.nan)
    for name in ("wavelength_p25", "wavelength_p75"):  # printed as numbers; the rest go through as_float
        if row[name] is None:
            row[name] = math.nan
    return row


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="*", help="run folders; RUN_DIR@C analyses that run from cycle C on")
    p.add_argument("--tables", nargs="+", type=Path, default=[],
                   help="tables written by --csv before: their rows join as they are (run folders gone)")
    p.add_argument("--from-cycle", type=float, default=10.0, help="summary over the landings from this cycle on")
    p.add_argument("--csv", type=Path, help="the table, one row per run")
    p.add_argument("--png", type=Path, help="the figure (needs matplotlib)")
    p.add_argument("--fits", type=Path, help="the lambda = c / f fits per Gamma as JSON (with --png)")
    p.add_argument("--map", type=Path, help="the pattern map (needs matplotlib)")
    p.add_argument("--cycles", type=Path, help="label and landing-to-landing correlation against cycle, per run")
    args = p.parse_args(argv)
    if not args.runs and not args.tables:
        p.error("give run folders, --tables, or both")
    runs = [run_argument(r, args.from_cycle) for r in args.runs]
    tabled = [(tabled_row(row), None) for table in args.tables for row in read_csv(table, text=("label_counts",))]
    names = [m[0]["name"] for m in tabled] + [run_name(run) for run, _ in runs]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        print(f"warning: {', '.join(twice)} given more than once: folded as repeats of one point", file=sys.stderr)
    measured = sorted([scan_row(run, cycle) for run, cycle in runs] + tabled,
                      key=lambda m: (round(m[0]["gamma"], 6), m[0]["frequency"], m[0]["name"]))
    rows = [row for row, _ in measured]
    print(f"{'run':32s} {'Gamma':>5s} {'f [Hz]':>7s} {'f*':>5s} {'landings':>8s} {'label':>10s} {'temporal':>8s} "
          f"{'lambda [mm]':>11s} {'IQR [mm]':>13s} {'lambda/h':>8s} {'across':>6s} {'lag1':>6s} {'lag2':>6s}  labels")
    for r in rows:
        print(f"{r['name'][-32:]:32s} {r['gamma']:5.2f} {r['frequency']:7.2f} {r['f_star']:5.2f} {r['landings']:8d} "
              f"{r['label']:>10s} {r['temporal']:>8s} {r['wavelength'] * 1e3:11.3f} "
              f"{r['wavelength_p25'] * 1e3:6.3f}-{r['wavelength_p75'] * 1e3:6.3f} "
              f"{r['wavelength'] / r['layer_depth']:8.2f} {as_float(r['wavelengths_across']):6.2f} "
              f"{as_float(r['lag1']):6.2f} {as_float(r['lag2']):6.2f}  {r['label_counts']}")
    if args.csv:
        write_csv(args.csv, rows, point_columns([]) + EXTRA)
    if args.cycles:
        plot_cycles([m for m in measured if m[1] is not None], args.cycles)
    folded = aggregate(rows, ["gamma", "frequency"])
    if args.map:
        plot_pattern_map(folded, args.map)
    if args.png:
        fits = plot_wavelength(folded, args.png,
                               args.fits or args.png.with_suffix(".fits.json"))
        for key, fit in fits.items():
            print(f"Gamma {key}: lambda = c / f with c = {fit['c'] * 1e3:.4g} mm Hz over {fit['points']} points, "
                  f"rms residual {fit['rms_residual'] * 1e3:.3g} mm; amplitude = c / f with c = "
                  f"{fit['amplitude_c'] * 1e3:.4g} mm Hz over {fit['amplitude_points']} points, rms residual "
                  f"{fit['amplitude_rms_residual'] * 1e3:.3g} mm")
    return 0


def plot_cycles(measured, path):
    """Each run's landings against cycle: correlation with the landing before, marked by label."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = min(3, len(measured))
    nrows = math.ceil(len(measured) / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(4.2 * cols, 2.6 * nrows), squeeze=False, sharey=True)
    shown = set()
    for ax, (meta, landings) in zip(axes.flat, measured):
        cycle = [r["cycle"] for r in landings]
        lag1 = [r["correlation_lag1"] for r in landings]
        ax.plot(cycle, lag1, "-", color="0.7", lw=0.8)
        for c, r, row in zip(cycle, lag1, landings):
            marker, colour = MARKERS.get(row["label"], ("$?$", "k"))
            ax.scatter([c], [r], marker=marker, s=22, color=colour,
                       label=row["label"] if row["label"] not in shown else None)
            shown.add(row["label"])
        ax.axvline(meta["from_cycle"], ls="--", color="0.5", lw=0.8)
        ax.axhline(0.0, color="0.85", lw=0.6)
        ax.set_title(f"{meta['name']}: Gamma {meta['gamma']:.2f}, f* {meta['f_star']:.2f}", fontsize=8)
        ax.set_xlabel("cycle", fontsize=8)
        ax.set_ylim(-1.05, 1.05)
    for ax in axes[:, 0]:
        ax.set_ylabel("corr. with landing before", fontsize=8)
    for ax in list(axes.flat)[len(measured):]:
        ax.axis("off")
    fig.legend(fontsize=7, loc="upper right")
    fig.tight_layout(rect=(0, 0, 0.93, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)




if __name__ == "__main__":
    raise SystemExit(main())
