"""Verlet neighbour list over the contact tables (launcher for ``warpdem.kernels.neighbors``).

Broadphase: a cell list sorted by bucket (``kernels/neighbors.py``: keys, a stable radix sort,
bucket ranges), preallocated; every rebuild is kernels only, so it can run inside a CUDA graph's
conditional node.

A half list: each pair within r_i + r_j + skin at the last build is listed once, in the row of
its lower index (after the first spatial reordering: by index parity, ``kernels.neighbors.owns_pair``),
in the pair table of :mod:`warpdem.contacts`, each slot carrying that pair's contact history.
Rebuilds are decided on the device (some particle moved more than skin/2 relative to the mean
displacement) and run under ``wp.capture_if``, so a captured step replays without host
synchronisation.

Tables sized from measurement: the pair table has :data:`INITIAL_CAPACITY` slots a row (unless
the config sets ``neighbors.capacity``), and rows that are longer continue in a spill pool shared
by all rows (``kernels.contacts.contact_slot``), which starts empty. A rebuild whose long rows do
not fit the pool halts the step (see ``kernels/neighbors.py``); :meth:`NeighborList.grow` then
enlarges the pool by :data:`GROWTH` over the measured need, and the integrator finishes the step.
The cell list has no per-cell capacity, so it never overflows.
"""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from .contacts import listed_mask
from .errors import ContactCapacityError
from .kernels import neighbors as kn
from .limits import MAX_TABLE_SLOTS
from .kernels.contacts import for_table
from .kernels.neighbors import CellGrid
from .kernels.state import Box as BoxStruct

#: Packing-fraction bound used to size the contact table (densest sphere packing, 0.7405).
_PACKING_BOUND = 0.75

#: Pair slots per row in the table's main block (longer rows continue in the spill pool).
INITIAL_CAPACITY = 8

#: A grown spill pool holds this factor over the slots a rebuild needed, plus one.
GROWTH = 1.25


def grown_size(needed: int) -> int:
    """Slots to allocate for a measured need of ``needed`` (headroom for the rows still growing)."""
    return int(math.ceil(GROWTH * needed)) + 1


def estimate_capacity(diameters, skin: float) -> int:
    """Upper estimate of the partners within r_i + r_j + skin of any particle.

    Counts how many of the smallest spheres fit, at the densest packing fraction, in the
    shell around the largest sphere that their centres can occupy. Capacity is per row of
    the half list, which in the worst case holds every partner of a particle.
    """
    r_min = 0.5 * float(np.min(diameters))
    r_max = 0.5 * float(np.max(diameters))
    shell = (r_max + 2.0 * r_min + skin) ** 3 - r_max**3
    return max(8, int(math.ceil(_PACKING_BOUND * shell / r_min**3)))


def bucket_dims(lengths, width: float, n: int) -> tuple[int, int, int]:
    """Bucket table dimensions: the box in x and y, and in z about two buckets per particle (at least 8 layers).

    Cells above the table's height share buckets with cells below (coordinates wrap), which costs a
    few extra distance tests where grains fly high, not correctness.
    """
    dx = int(min(512, math.ceil(lengths[0] / width) + 1))
    dy = int(min(512, math.ceil(lengths[1] / width) + 1))
    dz_box = int(math.ceil(lengths[2] / width) + 1)
    dz = int(max(8, min(dz_box, math.ceil(2.0 * n / (dx * dy)))))
    return max(dx, 3), max(dy, 3), dz


