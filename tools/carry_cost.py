"""What the history carry costs a neighbour-list rebuild (the linear search of issue 12 item 5).

    python tools/carry_cost.py [--case mixed] [--edge 0.004] [--device cpu] [--rounds 15]

Builds ``warpdem bench``'s case (``warpdem.bench.build``), lets it run ``--steps`` steps so its
rows hold their contacts, then times rebuilds (``NeighborList.rebuild``) two ways, interleaved so
that a busy machine slows both alike: with the old rows in place (each new pair's history is
looked up by a linear search of the old row, ``kernels.neighbors.find_partner``) and with the old
rows emptied first (count 0: no search, every pair starts fresh; the emptying is a memset outside
the timed call). Prints the medians, the carry's share of a rebuild, and a plain step's time for
scale. The carry's share of a whole run is that share times (rebuild time / step time) / (steps
per rebuild); docs/performance.md has the numbers.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import warp as wp

wp.config.log_level = wp.LOG_WARNING

from warpdem.bench import build  # noqa: E402


def timed_rebuild(sim, empty_rows: bool) -> float:
    """Seconds of one rebuild of ``sim``'s list, its old rows emptied first if ``empty_rows``."""
    neighbors = sim.neighbors
    if empty_rows:
        sim.contacts.pairs.count.zero_()
    wp.synchronize_device(sim.device)
    t0 = time.perf_counter()
    neighbors.rebuild(sim.integrator.state.position)
    wp.synchronize_device(sim.device)
    return time.perf_counter() - t0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--case", default="mixed")
    parser.add_argument("--edge", type=float, default=0.004, help="lateral box edge [m]")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--steps", type=int, default=300, help="steps before timing")
    parser.add_argument("--rounds", type=int, default=15, help="interleaved rounds of 3 rebuilds each way")
    args = parser.parse_args(argv)

    sim = build(args.case, args.edge, args.device, use_graph=False)
    sim.step(args.steps)
    count = sim.contacts.pairs.count.numpy()
    carried, fresh = [], []
    for _ in range(args.rounds):
        carried.append(np.median([timed_rebuild(sim, False) for _ in range(3)]))
        fresh.append(np.median([timed_rebuild(sim, True) for _ in range(3)]))
        sim.step(20)  # the emptied rebuilds reset every history: let the contacts close again
    with_carry, without = float(np.median(carried)), float(np.median(fresh))
    wp.synchronize_device(sim.device)
    t0 = time.perf_counter()
    sim.step(100)
    wp.synchronize_device(sim.device)
    step = (time.perf_counter() - t0) / 100
    print(f"{args.case}: {sim.n} particles on {args.device}, rows of {count.mean():.2f} partners "
          f"(longest {count.max()})")
    print(f"rebuild with the history carried {with_carry * 1e3:.3f} ms, with the old rows empty "
          f"{without * 1e3:.3f} ms: the carry is {(with_carry - without) / with_carry:.1%} of a rebuild")
    print(f"one step (its rebuilds included) {step * 1e3:.3f} ms: a rebuild is {with_carry / step:.2f} steps")


if __name__ == "__main__":
    main()
