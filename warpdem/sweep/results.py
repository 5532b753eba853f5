"""The sweep's results: one row per point, repeats aggregated, CSV + HDF5, the two figures.

Files in the sweep folder:

- ``results.csv`` / ``results.h5`` (group ``points``): one row per point (:data:`COLUMNS`);
- ``results_aggregated.csv`` / ``results.h5`` (group ``aggregated``): one row per parameter set,
  repeats by seed folded (label counts and majority; mean and sample standard deviation of the
  numbers);
- ``pattern_map.png``: the (f*, Gamma) plane, the majority label of each parameter set, with
  the boundaries of validation.md section C (Bizon et al. 1998, Fig. 3) drawn as bands;
- ``wavelength_vs_frequency.png`` and ``fits.json``: wavelength and amplitude against f, one
  series per Gamma, with the least-squares fit lambda = c / f (c [m Hz]).
"""

from __future__ import annotations

import csv
import json
import math
from collections import Counter
from pathlib import Path

import numpy as np

#: Columns of the points table after the parameter columns: (name, unit, meaning).
COLUMNS = [
    ("name", "-", "point folder under points/"),
    ("status", "-", "finished or failed"),
    ("seed", "1", "repeat seed (particles.seed), -1 without repeats"),
    ("branch", "-", "continuation branch: up, down, or empty"),
    ("gamma", "1", "Gamma = b (2 pi f)^2 / g"),
    ("frequency", "Hz", "drive frequency f"),
    ("f_star", "1", "f sqrt(h / g)"),
    ("drive_amplitude", "m", "b"),
    ("layer_depth", "m", "h = sum N_i d_i"),
    ("label", "-", "most frequent symmetry label over the analysed landings (docs/analysis.md); no_landing"),
    ("landings", "1", "landings analysed"),
    ("temporal", "-", "most frequent temporal response over the snapshot phases (f, f/2, f/4, f/8; none if no other)"),
    ("wavelength", "m", "median over the landings"),
    ("amplitude", "m", "median surface peak-to-valley over the landings"),
    ("collision_frequency_peak", "1/s", "pair-collision frequency peak per cycle, median over the whole cycles "
     "from the analysis's from_cycle on, and from cycle 1 at least (cycle_peak; statistics runs)"),
    ("dissipated_power_peak", "W", "dissipated-power peak per cycle, the same cycles (cycle_peak; statistics runs)"),
    ("steps", "1", "steps run"),
    ("attempts", "1", "attempts of the last invocation"),
    ("wall_time", "s", "wall time of the last invocation (run and analysis)"),
    ("error", "-", "the last attempt's error of a failed point"),
]
UNITS = {name: unit for name, unit, _ in COLUMNS}
#: Numeric columns that the aggregated table gives as mean and spread.
NUMBERS = ("gamma", "frequency", "f_star", "drive_amplitude", "layer_depth", "landings", "wavelength", "amplitude",
           "collision_frequency_peak", "dissipated_power_peak", "steps", "wall_time")
#: Columns that differ between two runs of the same sweep (identical-table comparisons skip them).
WALL_CLOCK = ("wall_time", "attempts")

#: validation.md section C: boundaries in Gamma (low, high; None = not reported) per f* range.
F_STAR_RANGES = ((0.2, 0.3), (0.35, 0.45), (0.6, 1.4))
BOUNDARIES = (
    ("flat -> f/2 squares/stripes", ((2.57, 2.64), (2.34, 2.48), (2.25, 2.38))),
    ("-> f/2 hexagons", ((3.78, 4.16), (3.80, 3.99), (3.76, 4.02))),
    ("hexagons -> flat", ((4.42, 4.61), (4.19, 4.28), (4.16, 4.42))),
    ("flat -> f/4 squares/stripes", ((5.46, 5.46), (5.42, 5.47), (5.51, 5.69))),
    ("f/4 stripes -> f/4 hexagons", (None, None, (6.84, 7.03))),
)


# ---------------------------------------------------------------- one point
def majority(counts: dict, default="none") -> str:
    """Most frequent key (ties: alphabetical first)."""
    if not counts:
        return default
    best = max(counts.values())
    return sorted(k for k, v in counts.items() if v == best)[0]


