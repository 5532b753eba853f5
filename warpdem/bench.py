"""Throughput benchmark: the paper's layers vibrated at Gamma 4, f 40 Hz.

    warpdem-bench --device cuda:0 --cases mono binary
    warpdem-bench --device cuda:0 --cases mono --cycles 1
    warpdem-bench --device cpu --edge 0.003 --steps 200

Protocol per case and variant: build the lattice layer, settle it for ``--settle`` seconds
with the container at rest (settling drag on), so that every particle rests on its
neighbours, then switch the vibration on, run ``--warmup`` steps (compilation, graph
capture) and one step with a neighbour-list rebuild (rows as a vibrated layer's rebuilds leave
them: closed contacts first), and time ``--steps`` steps. That window (the first ~2% of the cycle at the
default sizes) is the layer pressed on the floor with all its contacts closed: the most
expensive state of a cycle. ``--cycles C`` then also times C whole drive cycles in
``--chunks`` pieces per cycle (flight, impact, rebuilds included) and reports each piece.

Reports particle-steps per second, contacts per particle, neighbour-list rebuilds
and device memory per particle. ``--edge`` shrinks the box (same layer recipe) for
CPU-sized runs. Timings exclude compilation and settling.

Cases: ``mono`` and ``binary``, the paper's column-stacked lattice layers; ``dense``, a simple
cubic lattice with every neighbour pressed; ``mixed`` and ``binary_mixed``, the same particle
sets as ``mono`` and ``binary`` in a random bed at rest under gravity (about 5 closed contacts
per particle) with the particle order scrambled, so that partner reads are random gathers: the
realistic state of a vibrated layer; ``pattern`` and ``pattern_mixed``, 6 layers of 0.16 mm
spheres in a 100 d (16 mm) box (58,806 spheres on the lattice, 59,776 in the random bed): a typical pattern study (the 60k-sphere row of
docs/performance.md; ``--edge`` overrides the box as for the others). Their packing is built on the host before the timing (a
random tile of about 12 d repeated across the box: 3 s mono, 18 s binary on a 2-core machine;
cached per process, so the variants of a case reuse it).
"""

from __future__ import annotations

import argparse
import functools
import json
import time

import numpy as np
import warp as wp
from scipy.spatial import cKDTree

from .config import SimulationConfig
from .materials import series, sphere_mass, wall_loading_stiffness
from .reference_engine import ReferenceEngine
from .simulation import Simulation

D1, D2 = 1.6e-4, 8.0e-5
#: The paper's layers, as ``particles.layers`` recipes.
LAYERS = {
    "mono": [{"diameter": D1, "count": 7}],
    "binary": [{"diameter": D1, "count": 5}, {"diameter": D2, "count": 4, "species": 1}],
    "pattern": [{"diameter": D1, "count": 6}],  # a typical pattern study: 6 layers, 100 d box (58,806)
}
#: Box edge of a case when ``--edge`` is not given [m]: the paper's 2 cm, 100 d for the pattern layer.
DEFAULT_EDGE = {"pattern": 100 * D1, "pattern_mixed": 100 * D1}
#: Benchmark cases: the paper's layers; "dense": 7 layers of 0.16 mm spheres on a simple cubic
#: lattice, lateral sides periodic, every lattice neighbour pressed by 1e-7 d, so ~6 open contacts
#: per particle from the first step (a contact-dense stand-in for a randomised layer, for the cost
#: of contacts and their statistics); "mixed" / "binary_mixed" / "pattern_mixed": the particles of
#: "mono" / "binary" / "pattern" (same counts per box, to a tile's rounding) in a random bed at rest,
#: indices scrambled (_mixed_particles).
MIXED = {"mixed": "mono", "binary_mixed": "binary", "pattern_mixed": "pattern"}
CASES = (*LAYERS, "dense", *MIXED)
DENSE_SQUEEZE = 1.0e-7  # relative overlap of lattice neighbours in the "dense" case
#: Lateral width of the random tile the mixed beds repeat [large diameters]; a box edge holds
#: round(edge / (MIXED_TILE d)) tiles a side (at least one).
MIXED_TILE = 12.0
#: FIRE iterations of the mixed beds: (load / weight, iterations), compaction then relaxation.
MIXED_SCHEDULE = ((1.0e4, 1000), *((10.0 ** (4.0 - 0.5 * k), 300) for k in range(1, 9)), (1.0, 500))


