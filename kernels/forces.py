"""Force kernels: body forces and walls first (they initialise force/torque), then pairs.

Launch order per step: :func:`body_and_wall_forces` writes force and torque of every
particle, :func:`pair_forces` then adds the pair contacts, one record per pair (in the row that owns it),
with equal and opposite forces applied through atomics.
"""

import warp as wp

from .contact_laws import (
    InteractionParams,
    coulomb_tangential,
    normal_force,
    rolling_spring,
    rolling_stiffness,
    rotate_into_plane,
)
from .drive import Drive, container_acceleration
from .errors import WALL_PENETRATION, ErrorFlags, raise_error
from .contacts import (
    ContactTable,
    contact_slot,
    for_table,
    read_normal_force,
    read_overlap,
    read_rolling_torque,
    read_tangential_force,
    reset_contact,
    table_kernel,
    write_history,
    write_rolling_torque,
)
from .neighbors import halted
from .state import Box, ParticleModel, ParticleState, Walls, minimum_image
from .stats import ContactStats, book_pair, book_wall, contact_work, rolling_work, sliding_work


@wp.func
def rolling_increment(w_rel: wp.vec3d, n: wp.vec3d, dt: wp.float64):
    """Rolling rotation of one step [rad]: the relative rotation less its twisting part along n."""
    return (w_rel - wp.dot(w_rel, n) * n) * dt


@wp.func
def rolling_update(
    table: ContactTable, slot: wp.int32, n: wp.vec3d, w_rel: wp.vec3d, fn: wp.float64, k_load: wp.float64,
    r_eff: wp.float64, p: InteractionParams, dt: wp.float64,
):
    """Advance the rolling moment (only called with rolling resistance on).

    ``w_rel`` is the particle's angular velocity relative to the partner [rad/s]; its
    component along n (twisting) is not resisted. Returns (moment on the row's particle
    [N m], this step's Eq. 16 work [J]).
    """
    dtheta = rolling_increment(w_rel, n, dt)
    m_prev = rotate_into_plane(read_rolling_torque(table, slot), n)
    mr = rolling_spring(m_prev, dtheta, rolling_stiffness(p, k_load, r_eff), fn, p.rolling_resistance, r_eff)
    write_rolling_torque(table, slot, mr)
    return mr, rolling_work(m_prev, mr, dtheta)


@wp.func
def contact_update(
    table: ContactTable,
    slot: wp.int32,
    S: wp.float64,
    n: wp.vec3d,
    vc: wp.vec3d,
    w_rel: wp.vec3d,
    k_load: wp.float64,
    m_eff: wp.float64,
    r_eff: wp.float64,
    p: InteractionParams,
    dt: wp.float64,
    book: wp.int32,
):
    """Advance one contact's history by a step.

    ``n`` points from the partner to the particle, ``vc`` is the contact-point velocity
    of the particle relative to the partner and ``w_rel`` its relative angular velocity
    (mid-step velocities); ``r_eff`` [m] is the rolling radius R*. Returns the total and
    the tangential force on the row's particle [N], its rolling moment [N m], and this
    step's dissipated, shear, sliding and rolling work [J] (kernels/stats.py); the dissipated,
    shear and sliding work are computed only where ``book`` is nonzero (statistics on), else 0.
    """
    vn = wp.dot(vc, n)
    fn_old = read_normal_force(table, slot)
    S_old = read_overlap(table, slot)
    fn = normal_force(p, S, S_old, fn_old, vn, k_load, m_eff)
    vt = vc - vn * n
    dst = vt * dt
    ft_prev = rotate_into_plane(read_tangential_force(table, slot), n)
    ft, sliding = coulomb_tangential(
        ft_prev, dst, p.tangential_ratio * k_load, fn, p.mu_static, p.mu_dynamic, table.sliding[slot]
    )
    write_history(table, slot, fn, S, ft, sliding)
    # Work increment along n: the law's own dS, except in the step where the contact starts
    # (no history, S_old = 0): then the contact points also closed the rest of the gap, and
    # the integrator moved them by vn dt along n, so that is the increment the force works on.
    diss = wp.float64(0.0)
    shear = wp.float64(0.0)
    slide = wp.float64(0.0)
    if book != 0:
        dS = S - S_old
        if S_old == wp.float64(0.0):
            dS = -vn * dt
        diss, shear = contact_work(fn_old, fn, dS, ft_prev, ft, dst)
        slide = sliding_work(ft_prev, ft, dst, p.tangential_ratio * k_load)
    mr = wp.vec3d(wp.float64(0.0), wp.float64(0.0), wp.float64(0.0))
    roll = wp.float64(0.0)
    if table.rolling != 0:  # allocated exactly when this interaction's mu_r > 0
        mr, roll = rolling_update(table, slot, n, w_rel, fn, k_load, r_eff, p, dt)
    return fn * n + ft, ft, mr, diss, shear, slide, roll


