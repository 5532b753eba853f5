"""Where the pair-force kernel's time goes: the real kernel against stripped-down copies of it.

    python tools/ablate_pair_forces.py --device cuda:0 --cases mixed binary_mixed [--repeats 200] [--json FILE]

Builds each case as ``warpdem bench`` does, settles it briefly and runs some vibrated steps, then
freezes the state and times ``--repeats`` launches of each variant below between two CUDA events
(GPU time per launch, no launch overhead from the host). The state does not move between launches
and the real kernels run with a zero history step (``dt = 0``: the history is rewritten with the
values it had), so every variant sees the same neighbour list, contacts and memory layout.

Variants (each does less than the one before it):

- ``pair_forces``: the engine's kernel (contact laws, history, partner atomics).
- ``no_partner_atomics``: the same, without the two ``atomic_add`` to the partner (6 float64
  atomics per contact); the particle's own sum still goes out with one atomic per vector.
- ``no_atomics``: also the particle's own sum as a plain store.
- ``gather_all``: no contact law; reads everything the real kernel reads of each listed partner
  (position, velocity, angular velocity, radius, stiffness, mass) and of its history slot.
- ``gather_positions``: only the partner's index, position and radius (the distance test).
- ``gather_all_packed``: ``gather_all`` with the partner's data packed in two records, (x, y, z, r)
  in 32 B and (v, w, K, m) in 64 B (two and four float64 sectors), instead of seven arrays: what
  packing the partner reads would gain.
- ``body_and_wall_forces``, ``kick_drift``, ``kick``: the rest of a step, for scale.

The same after a rebuild of the neighbour list (a rebuild lists each row's closed contacts
first, kernels.neighbors.copy_contact_rows; a bed at rest has not rebuilt since its contacts
closed), with the warp-level branch counts of each state (``warp_branch_counts``). Then,
optionally (``--sorted``), the particles are put in spatial order
(``Simulation.sort_particles``) and every variant is timed again: the difference is what memory
locality is worth to each part. Not a test: the numbers guide docs/performance.md.
"""

import argparse
import json
import time

import numpy as np
import warp as wp

wp.config.log_level = wp.LOG_WARNING

from warpdem.bench import build, default_edge  # noqa: E402
from warpdem.kernels import forces as kf  # noqa: E402
from warpdem.kernels import integrate as ki  # noqa: E402
from warpdem.kernels.contacts import (  # noqa: E402
    TABLE_STRUCTS,
    contact_slot,
    for_table,
    read_normal_force,
    read_overlap,
    read_tangential_force,
)
from warpdem.kernels.contact_laws import InteractionParams  # noqa: E402
from warpdem.kernels.state import Box, ParticleModel, ParticleState, minimum_image  # noqa: E402
from warpdem.kernels.stats import ContactStats  # noqa: E402