def default_edge(case: str) -> float:
    """The box edge a case runs at when none is given [m]."""
    return DEFAULT_EDGE.get(case, 0.02)


def _dense_particles(edge: float):
    side = int(edge / D1)
    spacing = D1 * (1.0 - DENSE_SQUEEZE)
    g = (np.arange(side) + 0.5) * spacing
    z = 0.5 * D1 * (1.0 - DENSE_SQUEEZE) + np.arange(7) * spacing
    x, y, zz = np.meshgrid(g, g, z, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), zz.ravel()]), side * spacing


def _soft_sphere_bed(d, width, stiffness, wall_stiffness, weight, rng, repeats=1):
    """A random bed of spheres in static equilibrium on a floor, lateral sides periodic (units: the
    largest diameter and its pair stiffness; returns positions (N, 3)).

    Frictionless linear springs (``stiffness(di, dj)``, ``wall_stiffness(d)``), minimised with FIRE
    (Bitzek et al. 2006) from random positions at packing fraction 0.62: compacted under 1e4 x the
    weight ``weight``, then relaxed through decreasing loads down to the real weight
    (``MIXED_SCHEDULE``, its iterations times ``repeats``), so that the overlaps end at the scale
    the weight sets (a few 1e-6 d) with the contact network of a jammed bed: the Simulation starts
    at rest in that network. Overlaps much larger than the weight's scale would throw the bed apart.
    """
    n = len(d)
    r = 0.5 * d
    dmax = float(d.max())
    height = float(np.sum(np.pi / 6.0 * d**3)) / (width**2 * 0.62)
    x = np.column_stack([rng.random(n) * width, rng.random(n) * width, r + rng.random(n) * (height - d)])
    inertia = d[:, None]  # FIRE's masses: any positive choice; this one gives all contacts one frequency
    k_wall = wall_stiffness(d)
    skin = 0.1 * dmax
    lists = {}

    def neighbours():
        y = x.copy()
        y[:, :2] = np.mod(y[:, :2], width)
        y[:, :2] = np.where(y[:, :2] >= width, 0.0, y[:, :2])  # cKDTree wants [0, width)
        y[:, 2] = np.clip(y[:, 2], 0.0, None) + dmax
        tree = cKDTree(y, boxsize=[width, width, 2.0 * y[:, 2].max() + 10.0 * dmax])
        pairs = tree.query_pairs(dmax + skin, output_type="ndarray")
        dy = y[pairs[:, 0]] - y[pairs[:, 1]]
        dy[:, :2] -= width * np.round(dy[:, :2] / width)
        pairs = pairs[np.einsum("ij,ij->i", dy, dy) < (r[pairs[:, 0]] + r[pairs[:, 1]] + skin) ** 2]
        i, j = pairs[:, 0], pairs[:, 1]
        lists.update(i=i, j=j, reach=r[i] + r[j], k=stiffness(d[i], d[j]), reference=x.copy())

    def forces(load):
        i, j = lists["i"], lists["j"]
        dx = x[i] - x[j]
        dx[:, :2] -= width * np.round(dx[:, :2] / width)
        dist = np.sqrt(np.einsum("ij,ij->i", dx, dx))
        f = dx * (lists["k"] * np.maximum(lists["reach"] - dist, 0.0) / dist)[:, None]
        F = np.empty_like(x)
        for a in range(3):
            F[:, a] = np.bincount(i, f[:, a], n) - np.bincount(j, f[:, a], n)
        F[:, 2] += k_wall * np.maximum(r - x[:, 2], 0.0) - load * weight
        return F

    neighbours()
    v = np.zeros_like(x)
    dt, alpha, downhill = 0.1, 0.1, 0  # FIRE's step, mixing, and steps since the last stop
    for load, iterations in MIXED_SCHEDULE:
        for _ in range(iterations * repeats):
            F = forces(load)
            a = F / inertia
            if np.sum(F * v) > 0.0:  # FIRE: steer the velocity along the force, speed up
                v = (1.0 - alpha) * v + alpha * a * (np.linalg.norm(v) / max(np.linalg.norm(a), 1e-300))
                downhill += 1
                if downhill > 5:
                    dt, alpha = min(1.1 * dt, 1.0), 0.99 * alpha
            else:  # going uphill: stop, step back half a step, slow down
                x -= 0.5 * dt * v
                v[:] = 0.0
                dt, alpha, downhill = 0.5 * dt, 0.1, 0
            v += a * dt
            x += v * dt
            if np.abs(x - lists["reference"]).max() > 0.5 * skin:
                neighbours()
    x[:, :2] = np.mod(x[:, :2], width)
    x[:, :2] = np.where(x[:, :2] >= width, 0.0, x[:, :2])  # np.mod of a tiny negative can round to width
    return x


