"""Throughput benchmark: the paper's layers vibrated at Gamma 4, f 40 Hz.

    warpdem-bench --device cuda:0 --cases mono binary
    warpdem-bench --device cuda:0 --cases mono --cycles 1
    warpdem-bench --device cpu --edge 0.003 --steps 200

Protocol per case and variant: build the lattice layer, settle it for ``--settle`` seconds
with the container at rest (settling drag on), so that every particle rests on its
neighbours, then switch the vibration on, run ``--warmup`` steps (compilation, graph
capture) and time ``--steps`` steps. That window (the first ~2% of the cycle at the
default sizes) is the layer pressed on the floor with all its contacts closed: the most
expensive state of a cycle. ``--cycles C`` then also times C whole drive cycles in
``--chunks`` pieces per cycle (flight, impact, rebuilds included) and reports each piece.

Reports particle-steps per second, contacts per particle, neighbour-list rebuilds
and device memory per particle. ``--edge`` shrinks the box (same layer recipe) for
CPU-sized runs. Timings exclude compilation and settling.
"""

from __future__ import annotations

import argparse
import itertools
import json
import time

import numpy as np
import warp as wp

from .simulation import Simulation

D1, D2 = 1.6e-4, 8.0e-5
#: The paper's layers, as ``particles.layers`` recipes.
LAYERS = {
    "mono": [{"diameter": D1, "count": 7}],
    "binary": [{"diameter": D1, "count": 5}, {"diameter": D2, "count": 4, "species": 1}],
}
#: Benchmark cases: the paper's layers, and "dense": 7 layers of 0.16 mm spheres on a simple cubic
#: lattice, lateral sides periodic, every lattice neighbour pressed by 1e-7 d, so ~6 open contacts
#: per particle from the first step (a contact-dense stand-in for a randomised layer, for the cost
#: of contacts and their statistics).
CASES = (*LAYERS, "dense")
DENSE_SQUEEZE = 1.0e-7  # relative overlap of lattice neighbours in the "dense" case


def _dense_particles(edge: float):
    side = int(edge / D1)
    spacing = D1 * (1.0 - DENSE_SQUEEZE)
    g = (np.arange(side) + 0.5) * spacing
    z = 0.5 * D1 * (1.0 - DENSE_SQUEEZE) + np.arange(7) * spacing
    x, y, zz = np.meshgrid(g, g, z, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), zz.ravel()]), side * spacing


def build(case: str, edge: float, device, gamma=4.0, frequency=40.0, use_graph=True, statistics=False):
    vibration = {"gamma": gamma, "frequency": frequency}
    if case == "dense":
        positions, width = _dense_particles(edge)
        config = {"container": {"size": [width, width, 0.12], "periodic": [True, True]}, "vibration": vibration}
        return Simulation.from_particles(config, positions=positions, diameters=np.full(len(positions), D1),
                                         device=device, use_graph=use_graph, statistics=statistics,
                                         overlap_tolerance=1e-6)
    config = {
        "container": {"size": [edge, edge, 0.12]},
        "vibration": vibration,
        "particles": {"layers": LAYERS[case], "delta": 0.002, "jitter": 0.0005, "seed": 1},
    }
    return Simulation(config, device=device, use_graph=use_graph, statistics=statistics)


def _device_bytes(device):
    device = wp.get_device(device)
    if device.is_cuda and wp.is_mempool_enabled(device):
        return wp.get_mempool_used_mem_current(device)
    return None


def _timed(sim, steps):
    """(seconds, rebuilds) of ``steps`` steps, device synchronised at both ends."""
    wp.synchronize_device(sim.device)
    rebuilds0 = sim.neighbor_rebuilds
    t0 = time.perf_counter()
    sim.step(steps)
    wp.synchronize_device(sim.device)
    return time.perf_counter() - t0, sim.neighbor_rebuilds - rebuilds0


def _contacts_per_particle(sim):
    return 2.0 * int(sim.open_contacts()[1].sum()) / sim.n  # open pair contacts, counted on the device


