"""Estimated device bytes per particle of the paper's two layers at the lattice start (built on the CPU, ~1 min
per precision).

    python tools/memory_per_particle.py [--precision float64 float32]

``--precision``: storage of the contact history (config ``precision.history``), one line per layer each.
"""
import argparse

import warp as wp
wp.config.log_level = wp.LOG_WARNING
from warpdem.bench import build  # noqa: E402

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--precision", nargs="+", choices=("float64", "float32"), default=["float64", "float32"])
for precision in parser.parse_args().precision:
    for case in ("mono", "binary"):
        sim = build(case, 0.02, "cpu", precision=precision)
        c = sim.contacts.pairs.count.numpy()
        print(case, precision, sim.n, "capacity", sim.neighbors.capacity,
              "buckets", sim.neighbors.buckets, "bytes/particle %.0f" % (sim.memory_bytes() / sim.n),
              "tables B/p %.0f" % (sim.contacts.nbytes() / sim.n),
              "grid B/p %.0f" % (sim.neighbors.grid_bytes() / sim.n), "row mean %.2f max %d" % (c.mean(), c.max()),
              flush=True)
