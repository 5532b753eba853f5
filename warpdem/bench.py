"""Throughput benchmark: the paper's layers vibrated at Gamma 4, f 40 Hz.

    warpdem-bench --device cuda:0 --cases mono binary
    warpdem-bench --device cpu --cases small --steps 200

Reports particle-steps per second, contacts per particle, neighbour-list rebuilds
and device memory per particle. ``--edge`` shrinks the box (same layer recipe) for
CPU-sized runs. Timings exclude compilation and the settling warm-up.
"""

from __future__ import annotations

import argparse
import itertools
import json
import time

import warp as wp

from .simulation import Simulation

D1, D2 = 1.6e-4, 8.0e-5
CASES = {
    "mono": [{"diameter": D1, "count": 7}],
    "binary": [{"diameter": D1, "count": 5}, {"diameter": D2, "count": 4, "species": 1}],
}


def build(case: str, edge: float, device, gamma=4.0, frequency=40.0, use_graph=True, statistics=False):
    config = {
        "container": {"size": [edge, edge, 0.12]},
        "vibration": {"gamma": gamma, "frequency": frequency},
        "particles": {"layers": CASES[case], "delta": 0.002, "jitter": 0.0005, "seed": 1},
    }
    return Simulation(config, device=device, use_graph=use_graph, statistics=statistics)


def _device_bytes(device):
    device = wp.get_device(device)
    if device.is_cuda and wp.is_mempool_enabled(device):
        return wp.get_mempool_used_mem_current(device)
    return None


def measure(case, edge, device, warmup, steps, variant="graph"):
    t0 = time.perf_counter()
    before = _device_bytes(device)
    sim = build(case, edge, device, use_graph=variant != "nograph", statistics=variant == "stats")
    sim.step(warmup)
    wp.synchronize_device(sim.device)
    setup = time.perf_counter() - t0
    rebuilds0 = sim.neighbor_rebuilds
    t0 = time.perf_counter()
    sim.step(steps)
    wp.synchronize_device(sim.device)
    elapsed = time.perf_counter() - t0
    contacts = int(sim.open_contacts()[1].sum())  # open pair contacts, counted on the device
    after = _device_bytes(sim.device)
    measured = (after - before) / sim.n if before is not None else None
    return {
        "case": case,
        "variant": variant,
        "edge_m": edge,
        "particles": sim.n,
        "device": str(sim.device) + (f" ({sim.device.name})" if sim.device.is_cuda else ""),
        "dt_s": sim.dt,
        "steps": steps,
        "seconds": elapsed,
        "particle_steps_per_s": sim.n * steps / elapsed,
        "steps_per_s": steps / elapsed,
        "contacts_per_particle": 2.0 * contacts / sim.n,
        "capacity": sim.neighbors.capacity,
        "rebuilds": sim.neighbor_rebuilds - rebuilds0,
        "bytes_per_particle": sim.memory_bytes() / sim.n,
        "measured_device_bytes_per_particle": measured,
        "setup_and_warmup_s": setup,
        "graph": sim._use_graph,
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default=None)
    parser.add_argument("--cases", nargs="+", default=["mono", "binary"], choices=sorted(CASES))
    parser.add_argument("--edge", type=float, nargs="+", default=[0.02], help="box edge(s) [m]")
    parser.add_argument("--warmup", type=int, default=2000)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--variants", nargs="+", default=["graph"], choices=["graph", "nograph", "stats"],
                        help="graph: CUDA graph replay; nograph: kernel launches one by one; stats: graph with "
                             "collision/energy statistics on")
    parser.add_argument("--json", default=None, help="write the results to this file")
    args = parser.parse_args(argv)
    wp.config.log_level = wp.LOG_WARNING
    rows = []
    header = f"{'case':8s} {'variant':8s} {'edge m':>7s} {'N':>8s} {'p-steps/s':>11s} {'steps/s':>9s} {'contacts/p':>10s} " \
             f"{'rebuilds':>8s} {'B/particle':>10s} {'GPU B/p':>8s}  device"
    print(header, flush=True)
    for case, edge, variant in itertools.product(args.cases, args.edge, args.variants):
        r = measure(case, edge, args.device, args.warmup, args.steps, variant)
        rows.append(r)
        print(f"{r['case']:8s} {r['variant']:8s} {r['edge_m']:7.4f} {r['particles']:8d} "
              f"{r['particle_steps_per_s']:11.3e} {r['steps_per_s']:9.1f} {r['contacts_per_particle']:10.2f} "
              f"{r['rebuilds']:8d} {r['bytes_per_particle']:10.0f} "
              f"{(r['measured_device_bytes_per_particle'] or 0):8.0f}  {r['device']}", flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    return rows


if __name__ == "__main__":
    main()
