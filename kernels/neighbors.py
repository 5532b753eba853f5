"""Verlet neighbour list on a sorted cell list, with contact history carried across rebuilds.

Cells are cubes of edge w = 2 r_max + skin, hashed into a fixed table of buckets (cell
coordinates modulo the table dimensions, as in Warp's HashGrid, so any coordinate, negative
ones included, has a bucket). A rebuild computes each particle's bucket (:func:`prepare_grid_points`),
sorts the particles by bucket with a stable radix sort (``wp.utils.radix_sort_pairs``: equal
buckets keep index order, on the CPU and the GPU alike) and marks where each bucket's run starts
and ends in the sorted order (:func:`bucket_ranges`): a counting-sort cell list with no
per-cell capacity, 8 bytes per bucket plus 16 per particle. Every buffer is allocated once, so a
rebuild launches kernels only and can sit inside a CUDA graph's conditional node.

A rebuild is needed once some particle has moved more than half the skin relative to
the mean displacement of all particles since the last build (the layer's common free
flight never forces a rebuild: pair distances depend only on relative displacements).
The decision is taken on the device (:func:`flag_rebuild`) so the step needs no host
round trip; the host wraps the rebuild in ``wp.capture_if``.

Rows longer than the table's main block (``capacity``) continue in its spill pool: the build
lists a row's main block while counting its partners, and a longer row then reserves its excess
in the pool (an atomic counter) and walks again for the rest (kernels.contacts.contact_slot). Overflow halts, it never truncates: when the pool
cannot hold every row's excess, the slots the rebuild needed go to the ``halt`` array
(:data:`HALTED`, :data:`NEEDED_SLOTS`), the rebuilt list is not copied into the pair table, and
every later kernel of the step (and of the steps after it) returns at once (:func:`halted`).
The host sees the flag at the next error check, grows the pool and finishes the halted step
(``warpdem.integrator.Integrator``), so no force is ever computed from a truncated list.

Which row holds a pair (:func:`owns_pair`): the lower index's, until the particles are first
reordered in memory (``warpdem.ordering``); from then on (``balanced``) the lower index's when
i + j is even and the higher's when it is odd. In index order the first rule is the better one;
in spatial order it gives the warps long rows (a particle's neighbours ahead in the sort order are
not half of them: 9.05 against 7.58 slots in the longest row of each 32 on a sorted random bed,
7.49 / 8.07 scrambled; docs/performance.md). After a reordering a pair may sit in the other row;
the next rebuild then looks for a pair's history in both rows (``rehome``) and turns it round
(:func:`~warpdem.kernels.contacts.copy_contact_reversed`).
"""

import warp as wp

from .contacts import (
    ContactTable,
    contact_slot,
    copy_contact,
    copy_contact_reversed,
    read_overlap,
    reset_contact,
    table_kernel,
)
from .state import Box


HALTED = wp.constant(0)  # halt[0] = 1: a rebuild did not fit, the step is on hold
NEEDED_SLOTS = wp.constant(1)  # halt[1]: the spill slots that rebuild needed (all rows together)


@wp.func
def halted(halt: wp.array(dtype=wp.int32)):
    """Whether a rebuild overflowed and the step waits for the host to grow a table."""
    return halt[HALTED] != 0


@wp.struct
class CellGrid:
    """Sorted cell list: particles in bucket order and each bucket's run in that order."""

    width: wp.float32  # cell edge [m]
    dims: wp.vec3i  # buckets along x, y, z
    keys: wp.array(dtype=wp.int32)  # (2N,) bucket of each sorted particle (the radix sort's scratch: 2N)
    order: wp.array(dtype=wp.int32)  # (2N,) particle indices in bucket order, index order within a bucket
    start: wp.array(dtype=wp.int32)  # (buckets,) first position of the bucket's run in ``order``
    end: wp.array(dtype=wp.int32)  # (buckets,) one past its last (start = end: empty)


@wp.func
def cell_coord(v: wp.float32, width: wp.float32):
    return int(wp.floor(v / width))


@wp.func
def bucket_of(grid: CellGrid, cx: int, cy: int, cz: int):
    """Bucket index of a cell; non-negative modulo wraps any integer coordinate.

    z runs fastest, so a column of cells (the height of a thin layer) is one run of buckets and
    the particle order sorted by bucket keeps vertical and lateral neighbours close in memory.
    """
    bx = ((cx % grid.dims[0]) + grid.dims[0]) % grid.dims[0]
    by = ((cy % grid.dims[1]) + grid.dims[1]) % grid.dims[1]
    bz = ((cz % grid.dims[2]) + grid.dims[2]) % grid.dims[2]
    return (by * grid.dims[0] + bx) * grid.dims[2] + bz


