"""Contact history tables: the one home of their layout and of their storage precision.

A table holds ``capacity`` slots for each of N rows (particles) in its main block, slot-major, and
a spill pool of ``spill_capacity`` slots shared by the rows that are longer: slot k >= capacity of
row i lies at ``spill_start[i] + k - capacity`` in the pool (:func:`contact_slot`; the neighbour
list reserves a row's spill slots when it builds the row). So one long row does not size every
row (a random bed of 4.5 partners a row has rows of up to 13, binary 21). For particle pairs a row lists
partners (one record per pair, in the row that owns it: kernels.neighbors.owns_pair; after a
spatial reordering, and until the next rebuild, a pair may sit in the other row: the force
kernels do not mind); for walls the slot index within a row is the column of one wall the box has
(``warpdem.contacts.Contacts.wall_ids``: absent walls take no slot) and ``partner`` is unused. Every kernel reaches a slot through
:func:`contact_slot`, reads and writes the history through the ``read_*`` / ``write_*``
functions below, and copies or clears it through :func:`copy_contact` and
:func:`reset_contact`, so that the layout (slot-major, ``k * rows + row``), the fields and their
storage precision change in this file only; the host side (allocation, byte counts, checkpoints,
host views) is driven by ``warpdem.contacts.CONTACT_FIELDS`` and ``warpdem.contacts.slot_index``.

Storage precision (config ``precision.history``): the history fields (F_n, S_prev, F_t, M_r) are
stored as float64 (:data:`ContactTable64`) or float32 (:data:`ContactTable32`); every kernel
computes in float64 either way (``read_*`` casts up, ``write_*`` casts down). Warp structs have
fixed field types, so the two precisions are two struct classes made by :func:`_table_struct`,
and the kernels and functions that take a table annotate it :data:`ContactTable` (``typing.Any``):
Warp compiles one overload per struct, both registered at import by :func:`table_kernel`.
"""

from typing import Any

import warp as wp


def _table_struct(scalar, vector, name: str):
    """A contact-table struct whose history fields are stored as ``scalar`` / ``vector``."""

    class Table:
        """Contacts with history, ``capacity`` slots per row (see the module docstring)."""

        capacity: wp.int32  # slots per row in the main block
        rows: wp.int32  # N
        spill_capacity: wp.int32  # slots in the spill pool (0: none)
        count: wp.array(dtype=wp.int32)  # (N,) used slots per row
        spill_start: wp.array(dtype=wp.int32)  # (N,) first pool slot of a row longer than capacity ((1,) if no pool)
        partner: wp.array(dtype=wp.int32)  # partner index of a pair slot
        normal_force: wp.array(dtype=scalar)  # previous normal force F_prev [N]
        overlap: wp.array(dtype=scalar)  # previous overlap S_prev [m]; 0 = not in contact
        tangential_force: wp.array(dtype=vector)  # tangential force on the row's particle [N]
        sliding: wp.array(dtype=wp.int32)  # 1 while sliding
        rolling: wp.int32  # 1 if rolling_torque holds history (rolling resistance on), else it has length 1
        rolling_torque: wp.array(dtype=vector)  # rolling moment on the row's particle [N m]

    Table.__name__ = Table.__qualname__ = name
    return wp.struct(Table)


#: Warp dtypes (scalar, vector) of the history fields at each storage precision (config ``precision.history``).
STORAGE = {"float64": (wp.float64, wp.vec3d), "float32": (wp.float32, wp.vec3f)}

ContactTable64 = _table_struct(*STORAGE["float64"], "ContactTable64")
ContactTable32 = _table_struct(*STORAGE["float32"], "ContactTable32")

#: The table struct of each storage precision.
TABLE_STRUCTS = {"float64": ContactTable64, "float32": ContactTable32}

#: Annotation of a table parameter: either struct (one compiled overload each).
ContactTable = Any


#: (kernel key, table struct) -> the kernel's overload for tables of that struct.
_OVERLOADS = {}


def table_kernel(*names: str):
    """Decorator of a kernel whose parameters ``names`` are tables: one overload per precision.

    Registering both at import keeps a module's compiled contents (and its cache hash) the same
    whichever precision a process uses first, so a later one never rebuilds a loaded module.
    Launch the overload that :func:`for_table` picks.
    """

    def register(kernel):
        for struct in TABLE_STRUCTS.values():
            _OVERLOADS[(kernel.key, struct)] = wp.overload(kernel, {name: struct for name in names})
        return kernel

    return register


def for_table(kernel, table):
    """The overload of a :func:`table_kernel` for ``table``'s struct, to launch.

    A concrete overload converts Python numbers to its declared types as any kernel does (a generic
    kernel launched as such would infer float32 for a Python float), and skips the inference.
    """
    for struct in TABLE_STRUCTS.values():
        if isinstance(table, struct.cls):
            return _OVERLOADS[(kernel.key, struct)]
    raise TypeError(f"{kernel.key}: {type(table).__name__} is not a contact table")


# ---------------------------------------------------------------- stores that cast down
@wp.func
def _store(a: wp.array(dtype=wp.float64), i: wp.int32, value: wp.float64):
    a[i] = value


@wp.func
def _store(a: wp.array(dtype=wp.float32), i: wp.int32, value: wp.float64):
    a[i] = wp.float32(value)


