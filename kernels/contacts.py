"""Contact history tables: the one home of their layout.

A table holds ``capacity`` slots for each of N rows (particles). For particle pairs a row lists
partners j > i (one record per pair; after a spatial reordering, and until the next rebuild, a
pair may sit in the row of its higher index: the force kernels do not mind); for walls the slot index within a row is the wall id
(kernels.ids.Wall) and ``partner`` is unused. Every kernel reaches a slot through
:func:`contact_slot` and copies or clears history through :func:`copy_contact` and
:func:`reset_contact`, so that the layout (slot-major, ``k * rows + row``) and the fields change in
this file only; the host side (allocation, byte counts, checkpoints, host views) is driven by
``warpdem.contacts.CONTACT_FIELDS`` and ``warpdem.contacts.slot_index``.
"""

import warp as wp


@wp.struct
class ContactTable:
    """Contacts with history, ``capacity`` slots per row (see the module docstring)."""

    capacity: wp.int32
    rows: wp.int32  # N
    count: wp.array(dtype=wp.int32)  # (N,) used slots per row
    partner: wp.array(dtype=wp.int32)  # partner index of a pair slot
    normal_force: wp.array(dtype=wp.float64)  # previous normal force F_prev [N]
    overlap: wp.array(dtype=wp.float64)  # previous overlap S_prev [m]; 0 = not in contact
    tangential_force: wp.array(dtype=wp.vec3d)  # tangential force on the row's particle [N]
    sliding: wp.array(dtype=wp.int32)  # 1 while sliding
    rolling: wp.int32  # 1 if rolling_torque holds history (rolling resistance on), else it has length 1
    rolling_torque: wp.array(dtype=wp.vec3d)  # rolling moment on the row's particle [N m]


@wp.func
def contact_slot(table: ContactTable, row: wp.int32, k: wp.int32):
    """Address of slot k of a row: the only place that knows the layout.

    Slot-major (``k * rows + row``): at each k the threads of neighbouring particles read
    neighbouring addresses, so the accesses of a warp coalesce (row-major strided them by the
    capacity).
    """
    return k * table.rows + row


@wp.func
def reset_contact(table: ContactTable, slot: wp.int32):
    """Forget a contact's history (the contact has opened)."""
    table.normal_force[slot] = wp.float64(0.0)
    table.overlap[slot] = wp.float64(0.0)
    table.tangential_force[slot] = wp.vec3d(wp.float64(0.0), wp.float64(0.0), wp.float64(0.0))
    table.sliding[slot] = 0
    if table.rolling != 0:
        table.rolling_torque[slot] = wp.vec3d(wp.float64(0.0), wp.float64(0.0), wp.float64(0.0))


@wp.func
def copy_contact(src: ContactTable, s: wp.int32, dst: ContactTable, d: wp.int32):
    """dst slot d := src slot s, partner and history (both tables of one layout)."""
    dst.partner[d] = src.partner[s]
    dst.normal_force[d] = src.normal_force[s]
    dst.overlap[d] = src.overlap[s]
    dst.tangential_force[d] = src.tangential_force[s]
    dst.sliding[d] = src.sliding[s]
    if src.rolling != 0:
        dst.rolling_torque[d] = src.rolling_torque[s]


@wp.func
def copy_contact_reversed(src: ContactTable, s: wp.int32, dst: ContactTable, d: wp.int32, partner: wp.int32):
    """dst slot d := src slot s seen from the other particle of the pair (``partner``: the src row).

    F_n, S and the sliding flag belong to the pair; the tangential force and the rolling moment
    are stored as acting on the row's particle, so they change sign.
    """
    dst.partner[d] = partner
    dst.normal_force[d] = src.normal_force[s]
    dst.overlap[d] = src.overlap[s]
    dst.tangential_force[d] = -src.tangential_force[s]
    dst.sliding[d] = src.sliding[s]
    if src.rolling != 0:
        dst.rolling_torque[d] = -src.rolling_torque[s]


@wp.kernel
def gather_rows(src: ContactTable, perm: wp.array(dtype=wp.int32), inverse: wp.array(dtype=wp.int32),
                pair_rows: wp.int32, dst: ContactTable):
    """Row s of dst := row perm[s] of src (spatial reordering; both tables of one shape).

    ``pair_rows``: a pair table, whose used slots are copied and whose partners are renumbered
    (partner p becomes inverse[p]); else a wall table, whose every slot (one per wall) is copied.
    """
    s = wp.tid()
    r = perm[s]
    n = src.count[r]
    dst.count[s] = n
    slots = src.capacity
    if pair_rows != 0:
        slots = n
    for k in range(slots):
        d = contact_slot(dst, s, k)
        copy_contact(src, contact_slot(src, r, k), dst, d)
        if pair_rows != 0:
            dst.partner[d] = inverse[src.partner[contact_slot(src, r, k)]]