def point_row(folder, config, task, summary=None) -> dict:
    """The table row of a finished point folder (its trajectory, and its analysis/summary.json
    unless an analysis ``summary`` is given)."""
    from ..h5md import Trajectory

    folder = Path(folder)
    if summary is None:
        summary = json.loads((folder / "analysis" / "summary.json").read_text(encoding="utf-8"))
    g = config.gravity
    vib = config.vibration
    layers = (config.particles or {}).get("layers")
    h = task.get("layer_depth")
    if h is None and layers:
        h = sum(item["diameter"] * item["count"] for item in layers)
    median = summary.get("median") or {}
    first = peak_cycles_from(task.get("from_cycle", 0.0))
    peaks = {}
    with Trajectory(folder) as traj:
        names = set(traj.observable_names())
        steps = int(traj.observable("com_height")[0][-1]) if "com_height" in names else -1
        for column, series in (("collision_frequency_peak", "statistics/pair_collision_frequency"),
                               ("dissipated_power_peak", "statistics/dissipated_power")):
            if series in names:
                _, t, values, _ = traj.observable(series)
                peaks[column] = cycle_peak(t, values, vib.frequency, first=first)
            else:
                peaks[column] = math.nan
    row = dict(task.get("params") or {})
    row.update({
        "name": task["name"], "status": "finished", "seed": -1 if task.get("seed") is None else int(task["seed"]),
        "branch": task.get("branch", ""), "gamma": vib.gamma(g) if g > 0 else math.nan,
        "frequency": vib.frequency, "f_star": vib.frequency * math.sqrt(h / g) if h and g > 0 else math.nan,
        "drive_amplitude": vib.amplitude, "layer_depth": h if h else math.nan,
        "label": majority(summary.get("labels") or {}, "no_landing"), "landings": int(summary.get("count") or 0),
        "temporal": temporal_label(summary),
        "wavelength": as_float(median.get("wavelength")), "amplitude": as_float(median.get("peak_to_valley")),
        **peaks, "steps": steps, "attempts": 1, "wall_time": math.nan, "error": "",
    })
    return row


def as_float(x) -> float:
    """``x`` as a float, NaN for None (strict JSON writes NaN as null)."""
    return math.nan if x is None else float(x)


def peak_cycles_from(from_cycle: float) -> int:
    """The first whole drive cycle whose peak a summary from ``from_cycle`` counts: from_cycle
    rounded up, and 1 at least (cycle 0 holds the lattice's drop onto the floor)."""
    return max(1, int(math.ceil(float(from_cycle) - 1e-9)))


def cycle_peak(time, values, frequency, first: int = 1) -> float:
    """Typical peak of a series (samples at ``time`` [s]): the median over the whole drive cycles
    from cycle ``first`` on of each cycle's largest sample.

    The first cycle (cycle 0) holds the lattice's initial drop onto the floor. Runs with fewer than
    two whole cycles from ``first`` on (and runs at rest) give the largest sample of the whole run.
    """
    v = np.asarray(values, float)
    if not len(v):
        return math.nan
    if frequency > 0:
        maxima = cycle_maxima(time, v, frequency, first)
        if len(maxima) >= 2:
            return float(np.median(maxima))
    return float(v.max())


def sample_cycles(time, frequency) -> np.ndarray:
    """Each sample's drive cycle (int): that of the midpoint of the interval it covers (a sample's
    ``time`` [s] is its interval's end; the interval is the median spacing)."""
    t = np.asarray(time, float)
    interval = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    return np.floor((t - 0.5 * interval) * frequency).astype(int)


def whole_cycles_end(time, frequency) -> int:
    """The first drive cycle that a series sampled at ``time`` [s] (each sample's time the end of
    the interval it covers) does not cover to its end; a last sample within half an interval of a
    cycle's end closes that cycle (0 for an empty series)."""
    t = np.asarray(time, float)
    if not len(t):
        return 0
    interval = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    return int(np.floor((t[-1] + 0.5 * interval) * frequency))