@wp.func
def contact_release(
    table: ContactTable, slot: wp.int32, S: wp.float64, n: wp.vec3d, vc: wp.vec3d, w_rel: wp.vec3d,
    k_tangential: wp.float64, dt: wp.float64
):
    """Work of the step in which a contact opens (forces fall to zero), then forget it.

    The tangential force falls to the zero Coulomb cap, which the sliding work books as a
    slip (``k_tangential`` [N/m] is K_t). Returns (dissipated, shear, sliding, rolling) work [J].
    """
    zero = wp.vec3d(wp.float64(0.0), wp.float64(0.0), wp.float64(0.0))
    vn = wp.dot(vc, n)
    dst = (vc - vn * n) * dt
    ft_prev = rotate_into_plane(read_tangential_force(table, slot), n)
    diss, shear = contact_work(read_normal_force(table, slot), wp.float64(0.0), S - read_overlap(table, slot), ft_prev,
                               zero, dst)
    slide = sliding_work(ft_prev, zero, dst, k_tangential)
    roll = wp.float64(0.0)
    if table.rolling != 0:
        roll = rolling_work(rotate_into_plane(read_rolling_torque(table, slot), n), zero,
                            rolling_increment(w_rel, n, dt))
    reset_contact(table, slot)
    return diss, shear, slide, roll


@table_kernel("wall_contacts")
@wp.kernel
def body_and_wall_forces(
    model: ParticleModel,
    state: ParticleState,
    walls: Walls,
    wall_contacts: ContactTable,
    params: InteractionParams,
    drive: Drive,
    gravity: wp.vec3d,
    damping_rate: wp.float64,
    dt: wp.float64,
    history_dt: wp.float64,
    clock: wp.array(dtype=wp.int64),
    penetration_limit: wp.float64,
    errors: ErrorFlags,
    stats: ContactStats,
    halt: wp.array(dtype=wp.int32),
):
    """Gravity, the container's inertial force, optional settling drag, and wall contacts.

    ``damping_rate`` [1/s] is the settling drag (force -rate m v, torque -rate I w);
    it is zero during vibration. Forces are evaluated at t = clock dt; ``history_dt``
    [s] is the time over which the history advances (dt; 0 for the initial force evaluation,
    which must not move the tangential springs). Returns at once while ``halt`` is set.
    """
    if halted(halt):
        return
    i = wp.tid()
    step = clock[0]
    t = wp.float64(step) * dt
    m = model.mass[i]
    r = model.radius[i]
    v = state.velocity[i]
    w = state.angular_velocity[i]
    frame = wp.vec3d(wp.float64(0.0), wp.float64(0.0), -container_acceleration(drive, t))
    f = m * (gravity + frame) - (damping_rate * m) * v
    tq = -(damping_rate / model.inv_inertia[i]) * w
    x = state.position[i]
    for wall in range(wall_contacts.capacity):
        slot = contact_slot(wall_contacts, i, wall)
        n = walls.normal[wall]
        S = r - wp.dot(x - walls.point[wall], n)
        vc = v + wp.cross(w, -r * n) - walls.velocity[wall]
        if S <= wp.float64(0.0):
            if read_overlap(wall_contacts, slot) != wp.float64(0.0):
                diss, shear, slide, roll = contact_release(
                    wall_contacts, slot, S, n, vc, w, params.tangential_ratio * model.wall_stiffness[i],
                    history_dt,
                )
                if stats.enabled != 0:
                    book_wall(stats, i, diss, shear, slide, roll)
            continue
        if S > penetration_limit * r:
            raise_error(errors, WALL_PENETRATION, i, step, S / r)
        began = read_overlap(wall_contacts, slot) == wp.float64(0.0)
        F, ft, mr, diss, shear, slide, roll = contact_update(
            wall_contacts, slot, S, n, vc, w, model.wall_stiffness[i], m, r, params, history_dt, stats.enabled
        )
        if stats.enabled != 0:
            book_wall(stats, i, diss, shear, slide, roll)
            if began:
                stats.wall_collisions[i] = stats.wall_collisions[i] + 1
        f = f + F
        tq = tq + wp.cross(-r * n, ft) + mr
    state.force[i] = f
    state.torque[i] = tq