def _variants(table_struct):
    """The stripped-down kernels for tables of ``table_struct`` (closures: one module each):
    ({name: contact variant}, {name: gather variant}, the packed motion record's type)."""

    def contact_variant(partner_atomics: bool, own_atomic: bool):
        @wp.kernel(module="unique")
        def variant(model: ParticleModel, state: ParticleState, box: Box, contacts: table_struct,
                    params: InteractionParams, dt: wp.float64):
            i = wp.tid()
            xi = state.position[i]
            vi = state.velocity[i]
            wi = state.angular_velocity[i]
            ri = model.radius[i]
            ki_ = model.stiffness[i]
            mi = model.mass[i]
            fi = wp.vec3d(wp.float64(0.0), wp.float64(0.0), wp.float64(0.0))
            ti = wp.vec3d(wp.float64(0.0), wp.float64(0.0), wp.float64(0.0))
            for k in range(contacts.count[i]):
                slot = contact_slot(contacts, i, k)
                j = contacts.partner[slot]
                rj = model.radius[j]
                dx = minimum_image(xi - state.position[j], box)
                dist = wp.length(dx)
                S = ri + rj - dist
                if S <= wp.float64(0.0):
                    continue
                n = dx / dist
                kj = model.stiffness[j]
                mj = model.mass[j]
                wj = state.angular_velocity[j]
                vc = (vi + wp.cross(wi, -ri * n)) - (state.velocity[j] + wp.cross(wj, rj * n))
                F, ft, mr, diss, shear, slide, roll = kf.contact_update(
                    contacts, slot, S, n, vc, wi - wj, ki_ * kj / (ki_ + kj), mi * mj / (mi + mj),
                    ri * rj / (ri + rj), params, dt, 0)
                fi = fi + F
                ti = ti + wp.cross(-ri * n, ft) + mr
                if wp.static(partner_atomics):
                    wp.atomic_add(state.force, j, -F)
                    wp.atomic_add(state.torque, j, wp.cross(-rj * n, ft) - mr)
            if wp.static(own_atomic):
                wp.atomic_add(state.force, i, fi)
                wp.atomic_add(state.torque, i, ti)
            else:
                state.force[i] = fi
                state.torque[i] = ti

        return variant

    vec8d = wp.types.vector(length=8, dtype=wp.float64)

    def gather_variant(everything: bool, packed: bool):
        """Reads of each listed partner only; ``packed``: from (x, y, z, r) in 32 B and (v, w, K, m)
        in 64 B (``where``, ``motion``; the unpacked variants ignore them) instead of seven arrays."""

        @wp.kernel(module="unique")
        def variant(model: ParticleModel, state: ParticleState, box: Box, contacts: table_struct,
                    params: InteractionParams, dt: wp.float64, where: wp.array(dtype=wp.vec4d),
                    motion: wp.array(dtype=vec8d)):
            i = wp.tid()
            xi = state.position[i]
            ri = model.radius[i]
            acc = wp.vec3d(wp.float64(0.0), wp.float64(0.0), wp.float64(0.0))
            for k in range(contacts.count[i]):
                slot = contact_slot(contacts, i, k)
                j = contacts.partner[slot]
                xj = state.position[j]
                rj = wp.float64(0.0)
                if wp.static(packed):
                    pj = where[j]
                    xj = wp.vec3d(pj[0], pj[1], pj[2])
                    rj = pj[3]
                else:
                    rj = model.radius[j]
                dx = minimum_image(xi - xj, box)
                acc = acc + (ri + rj - wp.length(dx)) * dx
                if wp.static(everything):
                    history = read_normal_force(contacts, slot) + read_overlap(contacts, slot)
                    acc = acc + read_tangential_force(contacts, slot)
                    if wp.static(packed):
                        mj = motion[j]
                        acc = acc + wp.vec3d(mj[0] + mj[3], mj[1] + mj[4], mj[2] + mj[5])
                        acc = acc + (mj[6] + mj[7] + history) * dx
                    else:
                        acc = acc + state.velocity[j] + state.angular_velocity[j]
                        acc = acc + (model.stiffness[j] + model.mass[j] + history) * dx
            state.force[i] = acc  # a store, so that nothing is optimised away

        return variant

    gathers = {"gather_all": gather_variant(True, False), "gather_all_packed": gather_variant(True, True),
               "gather_positions": gather_variant(False, False)}
    return {"no_partner_atomics": contact_variant(False, True), "no_atomics": contact_variant(False, False)}, \
        gathers, vec8d


def _time(launch, repeats, device):
    """GPU time of one launch [us], averaged over ``repeats`` launches between two events (wall
    clock on the CPU)."""
    launch()  # compile and load outside the window
    wp.synchronize_device(device)
    if not device.is_cuda:
        t0 = time.perf_counter()
        for _ in range(repeats):
            launch()
        return (time.perf_counter() - t0) * 1e6 / repeats
    start, end = wp.Event(device, enable_timing=True), wp.Event(device, enable_timing=True)
    wp.record_event(start)
    for _ in range(repeats):
        launch()
    wp.record_event(end)
    return wp.get_event_elapsed_time(start, end) * 1e3 / repeats  # ms -> us


def _saved(sim):
    """Copies of what the variants overwrite: force, torque and both contact tables' history."""
    it = sim.integrator
    arrays = [it.state.force, it.state.torque]
    for table in (sim.contacts.pairs, sim.contacts.walls):
        arrays += [table.normal_force, table.overlap, table.tangential_force, table.sliding, table.rolling_torque]
    return [(a, wp.clone(a)) for a in arrays]


