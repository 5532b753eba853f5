"""Estimated device bytes per particle of the paper's two layers (built on the CPU, ~1 min per
precision and case), at the lattice start or, for ``mixed`` / ``binary_mixed``, as random beds after
the first rebuild (``warpdem bench``'s realistic cases, 108,900 / 326,800 spheres at 0.02 m; the
binary one takes a few minutes to relax).

    python tools/memory_per_particle.py [--precision float64 float32] [--cases mono binary mixed binary_mixed]

``--precision``: storage of the contact history (config ``precision.history``), one line per case each.
"""
import argparse

import numpy as np
import warp as wp
wp.config.log_level = wp.LOG_WARNING
from warpdem.bench import MIXED, build  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--precision", nargs="+", choices=("float64", "float32"), default=["float64", "float32"])
parser.add_argument("--cases", nargs="+", choices=("mono", "binary", *MIXED), default=["mono", "binary"])
parser.add_argument("--edge", type=float, default=0.02, help="box edge [m] (default the paper's 0.02)")
args = parser.parse_args()
for precision in args.precision:
    for case in args.cases:
        sim = build(case, args.edge, "cpu", precision=precision)
        if case in MIXED:
            sim.step(1)  # the first rebuild lists the bed's partners (and grows the spill pool)
        c = sim.contacts.pairs.count.numpy()
        spilled = int(np.maximum(c - sim.neighbors.capacity, 0).sum())
        print(case, precision, sim.n, "capacity", sim.neighbors.capacity, "spill pool", sim.neighbors.spill,
              "used %d (%.3f a particle)" % (spilled, spilled / sim.n), "walls", len(sim.contacts.wall_ids),
              "buckets", sim.neighbors.buckets, "bytes/particle %.0f" % (sim.memory_bytes() / sim.n),
              "tables B/p %.0f" % (sim.contacts.nbytes() / sim.n),
              "grid B/p %.0f" % (sim.neighbors.grid_bytes() / sim.n), "row mean %.2f max %d" % (c.mean(), c.max()),
              flush=True)