@functools.lru_cache(maxsize=8)
def _mixed_tile(layer: str, width: float, seed: int = 1):
    """One periodic tile of the random bed of ``layer``'s particle set: (positions [m], diameters [m],
    species), the recipe's counts per area. Cached: the variants of a case reuse it."""
    cfg = SimulationConfig()
    particle, wall = cfg.particle_material, cfg.wall_material
    d_list, species = [], []
    for layer_spec in LAYERS[layer]:
        d = layer_spec["diameter"]
        count = int(round(layer_spec["count"] * (width / (d * 1.002)) ** 2))  # the recipe's delta 0.002
        d_list.append(np.full(count, d))
        species.append(np.full(count, layer_spec.get("species", 0)))
    diameters = np.concatenate(d_list)
    species = np.concatenate(species)
    k0 = series(particle.youngs_modulus * D1, particle.youngs_modulus * D1)  # the large pair's K_l
    weight = sphere_mass(diameters, particle.density) * cfg.gravity / (k0 * D1)
    x = _soft_sphere_bed(
        diameters / D1, width / D1,
        lambda a, b: series(particle.youngs_modulus * a, particle.youngs_modulus * b) * D1 / k0,
        lambda a: wall_loading_stiffness(a * D1, particle, wall) / k0,
        weight, np.random.default_rng(seed), repeats=len(LAYERS[layer]))  # a binary mix relaxes slower
    return x * D1, diameters, species


def _mixed_particles(case: str, edge: float, seed: int = 1):
    """(positions, diameters, species, width) of a mixed case: ``round(edge / tile)`` tiles a side,
    the whole set in a random order (a seeded permutation)."""
    tiles = max(1, int(round(edge / (MIXED_TILE * D1))))
    width = edge / tiles
    x, d, s = _mixed_tile(MIXED[case], width)
    shifts = np.array([(a * width, b * width, 0.0) for a in range(tiles) for b in range(tiles)])
    positions = (x[None, :, :] + shifts[:, None, :]).reshape(-1, 3)
    order = np.random.default_rng(seed).permutation(len(positions))
    return positions[order], np.tile(d, tiles * tiles)[order], np.tile(s, tiles * tiles)[order], edge