def cycle_maxima(time, values, frequency, first: int = 1, contiguous: bool = False) -> np.ndarray:
    """Each whole drive cycle's largest sample, cycles ``first`` on. ``time`` [s]: each sample's
    time, the end of the interval it covers (``StatisticsRecorder``'s series); a sample belongs to
    the cycle holding its interval's midpoint (as ``StatisticsRecorder.cycle_peaks``). A cycle is
    whole when the samples cover it from its start to its end, each within half an interval: a
    run's last cycle counts whether its last sample falls a rounding error before or after the
    cycle's end, and a series that starts mid-cycle leaves that cycle out, as it leaves out the
    cycles before its first sample. Cycles without a sample (a gap in the series, or samples
    sparser than one a cycle) are left out, unless ``contiguous``: then (for windows of several
    cycles, ``tools/paper_statistics.py``, which a missing cycle would shift) a series that does
    not cover cycle ``first`` from its start, or that misses a cycle, raises ``ValueError``."""
    t, v = np.asarray(time, float), np.asarray(values, float)
    if not len(v):
        return np.zeros(0)
    interval = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    cycle = sample_cycles(t, frequency)
    start = int(math.ceil((t[0] - 1.5 * interval) * frequency - 1e-9))  # the first cycle covered from its start
    end = whole_cycles_end(t, frequency)  # cycles before this one are whole
    lo = max(int(first), start)
    keep = (cycle >= lo) & (cycle < end)
    present, slot = np.unique(cycle[keep], return_inverse=True)  # the whole cycles with samples, in order
    maxima = np.full(len(present), -np.inf)
    np.maximum.at(maxima, slot, v[keep])
    if contiguous:
        if start > int(first):
            raise ValueError(f"cycle_maxima: the series starts in drive cycle {start - 1}, after the start of "
                             f"cycle {int(first)}")
        missing = sorted(set(range(lo, end)) - set(present.tolist()))
        if missing:
            raise ValueError(f"cycle_maxima: no sample in drive cycle {missing[0]} ({len(missing)} such cycles; "
                             f"a sample every {interval:.3g} s, a drive period of {1.0 / frequency:.3g} s): "
                             f"a gap in the series")
    return maxima


def temporal_label(summary: dict) -> str:
    """A point's temporal response: the majority over the snapshot phases, or, without phase
    frames (``output.snapshots_per_cycle: 0``), that of the landings (landing to landing)."""
    by_phase = summary.get("temporal_response_by_phase") or {}
    if by_phase:
        return temporal_majority(by_phase)
    landings = summary.get("temporal_response_of_landings")
    return landings["label"] if landings else "none"


def temporal_majority(temporal: dict) -> str:
    """The most frequent temporal response over the snapshot phases, ``none`` counted only if alone."""
    counts = Counter(v["label"] for v in temporal.values())
    patterned = {k: n for k, n in counts.items() if k != "none"}
    return majority(patterned or dict(counts))


# ---------------------------------------------------------------- tables
def collect(sweep_dir, sweep) -> list[dict]:
    """One row per point of ``sweep`` from the points' point.json (failed and missing included)."""
    from .records import read_record

    rows = []
    for p in sweep.points:
        record = read_record(Path(sweep_dir) / "points" / p.name) or {}
        row = record.get("row") if record.get("status") == "finished" else None
        if row is None:
            errors = record.get("errors") or []
            row = dict(p.params)
            row.update({"name": p.name, "status": record.get("status", "missing"),
                        "seed": -1 if p.seed is None else p.seed, "branch": p.branch,
                        "attempts": record.get("attempts", 0), "wall_time": record.get("wall_time", math.nan),
                        "error": errors[-1] if errors else ""})
        else:
            row = dict(row)
            row["attempts"] = record.get("attempts", 1)
        rows.append(filled(row))
    return rows


def filled(row: dict) -> dict:
    """``row`` with every column of :data:`COLUMNS`: "" (text) or NaN where missing, and NaN for a
    number that is None (strict JSON writes NaN as null; an empty CSV cell)."""
    for name, unit, _ in COLUMNS:
        row.setdefault(name, "" if unit == "-" else math.nan)
        if unit != "-" and row[name] is None:
            row[name] = math.nan
    return row


