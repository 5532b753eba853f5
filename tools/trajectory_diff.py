"""Does this tree follow another tree's trajectory? Run one vibrated layer and save or compare it.

    PYTHONPATH=OLD_TREE python tools/trajectory_diff.py --save old.npz
    python tools/trajectory_diff.py --compare old.npz          # this tree against the saved run

The layer is ``warpdem bench``'s mono case on a 3 mm box (2,268 spheres of 0.16 mm, Gamma 4,
40 Hz) after a 0.5 ms settle, then ``--steps`` vibrated steps (default 1,000) on the CPU. The
comparison prints the largest position difference in particle diameters and the largest velocity
difference relative to the largest speed; a rewrite of the engine that keeps float64 storage must
stay within 1e-9 of a diameter over 1,000 steps (issue 12): compare with ``--precision float64``
(the contact history's default storage is float32, docs/model.md "Precision"; trees older than the
option store float64 and take no ``--precision``).
"""

from __future__ import annotations

import argparse

import numpy as np
import warp as wp

wp.config.log_level = wp.LOG_WARNING

from warpdem.bench import D1, build  # noqa: E402


def run(steps: int, device: str, edge: float, settle: float, sort_interval=None, precision=None) -> dict:
    extra = {} if sort_interval is None else {"sort_interval": sort_interval}  # older trees lack the options
    if precision is not None:
        extra["precision"] = precision
    sim = build("mono", edge, device, use_graph=False, **extra)
    sim.settle(settle, damping_rate=3000.0)
    sim.step(steps)
    st = sim.state()
    return {"position": st["position"], "velocity": st["velocity"], "angular_velocity": st["angular_velocity"],
            "rebuilds": sim.neighbor_rebuilds}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--edge", type=float, default=0.003)
    parser.add_argument("--settle", type=float, default=5.0e-4)
    parser.add_argument("--sort-interval", type=int, default=None,
                        help="steps between spatial reorderings (trees that have it; default: the tree's default)")
    parser.add_argument("--precision", choices=("float32", "float64"), default=None,
                        help="storage of the contact history (trees that have it; default: the tree's default)")
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--save")
    group.add_argument("--compare")
    args = parser.parse_args(argv)
    out = run(args.steps, args.device, args.edge, args.settle, args.sort_interval, args.precision)
    if args.save:
        np.savez(args.save, **out)
        print(f"saved {args.save}: {len(out['position'])} particles, {out['rebuilds']} rebuilds")
        return 0
    ref = np.load(args.compare)
    dx = np.abs(out["position"] - ref["position"]).max() / D1
    bitwise = all(np.array_equal(out[k], ref[k]) for k in ("position", "velocity", "angular_velocity"))
    dv = np.abs(out["velocity"] - ref["velocity"]).max() / max(np.abs(ref["velocity"]).max(), 1e-300)
    dw = np.abs(out["angular_velocity"] - ref["angular_velocity"]).max() / max(
        np.abs(ref["angular_velocity"]).max(), 1e-300)
    print(f"{args.steps} steps: max |dx| = {dx:.3e} d, max |dv| / max |v| = {dv:.3e}, "
          f"max |dw| / max |w| = {dw:.3e}; bitwise equal: {bitwise}; rebuilds {out['rebuilds']} "
          f"(reference {int(ref['rebuilds'])})")
    return 0 if dx < 1e-9 else 1


if __name__ == "__main__":
    raise SystemExit(main())
