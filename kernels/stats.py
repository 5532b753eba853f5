"""Device-side contact statistics, accumulated inside the step (no host copies per step).

Per step and contact, on the contact law's own increments (trapezoidal rule):

    dW_diss  = 1/2 (F_n,old + F_n) dS - 1/2 (F_t,old + F_t) . dS_t     (Eq. 15: -F_ij . v_rel dt)
    dW_shear = 1/2 (|F_t,old| + |F_t|) |dS_t|                            (Eq. 17 as the paper writes it)
    dW_slide = 1/2 (F_t,old + F_t) . dS_slip,  dS_slip = (trial - F_t) / K_t   (sliding friction)
    dW_roll  = -1/2 (M_r,old + M_r) . dtheta_r                           (Eq. 16, beside dW_diss)

with dS the overlap increment (in the step where a contact starts, -v_n dt: the contact
points' normal displacement in that step, gap included), dS_t the tangential increment and
dtheta_r the rolling rotation of this step; F_t,old (M_r,old) is the stored force (moment)
already rotated into the current tangent plane, trial = F_t,old - K_t dS_t the Coulomb law's
trial force. dW_slide is zero in a sticking step (F_t = trial) and is exactly the tangential
part of dW_diss less the change of the tangential spring energy |F_t|^2 / (2 K_t): the
frictional dissipation, a part of dW_diss. dW_shear is not: it also counts the reversible work
of a sticking spring. Rolling work is zero unless rolling resistance is on. A
particle-particle contact books half of its work on each particle, a wall contact all of it
on its particle; the ``owner_*`` arrays book each contact whole on one particle (the pair's
row owner). Work of the container's inertial force (container frame) is booked in the drift,
on the same position increments the integrator uses. All interval accumulators are reset by
the host at each sample.
"""

import warp as wp

from .contact_laws import InteractionParams, stored_energy
from .contacts import (
    ContactTable,
    contact_slot,
    read_normal_force,
    read_overlap,
    read_rolling_torque,
    read_tangential_force,
    table_kernel,
)
from .state import ParticleModel


@wp.struct
class ContactStats:
    enabled: wp.int32  # 0: nothing is booked
    species_count: wp.int32  # S; pair collisions are counted per (row particle, partner species)
    work_diss: wp.array(dtype=wp.float64)  # (N,) attributed dissipated work this interval [J]
    work_shear: wp.array(dtype=wp.float64)  # (N,) attributed shear work (Eq. 17) this interval [J]
    work_slide: wp.array(dtype=wp.float64)  # (N,) attributed sliding-friction dissipation this interval [J]
    work_roll: wp.array(dtype=wp.float64)  # (N,) attributed rolling-resistance work this interval [J]
    owner_diss: wp.array(dtype=wp.float64)  # (N,) whole-contact dissipated work by owner [J]
    owner_shear: wp.array(dtype=wp.float64)  # (N,) whole-contact shear work by owner [J]
    input_work: wp.array(dtype=wp.float64)  # (N,) work of the container's inertial force [J]
    pair_collisions: wp.array(dtype=wp.int32)  # (N * S,) pair contacts begun, by partner species
    wall_collisions: wp.array(dtype=wp.int32)  # (N,) wall contacts begun


@wp.func
def contact_work(
    fn_old: wp.float64, fn: wp.float64, dS: wp.float64, ft_old: wp.vec3d, ft: wp.vec3d, dst: wp.vec3d
):
    """(dissipated, shear) work of one contact over one step [J]."""
    diss = wp.float64(0.5) * (fn_old + fn) * dS - wp.float64(0.5) * wp.dot(ft_old + ft, dst)
    shear = wp.float64(0.5) * (wp.length(ft_old) + wp.length(ft)) * wp.length(dst)
    return diss, shear


@wp.func
def sliding_work(ft_old: wp.vec3d, ft: wp.vec3d, dst: wp.vec3d, k_tangential: wp.float64):
    """Frictional dissipation of one contact over one step [J], >= 0 in a sliding step.

    1/2 (F_t,old + F_t) . dS_slip with the slip dS_slip = (trial - F_t) / K_t [m], trial =
    F_t,old - K_t dS_t the Coulomb law's trial force (the same operations, so a sticking step
    gives exactly 0). Equals the tangential work less the change of |F_t|^2 / (2 K_t).
    """
    w = wp.float64(0.0)
    if k_tangential > wp.float64(0.0):
        trial = ft_old - k_tangential * dst
        w = wp.float64(0.5) * wp.dot(ft_old + ft, trial - ft) / k_tangential
    return w


@wp.func
def rolling_work(m_old: wp.vec3d, m: wp.vec3d, dtheta: wp.vec3d):
    """Rolling-resistance work of one contact over one step, Eq. 16 [J] (positive when dissipating)."""
    return -wp.float64(0.5) * wp.dot(m_old + m, dtheta)


