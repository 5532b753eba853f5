"""Are a run's patterns locally ridges (stripes, labyrinths), hexagons, or neither?

    python tools/local_order.py RUN_DIR[@C] [RUN_DIR[@C] ...] --from-cycle 10 [--stack M] \
        [--csv OUT.csv] [--png OUT.png]

For each landing frame from cycle C on (``RUN_DIR@C``; else ``--from-cycle``), or for each
``--stack`` consecutive landings' alternating-sign mean (f/2 patterns): the top surface
(``warpdem.analysis.heightfield.height_field``, one cell per largest diameter, as ``warpdem
analyze``), its spectral wavelength, and ``warpdem.analysis.local_order.field_order`` against 8
phase-randomised surrogates: the median structure-tensor coherence, its ratio to the surrogates',
the triad skewness and its size in the surrogates' standard deviations (z). A field without a
spectral peak, or whose peak is under ``MIN_WAVELENGTH_CELLS`` grid cells (a layer without a
pattern peaks at the grain scale), is skipped and counted in ``unresolved_fields``; a run with
none left reads ``none``.

One row per run, medians over its fields: wavelength, coherence (and IQR), surrogate coherence,
ratio, |skewness|, |z|, the share of fields with |z| >= 3, the share of consecutive fields whose
skewness changes sign (f/2 hexagons alternate between peaks and cells; pairs across a skipped
field left out), the share of the
surface's variance in the band (the measure's signal-to-noise), the triads' net share (the
normalised bispectrum over the band, signed by the skewness: hexagons 1, random phases about 0),
and the verdict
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
from warpdem.analysis.local_order import (HEXAGONAL_Z, alternating_mean, band_passed, field_order, local_order,
                                          resolves, triad_angles, verdict)
from warpdem.analysis.run import check_from_cycle, from_cycle_on, run_argument, run_name
from warpdem.analysis.spectrum import radial_spectrum
from warpdem.config import load_config
from warpdem.h5md import Trajectory

COLUMNS = ["run", "gamma", "frequency_hz", "from_cycle", "stack", "fields", "unresolved_fields", "wavelength_mm", "coherence",
           "coherence_p25", "coherence_p75", "surrogate_coherence", "ratio", "skewness_abs", "skewness_z_abs",
           "share_z_over_3", "sign_alternation", "band_fraction", "triad_share", "verdict"]


def measure(run_dir: Path, from_cycle: float, draws: int = 8, stack: int = 1, all_cycles: bool = False):
    """(row, example, series): the run's row of the table, its last field's (field, LocalOrder,
    cycle) and every field's (cycle, triad skewness, z). ``all_cycles``: the series (not the row)
    starts at cycle 0.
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
    landing = np.asarray(traj.kind) == 1
    frames = np.flatnonzero(landing if all_cycles else landing & from_cycle_on(cycles, from_cycle))
    measured, series, shares, last, unresolved, numbers = [], [], [], None, [], []
    for number, group in enumerate(range(0, len(frames) - stack + 1, stack)):
        ks = frames[group:group + stack]
        field = alternating_mean(height_field(np.asarray(traj.positions[j], dtype=float), d, lengths, resolution,
                                              periodic=periodic) for j in ks)
        wavelength = radial_spectrum(field).wavelength
        if not resolves(field, wavelength):  # no spectral peak, or one at the grain scale: no pattern to measure
            unresolved.append(float(cycles[ks[-1]]))
            continue
        numbers.append(number)  # the field's place among the landings (groups), to find neighbours
        measured.append(field_order(field, wavelength, draws=draws, seed=int(ks[-1])))
        shares.append(np.sign(measured[-1].skewness) * triad_angles(field, wavelength)[1].sum())
        series.append((float(cycles[ks[-1]]), measured[-1].skewness, measured[-1].skewness_z))
        last = (field, wavelength, float(cycles[ks[-1]]))
    # the figure's field: the last one, its coherence map computed once, here
    example = None if last is None else (last[0], local_order(last[0], last[1]), last[2])
    row = {"run": run_name(run_dir), "gamma": vibration.gamma(gravity), "frequency_hz": vibration.frequency,
           "from_cycle": from_cycle, "stack": stack, "fields": len(measured)}
    settled = from_cycle_on([c for c, _, _ in series], from_cycle)
    measured = [m for m, keep in zip(measured, settled) if keep]
    shares = [t for t, keep in zip(shares, settled) if keep]
    numbers = np.array([n for n, keep in zip(numbers, settled) if keep], dtype=int)
    row["fields"] = len(measured)
    row["unresolved_fields"] = int(np.count_nonzero(from_cycle_on(unresolved, from_cycle))) if unresolved else 0
    if not measured:
        return {**row, **{k: math.nan for k in COLUMNS[7:-1]}, "verdict": "none"}, None, series
    col = {name: np.array([getattr(m, name) for m in measured]) for name in
           ("wavelength", "coherence", "surrogate_coherence", "ratio", "skewness", "skewness_z", "band_fraction")}
    signs = np.sign(col["skewness"])
    row.update({
        "wavelength_mm": float(np.median(col["wavelength"])) * 1e3,
        "coherence": float(np.median(col["coherence"])),
        "coherence_p25": float(np.percentile(col["coherence"], 25)),
        "coherence_p75": float(np.percentile(col["coherence"], 75)),
        "surrogate_coherence": float(np.median(col["surrogate_coherence"])),
        "ratio": float(np.nanmedian(col["ratio"])) if np.isfinite(col["ratio"]).any() else math.nan,
        "skewness_abs": float(np.median(np.abs(col["skewness"]))),
        "skewness_z_abs": (float(np.nanmedian(np.abs(col["skewness_z"]))) if np.isfinite(col["skewness_z"]).any()
                           else math.nan),
        "share_z_over_3": float(np.mean(np.abs(col["skewness_z"]) >= HEXAGONAL_Z)),
        # consecutive fields (next landings, or groups; not across a skipped one) whose skewness has
        # opposite signs: 1 for f/2 hexagons (peaks, then cells)
        "sign_alternation": (float(np.mean((signs[1:] != signs[:-1])[np.diff(numbers) == 1]))
                             if np.any(np.diff(numbers) == 1) else math.nan),
        "band_fraction": float(np.median(col["band_fraction"])),
        "triad_share": float(np.median(shares)),
    })
    row["verdict"] = verdict(row["coherence"], row["ratio"], row["skewness_abs"], row["skewness_z_abs"])
    return row, example, series