def measure(case, edge, device, warmup, steps, variant="graph", settle=2.0e-3, cycles=0.0, chunks=20,
            report=None):
    """One benchmark row (dict); with ``cycles`` > 0 its ``cycle`` entry lists the timed pieces.

    ``report``: called with each cycle piece as it is measured (progress on long runs).
    """
    t0 = time.perf_counter()
    before = _device_bytes(device)
    sim = build(case, edge, device, use_graph=variant != "nograph", statistics=variant == "stats")
    if settle > 0:
        sim.settle(settle, damping_rate=3000.0)
    sim.step(warmup)
    wp.synchronize_device(sim.device)
    setup = time.perf_counter() - t0
    elapsed, rebuilds = _timed(sim, steps)
    contacts = _contacts_per_particle(sim)
    list_rows = sim.contacts.pairs.count.numpy()  # partners per half-list row (capacity is per row)
    after = _device_bytes(sim.device)
    measured = (after - before) / sim.n if before is not None else None
    pieces = []
    if cycles > 0:
        period = sim.config.vibration.period
        per_piece = max(1, int(round(period / chunks / sim.dt)))
        for _ in range(int(round(cycles * chunks))):
            seconds, piece_rebuilds = _timed(sim, per_piece)
            pieces.append({"phase": (sim.time / period) % 1.0, "steps": per_piece, "seconds": seconds,
                           "particle_steps_per_s": sim.n * per_piece / seconds, "rebuilds": piece_rebuilds,
                           "contacts_per_particle": _contacts_per_particle(sim)})
            if report is not None:
                report(pieces[-1])
    row = {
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
        "contacts_per_particle": contacts,
        "capacity": sim.neighbors.capacity,
        "list_row_mean": float(list_rows.mean()),
        "list_row_max": int(list_rows.max()),
        "rebuilds": rebuilds,
        "bytes_per_particle": sim.memory_bytes() / sim.n,
        "measured_device_bytes_per_particle": measured,
        "setup_and_warmup_s": setup,
        "graph": sim.uses_graph,
        "settle_s": settle,
    }
    if pieces:
        steps_total = sum(p["steps"] for p in pieces)
        seconds_total = sum(p["seconds"] for p in pieces)
        row["cycle"] = pieces
        row["cycle_particle_steps_per_s"] = sim.n * steps_total / seconds_total
        row["cycle_rebuilds"] = sum(p["rebuilds"] for p in pieces)
        row["cycle_mean_contacts_per_particle"] = sum(p["contacts_per_particle"] for p in pieces) / len(pieces)
    return row


def _print_piece(p):
    print(f"    phase {p['phase']:5.3f}  {p['particle_steps_per_s']:11.3e} p-steps/s  "
          f"contacts/p {p['contacts_per_particle']:5.2f}  rebuilds {p['rebuilds']}", flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default=None)
    parser.add_argument("--cases", nargs="+", default=["mono", "binary"], choices=sorted(CASES))
    parser.add_argument("--edge", type=float, nargs="+", default=[0.02], help="box edge(s) [m]")
    parser.add_argument("--settle", type=float, default=2.0e-3, help="settling time at rest before the vibration [s]")
    parser.add_argument("--warmup", type=int, default=500, help="vibrated steps before the timed window")
    parser.add_argument("--steps", type=int, default=2000, help="timed steps (layer still on the floor)")
    parser.add_argument("--cycles", type=float, default=0.0, help="also time this many whole drive cycles")
    parser.add_argument("--chunks", type=int, default=20, help="timed pieces per cycle")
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
        r = measure(case, edge, args.device, args.warmup, args.steps, variant, settle=args.settle,
                    cycles=args.cycles, chunks=args.chunks, report=_print_piece)
        rows.append(r)
        print(f"{r['case']:8s} {r['variant']:8s} {r['edge_m']:7.4f} {r['particles']:8d} "
              f"{r['particle_steps_per_s']:11.3e} {r['steps_per_s']:9.1f} {r['contacts_per_particle']:10.2f} "
              f"{r['rebuilds']:8d} {r['bytes_per_particle']:10.0f} "
              f"{(r['measured_device_bytes_per_particle'] or 0):8.0f}  {r['device']}", flush=True)
        if "cycle" in r:
            print(f"    whole cycle: {r['cycle_particle_steps_per_s']:.3e} p-steps/s, {r['cycle_rebuilds']} rebuilds, "
                  f"mean contacts/p {r['cycle_mean_contacts_per_particle']:.2f}", flush=True)
        if args.json:  # rewritten after every row: a run cut short keeps what it measured
            with open(args.json, "w") as fh:
                json.dump(rows, fh, indent=2)
    return rows


if __name__ == "__main__":
    main()
