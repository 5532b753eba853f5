"""Collision and dissipation peaks, and segregation, of mono, binary and ternary layers (the paper's
Figs. 22-24 and its segregation profiles), from run folders with statistics on.

    python tools/paper_statistics.py MONO BINARY TERNARY --from-cycle 4 [--window 2] \
        [--until-cycle U] [--csv OUT.csv] [--png OUT.png]

The first run is the reference (the mono layer). For each run, over the whole drive cycles from
``--from-cycle`` on (rounded up; never cycle 0, the lattice's drop): the median and range of each
cycle's (``--window W``: each W cycles') peak of the pair-collision frequency [1/s] (pair collisions begun per second, each pair
once) and of the total dissipated power [W] (``warpdem.sweep.results.cycle_maxima``; with
``--window 1``, the sweep table's columns with the same from_cycle, analysis revision 3 on; the
column ``windows`` counts the windows), both also divided by the
number of particles, and the change against the reference [%] of each total and of the power per
particle (the paper's "delta with respect to the monodisperse case" is of the totals, Fig. 23;
its Fig. 24 has total and per-particle power). At the last landing frame: each species' diameter
(species ids follow the config's layer order, not size: in the paper's ternary layer 0 = 0.16 mm,
2 = 0.12 mm, 1 = 0.08 mm), volume-weighted mean height over the floor [mm]
(``warpdem.analysis.segregation_profile``) and the Lacey index of species 0 against the rest
(``lacey_index_auto``; 0 segregated, 1 mixed). Lofted spheres: at each landing frame of the
whole cycles the peaks count (``landings_counted`` of them), the share [%] of spheres whose
centre is more than ``LOFT_DEPTHS`` layer depths (h = sum N_i d_i of the config's layers; NaN
without a layer recipe) over the floor, the median over those landings, of all spheres
(``lofted_pct``) and of each species (``lofted_pct_by_species``). A landing frame is taken just
after the first touch-down (docs/output.md), so this measures how stretched in height the layer
arrives: a compact layer has few lofted spheres, a layer that flies stretched to several depths
(or with grains bouncing high above it) many. ``compact_lofted_pct``: the same share at each
of those cycles' most compact frame (the smallest share among its phase and landing frames;
docs/output.md), the median over those ``compact_cycles``: a layer stretched only in flight has a
small one, a layer that stays dilute (a gas) a large one. With snapshots sparser than every cycle
(``output.snapshot_every_cycles`` > 1, or ``snapshots_per_cycle: 0``) a cycle without a phase
frame is judged by its landing frame alone, and one without any frame is left out. ``--until-cycle U``: everything from drive cycle U
on is left out (series, frames, the last landing), to compare runs of different lengths over the
same cycles. Nothing is written into the run folders.
``--png``: the two series against drive cycle over the last two cycles, and each species' volume
fraction against height at the last landing.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np

from warpdem.analysis.run import check_from_cycle, run_argument, run_name
from warpdem.analysis.segregation import lacey_index_auto, segregation_profile
from warpdem.config import load_config
from warpdem.h5md import Trajectory
from warpdem.sweep.results import cycle_maxima, peak_cycles_from, sample_cycles, whole_cycles_end

SERIES = {"collision": "statistics/pair_collision_frequency", "power": "statistics/dissipated_power"}
COLUMNS = ["run", "particles", "mean_diameter_mm", "species_mm", "from_cycle", "window", "until_cycle", "windows",
           "collision_peak_per_s", "collision_peak_min", "collision_peak_max", "collision_delta_pct",
           "collision_peak_per_particle_per_s",
           "power_peak_w", "power_peak_min", "power_peak_max", "power_delta_pct", "power_peak_per_particle_w",
           "power_per_particle_delta_pct", "last_landing_cycle", "com_height_mm_by_species", "lacey_index",
           "landings_counted", "lofted_pct", "lofted_pct_by_species", "compact_cycles", "compact_lofted_pct"]
LOFT_DEPTHS = 3.0  # at a landing, a sphere centred higher than this many layer depths h over the floor is lofted


def window_maxima(maxima, window: int) -> np.ndarray:
    """The largest of each ``window`` consecutive cycle maxima (an incomplete last window left out)."""
    m = np.asarray(maxima, float)
    whole = len(m) // window * window
    return m[:whole].reshape(-1, window).max(axis=1)


def frame_cycles(cycles, step_cycles: float) -> np.ndarray:
    """Each frame's drive cycle (int), from its time in cycles: frames fall on steps, so a frame
    within one step (``step_cycles`` [cycles]) before a cycle's start opens that cycle."""
    return np.floor(np.asarray(cycles, float) + step_cycles + 1e-12).astype(int)


