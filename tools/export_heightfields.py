"""Export a run's frames as compact height fields (for analysis away from the GPU host).

    python tools/export_heightfields.py RUN_DIR OUT.npz [--resolution N]

Reads every frame of RUN_DIR/trajectory.h5md (``warpdem.h5md.Trajectory``), computes its top
surface with ``warpdem.analysis.heightfield.height_field`` at ``--resolution`` cells along x
(default: one cell per largest diameter, as ``warpdem analyze`` does) and writes one .npz:
``z_top`` and ``z_robust`` (frames, ny, nx) float32 [m] (the paper's highest-grain surface and the
packing-fraction one, docs/analysis.md), ``kind`` (0 phase frame, 1 landing), ``step``, ``time`` [s],
``lengths`` (Lx, Ly) [m], ``periodic``, ``diameter`` (largest) [m], ``frequency`` [Hz].
A 60k-sphere layer's frame is 40 kB this way instead of 0.7 MB of positions.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import yaml

from warpdem.analysis.heightfield import height_field
from warpdem.h5md import Trajectory


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_dir")
    parser.add_argument("out")
    parser.add_argument("--resolution", type=int, default=None)
    args = parser.parse_args(argv)
    traj = Trajectory(args.run_dir)
    d = np.asarray(traj.diameter, dtype=float)
    lengths = tuple(float(v) for v in np.asarray(traj.edges)[:2])
    periodic = tuple(bool(p) for p in np.asarray(traj.periodic)[:2])
    resolution = args.resolution or int(math.ceil(lengths[0] / float(d.max())))
    fields = {"top": [], "robust": []}
    for k in range(len(traj.step)):
        x = np.asarray(traj.positions[k], dtype=float)
        for surface, out in fields.items():
            out.append(height_field(x, d, lengths, resolution, periodic=periodic, surface=surface).z.astype(np.float32))
    frequency = float(yaml.safe_load(traj.config_yaml)["vibration"]["frequency"])
    np.savez_compressed(args.out, z_top=np.array(fields["top"]), z_robust=np.array(fields["robust"]), kind=np.asarray(traj.kind), step=np.asarray(traj.step),
                        time=np.asarray(traj.time), lengths=np.array(lengths), periodic=np.array(periodic),
                        diameter=float(d.max()), frequency=frequency)
    shape = fields["top"][0].shape if fields["top"] else None
    print(f"{args.out}: {len(fields['top'])} frames of {shape} cells")


if __name__ == "__main__":
    main()