@wp.func
def point_bucket(grid: CellGrid, p: wp.vec3):
    return bucket_of(grid, cell_coord(p[0], grid.width), cell_coord(p[1], grid.width), cell_coord(p[2], grid.width))


@wp.func
def wrapped_point(x: wp.vec3d, box: Box):
    """Float32 copy of a position, wrapped into the box on periodic axes [m]."""
    for axis in range(3):
        if box.periodic[axis] != 0:
            L = box.lengths[axis]
            x[axis] = x[axis] - L * wp.floor(x[axis] / L)
    return wp.vec3(wp.float32(x[0]), wp.float32(x[1]), wp.float32(x[2]))


@wp.func
def set_key(grid: CellGrid, i: wp.int32, p: wp.vec3):
    """keys[i] = bucket of particle i at p, order[i] = i: the input of the stable sort by bucket."""
    grid.keys[i] = point_bucket(grid, p)
    grid.order[i] = i


@wp.kernel
def position_keys(position: wp.array(dtype=wp.vec3d), box: Box, grid: CellGrid):
    """Sort keys from the positions alone (spatial reordering, between rebuilds)."""
    i = wp.tid()
    set_key(grid, i, wrapped_point(position[i], box))


@wp.kernel
def clear_buckets(grid: CellGrid):
    b = wp.tid()
    grid.start[b] = 0
    grid.end[b] = 0


@wp.kernel
def bucket_ranges(grid: CellGrid, n: wp.int32):
    """Mark each bucket's run in the sorted order: start at its first position, end past its last."""
    s = wp.tid()
    k = grid.keys[s]
    if s == 0:
        grid.start[k] = s
    elif grid.keys[s - 1] != k:
        grid.start[k] = s
    if s == n - 1:
        grid.end[k] = s + 1
    elif grid.keys[s + 1] != k:
        grid.end[k] = s + 1


#: Threads per block, and particles per tile, of the displacement sum.
SUM_BLOCK = wp.constant(256)


@wp.kernel
def displacement_block_sums(
    position: wp.array(dtype=wp.vec3d), reference: wp.array(dtype=wp.vec3d), partial: wp.array(dtype=wp.vec3d)
):
    """partial[b] = sum of (position - reference) over particles [b * SUM_BLOCK, (b + 1) * SUM_BLOCK) [m].

    Stage 1 of a deterministic two-stage sum, one tile per block (``wp.launch_tiled``, block_dim
    SUM_BLOCK): the tile sum is a fixed reduction tree, so repeated runs add in the same order.
    Loads past the end of the arrays read zeros.
    """
    b = wp.tid()
    moved = wp.tile_load(position, shape=SUM_BLOCK, offset=b * SUM_BLOCK) - wp.tile_load(
        reference, shape=SUM_BLOCK, offset=b * SUM_BLOCK
    )
    wp.tile_store(partial, wp.tile_sum(moved), offset=b)


@wp.kernel
def displacement_total(partial: wp.array(dtype=wp.vec3d), out: wp.array(dtype=wp.vec3d)):
    """out[0] = sum of partial (stage 2: one block walks the partial sums a tile at a time) [m]."""
    total = wp.tile_zeros(shape=1, dtype=wp.vec3d)
    for start in range(0, partial.shape[0], SUM_BLOCK):
        total += wp.tile_sum(wp.tile_load(partial, shape=SUM_BLOCK, offset=start))
    wp.tile_store(out, total)


@wp.kernel
def flag_rebuild(
    position: wp.array(dtype=wp.vec3d),
    reference: wp.array(dtype=wp.vec3d),
    displacement_sum: wp.array(dtype=wp.vec3d),
    inv_count: wp.float64,
    half_skin: wp.float64,
    rebuild: wp.array(dtype=wp.int32),
):
    """Set rebuild[0] = 1 if |dx_i - mean dx| > skin / 2 for any particle (dx = position - reference, unwrapped)."""
    i = wp.tid()
    rel = (position[i] - reference[i]) - displacement_sum[0] * inv_count
    if wp.dot(rel, rel) > half_skin * half_skin:
        rebuild[0] = 1