def compact_share(shares, index, first: int, end: int) -> list[float]:
    """Each cycle's smallest share, cycles ``first`` to ``end`` - 1 (``shares``: one per frame,
    ``index``: each frame's cycle); a cycle without a frame is left out."""
    shares, index = np.asarray(shares, float), np.asarray(index, int)
    return [float(shares[index == c].min()) for c in range(first, end) if np.any(index == c)]


def measure(run_dir: Path, from_cycle: float, window: int = 1, until_cycle: int | None = None) -> tuple[dict, dict]:
    """(row, drawn): the run's row (without the deltas) and what the figure draws. ``window``:
    peaks over that many cycles (2 for a period-doubled layer, whose cycles alternate strong and
    weak impacts). ``until_cycle``: only what comes before that drive cycle counts (series samples,
    frames, the last landing), as if the run had ended there; None: the whole run."""
    from_cycle = check_from_cycle(from_cycle)
    first = peak_cycles_from(from_cycle)
    config = load_config(Path(run_dir) / "config.yaml")
    frequency = config.vibration.frequency
    recipe = (config.particles or {}).get("layers") or []  # h = sum N_i d_i; none: no lofted share
    depth = sum(float(layer["diameter"]) * int(layer["count"]) for layer in recipe)
    with Trajectory(run_dir) as traj:
        d = np.asarray(traj.diameter, float)
        species = np.asarray(traj.species, int)
        series = {}
        for key, name in SERIES.items():
            if name not in set(traj.observable_names()):
                raise ValueError(f"{run_dir}: no {name} series (run it with statistics: true)")
            _, t, v, _ = traj.observable(name)
            t, v = np.asarray(t, float), np.asarray(v, float)
            if until_cycle is not None:
                keep = sample_cycles(t, frequency) < until_cycle
                t, v = t[keep], v[keep]
            series[key] = (t, v)
        # the cycles counted: first to end - 1, end the series' first cycle not covered whole
        end = whole_cycles_end(series["collision"][0], frequency)
        kind, cycle_of = np.asarray(traj.kind), np.asarray(traj.time, float) * frequency
        steps = np.asarray(traj.step, float)
        step_cycles = float(cycle_of[-1] / steps[-1]) if len(steps) and steps[-1] > 0 else 0.0  # one step [cycles]
        index = frame_cycles(cycle_of, step_cycles)
        before = index < (until_cycle if until_cycle is not None else np.inf)
        landings = np.flatnonzero((kind == 1) & before)
        counted = np.flatnonzero((index >= first) & (index < end))
        # each counted frame's share of spheres above LOFT_DEPTHS * h over the floor (z = 0); the
        # landings' per-sphere flags, for the shares by species
        lofted, shares = [], []
        for i in counted if depth > 0 else ():  # no layer recipe: no lofted share
            high = np.asarray(traj.positions[i], float)[:, 2] > LOFT_DEPTHS * depth
            shares.append(float(high.mean()))
            if kind[i] == 1:
                lofted.append(high)
        last = None if not len(landings) else (np.asarray(traj.positions[landings[-1]], float),
                                                float(traj.time[landings[-1]]) * frequency)
        lengths = tuple(float(v) for v in np.asarray(traj.edges)[:2])
    n = len(d)
    row = {"run": run_name(run_dir), "particles": n, "mean_diameter_mm": float(d.mean()) * 1e3,
           "from_cycle": from_cycle, "window": window, "until_cycle": "" if until_cycle is None else until_cycle}
    windows = set()
    for key, (t, v) in series.items():
        peaks = window_maxima(cycle_maxima(t, v, frequency, first, contiguous=True), window)
        if len(peaks) < 2:
            until = "" if until_cycle is None else f" before cycle {until_cycle}"
            raise ValueError(f"{run_dir}: fewer than two whole windows of {window} cycles from cycle {first} on{until}")
        windows.add(len(peaks))
        unit = "per_s" if key == "collision" else "w"
        peak = float(np.median(peaks))  # window 1: as cycle_peak(..., first=first)
        row[f"{key}_peak_{unit}"], row[f"{key}_peak_per_particle_{unit}"] = peak, peak / n
        row[f"{key}_peak_min"], row[f"{key}_peak_max"] = float(peaks.min()), float(peaks.max())
    row["windows"] = min(windows)
    row["landings_counted"] = int(np.sum(kind[counted] == 1))
    # each counted cycle's most compact frame (its smallest share, phase and landing frames alike)
    compact = compact_share(shares, index[counted], first, end) if depth > 0 else []
    row["compact_cycles"] = len(compact)
    row["compact_lofted_pct"] = 100.0 * float(np.median(compact)) if compact else math.nan
    # each species by its diameter (species ids follow the config's order, not size)
    sizes = {int(k): float(d[species == k].mean()) for k in np.unique(species)}
    row["species_mm"] = " ".join(f"{k}:{sizes[k] * 1e3:.3g}" for k in sorted(sizes))
    row["lofted_pct"] = 100.0 * float(np.median([f.mean() for f in lofted])) if lofted else math.nan
    row["lofted_pct_by_species"] = " ".join(
        f"{k}:{100.0 * float(np.median([f[species == k].mean() for f in lofted])):.1f}" for k in sorted(sizes)) if lofted else ""
    profile = None
    row["last_landing_cycle"] = math.nan if last is None else last[1]
    if last is not None and len(sizes) > 1:
        # positions are in the container's frame: the floor is z = 0 (warpdem.container)
        profile = segregation_profile(last[0], d, species, bins=20)
        row["com_height_mm_by_species"] = " ".join(f"{k}:{profile.com_height[k] * 1e3:.3f}" for k in sorted(sizes))
        row["lacey_index"] = lacey_index_auto(last[0], d, species, lengths, reference=0)
    else:
        row["com_height_mm_by_species"], row["lacey_index"] = "", math.nan
    return row, {"series": series, "frequency": frequency, "profile": profile, "sizes": sizes}