@wp.func
def _store(a: wp.array(dtype=wp.vec3d), i: wp.int32, value: wp.vec3d):
    a[i] = value


@wp.func
def _store(a: wp.array(dtype=wp.vec3f), i: wp.int32, value: wp.vec3d):
    a[i] = wp.vec3f(value)


@wp.func
def contact_slot(table: ContactTable, row: wp.int32, k: wp.int32):
    """Address of slot k of a row: the only place that knows the layout.

    Main block slot-major (``k * rows + row``): at each k the threads of neighbouring particles
    read neighbouring addresses, so the accesses of a warp coalesce (row-major strided them by the
    capacity). Slots k >= capacity: the row's run in the spill pool, after the main block.
    """
    if k < table.capacity:
        return k * table.rows + row
    return table.rows * table.capacity + table.spill_start[row] + (k - table.capacity)


# ---------------------------------------------------------------- the history, in float64
@wp.func
def read_normal_force(table: ContactTable, slot: wp.int32):
    """F_prev of a slot [N], as float64."""
    return wp.float64(table.normal_force[slot])


@wp.func
def read_overlap(table: ContactTable, slot: wp.int32):
    """S_prev of a slot [m], as float64; 0: not in contact (a positive S stays positive in float32)."""
    return wp.float64(table.overlap[slot])


@wp.func
def read_tangential_force(table: ContactTable, slot: wp.int32):
    """F_t on the row's particle [N], as vec3d."""
    return wp.vec3d(table.tangential_force[slot])


@wp.func
def read_rolling_torque(table: ContactTable, slot: wp.int32):
    """M_r on the row's particle [N m], as vec3d (only with ``table.rolling``)."""
    return wp.vec3d(table.rolling_torque[slot])


@wp.func
def write_history(table: ContactTable, slot: wp.int32, fn: wp.float64, S: wp.float64, ft: wp.vec3d,
                  sliding: wp.int32):
    """Store a step's F_n, S, F_t and sliding flag (cast to the table's precision)."""
    _store(table.normal_force, slot, fn)
    _store(table.overlap, slot, S)
    _store(table.tangential_force, slot, ft)
    table.sliding[slot] = sliding


@wp.func
def write_rolling_torque(table: ContactTable, slot: wp.int32, mr: wp.vec3d):
    """Store a step's rolling moment (cast to the table's precision; only with ``table.rolling``)."""
    _store(table.rolling_torque, slot, mr)


@wp.func
def reset_contact(table: ContactTable, slot: wp.int32):
    """Forget a contact's history (the contact has opened)."""
    zero = wp.vec3d(wp.float64(0.0), wp.float64(0.0), wp.float64(0.0))
    write_history(table, slot, wp.float64(0.0), wp.float64(0.0), zero, 0)
    if table.rolling != 0:
        write_rolling_torque(table, slot, zero)


@wp.func
def copy_contact(src: ContactTable, s: wp.int32, dst: ContactTable, d: wp.int32):
    """dst slot d := src slot s, partner and history (both tables of one layout and precision)."""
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
    are stored as acting on the row's particle, so they change sign (exact in either precision).
    """
    dst.partner[d] = partner
    dst.normal_force[d] = src.normal_force[s]
    dst.overlap[d] = src.overlap[s]
    dst.tangential_force[d] = -src.tangential_force[s]
    dst.sliding[d] = src.sliding[s]
    if src.rolling != 0:
        dst.rolling_torque[d] = -src.rolling_torque[s]


@table_kernel("src", "dst")
@wp.kernel
def gather_rows(src: ContactTable, perm: wp.array(dtype=wp.int32), inverse: wp.array(dtype=wp.int32),
                pair_rows: wp.int32, dst: ContactTable):
    """Row s of dst := row perm[s] of src (spatial reordering; both tables of one shape).

    ``pair_rows``: a pair table, whose used slots are copied and whose partners are renumbered
    (partner p becomes inverse[p]); else a wall table, whose every slot (one per wall) is copied.
    A row's spill run keeps its place in the pool (its start moves with the row).
    """
    s = wp.tid()
    r = perm[s]
    n = src.count[r]
    dst.count[s] = n
    if src.spill_capacity > 0:
        dst.spill_start[s] = src.spill_start[r]
    slots = src.capacity
    if pair_rows != 0:
        slots = n
    for k in range(slots):
        d = contact_slot(dst, s, k)
        copy_contact(src, contact_slot(src, r, k), dst, d)
        if pair_rows != 0:
            dst.partner[d] = inverse[src.partner[contact_slot(src, r, k)]]


@table_kernel("src", "dst")
@wp.kernel
def copy_rows_resized(src: ContactTable, dst: ContactTable, spill_used: wp.array(dtype=wp.int32)):
    """Row i of dst := row i of src, for tables of other sizes (a grown spill pool or main block):
    the spill run of a row longer than dst.capacity is reserved anew in dst's pool (``spill_used``:
    its slots taken so far, zero it first; the caller made the pool large enough)."""
    i = wp.tid()
    n = src.count[i]
    dst.count[i] = n
    if n > dst.capacity:
        dst.spill_start[i] = wp.atomic_add(spill_used, 0, n - dst.capacity)
    for k in range(n):
        copy_contact(src, contact_slot(src, i, k), dst, contact_slot(dst, i, k))