@table_kernel("contacts")
@wp.kernel
def pair_forces(
    model: ParticleModel,
    state: ParticleState,
    box: Box,
    contacts: ContactTable,
    params: InteractionParams,
    dt: wp.float64,
    stats: ContactStats,
    halt: wp.array(dtype=wp.int32),
):
    """Particle-particle contacts over the half neighbour list; adds to force and torque."""
    if halted(halt):
        return
    i = wp.tid()
    xi = state.position[i]
    vi = state.velocity[i]
    wi = state.angular_velocity[i]
    ri = model.radius[i]
    ki = model.stiffness[i]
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
            if read_overlap(contacts, slot) != wp.float64(0.0):
                n_open = dx / dist
                wj_open = state.angular_velocity[j]
                vc_open = (vi + wp.cross(wi, -ri * n_open)) - (state.velocity[j] + wp.cross(wj_open, rj * n_open))
                kj_open = model.stiffness[j]
                kt_open = params.tangential_ratio * (ki * kj_open / (ki + kj_open))
                diss, shear, slide, roll = contact_release(
                    contacts, slot, S, n_open, vc_open, wi - wj_open, kt_open, dt
                )
                if stats.enabled != 0:
                    book_pair(stats, i, j, diss, shear, slide, roll)
            continue
        n = dx / dist
        kj = model.stiffness[j]
        mj = model.mass[j]
        k_load = ki * kj / (ki + kj)
        m_eff = mi * mj / (mi + mj)
        wj = state.angular_velocity[j]
        vc = (vi + wp.cross(wi, -ri * n)) - (state.velocity[j] + wp.cross(wj, rj * n))
        began = read_overlap(contacts, slot) == wp.float64(0.0)
        F, ft, mr, diss, shear, slide, roll = contact_update(
            contacts, slot, S, n, vc, wi - wj, k_load, m_eff, ri * rj / (ri + rj), params, dt, stats.enabled
        )
        if stats.enabled != 0:
            book_pair(stats, i, j, diss, shear, slide, roll)
            if began:
                c = i * stats.species_count + model.species[j]
                stats.pair_collisions[c] = stats.pair_collisions[c] + 1
        fi = fi + F
        ti = ti + wp.cross(-ri * n, ft) + mr
        wp.atomic_add(state.force, j, -F)
        wp.atomic_add(state.torque, j, wp.cross(-rj * n, ft) - mr)
    wp.atomic_add(state.force, i, fi)
    wp.atomic_add(state.torque, i, ti)


def compute(*, model, state, walls, box, pair_table, wall_table, pair_params, wall_params, drive, gravity,
            damping_rate, dt, history_dt, clock, penetration_limit, errors, stats, halt, device):
    """Launch one force evaluation: body forces and walls (which initialise force and torque), then pairs.

    ``model`` / ``state``: ParticleModel and ParticleState; ``dt`` [s] places the drive at
    t = clock dt; ``history_dt`` [s] is the time over which the contact histories advance (dt in
    a step, 0 for the initial evaluation); ``damping_rate`` [1/s] the settling drag;
    ``penetration_limit`` in radii; ``halt``: the neighbour list's overflow flags (nothing runs while set).
    """
    n = state.position.shape[0]
    wp.launch(for_table(body_and_wall_forces, wall_table), n, device=device, inputs=[
        model, state, walls, wall_table, wall_params, drive, gravity, damping_rate, dt, history_dt, clock,
        penetration_limit, errors, stats, halt])
    wp.launch(for_table(pair_forces, pair_table), n, device=device,
              inputs=[model, state, box, pair_table, pair_params, history_dt, stats, halt])
