"""How the analysis labels a simulated layer's landings (issue 13 item 11: labels on simulated patterns).

    python tools/label_calibration.py RUN_DIR [RUN_DIR ...] [--from-cycle 10] [--csv OUT.csv]

For each run folder: runs ``warpdem analyze`` on its landing frames (``analyze_run``), keeps the
landings from ``--from-cycle`` on (after the transient), and prints one line: landings, label
counts, medians of Q2 / Q4 / Q6, the significance (above 1: a pattern) and the spectral-peak
wavelength [in grain diameters and across the box], and the landing-to-landing temporal response
twice: on the raw top surface and smoothed to the pattern's scale (what ``warpdem analyze`` uses;
the smoothing width here comes from the kept landings, analyze's from all of them), labelled in
drive cycles from the landings' spacing (``landing_interval``, column ``cycles_per_frame``: a
layer that lands every other cycle and inverts reads f/4).
The wavelength here is the spectral peak of every frame, labelled a pattern or not (``analyze``
reports it only for patterns). ``--csv`` writes the lines as a table.
"""

from __future__ import annotations

import argparse
import csv
import math
from collections import Counter
from pathlib import Path

import numpy as np

from warpdem.analysis.heightfield import height_field
from warpdem.analysis.run import analyze_run
from warpdem.analysis.spectrum import radial_spectrum
from warpdem.analysis.temporal import landing_interval, pattern_smoothing, temporal_response
from warpdem.h5md import Trajectory


def calibrate(run_dir: Path, from_cycle: float) -> dict:
    """One run's landing labels and temporal response after ``from_cycle`` (dict of the table's columns)."""
    folder = analyze_run(run_dir)
    with open(folder / "landings.csv") as fh:
        rows = [r for r in csv.DictReader(fh) if float(r["cycle [1]"]) >= from_cycle]
    traj = Trajectory(run_dir)
    try:
        d = np.asarray(traj.diameter, float)
        lengths = tuple(float(v) for v in np.asarray(traj.edges)[:2])
        periodic = tuple(bool(p) for p in np.asarray(traj.periodic)[:2])
        resolution = int(math.ceil(lengths[0] / float(d.max())))
        steps = {int(float(r["step [1]"])) for r in rows}
        frames = [k for k in range(len(traj.step)) if int(traj.step[k]) in steps and int(traj.kind[k]) == 1]
        fields = [height_field(np.asarray(traj.positions[k], float), d, lengths, resolution, periodic=periodic)
                  for k in frames]
    finally:
        traj.close()
    cycles_per_frame = landing_interval([float(r["cycle [1]"]) for r in rows])
    raw = temporal_response([f.z for f in fields], cycles_per_frame=cycles_per_frame)
    sigma = pattern_smoothing(fields)
    smooth = temporal_response([f.z for f in fields], smooth=sigma, periodic=periodic, cycles_per_frame=cycles_per_frame)
    peaks = [w for w in (radial_spectrum(f).wavelength for f in fields) if np.isfinite(w)]
    wavelength = float(np.median(peaks)) if peaks else math.nan

    def median(name):
        return float(np.nanmedian([float(r[name]) for r in rows])) if rows else math.nan

    return {
        "run": run_dir.name, "landings": len(rows), "from_cycle": from_cycle,
        "labels": " ".join(f"{k} {v}" for k, v in Counter(r["label [-]"] for r in rows).most_common()),
        "q2": median("q2 [1]"), "q4": median("q4 [1]"), "q6": median("q6 [1]"),
        "significance": median("significance [1]"),
        "wavelength_d": wavelength / float(d.max()), "wavelengths_across": min(lengths) / wavelength,
        "raw_lag1": raw.lag1, "raw_lag2": raw.lag2, "raw_label": raw.label,
        "smoothed_lag1": smooth.lag1, "smoothed_lag2": smooth.lag2, "smoothed_label": smooth.label,
        "smoothing_cells": sigma, "cycles_per_frame": cycles_per_frame,
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dirs", nargs="+", type=Path)
    parser.add_argument("--from-cycle", type=float, default=10.0, help="first drive cycle kept")
    parser.add_argument("--csv", type=Path, default=None)
    args = parser.parse_args(argv)
    lines = []
    for run_dir in args.run_dirs:
        c = calibrate(run_dir, args.from_cycle)
        lines.append(c)
        print(f"{c['run']}: {c['landings']} landings from cycle {c['from_cycle']:g}: {c['labels']}; "
              f"Q2/Q4/Q6 {c['q2']:.2f}/{c['q4']:.2f}/{c['q6']:.2f}, significance {c['significance']:.2f}; "
              f"spectral peak {c['wavelength_d']:.1f} d ({c['wavelengths_across']:.1f} across); "
              f"landing to landing raw {c['raw_lag1']:+.2f}/{c['raw_lag2']:+.2f} ({c['raw_label']}), "
              f"smoothed over {c['smoothing_cells']:.1f} cells {c['smoothed_lag1']:+.2f}/{c['smoothed_lag2']:+.2f} "
              f"({c['smoothed_label']}; landings {c['cycles_per_frame']} cycles apart)")
    if args.csv is not None:
        with open(args.csv, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(lines[0]))
            writer.writeheader()
            writer.writerows(lines)


if __name__ == "__main__":
    main()