@wp.func
def book_pair(
    stats: ContactStats, i: wp.int32, j: wp.int32, diss: wp.float64, shear: wp.float64, slide: wp.float64,
    roll: wp.float64,
):
    """Half of a pair contact's work to each particle; the whole to the row owner i."""
    half = wp.float64(0.5)
    wp.atomic_add(stats.work_diss, i, half * diss)
    wp.atomic_add(stats.work_diss, j, half * diss)
    wp.atomic_add(stats.work_shear, i, half * shear)
    wp.atomic_add(stats.work_shear, j, half * shear)
    if slide != wp.float64(0.0):
        wp.atomic_add(stats.work_slide, i, half * slide)
        wp.atomic_add(stats.work_slide, j, half * slide)
    if roll != wp.float64(0.0):
        wp.atomic_add(stats.work_roll, i, half * roll)
        wp.atomic_add(stats.work_roll, j, half * roll)
    stats.owner_diss[i] = stats.owner_diss[i] + diss
    stats.owner_shear[i] = stats.owner_shear[i] + shear


@wp.func
def book_wall(
    stats: ContactStats, i: wp.int32, diss: wp.float64, shear: wp.float64, slide: wp.float64, roll: wp.float64
):
    """All of a wall contact's work to its particle."""
    wp.atomic_add(stats.work_diss, i, diss)
    wp.atomic_add(stats.work_shear, i, shear)
    if slide != wp.float64(0.0):
        wp.atomic_add(stats.work_slide, i, slide)
    if roll != wp.float64(0.0):
        wp.atomic_add(stats.work_roll, i, roll)
    stats.owner_diss[i] = stats.owner_diss[i] + diss
    stats.owner_shear[i] = stats.owner_shear[i] + shear


@table_kernel("contacts", "wall_contacts")
@wp.kernel
def open_contact_energy(
    model: ParticleModel,
    contacts: ContactTable,
    wall_contacts: ContactTable,
    pp: InteractionParams,
    pw: InteractionParams,
    energy: wp.array(dtype=wp.float64),
    open_pairs: wp.array(dtype=wp.int32),
    open_walls: wp.array(dtype=wp.int32),
):
    """Per particle (row): stored elastic energy of its open contacts [J] and their counts."""
    i = wp.tid()
    e = wp.float64(0.0)
    zero = wp.vec3d(wp.float64(0.0), wp.float64(0.0), wp.float64(0.0))
    ki = model.stiffness[i]
    ri = model.radius[i]
    n_pairs = wp.int32(0)
    for k in range(contacts.count[i]):
        slot = contact_slot(contacts, i, k)
        S = read_overlap(contacts, slot)
        if S > wp.float64(0.0):
            j = contacts.partner[slot]
            kj = model.stiffness[j]
            rj = model.radius[j]
            mr = zero
            if contacts.rolling != 0:
                mr = read_rolling_torque(contacts, slot)
            e += stored_energy(pp, S, read_normal_force(contacts, slot), read_tangential_force(contacts, slot), mr,
                               ki * kj / (ki + kj), ri * rj / (ri + rj))
            n_pairs += 1
    n_walls = wp.int32(0)
    for w in range(wall_contacts.capacity):
        slot = contact_slot(wall_contacts, i, w)
        S = read_overlap(wall_contacts, slot)
        if S > wp.float64(0.0):
            mr = zero
            if wall_contacts.rolling != 0:
                mr = read_rolling_torque(wall_contacts, slot)
            e += stored_energy(pw, S, read_normal_force(wall_contacts, slot),
                               read_tangential_force(wall_contacts, slot), mr, model.wall_stiffness[i], ri)
            n_walls += 1
    energy[i] = e
    open_pairs[i] = n_pairs
    open_walls[i] = n_walls


@table_kernel("wall_contacts")
@wp.kernel
def count_wall_contacts(wall_contacts: ContactTable, wall: wp.int32, count: wp.array(dtype=wp.int32)):
    """count[0] += number of particles touching wall ``wall`` (zero count[0] first)."""
    i = wp.tid()
    if read_overlap(wall_contacts, contact_slot(wall_contacts, i, wall)) > wp.float64(0.0):
        wp.atomic_add(count, 0, 1)


@table_kernel("contacts", "wall_contacts")
@wp.kernel
def contact_overlaps(
    model: ParticleModel,
    contacts: ContactTable,
    wall_contacts: ContactTable,
    floor: wp.int32,
    overlap_sum: wp.array(dtype=wp.float64),
    overlap_max: wp.array(dtype=wp.float64),
    open_pairs: wp.array(dtype=wp.int32),
    floor_overlap: wp.array(dtype=wp.float64),
):
    """Per particle (row): the sum and largest of S / (r_i + r_j) over its open pair contacts, their
    count, and its floor overlap S / (2 r_i) (0 off the floor); stored overlaps, device precision."""
    i = wp.tid()
    ri = model.radius[i]
    total = wp.float64(0.0)
    largest = wp.float64(0.0)
    n = wp.int32(0)
    for k in range(contacts.count[i]):
        slot = contact_slot(contacts, i, k)
        S = read_overlap(contacts, slot)
        if S > wp.float64(0.0):
            rel = S / (ri + model.radius[contacts.partner[slot]])
            total += rel
            largest = wp.max(largest, rel)
            n += 1
    overlap_sum[i] = total
    overlap_max[i] = largest
    open_pairs[i] = n
    S_floor = read_overlap(wall_contacts, contact_slot(wall_contacts, i, floor))
    floor_overlap[i] = wp.max(S_floor, wp.float64(0.0)) / (wp.float64(2.0) * ri)
