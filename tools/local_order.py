"""Are a run's patterns locally ridges (stripes, labyrinths), hexagons, or neither?

    python tools/local_order.py RUN_DIR[@C] [RUN_DIR[@C] ...] --from-cycle 10 [--stack M] \
        [--csv OUT.csv] [--png OUT.png]

For each landing frame from cycle C on (``RUN_DIR@C``; else ``--from-cycle``), or for each
``--stack`` consecutive landings' alternating-sign mean (f/2 patterns): the top surface
(``warpdem.analysis.heightfield.height_field``, one cell per largest diameter, as ``warpdem
analyze``), its spectral wavelength, and ``warpdem.analysis.local_order.field_order`` against 8
phase-randomised surrogates: the median structure-tensor coherence, its ratio to the surrogates',
the triad skewness and its size in the surrogates' standard deviations (z).

One row per run, medians over its fields: wavelength, coherence (and IQR), surrogate coherence,
ratio, |skewness|, |z|, the share of fields with |z| >= 3, the share of consecutive fields whose
skewness changes sign (f/2 hexagons alternate between peaks and cells), the share of the
surface's variance in the band (the measure's signal-to-noise), and the verdict
(``warpdem.analysis.local_order.verdict``: ``ridges``, ``hexagonal`` or ``as its spectrum``),
calibrated on Swift-Hohenberg labyrinths and hexagons and on random fields (docs/analysis.md
"Local order"). ``--png``: one field of each run, its surface and its coherence map.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np
from warpdem.analysis.heightfield import height_field
from warpdem.analysis.local_order import HEXAGONAL_Z, alternating_mean, field_order, local_order, verdict
from warpdem.analysis.run import check_from_cycle, from_cycle_on, run_argument, run_name
from warpdem.analysis.spectrum import radial_spectrum
from warpdem.config import load_config
from warpdem.h5md import Trajectory

COLUMNS = ["run", "gamma", "frequency_hz", "from_cycle", "stack", "fields", "wavelength_mm", "coherence",
           "coherence_p25", "coherence_p75", "surrogate_coherence", "ratio", "skewness_abs", "skewness_z_abs",
           "share_z_over_3", "sign_alternation", "band_fraction", "verdict"]


def measure(run_dir: Path, from_cycle: float, draws: int = 8, stack: int = 1):
    """(row, example): the run's row of the table and its last field's (field, LocalOrder, cycle).
    ``stack``: analyse the alternating-sign mean of each ``stack`` consecutive landings
    (``alternating_mean``, for f/2 patterns) instead of single landings."""
    from_cycle = check_from_cycle(from_cycle)
    traj = Trajectory(run_dir)
    config = load_config(Path(run_dir) / "config.yaml")
    vibration, gravity = config.vibration, float(config.gravity)
    d = np.asarray(traj.diameter, dtype=float)
    lengths = tuple(float(v) for v in np.asarray(traj.edges)[:2])
    periodic = tuple(bool(p) for p in np.asarray(traj.periodic)[:2])
    resolution = int(math.ceil(lengths[0] / float(d.max())))
    cycles = np.asarray(traj.time, dtype=float) * vibration.frequency
    frames = np.flatnonzero((np.asarray(traj.kind) == 1) & from_cycle_on(cycles, from_cycle))
    measured, example = [], None
    for group in range(0, len(frames) - stack + 1, stack):
        ks = frames[group:group + stack]
        field = alternating_mean(height_field(np.asarray(traj.positions[j], dtype=float), d, lengths, resolution,
                                              periodic=periodic) for j in ks)
        wavelength = radial_spectrum(field).wavelength
        if not np.isfinite(wavelength):
            continue
        measured.append(field_order(field, wavelength, draws=draws, seed=int(ks[-1])))
        example = (field, local_order(field, wavelength), float(cycles[ks[-1]]))
    row = {"run": run_name(run_dir), "gamma": vibration.gamma(gravity), "frequency_hz": vibration.frequency,
           "from_cycle": from_cycle, "stack": stack, "fields": len(measured)}
    if not measured:
        return {**row, **{k: math.nan for k in COLUMNS[6:-1]}, "verdict": "none"}, None
    col = {name: np.array([getattr(m, name) for m in measured]) for name in
           ("wavelength", "coherence", "surrogate_coherence", "ratio", "skewness", "skewness_z", "band_fraction")}
    signs = np.sign(col["skewness"])
    row.update({
        "wavelength_mm": float(np.median(col["wavelength"])) * 1e3,
        "coherence": float(np.median(col["coherence"])),
        "coherence_p25": float(np.percentile(col["coherence"], 25)),
        "coherence_p75": float(np.percentile(col["coherence"], 75)),
        "surrogate_coherence": float(np.median(col["surrogate_coherence"])),
        "ratio": float(np.median(col["ratio"])),
        "skewness_abs": float(np.median(np.abs(col["skewness"]))),
        "skewness_z_abs": float(np.median(np.abs(col["skewness_z"]))),
        "share_z_over_3": float(np.mean(np.abs(col["skewness_z"]) >= HEXAGONAL_Z)),
        # consecutive fields whose skewness has opposite signs: 1 for f/2 hexagons (peaks, then cells)
        "sign_alternation": float(np.mean(signs[1:] != signs[:-1])) if len(signs) > 1 else math.nan,
        "band_fraction": float(np.median(col["band_fraction"])),
    })
    row["verdict"] = verdict(row["coherence"], row["ratio"], row["skewness_abs"], row["skewness_z_abs"])
    return row, example


def plot(examples, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(examples), figsize=(3.2 * len(examples), 6.2), squeeze=False)
    for col, (row, (field, order, cycle)) in enumerate(examples):
        extent = (0, field.lengths[0] * 1e3, 0, field.lengths[1] * 1e3)
        axes[0, col].imshow((field.z - field.z.mean()) * 1e3, origin="lower", extent=extent, cmap="viridis")
        axes[0, col].set_title(f"{row['run'][-28:]}\nGamma {row['gamma']:g}, {row['frequency_hz']:.1f} Hz, "
                               f"cycle {cycle:.1f}", fontsize=7)
        im = axes[1, col].imshow(order.coherence, origin="lower", extent=extent, cmap="magma", vmin=0, vmax=1)
        axes[1, col].set_title(f"coherence {order.median:.2f} ({row['verdict']})", fontsize=7)
        for ax in axes[:, col]:
            ax.set_xlabel("x [mm]", fontsize=7)
            ax.tick_params(labelsize=6)
    fig.colorbar(im, ax=axes[1, :].tolist(), shrink=0.8, label="coherence")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", help="run folders; RUN_DIR@C takes that run's landings from cycle C on")
    p.add_argument("--from-cycle", type=float, default=10.0)
    p.add_argument("--draws", type=int, default=8, help="phase-randomised surrogates per field")
    p.add_argument("--stack", type=int, default=1,
                   help="analyse the alternating-sign mean of this many consecutive landings (f/2 patterns)")
    p.add_argument("--csv", type=Path)
    p.add_argument("--png", type=Path)
    args = p.parse_args(argv)
    runs = [run_argument(r, args.from_cycle) for r in args.runs]
    rows, examples = [], []
    print(f"{'run':30s} {'Gamma':>5s} {'f [Hz]':>7s} {'fields':>6s} {'lambda':>6s} {'coherence (IQR)':>17s} "
          f"{'surr.':>5s} {'ratio':>5s} {'|skew|':>6s} {'|z|':>5s} {'z>3':>4s} {'alt.':>4s} {'band':>4s}  verdict")
    for run, cycle in runs:
        row, example = measure(run, cycle, args.draws, args.stack)
        rows.append(row)
        if example is not None:
            examples.append((row, example))
        print(f"{row['run'][-30:]:30s} {row['gamma']:5.2f} {row['frequency_hz']:7.2f} {row['fields']:6d} "
              f"{row['wavelength_mm']:6.3f} {row['coherence']:5.3f} ({row['coherence_p25']:.2f}-{row['coherence_p75']:.2f}) "
              f"{row['surrogate_coherence']:5.3f} {row['ratio']:5.2f} {row['skewness_abs']:6.3f} "
              f"{row['skewness_z_abs']:5.2f} {row['share_z_over_3']:4.2f} {row['sign_alternation']:4.2f} "
              f"{row['band_fraction']:4.2f}  {row['verdict']}", flush=True)
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            writer = csv.DictWriter(fh, COLUMNS)
            writer.writeheader()
            writer.writerows({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()} for r in rows)
    if args.png and examples:
        plot(examples, args.png)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
