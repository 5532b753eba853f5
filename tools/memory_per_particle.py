"""Estimated device bytes per particle of the paper's two layers at the lattice start (built on the CPU, ~1 min).

    python tools/memory_per_particle.py
"""
import warp as wp
wp.config.log_level = wp.LOG_WARNING
from warpdem.bench import build
for case in ("mono", "binary"):
    sim = build(case, 0.02, "cpu")
    c = sim.contacts.pairs.count.numpy()
    print(case, sim.n, "capacity", sim.neighbors.capacity,
          "buckets", sim.neighbors.buckets, "bytes/particle %.0f" % (sim.memory_bytes() / sim.n),
          "grid B/p %.0f" % (sim.neighbors.grid_bytes() / sim.n), "row mean %.2f max %d" % (c.mean(), c.max()))