def build(case: str, edge: float, device, gamma=4.0, frequency=40.0, use_graph=True, statistics=False,
          sort_interval=None, precision=None):
    """The case's Simulation on a box of lateral ``edge`` [m] (``sort_interval``: steps between spatial
    reorderings, None = the default; ``precision``: storage of the contact history, "float32" or
    "float64", None = the default)."""
    vibration = {"gamma": gamma, "frequency": frequency}
    neighbors = {} if sort_interval is None else {"sort_interval": int(sort_interval)}
    extra = {} if precision is None else {"precision": {"history": precision}}
    if case in MIXED:
        positions, diameters, species, width = _mixed_particles(case, edge)
        config = {"container": {"size": [width, width, 0.12], "periodic": [True, True]}, "vibration": vibration,
                  "neighbors": neighbors, **extra}
        return Simulation.from_particles(config, positions=positions, diameters=diameters, species=species,
                                         device=device, use_graph=use_graph, statistics=statistics)
    if case == "dense":
        positions, width = _dense_particles(edge)
        config = {"container": {"size": [width, width, 0.12], "periodic": [True, True]}, "vibration": vibration,
                  "neighbors": neighbors, **extra}
        return Simulation.from_particles(config, positions=positions, diameters=np.full(len(positions), D1),
                                         device=device, use_graph=use_graph, statistics=statistics,
                                         overlap_tolerance=1e-6)
    config = {
        "container": {"size": [edge, edge, 0.12]},
        "vibration": vibration,
        "particles": {"layers": LAYERS[case], "delta": 0.002, "jitter": 0.0005, "seed": 1},
        "neighbors": neighbors,
        **extra,
    }
    return Simulation(config, device=device, use_graph=use_graph, statistics=statistics)


#: Benchmark variants: how the step runs.
VARIANTS = {
    "graph": "CUDA graph replay, the config defaults (particles in the order they were made, history float32)",
    "nograph": "kernel launches one by one",
    "graph16": "CUDA graph replay, 16 steps to a graph launch (Simulation.steps_per_graph)",
    "stats": "graph with collision/energy statistics on",
    "sorted": "graph, particles sorted in memory every 1000 steps and at the start (neighbors.sort_interval)",
    "unsorted": "graph, particles never reordered (sort_interval 0, the default: the mixed cases stay scrambled)",
    "fp32": "graph, contact history stored as float32 (precision.history; the default since 0bdfdfa)",
    "fp64": "graph, contact history stored as float64",
    "reference": "the straightforward reference: a hash-grid query every step, one thread per particle, full list, "
                 "no atomics (warpdem.reference_engine)",
}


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
    if hasattr(sim, "contacts_per_particle"):  # the reference engine counts its own
        return sim.contacts_per_particle()
    return 2.0 * int(sim.open_contacts()[1].sum()) / sim.n  # open pair contacts, counted on the device


