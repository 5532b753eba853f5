"""Kernels of the straightforward reference engine (``warpdem.reference_engine``; SI units, float64).

The design the engine is compared against (issue 12, benchmark (b)): every step a ``wp.HashGrid``
is built over the positions, then one thread per particle queries its neighbours (a full list:
both particles of a pair compute it) and sums its own force and torque, with no atomics. Each
particle keeps its own copy of the history of each of its contacts in a per-particle table of
fixed capacity (``kernels.contacts.ContactTable64``, slot-major ``k * N + i``): partner, F_n,
S_prev, F_t on the row's particle and the sliding flag. The table is double-buffered: a step
reads the old table and writes the fresh one, and the host swaps them.

The laws are those of the engine (``kernels.contact_laws``: ``normal_force``,
``rotate_into_plane``, ``coulomb_tangential``), with the operands in the order of
``kernels.forces.pair_forces``.

**Newton's third law holds exactly.** Both threads of a pair (a, b), a < b, evaluate the pair in
the same orientation, from the lower index: n points from b to a, the separation is
``minimum_image(x_a - x_b)``, ``K_l = K_a K_b / (K_a + K_b)``, the relative velocity is that of a's
contact point. Both threads therefore run the same operations on the same operands, and read the
same history (F_t is stored as acting on the row's particle: +F_t in a's row, -F_t in b's, and
the sign is undone on reading; negation is exact). So they obtain bitwise the same F, a adds +F
and b adds -F, and the two copies of the history stay exact negations of each other (equal F_n,
S, sliding flag; opposite F_t), step after step. Writing the pair from each particle's own side
would also flip n and the relative velocity exactly in IEEE arithmetic, but a compiler that fuses
multiply-adds (FMA contraction, the CUDA default) may round the two call sites differently; one
orientation leaves nothing to round differently.

The grid holds scaled, wrapped positions (:func:`grid_points`): on a periodic axis the box edge
is a whole number of cells, so the grid's hash (cell coordinates modulo its dimensions) puts the
cells beyond one face in the buckets at the other, and a query near a face finds the partners
across the periodic seam; the true separation is the minimum image of the float64 positions.
"""

import warp as wp

from .contact_laws import InteractionParams, coulomb_tangential, normal_force, rotate_into_plane
from .contacts import (
    ContactTable64,
    contact_slot,
    read_normal_force,
    read_overlap,
    read_tangential_force,
    write_history,
)
from .neighbors import HALTED, NEEDED_SLOTS, halted
from .state import Box, ParticleModel, ParticleState, minimum_image

#: halt[OVERFLOW_PARTICLE]: a particle whose contacts did not fit its row (beside kernels.neighbors'
#: HALTED flag, in the same halt array; here halt[NEEDED_SLOTS] holds the longest row that did not
#: fit, the reference's tables having no spill pool).
OVERFLOW_PARTICLE = wp.constant(2)


@wp.kernel
def grid_points(position: wp.array(dtype=wp.vec3d), box: Box, scale: wp.vec3d, points: wp.array(dtype=wp.vec3d),
                halt: wp.array(dtype=wp.int32)):
    """points[i] = position wrapped into the box on periodic axes, times ``scale`` [cells/m] per axis.

    In these units a grid cell is 1 wide; ``scale`` makes a periodic edge a whole number of cells.
    """
    if halted(halt):
        return
    i = wp.tid()
    x = position[i]
    for axis in range(3):
        if box.periodic[axis] != 0:
            L = box.lengths[axis]
            x[axis] = x[axis] - L * wp.floor(x[axis] / L)
    points[i] = wp.cw_mul(x, scale)


@wp.kernel
def reference_pair_forces(
    grid: wp.uint64,
    points: wp.array(dtype=wp.vec3d),
    query_radius: wp.float64,
    model: ParticleModel,
    state: ParticleState,
    box: Box,
    old: ContactTable64,
    fresh: ContactTable64,
    params: InteractionParams,
    dt: wp.float64,
    halt: wp.array(dtype=wp.int32),
):
    """Particle-particle contacts of particle i: query the grid, sum i's force and torque, write row i of ``fresh``.

    ``query_radius`` [cells] covers 2 r_max (padded for rounding) on every axis. Adds to
    state.force / state.torque [N, N m] (set by ``body_and_wall_forces``); only thread i writes
    particle i. A contact's history is looked up in row i of ``old`` (none: first touch); a contact
    that has opened (S <= 0) is not carried over. More contacts than ``fresh.capacity`` set the halt
    flags (the step stops; the host raises), so no history is ever dropped silently.
    """
    if halted(halt):
        return
    i = wp.tid()
    f = wp.vec3d(wp.float64(0.0), wp.float64(0.0), wp.float64(0.0))
    tq = wp.vec3d(wp.float64(0.0), wp.float64(0.0), wp.float64(0.0))
    r_self = model.radius[i]
    count = int(0)
    old_count = old.count[i]
    j = int(0)
    query = wp.hash_grid_query(grid, points[i], query_radius)
    while wp.hash_grid_query_next(query, j):
        if j == i:
            continue
        a = wp.min(i, j)  # the pair is evaluated from its lower index in both threads
        b = wp.max(i, j)
        sign = wp.float64(1.0)
        if i == b:
            sign = wp.float64(-1.0)
        ra = model.radius[a]
        rb = model.radius[b]
        dx = minimum_image(state.position[a] - state.position[b], box)
        dist = wp.length(dx)
        S = ra + rb - dist
        if S <= wp.float64(0.0):
            continue
        # the history of this contact in row i (F_t stored as on particle i)
        fn_old = wp.float64(0.0)
        S_old = wp.float64(0.0)
        ft_old = wp.vec3d(wp.float64(0.0), wp.float64(0.0), wp.float64(0.0))
        sliding = wp.int32(0)
        for k in range(old_count):
            slot = contact_slot(old, i, k)
            if old.partner[slot] == j:
                fn_old = read_normal_force(old, slot)
                S_old = read_overlap(old, slot)
                ft_old = sign * read_tangential_force(old, slot)
                sliding = old.sliding[slot]
                break
        n = dx / dist
        ka = model.stiffness[a]
        kb = model.stiffness[b]
        ma = model.mass[a]
        mb = model.mass[b]
        k_load = ka * kb / (ka + kb)
        m_eff = ma * mb / (ma + mb)
        wa = state.angular_velocity[a]
        wb = state.angular_velocity[b]
        vc = (state.velocity[a] + wp.cross(wa, -ra * n)) - (state.velocity[b] + wp.cross(wb, rb * n))
        vn = wp.dot(vc, n)
        fn = normal_force(params, S, S_old, fn_old, vn, k_load, m_eff)
        dst = (vc - vn * n) * dt
        ft, new_sliding = coulomb_tangential(
            rotate_into_plane(ft_old, n), dst, params.tangential_ratio * k_load, fn, params.mu_static,
            params.mu_dynamic, sliding,
        )
        if count < fresh.capacity:
            slot = contact_slot(fresh, i, count)
            fresh.partner[slot] = j
            write_history(fresh, slot, fn, S, sign * ft, new_sliding)
        count += 1
        f = f + sign * (fn * n + ft)
        tq = tq + wp.cross(-r_self * n, ft)  # same sense on a and b (docs/model.md)
    if count > fresh.capacity:
        halt[HALTED] = 1
        halt[OVERFLOW_PARTICLE] = i
        wp.atomic_max(halt, NEEDED_SLOTS, count)
        count = fresh.capacity
    fresh.count[i] = count
    state.force[i] = state.force[i] + f
    state.torque[i] = state.torque[i] + tq