def ablate(sim, repeats):
    """{variant: us per launch} on ``sim``'s current (frozen) state, which is restored afterwards (so
    the run can go on)."""
    saved = _saved(sim)
    out = _ablate(sim, repeats)
    for array, copy in saved:
        wp.copy(array, copy)
    return out


def _ablate(sim, repeats):
    it = sim.integrator
    device, n = sim.device, sim.n
    table = sim.contacts.pairs
    struct = next(s for s in TABLE_STRUCTS.values() if isinstance(table, s.cls))
    stats = sim._no_stats  # noqa: SLF001 - the disabled statistics record of a step without statistics
    zero = 0.0
    args = [it.model, it.state, it.box, table, it.pair_params]
    out = {}
    real = for_table(kf.pair_forces, table)
    out["pair_forces"] = _time(lambda: wp.launch(real, n, inputs=[*args, zero, stats, it.neighbors.halt],
                                                 device=device), repeats, device)
    contact_variants, gathers, vec8d = _variants(struct)
    for name, kernel in contact_variants.items():
        out[name] = _time(lambda kernel=kernel: wp.launch(kernel, n, inputs=[*args, zero], device=device),
                          repeats, device)
    x, r = it.state.position.numpy(), it.model.radius.numpy()  # the packed partner records, made on the host
    v, w = it.state.velocity.numpy(), it.state.angular_velocity.numpy()
    packed = [wp.array(np.column_stack([x, r]), dtype=wp.vec4d, device=device),
              wp.array(np.column_stack([v, w, it.model.stiffness.numpy(), it.model.mass.numpy()]), dtype=vec8d,
                       device=device)]
    for name, kernel in gathers.items():
        out[name] = _time(lambda kernel=kernel: wp.launch(kernel, n, inputs=[*args, zero, *packed], device=device),
                          repeats, device)
    walls = for_table(kf.body_and_wall_forces, sim.contacts.walls)
    out["body_and_wall_forces"] = _time(lambda: wp.launch(walls, n, inputs=[
        it.model, it.state, it.walls, sim.contacts.walls, it.wall_params, sim._drive, it.gravity,  # noqa: SLF001
        0.0, it.dt, zero, it.clock, it.penetration_limit, it.errors, stats, it.neighbors.halt], device=device),
        repeats, device)
    out["kick_drift"] = _time(lambda: wp.launch(ki.kick_drift, n, inputs=[
        it.model, it.state, 0.0, sim._drive, it.clock, stats, it.neighbors.halt], device=device),  # noqa: SLF001
        repeats, device)
    out["kick"] = _time(lambda: wp.launch(ki.kick, n, inputs=[
        it.model, it.state, 0.0, it.speed_limit, it.clock, it.errors, it.neighbors.halt], device=device),
        repeats, device)
    return out


def warp_branch_counts(sim, width=32):
    """How often a warp of ``width`` consecutive rows takes the pair kernel's contact branch.

    Returns (loop iterations per warp, contact-branch passes per warp, the same if every row listed
    its closed contacts first, closed contacts per row, and the loop iterations per warp if the
    same pairs were owned by the lower index / by parity): the threads of a warp walk their rows in
    step, so the branch runs at slot k if any row of the warp has a closed contact (S_prev > 0) at k.
    """
    t = sim.contacts.pair_view()
    count, overlap = t["count"], t["overlap"]  # overlap: (rows, capacity)
    listed = np.arange(overlap.shape[1])[None, :] < count[:, None]
    closed = (overlap != 0) & listed
    pad = -len(count) % width

    def per_warp(a):
        return np.pad(a, ((0, pad), (0, 0))).reshape(-1, width, a.shape[1])

    def longest_per_warp(per_row):
        return float(np.pad(per_row, (0, pad)).reshape(-1, width).max(axis=1).mean())

    per_row = closed.sum(axis=1)
    # the same pairs in the same device order under each ownership rule (kernels.neighbors.owns_pair)
    rows = np.nonzero(listed)[0]
    partners = t["partner"][listed].astype(np.int64)
    lo, hi = np.minimum(rows, partners), np.maximum(rows, partners)
    by_lower = np.bincount(lo, minlength=len(count))
    by_parity = np.bincount(np.where((lo + hi) % 2 == 0, lo, hi), minlength=len(count))
    return (float(per_warp(listed).any(axis=1).sum(axis=1).mean()),
            float(per_warp(closed).any(axis=1).sum(axis=1).mean()),
            longest_per_warp(per_row), float(per_row.mean()), longest_per_warp(by_lower), longest_per_warp(by_parity))