def aggregate(rows, axes) -> list[dict]:
    """Repeats folded: one row per (parameters without the seed, branch)."""
    groups = {}
    for row in rows:
        key = tuple(json.dumps(row.get(a), sort_keys=True) for a in axes) + (row.get("branch", ""),)
        groups.setdefault(key, []).append(row)
    out = []
    for members in groups.values():
        done = [r for r in members if r["status"] == "finished"]
        first = members[0]
        agg = {a: first.get(a) for a in axes}
        labels = Counter(r["label"] for r in done)
        temporal = Counter(r["temporal"] for r in done)
        agg.update({"branch": first.get("branch", ""), "repeats": len(members), "finished": len(done),
                    "failed": sum(r["status"] == "failed" for r in members),
                    "label": majority(dict(labels)) if done else "",
                    "label_counts": ";".join(f"{k}:{v}" for k, v in sorted(labels.items())),
                    "temporal": majority(dict(temporal)) if done else "",
                    "temporal_counts": ";".join(f"{k}:{v}" for k, v in sorted(temporal.items()))})
        for name in NUMBERS:
            values = np.array([float(r[name]) for r in done], float)
            finite = values[np.isfinite(values)]
            agg[f"{name}_mean"] = float(finite.mean()) if len(finite) else math.nan
            agg[f"{name}_std"] = float(finite.std(ddof=1)) if len(finite) > 1 else math.nan
        out.append(agg)
    return out


def point_columns(axes):
    return [a for a in axes if a not in UNITS] + [name for name, _, _ in COLUMNS]


def aggregated_columns(axes):
    cols = [a for a in axes if a not in UNITS] + ["branch", "repeats", "finished", "failed", "label", "label_counts",
                                                  "temporal", "temporal_counts"]
    for name in NUMBERS:
        cols += [f"{name}_mean", f"{name}_std"]
    return cols


def _unit(col):
    base = col.rsplit("_", 1)[0] if col.endswith(("_mean", "_std")) else col
    return UNITS.get(base, "")


def write_csv(path, rows, columns):
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow([f"{c} [{_unit(c)}]" if _unit(c) not in ("", "-") else c for c in columns])
        for r in rows:
            w.writerow([_cell(r.get(c)) for c in columns])


def read_csv(path, text=()) -> list[dict]:
    """The rows of a table written by :func:`write_csv` (``results.csv``, ``tools/runs_table.py
    --csv``) as :func:`point_row` makes them: headers without their `` [unit]``; the text columns
    (:data:`COLUMNS` of unit ``-``, and those named in ``text``) as written; numbers as int or
    float (``nan``, and an empty numeric cell, as NaN); JSON lists and objects decoded. Columns of
    :data:`COLUMNS` that the table lacks (an older version's) are filled as :func:`collect` fills
    a failed point's row (:func:`filled`: "" or NaN)."""
    text = {name for name, unit in UNITS.items() if unit == "-"} | set(text)
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = [name.split(" [", 1)[0] for name in next(reader)]
        rows = []
        for line in reader:
            rows.append(filled({name: cell if name in text else _parse(cell) for name, cell in zip(header, line)}))
        return rows


def _parse(cell: str):
    if cell == "":
        return None
    if cell[:1] in "[{":
        try:
            return json.loads(cell)
        except ValueError:
            return cell
    for kind in (int, float):
        try:
            return kind(cell)
        except ValueError:
            pass
    return cell


def _cell(v):
    if isinstance(v, float):
        return "nan" if math.isnan(v) else repr(v)
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    return "" if v is None else v


def write_tables(sweep_dir, sweep) -> dict:
    """results.csv, results_aggregated.csv and results.h5 in the sweep folder; returns the paths."""
    import h5py

    sweep_dir = Path(sweep_dir)
    rows = collect(sweep_dir, sweep)
    agg = aggregate(rows, sweep.axes)
    pcols, acols = point_columns(sweep.axes), aggregated_columns(sweep.axes)
    write_csv(sweep_dir / "results.csv", rows, pcols)
    write_csv(sweep_dir / "results_aggregated.csv", agg, acols)
    tmp = sweep_dir / "results.h5.tmp"
    with h5py.File(tmp, "w") as h:
        h.attrs["sweep"] = sweep.name
        for group, table, cols in (("points", rows, pcols), ("aggregated", agg, acols)):
            g = h.create_group(group)
            for c in cols:
                values = [r.get(c) for r in table]
                if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
                    data = np.array(values, dtype=float)
                else:
                    data = np.array([_cell(v) if not isinstance(v, str) else v for v in values],
                                    dtype=h5py.string_dtype())
                ds = g.create_dataset(c, data=data)
                if _unit(c) not in ("", "-"):
                    ds.attrs["unit"] = _unit(c)
    tmp.replace(sweep_dir / "results.h5")
    return {"rows": rows, "aggregated": agg}


