"""Vibrate a layer from a YAML config and print its flight, cycle by cycle.

    python tools/run_layer.py configs/quickstart.yaml --cycles 3 [--device cuda:0]

Prints, 16 times a cycle, the phase, the container displacement s(t), the layer's
centre-of-mass height, its clearance above the floor (lowest particle bottom) and the
number of floor contacts, so take-off (clearance > 0, no floor contacts) and landing
(clearance back to ~0) are visible. Heights are in the container frame. For
runs with HDF5 output use `warpdem run CONFIG`.
"""

import argparse
import math
import time

import numpy as np
import warp as wp
import yaml

import warpdem


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("config")
    parser.add_argument("--cycles", type=float, default=3.0)
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args(argv)
    wp.config.log_level = wp.LOG_WARNING
    with open(args.config) as fh:
        sim = warpdem.Simulation(yaml.safe_load(fh), device=args.device)
    vib = sim.config.vibration
    print(f"{sim.n} particles, Gamma {vib.gamma(sim.config.gravity):.2f}, f {vib.frequency:g} Hz, "
          f"b {vib.amplitude * 1e6:.1f} um, dt {sim.dt:.3g} s ({vib.period / sim.dt:.0f} steps/cycle)")
    mass = sim.masses
    per_sample = max(1, int(round(vib.period / 16 / sim.dt)))
    samples = int(math.ceil(args.cycles * 16))
    start = time.perf_counter()
    print(f"{'cycle':>6s} {'phase/2pi':>9s} {'s(t) um':>8s} {'COM um':>8s} {'clearance um':>12s} {'floor contacts':>14s}")
    for _ in range(samples):
        sim.step(per_sample)
        state = sim.state()
        z = state["position"][:, 2]
        com = float(np.sum(mass * z) / mass.sum())
        clearance = float(np.min(z - 0.5 * state["diameter"]))
        floor = sim.floor_contacts()
        cycle = sim.time / vib.period
        print(f"{int(cycle):6d} {cycle % 1:9.3f} {float(vib.displacement(sim.time)) * 1e6:8.1f} "
              f"{com * 1e6:8.1f} {clearance * 1e6:12.2f} {floor:14d}", flush=True)
    elapsed = time.perf_counter() - start
    print(f"{sim.steps} steps in {elapsed:.1f} s: {sim.steps * sim.n / elapsed:.3g} particle-steps/s on {sim.device}")


if __name__ == "__main__":
    main()
