"""Collision and dissipation peaks, and segregation, of mono, binary and ternary layers (the paper's
Figs. 22-24 and its segregation profiles), from run folders with statistics on.

    python tools/paper_statistics.py MONO BINARY TERNARY --from-cycle 4 \
        [--csv OUT.csv] [--png OUT.png]

The first run is the reference (the mono layer). For each run, over the whole drive cycles from
``--from-cycle`` on: the median and range of each cycle's peak of the pair-collision frequency
[1/s] and of the total dissipated power [W] (``warpdem.sweep.results.cycle_peak``, the sweep
table's columns), both also per particle, each total's change against the reference [%] (the
paper's "delta with respect to the monodisperse case"), and, at the last landing, each species'
volume-weighted mean height over the floor [m] and the Lacey index (from ``warpdem analyze``'s
analysis.h5; 0 segregated, 1 mixed). ``--png``: the two series against drive cycle over the last
two cycles, and each species' volume fraction against height at the last landing.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import h5py
import numpy as np

from warpdem.analysis.run import analyze_run, check_from_cycle, run_argument, run_name
from warpdem.config import load_config
from warpdem.h5md import Trajectory
from warpdem.sweep.results import cycle_maxima, cycle_peak

SERIES = {"collision": "statistics/pair_collision_frequency", "power": "statistics/dissipated_power"}
COLUMNS = ["run", "particles", "mean_diameter_mm", "from_cycle", "cycles",
           "collision_peak_per_s", "collision_peak_min", "collision_peak_max", "collision_delta_pct",
           "collision_peak_per_particle_per_s",
           "power_peak_w", "power_peak_min", "power_peak_max", "power_delta_pct", "power_peak_per_particle_w",
           "com_height_mm_by_species", "lacey_index"]


def measure(run_dir: Path, from_cycle: float) -> tuple[dict, dict]:
    """(row, series): the run's row (without the deltas) and what the figure draws."""
    from_cycle = check_from_cycle(from_cycle)
    first = int(math.ceil(from_cycle - 1e-9))
    config = load_config(Path(run_dir) / "config.yaml")
    frequency = config.vibration.frequency
    with Trajectory(run_dir) as traj:
        d = np.asarray(traj.diameter, float)
        species = np.asarray(traj.species, int)
        series = {}
        for key, name in SERIES.items():
            if name not in set(traj.observable_names()):
                raise ValueError(f"{run_dir}: no {name} series (run it with statistics: true)")
            _, t, v, _ = traj.observable(name)
            series[key] = (np.asarray(t, float), np.asarray(v, float))
    n = len(d)
    row = {"run": run_name(run_dir), "particles": n, "mean_diameter_mm": float(d.mean()) * 1e3,
           "from_cycle": from_cycle}
    for key, (t, v) in series.items():
        peaks = cycle_maxima(t, v, frequency, first)
        if len(peaks) < 2:
            raise ValueError(f"{run_dir}: fewer than two whole cycles from cycle {first} on")
        row["cycles"] = len(peaks)
        median = cycle_peak(t, v, frequency, first=first)
        unit = "per_s" if key == "collision" else "w"
        row[f"{key}_peak_{unit}"] = median
        row[f"{key}_peak_min"], row[f"{key}_peak_max"] = float(peaks.min()), float(peaks.max())
        row[f"{key}_peak_per_particle_{unit}"] = median / n
    analysis = Path(run_dir) / "analysis"
    if not (analysis / "analysis.h5").exists():
        analyze_run(run_dir, from_cycle=from_cycle)
    with h5py.File(analysis / "analysis.h5", "r") as h:
        lacey = np.asarray(h["landings/lacey_index"][()], float)
        profile = None
        if "segregation" in h and len(lacey):
            g = h["segregation"]
            profile = (np.asarray(g["z_edges"][()]), np.asarray(g["fraction"][()])[-1],
                       np.asarray(g["com_height"][()])[-1])
    row["lacey_index"] = float(lacey[-1]) if len(lacey) else math.nan
    # positions are in the container's frame: the floor is z = 0 (warpdem.container)
    row["com_height_mm_by_species"] = ("" if profile is None else
                                       " ".join(f"{k}:{z * 1e3:.3f}" for k, z in enumerate(profile[2])))
    profile = None if profile is None else profile[:2]
    return row, {"series": series, "frequency": frequency, "profile": profile, "species": np.unique(species)}


def with_deltas(rows):
    """Each row's change of the two totals against the first row's [%]."""
    ref = rows[0]
    for r in rows:
        r["collision_delta_pct"] = 100.0 * (r["collision_peak_per_s"] / ref["collision_peak_per_s"] - 1.0)
        r["power_delta_pct"] = 100.0 * (r["power_peak_w"] / ref["power_peak_w"] - 1.0)
    return rows


def plot(rows, drawn, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for k, (row, d) in enumerate(zip(rows, drawn)):
        colour = f"C{k}"
        for ax, key, scale in ((axes[0], "collision", 1e-6), (axes[1], "power", 1e3)):
            t, v = d["series"][key]
            c = t * d["frequency"]
            keep = c >= max(0.0, np.floor(c.max()) - 2.0)
            ax.plot(c[keep], v[keep] * scale, color=colour, lw=1.0, label=f"{row['run']} (N = {row['particles']})")
        if d["profile"] is not None:
            edges, fraction = d["profile"]
            mid = 0.5 * (edges[1:] + edges[:-1]) * 1e3
            for s, style in zip(range(fraction.shape[0]), ("-", "--", ":")):
                axes[2].plot(fraction[s], mid, style, color=colour, label=f"{row['run']}, species {s}")
    axes[0].set_ylabel("pair collisions [1e6 / s]")
    axes[1].set_ylabel("dissipated power [mW]")
    for ax in axes[:2]:
        ax.set_xlabel("drive cycle")
        ax.legend(fontsize=7)
    axes[2].set_xlabel("volume fraction at the last landing")
    axes[2].set_ylabel("height over the floor [mm]")
    axes[2].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", help="run folders with statistics; the first is the reference (mono)")
    p.add_argument("--from-cycle", type=float, default=2.0)
    p.add_argument("--csv", type=Path)
    p.add_argument("--png", type=Path)
    args = p.parse_args(argv)
    measured = [measure(run, cycle) for run, cycle in (run_argument(r, args.from_cycle) for r in args.runs)]
    rows = with_deltas([m[0] for m in measured])
    print(f"{'run':24s} {'N':>7s} {'cycles':>6s} {'collisions/s (range)':>28s} {'delta':>7s} "
          f"{'power [W] (range)':>30s} {'delta':>7s} {'per particle [W]':>16s}  Lacey  mean heights [mm]")
    for r in rows:
        print(f"{r['run'][-24:]:24s} {r['particles']:7d} {r['cycles']:6d} {r['collision_peak_per_s']:10.4g} "
              f"({r['collision_peak_min']:.3g}-{r['collision_peak_max']:.3g}) {r['collision_delta_pct']:+6.1f}% "
              f"{r['power_peak_w']:10.4g} ({r['power_peak_min']:.3g}-{r['power_peak_max']:.3g}) "
              f"{r['power_delta_pct']:+6.1f}% {r['power_peak_per_particle_w']:16.4g}  {r['lacey_index']:5.2f}  "
              f"{r['com_height_mm_by_species']}")
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            writer = csv.DictWriter(fh, COLUMNS)
            writer.writeheader()
            writer.writerows({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()} for r in rows)
    if args.png:
        plot(rows, [m[1] for m in measured], args.png)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
