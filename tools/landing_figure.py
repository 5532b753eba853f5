"""Top surface at a run's last landings, raw and on the pattern's scale: what an f/2 pattern looks like.

    python tools/landing_figure.py RUN_DIR OUT.png [--landings 4] [--title TEXT]

Reads the last ``--landings`` landing frames of RUN_DIR (``warpdem.h5md.Trajectory``), computes
their top surface as ``warpdem analyze`` does (one cell per largest diameter, the paper's
highest-grain surface) and draws two rows: the raw surface and the surface smoothed with the
Gaussian ``warpdem analyze`` correlates on (``pattern_smoothing``: 1/8 of the spectral-peak
wavelength). Each panel is titled with its cycle, its label as ``warpdem analyze`` gives it (``isotropic``
when the smoothed surface inverts against a landing up to two before or after it, among
those read) and its correlation with the landing before.
An f/2 pattern shows in the lower row as peaks and valleys that swap from one landing to the next.
"""

from __future__ import annotations

import argparse
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

from warpdem.analysis.heightfield import height_field  # noqa: E402
from warpdem.analysis.pattern import analyze_field  # noqa: E402
from warpdem.analysis.symmetry import FLAT_RMS_D  # noqa: E402
from warpdem.analysis.temporal import THRESHOLD, correlation, pattern_smoothing, smoothed  # noqa: E402
from warpdem.h5md import Trajectory  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir")
    parser.add_argument("out")
    parser.add_argument("--landings", type=int, default=4)
    parser.add_argument("--title", default=None)
    args = parser.parse_args(argv)
    traj = Trajectory(args.run_dir)
    try:
        d = np.asarray(traj.diameter, float)
        lengths = tuple(float(v) for v in np.asarray(traj.edges)[:2])
        periodic = tuple(bool(p) for p in np.asarray(traj.periodic)[:2])
        frequency = float(yaml.safe_load(traj.config_yaml)["vibration"]["frequency"])
        resolution = int(math.ceil(lengths[0] / float(d.max())))
        frames = np.flatnonzero(np.asarray(traj.kind) == 1)[-(args.landings + 2):]
        fields = [height_field(np.asarray(traj.positions[k], float), d, lengths, resolution, periodic=periodic)
                  for k in frames]
        cycles = [float(traj.time[k]) * frequency for k in frames]
    finally:
        traj.close()
    sigma = pattern_smoothing(fields)
    smooth = [smoothed(f.z, sigma, periodic) for f in fields]
    shown = range(2, len(fields))  # the first two only give the first panel its correlations
    fig, axes = plt.subplots(2, len(shown), figsize=(2.6 * len(shown), 6.2), squeeze=False)
    extent = (0, lengths[0] / d.max(), 0, lengths[1] / d.max())
    for col, i in enumerate(shown):
        # as warpdem analyze labels it: a surface inverting within two landings is a pattern
        around = [smooth[j] for j in (i - 2, i - 1, i + 1, i + 2) if 0 <= j < len(smooth)]
        inverts = any(correlation(smooth[i], z) <= -THRESHOLD for z in around)
        label = analyze_field(fields[i], flat_rms=FLAT_RMS_D * float(np.min(d)), rms=float(fields[i].z.std()),
                              subharmonic=inverts).label
        for row, (z, name) in enumerate(((fields[i].z, "raw"), (smooth[i], f"smoothed {sigma:.1f} cells"))):
            ax = axes[row, col]
            ax.imshow((z - z.mean()) / d.max(), origin="lower", extent=extent, cmap="viridis")
            ax.set_xticks([])
            ax.set_yticks([])
            if row == 0:
                ax.set_title(f"cycle {cycles[i]:.2f}: {label}\nr(prev) raw {correlation(fields[i].z, fields[i - 1].z):+.2f}",
                             fontsize=8)
            else:
                ax.set_title(f"{name}\nr(prev) {correlation(smooth[i], smooth[i - 1]):+.2f}", fontsize=8)
    if args.title:
        fig.suptitle(args.title, fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"{args.out}: landings at cycles {', '.join(f'{c:.2f}' for c in cycles[2:])}")


if __name__ == "__main__":
    main()