class NeighborList:
    """Half Verlet list on a sorted cell list; it indexes the pair table of a :class:`~warpdem.contacts.Contacts`.

    A rebuild writes the new rows into ``contacts.scratch`` (carrying the history of pairs that
    stay listed) and copies them back into ``contacts.pairs``.

    Args:
        radius: particle radii [m], device array of shape (N,).
        box: device box record (lengths [m], periodic flags).
        skin: list skin [m].
        contacts: the contact tables whose pair rows this list fills.
    """

    def __init__(self, radius: wp.array, box: BoxStruct, *, skin: float, contacts, device):
        self.device = device
        self.n = radius.shape[0]
        self.radius = radius
        self.box = box
        self.skin = float(skin)
        self.contacts = contacts
        self.max_radius = float(np.max(radius.numpy())) if self.n else 0.0
        self.cell_width = 2.0 * self.max_radius + self.skin
        grid = CellGrid()
        grid.width = self.cell_width
        lengths = tuple(float(box.lengths[k]) for k in range(3))
        grid.dims = wp.vec3i(*bucket_dims(lengths, self.cell_width, self.n))
        buckets = int(grid.dims[0] * grid.dims[1] * grid.dims[2])
        grid.keys = wp.zeros(2 * max(self.n, 1), dtype=wp.int32, device=device)  # the radix sort needs 2N
        grid.order = wp.zeros(2 * max(self.n, 1), dtype=wp.int32, device=device)
        grid.start = wp.zeros(buckets, dtype=wp.int32, device=device)
        grid.end = wp.zeros(buckets, dtype=wp.int32, device=device)
        self.grid = grid
        self.buckets = buckets
        self._sum_blocks = max(1, -(-self.n // int(kn.SUM_BLOCK)))
        self._partial = wp.zeros(self._sum_blocks, dtype=wp.vec3d, device=device)
        self.points = wp.zeros(self.n, dtype=wp.vec3, device=device)
        self.reference = wp.zeros(self.n, dtype=wp.vec3d, device=device)
        self.displacement_sum = wp.zeros(1, dtype=wp.vec3d, device=device)
        self.rebuild_flag = wp.ones(1, dtype=wp.int32, device=device)
        self.rebuilds = wp.zeros(1, dtype=wp.int64, device=device)
        #: 1 after the particles were reordered: the next rebuild looks for a pair's history in both rows
        self.rehome = wp.zeros(1, dtype=wp.int32, device=device)
        #: 1 once the particles were reordered: pairs are owned by index parity (kernels.neighbors.owns_pair)
        self.balanced = wp.zeros(1, dtype=wp.int32, device=device)
        #: overflow flags of the last rebuild (kernels.neighbors HALTED, NEEDED_SLOTS)
        self.halt = wp.zeros(2, dtype=wp.int32, device=device)
        self._spill_used = wp.zeros(1, dtype=wp.int32, device=device)  # pool slots a rebuild has reserved
        self.growths = []  # (table, old size, new size, rebuilds before it) of every growth, in order
        if self.n:
            # the sort's scratch is sized on its first call: make that call here, outside any CUDA graph
            # capture (a capture that has to grow it breaks the CUDA context: NVIDIA/warp#1373)
            wp.utils.radix_sort_pairs(grid.keys, grid.order, self.n)

    @property
    def capacity(self) -> int:
        """Pair slots per row in the contact table's main block (longer rows spill into its pool)."""
        return self.contacts.capacity

    @property
    def spill(self) -> int:
        """Slots of the pair table's spill pool (it grows when the long rows need more)."""
        return self.contacts.spill

    def overflow(self) -> int | None:
        """Spill slots the last rebuild needed if they did not fit the pool, else None (host read)."""
        flags = self.halt.numpy()
        if flags[int(kn.HALTED)] == 0:
            return None
        return int(flags[int(kn.NEEDED_SLOTS)])

    def grow(self, needed_slots: int):
        """Enlarge the spill pool to hold ``needed_slots`` and clear the halt (graphs must be recaptured)."""
        if needed_slots > self.spill:
            new = grown_size(needed_slots)
            if self.n * self.capacity + new > MAX_TABLE_SLOTS:
                raise ContactCapacityError(
                    f"the contact rows need {needed_slots} spill slots; with {self.n} particles x {self.capacity} "
                    f"slots they exceed int32 addressing (2^31): reduce neighbors.skin or the size ratio",
                    needed=needed_slots, capacity=self.spill)
            self.growths.append(("pair spill slots", self.spill, new, self.rebuild_count()))
            self.contacts.resize(spill=new)
        self.halt.zero_()

    def arrays(self) -> dict:
        """The list's own state a checkpoint must hold (reference positions, rebuild bookkeeping)."""
        return {"nl_reference": self.reference, "nl_rebuild_flag": self.rebuild_flag, "nl_rebuilds": self.rebuilds,
                "nl_rehome": self.rehome, "nl_balanced": self.balanced}

    def rebuild_count(self) -> int:
        """Completed rebuilds (host read)."""
        return int(self.rebuilds.numpy()[0])

    def grid_bytes(self) -> int:
        """Device bytes of the cell list: bucket ranges, sort keys and order (the float32 points are in
        ``budget.state_bytes``)."""
        return self.buckets * 8 + max(self.n, 1) * 16

    def spatial_order(self, position: wp.array) -> wp.array:
        """Particle indices sorted by cell at ``position`` (index order within a cell), device (N,) int32.

        The view aliases the cell list's scratch: use it before the next rebuild.
        """
        wp.launch(kn.position_keys, self.n, inputs=[position, self.box, self.grid], device=self.device)
        self._sort_by_bucket()
        return self.grid.order[: self.n]

    def _sort_by_bucket(self):
        """Stable sort of (keys, order) by bucket: the keys' kernel set order to the identity."""
        wp.utils.radix_sort_pairs(self.grid.keys, self.grid.order, self.n)

    def permuted(self, perm: wp.array, gather):
        """The particles were reordered (new s = old perm[s]): carry the reference positions along and
        rebuild at the next step, finding pairs stored the other way round, with rows balanced by parity
        from now on (the permuted rows would keep the old order's ownership until the next rebuild)."""
        moved = wp.empty_like(self.reference)
        wp.launch(gather, self.n, inputs=[self.reference, perm, moved], device=self.device)
        wp.copy(self.reference, moved)
        self.rehome.fill_(1)
        self.balanced.fill_(1)
        self.request_rebuild()

    def request_rebuild(self):
        """Rebuild at the next update (in the next step), whatever the displacements."""
        self.rebuild_flag.fill_(1)

    def update(self, position: wp.array):
        """Flag a rebuild if needed (on the device) and run it conditionally."""
        if self.n == 0:
            return
        block = int(kn.SUM_BLOCK)
        wp.launch_tiled(kn.displacement_block_sums, dim=[self._sum_blocks], inputs=[position, self.reference, self._partial],
                        block_dim=block, device=self.device)
        wp.launch_tiled(kn.displacement_total, dim=[1], inputs=[self._partial, self.displacement_sum], block_dim=block,
                        device=self.device)
        wp.launch(
            kn.flag_rebuild,
            self.n,
            inputs=[position, self.reference, self.displacement_sum, 1.0 / self.n, 0.5 * self.skin, self.rebuild_flag],
            device=self.device,
        )
        wp.capture_if(self.rebuild_flag, on_true=lambda: self.rebuild(position))

    def rebuild(self, position: wp.array):
        """Rebuild the list now, carrying the history of surviving pairs."""
        if self.n == 0:
            return
        wp.launch(kn.prepare_grid_points, self.n, inputs=[position, self.box, self.points, self.reference, self.grid],
                  device=self.device)
        self._sort_by_bucket()
        wp.launch(kn.clear_buckets, self.buckets, inputs=[self.grid], device=self.device)
        wp.launch(kn.bucket_ranges, self.n, inputs=[self.grid, self.n], device=self.device)
        wp.launch(kn.clear_counter, 1, inputs=[self._spill_used], device=self.device)
        wp.launch(
            for_table(kn.build_neighbor_list, self.contacts.pairs),
            self.n,
            inputs=[
                self.grid, self.points, self.radius, self.max_radius, self.skin, self.box,
                self.contacts.pairs, self.contacts.scratch, self.rehome, self.balanced, self._spill_used, self.halt,
            ],
            device=self.device,
        )
        wp.launch(for_table(kn.copy_contact_rows, self.contacts.pairs), self.n,
                  inputs=[self.contacts.scratch, self.contacts.pairs, self.rebuild_flag, self.rebuilds, self.rehome,
                          self.halt],
                  device=self.device)

    def pairs(self) -> np.ndarray:
        """All listed pairs (i, j), i < j, as an int array of shape (M, 2), in this list's (device) numbering."""
        view = self.contacts.pair_view()
        listed = listed_mask(view)
        rows = np.nonzero(listed)[0]
        pairs = np.stack([rows, view["partner"][listed].astype(np.int64)], axis=1)
        return np.sort(pairs, axis=1)