def plot(examples, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, len(examples), figsize=(3.2 * len(examples), 8.8), squeeze=False)
    for col, (row, (field, order, cycle)) in enumerate(examples):
        extent = (0, field.lengths[0] * 1e3, 0, field.lengths[1] * 1e3)
        passed = band_passed(field, order.wavelength)
        top = float(np.abs(passed).max()) * 1e3
        axes[0, col].imshow(passed * 1e3, origin="lower", extent=extent, cmap="RdBu_r", vmin=-top, vmax=top)
        axes[0, col].set_title(f"{row['run'][-28:]}\nGamma {row['gamma']:g}, {row['frequency_hz']:.1f} Hz, "
                               f"cycle {cycle:.1f}", fontsize=7)
        im = axes[1, col].imshow(order.coherence, origin="lower", extent=extent, cmap="magma", vmin=0, vmax=1)
        axes[1, col].set_title(f"coherence {order.median:.2f}; run: {row['verdict']}", fontsize=7)
        edges, share = triad_angles(field, order.wavelength)
        axes[2, col].bar(0.5 * (edges[1:] + edges[:-1]), share, width=edges[1] - edges[0], color="C1")
        axes[2, col].axvline(120.0, color="0.5", ls="--", lw=0.8)
        axes[2, col].set_xlim(60, 180)
        axes[2, col].set_title(f"triads: net share {share.sum():+.2f}", fontsize=7)
        axes[2, col].set_xlabel("angle between k1 and k2 [degrees]", fontsize=7)
        for ax in axes[:2, col]:
            ax.set_xlabel("x [mm]", fontsize=7)
        for ax in axes[:, col]:
            ax.tick_params(labelsize=6)
    fig.subplots_adjust(hspace=0.45)
    fig.colorbar(im, ax=axes[1, :].tolist(), shrink=0.8, label="coherence")
    axes[0, 0].set_ylabel("band-passed surface [mm]", fontsize=7)
    axes[2, 0].set_ylabel("share of the triad skewness", fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_cycles(histories, path):
    """Each run's triad skewness against cycle, the fields of |z| >= 3 filled."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = min(3, len(histories))
    nrows = math.ceil(len(histories) / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(4.2 * cols, 2.5 * nrows), squeeze=False, sharey=True)
    for ax, (row, series) in zip(axes.flat, histories):
        if series:
            cycle, skew, z = (np.array(v) for v in zip(*series))
            strong = np.abs(z) >= HEXAGONAL_Z
            ax.plot(cycle, skew, "-", color="0.7", lw=0.8)
            ax.plot(cycle[strong], skew[strong], "o", ms=3.5, color="C3", label=f"|z| >= {HEXAGONAL_Z:g}")
            ax.plot(cycle[~strong], skew[~strong], "o", ms=3.5, mfc="none", color="C0", label=f"|z| < {HEXAGONAL_Z:g}")
        ax.axvline(row["from_cycle"], ls="--", color="0.5", lw=0.8)
        ax.axhline(0.0, color="0.85", lw=0.6)
        ax.set_title(f"{row['run']}: Gamma {row['gamma']:.2f}, {row['frequency_hz']:.1f} Hz", fontsize=8)
        ax.set_xlabel("cycle", fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel("triad skewness", fontsize=8)
    for ax in list(axes.flat)[len(histories):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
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
    p.add_argument("--png", type=Path, help="one field of each run: band-passed surface, coherence map")
    p.add_argument("--cycles", type=Path, help="triad skewness against cycle, every landing from cycle 0")
    args = p.parse_args(argv)
    runs = [run_argument(r, args.from_cycle) for r in args.runs]
    rows, examples, histories = [], [], []
    print(f"{'run':30s} {'Gamma':>5s} {'f [Hz]':>7s} {'fields':>6s} {'unres.':>6s} {'lambda':>6s} {'coherence (IQR)':>17s} "
          f"{'surr.':>5s} {'ratio':>5s} {'|skew|':>6s} {'|z|':>5s} {'z>3':>4s} {'alt.':>4s} {'band':>4s} {'triad':>5s}  verdict")
    for run, cycle in runs:
        row, example, series = measure(run, cycle, args.draws, args.stack, all_cycles=args.cycles is not None)
        histories.append((row, series))
        rows.append(row)
        if example is not None:
            examples.append((row, example))
        print(f"{row['run'][-30:]:30s} {row['gamma']:5.2f} {row['frequency_hz']:7.2f} {row['fields']:6d} "
              f"{row['unresolved_fields']:6d} "
              f"{row['wavelength_mm']:6.3f} {row['coherence']:5.3f} ({row['coherence_p25']:.2f}-{row['coherence_p75']:.2f}) "
              f"{row['surrogate_coherence']:5.3f} {row['ratio']:5.2f} {row['skewness_abs']:6.3f} "
              f"{row['skewness_z_abs']:5.2f} {row['share_z_over_3']:4.2f} {row['sign_alternation']:4.2f} "
              f"{row['band_fraction']:4.2f} {row['triad_share']:5.2f}  {row['verdict']}", flush=True)
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            writer = csv.DictWriter(fh, COLUMNS)
            writer.writeheader()
            writer.writerows({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()} for r in rows)
    if args.png and examples:
        plot(examples, args.png)
    if args.cycles:
        plot_cycles(histories, args.cycles)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