def with_deltas(rows):
    """Each row's change against the first row's [%], of the totals and of the per-particle values
    (NaN where the first row's is 0)."""
    ref = rows[0]

    def delta(value, reference):
        return 100.0 * (value / reference - 1.0) if reference else math.nan

    for r in rows:
        r["collision_delta_pct"] = delta(r["collision_peak_per_s"], ref["collision_peak_per_s"])
        r["power_delta_pct"] = delta(r["power_peak_w"], ref["power_peak_w"])
        r["power_per_particle_delta_pct"] = delta(r["power_peak_per_particle_w"], ref["power_peak_per_particle_w"])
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
            half = 0.5 * float(np.median(np.diff(c))) if len(c) > 1 else 0.0
            keep = c >= max(0.0, np.floor(c.max() + half) - 2.0)  # the last two whole cycles (and a partial one after them)
            ax.plot(c[keep], v[keep] * scale, color=colour, lw=1.0, label=f"{row['run']} (N = {row['particles']})")
        if d["profile"] is not None:
            edges, fraction = d["profile"].z_edges, d["profile"].fraction
            mid = 0.5 * (edges[1:] + edges[:-1]) * 1e3
            by_size = sorted(d["sizes"], key=d["sizes"].get, reverse=True)  # largest first
            for k, style in zip(by_size, ("-", "--", ":")):
                axes[2].plot(fraction[k], mid, style, color=colour,
                             label=f"{row['run']}, {d['sizes'][k] * 1e3:.2g} mm")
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
    p.add_argument("--from-cycle", type=float, default=4.0)
    p.add_argument("--window", type=int, default=1,
                   help="peaks over this many cycles (2 for period-doubled layers); the column 'windows' counts them")
    p.add_argument("--until-cycle", type=int,
                   help="count only the drive cycles before this one (series, frames, last landing): "
                        "compares a longer run with a shorter one over the same cycles")
    p.add_argument("--csv", type=Path)
    p.add_argument("--png", type=Path)
    args = p.parse_args(argv)
    if args.window < 1:
        p.error("--window must be 1 or more")
    measured = [measure(run, cycle, args.window, args.until_cycle) for run, cycle in (run_argument(r, args.from_cycle) for r in args.runs)]
    rows = with_deltas([m[0] for m in measured])
    print(f"peaks over windows of {args.window} cycle(s) from cycle {args.from_cycle:g}"
          + (f" until cycle {args.until_cycle}" if args.until_cycle is not None else ""))
    print(f"{'run':24s} {'N':>7s} {'windows':>7s} {'collisions/s (range)':>28s} {'delta':>7s} "
          f"{'power [W] (range)':>30s} {'delta':>7s} {'per particle [W]':>16s} {'delta':>7s}  Lacey  "
          f"species [mm]: mean height [mm]; lofted [%] (landings); at the most compact frame [%] (cycles)")
    for r in rows:
        print(f"{r['run'][-24:]:24s} {r['particles']:7d} {r['windows']:7d} {r['collision_peak_per_s']:10.4g} "
              f"({r['collision_peak_min']:.3g}-{r['collision_peak_max']:.3g}) {r['collision_delta_pct']:+6.1f}% "
              f"{r['power_peak_w']:10.4g} ({r['power_peak_min']:.3g}-{r['power_peak_max']:.3g}) "
              f"{r['power_delta_pct']:+6.1f}% {r['power_peak_per_particle_w']:16.4g} "
              f"{r['power_per_particle_delta_pct']:+6.1f}%  {r['lacey_index']:5.2f}  "
              f"{r['species_mm']}: {r['com_height_mm_by_species']}; {r['lofted_pct']:.1f} "
              f"({r['lofted_pct_by_species']}; {r['landings_counted']}); {r['compact_lofted_pct']:.1f} ({r['compact_cycles']})")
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