@wp.kernel
def prepare_grid_points(
    position: wp.array(dtype=wp.vec3d),
    box: Box,
    points: wp.array(dtype=wp.vec3),
    reference: wp.array(dtype=wp.vec3d),
    grid: CellGrid,
):
    """Float32 copy of the positions, wrapped into the box on periodic axes; new reference; sort keys."""
    i = wp.tid()
    reference[i] = position[i]
    p = wrapped_point(position[i], box)
    points[i] = p
    set_key(grid, i, p)


@wp.func
def find_partner(table: ContactTable, row: wp.int32, partner: wp.int32):
    """Slot of ``partner`` in ``row`` of the table, or -1 (a row lists a partner at most once)."""
    for k in range(table.count[row]):
        s = contact_slot(table, row, k)
        if table.partner[s] == partner:
            return s
    return wp.int32(-1)


@wp.func
def carry_history(old: ContactTable, fresh: ContactTable, i: wp.int32, j: wp.int32, new_slot: wp.int32,
                  rehome: wp.int32):
    """Copy the history of pair (i, j) from the old table into new_slot (fresh history if absent).

    The pair is looked for in row i; with ``rehome`` (the particles were reordered since the old
    table was built) also in row j, where it is stored the other way round.
    """
    found = find_partner(old, i, j)
    if found >= 0:
        copy_contact(old, found, fresh, new_slot)
        return
    if rehome != 0:
        found = find_partner(old, j, i)
    if found >= 0:
        copy_contact_reversed(old, found, fresh, new_slot, j)
    else:
        fresh.partner[new_slot] = j
        reset_contact(fresh, new_slot)


@wp.func
def image_needed(shift: int, periodic: wp.int32, p: wp.float32, radius: wp.float32, length: wp.float32):
    """Whether the query at image shift -1/0/+1 along one axis can reach any particle."""
    needed = shift == 0
    if shift != 0 and periodic != 0:
        if shift == 1:
            needed = p + radius > length
        else:
            needed = p - radius < wp.float32(0.0)
    return needed


@wp.func
def owns_pair(i: wp.int32, j: wp.int32, balanced: wp.int32):
    """Whether row i lists the pair (i, j), i != j: i < j, or with ``balanced`` i < j exactly when
    i + j is even (each particle then lists about half its neighbours, whatever its index)."""
    lower = i < j
    if balanced != 0:
        return lower == ((i + j) % 2 == 0)
    return lower


@wp.func
def visit_owned_partners(
    grid: CellGrid, points: wp.array(dtype=wp.vec3), radius: wp.array(dtype=wp.float64), max_radius: wp.float32,
    skin: wp.float32, box: Box, i: wp.int32, by_parity: wp.int32, old: ContactTable, fresh: ContactTable,
    both_rows: wp.int32, first: wp.int32, last: wp.int32,
):
    """Walk the partners row i owns (:func:`owns_pair`) within r_i + r_j + skin, periodic images
    included; returns how many. Those found as number ``first`` to ``last`` - 1 are written into
    slots first..last-1 of the row of ``fresh`` with their carried history (a spill run must be
    reserved before its slots are written).

    Visits the buckets of the cells overlapping the query sphere (radius r_i + r_max + skin)
    around the particle and around its images p_i - s L on periodic axes where the sphere
    crosses the box face; the box is at least twice the largest cutoff wide, so no pair is
    found twice.
    """
    p = points[i]
    ri = wp.float32(radius[i])
    query_radius = ri + max_radius + skin
    Lx = wp.float32(box.lengths[0])
    Ly = wp.float32(box.lengths[1])
    w = grid.width
    found = wp.int32(0)
    for sx in range(-1, 2):
        if not image_needed(sx, box.periodic[0], p[0], query_radius, Lx):
            continue
        for sy in range(-1, 2):
            if not image_needed(sy, box.periodic[1], p[1], query_radius, Ly):
                continue
            q = p - wp.vec3(wp.float32(sx) * Lx, wp.float32(sy) * Ly, wp.float32(0.0))
            x0 = cell_coord(q[0] - query_radius, w)
            x1 = cell_coord(q[0] + query_radius, w)
            y0 = cell_coord(q[1] - query_radius, w)
            y1 = cell_coord(q[1] + query_radius, w)
            z0 = cell_coord(q[2] - query_radius, w)
            z1 = cell_coord(q[2] + query_radius, w)
            for cz in range(z0, z1 + 1):
                for cy in range(y0, y1 + 1):
                    for cx in range(x0, x1 + 1):
                        b = bucket_of(grid, cx, cy, cz)
                        for m in range(grid.start[b], grid.end[b]):
                            j = grid.order[m]
                            if j == i or not owns_pair(i, j, by_parity):
                                continue
                            cutoff = ri + wp.float32(radius[j]) + skin
                            if wp.length(q - points[j]) < cutoff:
                                if found >= first and found < last:
                                    carry_history(old, fresh, i, j, contact_slot(fresh, i, found), both_rows)
                                found += 1
    return found