# ---------------------------------------------------------------- fits and figures
def fit_inverse(frequency, wavelength):
    """Least-squares c of lambda = c / f [m Hz] over the finite pairs; (c, n, rms residual [m])."""
    f = np.asarray(frequency, float)
    lam = np.asarray(wavelength, float)
    ok = np.isfinite(f) & np.isfinite(lam) & (f > 0)
    f, lam = f[ok], lam[ok]
    if len(f) == 0:
        return math.nan, 0, math.nan
    c = float(np.sum(lam / f) / np.sum(1.0 / f**2))
    return c, int(len(f)), float(np.sqrt(np.mean((lam - c / f) ** 2)))


MARKERS = {"flat": ("o", "0.6"), "squares": ("s", "tab:blue"), "stripes": ("|", "tab:green"),
           "hexagons": ("h", "tab:red"), "mixed": ("D", "tab:purple"), "isotropic": ("*", "tab:brown"),
           "disordered": ("x", "k")}


def plot_pattern_map(agg, path):
    """Majority label per parameter set in the (f*, Gamma) plane, validation.md C bands on top."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5.5))
    colours = plt.cm.tab10(np.linspace(0, 1, 10))
    for k, (what, bands) in enumerate(BOUNDARIES):
        for (lo, hi), band in zip(F_STAR_RANGES, bands):
            if band is None:
                continue
            g0, g1 = band
            if g1 - g0 < 0.02:
                g0, g1 = g0 - 0.01, g1 + 0.01
            ax.fill_between([lo, hi], g0, g1, color=colours[k], alpha=0.3, lw=0,
                            label=what if (lo, hi) == F_STAR_RANGES[-1] else None)
    shown = set()
    for r in agg:
        x, y = r.get("f_star_mean", math.nan), r.get("gamma_mean", math.nan)
        if not (np.isfinite(x) and np.isfinite(y)):
            continue
        label = r["label"] or "failed"
        marker, colour = MARKERS.get(label, ("$?$", "k")) if label != "failed" else ("$!$", "tab:orange")
        temporal = r.get("temporal") or ""
        face = colour if temporal.startswith("f/") else "none"  # any subharmonic response: filled
        style = ({"c": colour} if marker in ("x", "|") or marker.startswith("$")  # unfilled markers
                 else {"edgecolors": colour, "facecolors": face})
        ax.scatter([x], [y], marker=marker, s=60, label=label if label not in shown else None, zorder=3, **style)
        shown.add(label)
        if r.get("branch"):
            ax.annotate(r["branch"][0], (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
    ax.set_xlabel("f* = f sqrt(h/g)")
    ax.set_ylabel("Gamma")
    ax.set_title("Pattern map (filled: f/2 or f/4 response); bands: validation.md C (Bizon et al. 1998)", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


#: Majority labels of a point without a pattern: its wavelength and amplitude are drawn (open
#: markers) but not fitted, since they measure noise or the pattern of a minority of its frames.
NO_PATTERN = ("flat", "disordered", "no_landing", "none")


def _columns(rows, *keys):
    """One float array per key over ``rows`` (NaN where a row lacks the key)."""
    return [np.array([r.get(k, math.nan) for r in rows], dtype=float) for k in keys]


def plot_wavelength(agg, path, fits_path):
    """Wavelength and amplitude against f per Gamma, each with a c / f fit (written to fits_path),
    and the dimensionless wavelength lambda / h against f* = f sqrt(h / g).

    The fits take the points whose majority ``label`` is a pattern (not one of NO_PATTERN; a row
    without a label counts as one); the others are drawn open and listed under ``excluded``."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(14, 4.2))
    fits = {}
    by_gamma = {}
    for r in agg:
        g = r.get("gamma_mean", math.nan)
        if np.isfinite(g):
            by_gamma.setdefault(round(g, 3), []).append(r)
    for gamma, rows in sorted(by_gamma.items()):
        rows = sorted(rows, key=lambda r: r["frequency_mean"])
        fitted = [r for r in rows if r.get("label", "pattern") not in NO_PATTERN]
        excluded = [r for r in rows if r.get("label", "pattern") in NO_PATTERN]
        f, lam, lam_s, amp, amp_s = _columns(fitted, "frequency_mean", "wavelength_mean", "wavelength_std",
                                             "amplitude_mean", "amplitude_std")
        c, n, rms = fit_inverse(f, lam)
        c_amp, n_amp, rms_amp = fit_inverse(f, amp)
        fits[f"{gamma:g}"] = {"gamma": gamma, "c": c, "c_unit": "m Hz", "points": n, "rms_residual": rms,
                              "amplitude_c": c_amp, "amplitude_points": n_amp, "amplitude_rms_residual": rms_amp,
                              "excluded": [{"frequency": float(r["frequency_mean"]), "label": r.get("label")}
                                           for r in excluded]}
        line = a1.errorbar(f, lam * 1e3, yerr=np.nan_to_num(lam_s) * 1e3, fmt="o", ms=4, capsize=2,
                           label=f"Gamma {gamma:g}")
        colour = line[0].get_color()
        if excluded:
            f_x, lam_x, amp_x = _columns(excluded, "frequency_mean", "wavelength_mean", "amplitude_mean")
            a1.plot(f_x, lam_x * 1e3, "o", ms=5, mfc="none", color=colour, label=f"Gamma {gamma:g}, no pattern (not fitted)")
            a2.plot(f_x, amp_x * 1e3, "o", ms=5, mfc="none", color=colour)
        if n:
            ff = np.linspace(np.nanmin(f[np.isfinite(lam)]), np.nanmax(f[np.isfinite(lam)]), 100)
            a1.plot(ff, c / ff * 1e3, "-", color=colour, lw=1, label=f"c/f, c = {c * 1e3:.3g} mm Hz")
        a2.errorbar(f, amp * 1e3, yerr=np.nan_to_num(amp_s) * 1e3, fmt="o", ms=4, capsize=2, color=colour,
                    label=f"Gamma {gamma:g}")
        if n_amp:
            ff = np.linspace(np.nanmin(f[np.isfinite(amp)]), np.nanmax(f[np.isfinite(amp)]), 100)
            a2.plot(ff, c_amp / ff * 1e3, "-", color=colour, lw=1, label=f"c/f, c = {c_amp * 1e3:.3g} mm Hz")
        h, f_star = _columns(fitted, "layer_depth_mean", "f_star_mean")
        a3.errorbar(f_star, lam / h, yerr=np.nan_to_num(lam_s) / h, fmt="o-", ms=4, capsize=2, color=colour,
                    label=f"Gamma {gamma:g}")
    for ax, what, x in ((a1, "wavelength [mm]", "f [Hz]"), (a2, "amplitude (peak-to-valley) [mm]", "f [Hz]"),
                        (a3, "wavelength / layer depth h", "f* = f sqrt(h/g)")):
        ax.set_xlabel(x)
        ax.set_ylabel(what)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    if not any(v["points"] for v in fits.values()):
        a1.text(0.5, 0.5, "no point has a wavelength (flat or disordered)", transform=a1.transAxes, ha="center",
                fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    from .. import jsonio

    Path(fits_path).write_text(jsonio.dumps(fits, indent=2), encoding="utf-8")
    return fits


def write_results(sweep_dir, sweep) -> dict:
    """Tables and (with matplotlib) both figures; returns {"rows", "aggregated", "figures"}."""
    out = write_tables(sweep_dir, sweep)
    sweep_dir = Path(sweep_dir)
    figures = []
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return {**out, "figures": figures}
    plot_pattern_map(out["aggregated"], sweep_dir / "pattern_map.png")
    plot_wavelength(out["aggregated"], sweep_dir / "wavelength_vs_frequency.png", sweep_dir / "fits.json")
    figures = [sweep_dir / "pattern_map.png", sweep_dir / "wavelength_vs_frequency.png"]
    return {**out, "figures": figures}