def measure(case, edge, device, warmup, steps, variant="graph", settle=2.0e-3, cycles=0.0, chunks=20,
            report=None):
    """One benchmark row (dict); with ``cycles`` > 0 its ``cycle`` entry lists the timed pieces.

    ``report``: called with each cycle piece as it is measured (progress on long runs). Variant
    "reference": the ReferenceEngine copied from the settled and warmed-up Simulation runs its own
    ``warmup`` steps (compilation, graph capture), then is timed; ``rebuilds`` counts its grid
    builds (one a step), ``capacity`` and ``list_row_*`` its contact rows (full list, open contacts).
    ``spill_slots``: the engine's spill pool (rows longer than ``capacity`` continue there).
    """
    t0 = time.perf_counter()
    before = _device_bytes(device)
    sim = build(case, edge, device, use_graph=variant != "nograph", statistics=variant == "stats",
                sort_interval={"sorted": 1000, "unsorted": 0}.get(variant),
                precision={"fp32": "float32", "fp64": "float64"}.get(variant))
    if variant == "graph16":
        sim.steps_per_graph = 16
    built = time.perf_counter() - t0
    if settle > 0:
        sim.settle(settle, damping_rate=3000.0)
    sim.step(warmup)
    # A vibrated layer rebuilds its list every few dozen steps; a bed at rest has not rebuilt since
    # its contacts closed. One rebuild puts its rows as a rebuild leaves them (closed contacts first).
    sim.neighbors.request_rebuild()
    sim.step(1)
    engine = sim
    if variant == "reference":
        engine = ReferenceEngine.from_simulation(sim)
        engine.step(warmup)
    wp.synchronize_device(sim.device)
    setup = time.perf_counter() - t0
    elapsed, rebuilds = _timed(engine, steps)
    contacts = _contacts_per_particle(engine)
    list_rows = engine.pairs.count.numpy() if engine is not sim else sim.contacts.pairs.count.numpy()
    listed = sim.neighbors.pairs()  # device numbering: how far apart in memory a pair's particles are
    index_gap = float(np.abs(listed[:, 1] - listed[:, 0]).mean() / sim.n) if len(listed) else 0.0
    after = _device_bytes(sim.device)
    measured = (after - before) / sim.n if before is not None and engine is sim else None
    pieces = []
    if cycles > 0:
        period = sim.config.vibration.period
        per_piece = max(1, int(round(period / chunks / sim.dt)))
        for _ in range(int(round(cycles * chunks))):
            seconds, piece_rebuilds = _timed(engine, per_piece)
            pieces.append({"phase": (engine.time / period) % 1.0, "steps": per_piece, "seconds": seconds,
                           "particle_steps_per_s": sim.n * per_piece / seconds, "rebuilds": piece_rebuilds,
                           "contacts_per_particle": _contacts_per_particle(engine)})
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
        "capacity": engine.capacity if engine is not sim else sim.neighbors.capacity,
        "spill_slots": 0 if engine is not sim else sim.neighbors.spill,
        "list_row_mean": float(list_rows.mean()),
        "list_row_max": int(list_rows.max()),
        "pair_index_gap": index_gap,
        "rebuilds": rebuilds,
        "bytes_per_particle": engine.memory_bytes() / sim.n,
        "measured_device_bytes_per_particle": measured,
        "build_s": built,
        "setup_and_warmup_s": setup,
        "graph": engine.uses_graph,
        # what the graphs held at the end (a failed 16-step capture falls back to 1)
        "steps_per_graph": getattr(engine, "steps_per_graph", 1),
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
    parser.add_argument("--edge", type=float, nargs="+", default=None,
                        help="box edge(s) [m] (default: 0.02, the paper's box; 0.016 = 100 d for the pattern cases)")
    parser.add_argument("--settle", type=float, default=2.0e-3, help="settling time at rest before the vibration [s]")
    parser.add_argument("--warmup", type=int, default=500, help="vibrated steps before the timed window")
    parser.add_argument("--steps", type=int, default=2000, help="timed steps (layer still on the floor)")
    parser.add_argument("--cycles", type=float, default=0.0, help="also time this many whole drive cycles")
    parser.add_argument("--chunks", type=int, default=20, help="timed pieces per cycle")
    parser.add_argument("--variants", nargs="+", default=["graph"], choices=list(VARIANTS),
                        help="; ".join(f"{k}: {v}" for k, v in VARIANTS.items()))
    parser.add_argument("--json", default=None, help="write the results to this file")
    args = parser.parse_args(argv)
    wp.config.log_level = wp.LOG_WARNING
    rows = []
    header = f"{'case':12s} {'variant':9s} {'edge m':>7s} {'N':>8s} {'p-steps/s':>11s} {'steps/s':>9s} " \
             f"{'contacts/p':>10s} {'rebuilds':>8s} {'B/particle':>10s} {'GPU B/p':>8s}  device"
    print(header, flush=True)
    runs = [(case, edge, variant) for case in args.cases for edge in (args.edge or [default_edge(case)])
            for variant in args.variants]
    for case, edge, variant in runs:
        r = measure(case, edge, args.device, args.warmup, args.steps, variant, settle=args.settle,
                    cycles=args.cycles, chunks=args.chunks, report=_print_piece)
        rows.append(r)
        print(f"{r['case']:12s} {r['variant']:9s} {r['edge_m']:7.4f} {r['particles']:8d} "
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