@wp.kernel
def clear_counter(counter: wp.array(dtype=wp.int32)):
    """counter[0] := 0 (a kernel, not a memset: it runs inside the rebuild's conditional graph node)."""
    counter[0] = 0


@table_kernel("old", "fresh")
@wp.kernel
def build_neighbor_list(
    grid: CellGrid,
    points: wp.array(dtype=wp.vec3),
    radius: wp.array(dtype=wp.float64),
    max_radius: wp.float32,
    skin: wp.float32,
    box: Box,
    old: ContactTable,
    fresh: ContactTable,
    rehome: wp.array(dtype=wp.int32),
    balanced: wp.array(dtype=wp.int32),
    spill_used: wp.array(dtype=wp.int32),
    halt: wp.array(dtype=wp.int32),
):
    """Row i of ``fresh`` := every j that row i owns (:func:`owns_pair`) with |x_i - x_j| < r_i + r_j + skin,
    with the history carried from ``old``.

    One walk (:func:`visit_owned_partners`) lists the row's main block and counts the row; a row
    longer than the main block then reserves its excess in the spill pool (``spill_used``: the
    pool's slots taken, zeroed before the launch) and walks again to list the rest. A pool too
    small for the rows halts the step (NEEDED_SLOTS: the spill slots needed so far; the last row to
    reserve sees them all) and the row keeps its main block.
    """
    if halted(halt):  # an earlier step's rebuild did not fit: nothing runs until the host grows the pool
        return
    i = wp.tid()
    by_parity = balanced[0]
    both_rows = rehome[0]
    width = fresh.capacity
    n = visit_owned_partners(grid, points, radius, max_radius, skin, box, i, by_parity, old, fresh, both_rows, 0,
                             width)
    listed = n
    excess = n - width
    if excess > 0:
        start = wp.atomic_add(spill_used, 0, excess)
        if start + excess > fresh.spill_capacity:
            halt[HALTED] = 1
            wp.atomic_max(halt, NEEDED_SLOTS, start + excess)
            listed = width
        else:
            fresh.spill_start[i] = start
            visit_owned_partners(grid, points, radius, max_radius, skin, box, i, by_parity, old, fresh, both_rows,
                                 width, n)
    fresh.count[i] = listed


@table_kernel("src", "dst")
@wp.kernel
def copy_contact_rows(
    src: ContactTable, dst: ContactTable, rebuild: wp.array(dtype=wp.int32), rebuilds: wp.array(dtype=wp.int64),
    rehome: wp.array(dtype=wp.int32), halt: wp.array(dtype=wp.int32),
):
    """dst row i := src row i, its closed contacts first; thread 0 clears the rebuild and rehome flags
    and counts the rebuild (not if halted).

    Closed contacts (a history with S_prev > 0) go first, each group in its listed order: the
    threads of a warp walk their rows in step, so a contact in slot k of one row makes the whole
    warp take the contact-law branch at k. With the contacts in front, the warp takes it as often
    as its row with the most contacts has contacts (5.1 times a warp, against 7.1 in listed order,
    on a random bed of 2.45 closed contacts per row; docs/performance.md).
    """
    if halted(halt):
        return
    i = wp.tid()
    n = src.count[i]
    dst.count[i] = n
    if n > src.capacity:
        dst.spill_start[i] = src.spill_start[i]  # both tables have one size: the same spill run
    front = wp.int32(0)
    for k in range(n):
        if read_overlap(src, contact_slot(src, i, k)) != wp.float64(0.0):
            copy_contact(src, contact_slot(src, i, k), dst, contact_slot(dst, i, front))
            front += 1
    for k in range(n):
        if read_overlap(src, contact_slot(src, i, k)) == wp.float64(0.0):
            copy_contact(src, contact_slot(src, i, k), dst, contact_slot(dst, i, front))
            front += 1
    if i == 0:
        rebuild[0] = 0
        rehome[0] = 0
        rebuilds[0] = rebuilds[0] + wp.int64(1)