def run_case(case, edge, device, settle, warmup, repeats, sorted_too):
    sim = build(case, edge, device, use_graph=True)
    if settle > 0:
        sim.settle(settle, damping_rate=3000.0)
    sim.step(warmup)
    wp.synchronize_device(sim.device)
    rows = sim.contacts.pairs.count.numpy()
    contacts = 2.0 * int(sim.open_contacts()[1].sum()) / sim.n
    result = {"case": case, "n": sim.n, "contacts_per_particle": contacts, "list_row_mean": float(rows.mean()),
              "list_row_max": int(rows.max()), "warp32_max_row_mean": float(
                  np.pad(rows, (0, -len(rows) % 32)).reshape(-1, 32).max(axis=1).mean()),
              "device": str(sim.device) + (f" ({sim.device.name})" if sim.device.is_cuda else ""),
              "branch_counts": {"scrambled": warp_branch_counts(sim)},
              "us_per_launch": {"scrambled": ablate(sim, repeats)}}
    # the rows as a rebuild leaves them once the contacts have closed (closed contacts first)
    sim.neighbors.request_rebuild()
    sim.step(1)
    wp.synchronize_device(sim.device)
    result["branch_counts"]["scrambled, rebuilt"] = warp_branch_counts(sim)
    result["us_per_launch"]["scrambled, rebuilt"] = ablate(sim, repeats)
    if sorted_too:
        sim.sort_particles()
        sim.step(1)  # a reordering is followed by a rebuild in the new order
        wp.synchronize_device(sim.device)
        result["branch_counts"]["sorted"] = warp_branch_counts(sim)
        result["us_per_launch"]["sorted"] = ablate(sim, repeats)
    return result


def print_result(r):
    print(f"\n{r['case']}: {r['n']} particles, {r['contacts_per_particle']:.2f} contacts/particle, list rows "
          f"mean {r['list_row_mean']:.2f}, max {r['list_row_max']}, mean of the longest row per 32 "
          f"{r['warp32_max_row_mean']:.2f} ({r['device']})")
    for order, (iters, passes, front, per_row, lower, parity) in r["branch_counts"].items():
        print(f"{order}: per warp of 32 rows {iters:.2f} loop iterations, {passes:.2f} contact-branch passes "
              f"({front:.2f} with closed contacts first; {per_row:.2f} closed contacts per row); rows owned by "
              f"the lower index would give {lower:.2f} loop iterations, by parity {parity:.2f}")
    orders = list(r["us_per_launch"])
    print(f"{'variant':22s}" + "".join(f"{o + ' us':>22s}" for o in orders))
    for name in r["us_per_launch"][orders[0]]:
        print(f"{name:22s}" + "".join(f"{r['us_per_launch'][o][name]:22.2f}" for o in orders))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--device", default="cuda:0")
    parser.add_argument("--cases", nargs="+", default=["mixed"])
    parser.add_argument("--edge", type=float, default=None, help="box edge [m] (default: the case's own, bench.default_edge)")
    parser.add_argument("--settle", type=float, default=3.0e-4, help="settling time [s]")
    parser.add_argument("--warmup", type=int, default=400)
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--sorted", action="store_true", help="also time the variants after a spatial sort")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    results = []
    for case in args.cases:
        results.append(run_case(case, args.edge or default_edge(case), args.device, args.settle, args.warmup, args.repeats,
                                args.sorted))
        print_result(results[-1])
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(results, fh, indent=1)


if __name__ == "__main__":
    main()
