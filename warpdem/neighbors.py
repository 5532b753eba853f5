"""Verlet neighbour list with contact history (launcher for ``warpdem.kernels.neighbors``).

A half list: row i holds the partners j > i within r_i + r_j + skin at the last build,
each slot carrying that pair's contact history. Rebuilds are decided on the device
(some particle moved more than skin/2 relative to the mean displacement) and run under
``wp.capture_if``, so a captured step replays without host synchronisation.
"""

from __future__ import annotations

import math

import numpy as np
import warp as wp

from .kernels import neighbors as kn
from .kernels.state import Box as BoxStruct
from .kernels.state import ContactTable

#: Packing-fraction bound used to size the contact table (densest sphere packing, 0.7405).
_PACKING_BOUND = 0.75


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


def allocate_contact_table(n: int, capacity: int, device) -> ContactTable:
    """Zeroed contact table with ``capacity`` slots for each of ``n`` rows."""
    table = ContactTable()
    table.capacity = capacity
    size = max(n * capacity, 1)
    table.count = wp.zeros(n, dtype=wp.int32, device=device)
    table.partner = wp.zeros(size, dtype=wp.int32, device=device)
    table.normal_force = wp.zeros(size, dtype=wp.float64, device=device)
    table.overlap = wp.zeros(size, dtype=wp.float64, device=device)
    table.tangential_force = wp.zeros(size, dtype=wp.vec3d, device=device)
    table.sliding = wp.zeros(size, dtype=wp.int32, device=device)
    return table


def contact_table_bytes(n: int, capacity: int) -> int:
    """Device bytes of one contact table (partner, F_n, S, F_t, sliding)."""
    return n * 4 + n * capacity * (4 + 8 + 8 + 24 + 4)


class NeighborList:
    """Half Verlet list on a Warp HashGrid; owns the particle-pair contact table.

    Args:
        radius: particle radii [m], device array of shape (N,).
        box: device box record (lengths [m], periodic flags).
        skin: list skin [m].
        capacity: partner slots per particle.
        errors: device error flags (overflow is reported there).
        clock: device step counter, shape (1,).
    """

    def __init__(self, radius: wp.array, box: BoxStruct, *, skin: float, capacity: int, errors, clock, device):
        self.device = device
        self.n = radius.shape[0]
        self.radius = radius
        self.box = box
        self.skin = float(skin)
        self.capacity = int(capacity)
        self.max_radius = float(np.max(radius.numpy())) if self.n else 0.0
        self.cell_width = 2.0 * self.max_radius + self.skin
        self.errors = errors
        self.clock = clock
        dim = int(min(128, max(8, math.ceil((2.0 * max(self.n, 1)) ** (1.0 / 3.0)))))
        self.grid = wp.HashGrid(dim, dim, dim, device=device)
        self.grid.reserve(max(self.n, 1))
        self.points = wp.zeros(self.n, dtype=wp.vec3, device=device)
        self.reference = wp.zeros(self.n, dtype=wp.vec3d, device=device)
        self.displacement = wp.zeros(self.n, dtype=wp.vec3d, device=device)
        self.displacement_sum = wp.zeros(1, dtype=wp.vec3d, device=device)
        self.rebuild_flag = wp.ones(1, dtype=wp.int32, device=device)
        self.rebuilds = wp.zeros(1, dtype=wp.int64, device=device)
        self.table = allocate_contact_table(self.n, self.capacity, device)
        self._scratch = allocate_contact_table(self.n, self.capacity, device)

    def required_box_width(self) -> float:
        """Smallest periodic box edge [m] for which every pair is found exactly once."""
        return 2.0 * self.cell_width

    def request_rebuild(self):
        """Force a rebuild at the next :meth:`update` (e.g. after positions were set)."""
        self.rebuild_flag.fill_(1)

    def update(self, position: wp.array):
        """Flag a rebuild if needed (on the device) and run it conditionally."""
        if self.n == 0:
            return
        wp.launch(kn.displacement_since_build, self.n, inputs=[position, self.reference, self.displacement],
                  device=self.device)
        wp.utils.array_sum(self.displacement, out=self.displacement_sum)
        wp.launch(
            kn.flag_rebuild,
            self.n,
            inputs=[self.displacement, self.displacement_sum, 1.0 / self.n, 0.5 * self.skin, self.rebuild_flag],
            device=self.device,
        )
        wp.capture_if(self.rebuild_flag, on_true=lambda: self.rebuild(position))

    def rebuild(self, position: wp.array):
        """Rebuild the list now, carrying the history of surviving pairs."""
        if self.n == 0:
            return
        wp.launch(kn.prepare_grid_points, self.n, inputs=[position, self.box, self.points, self.reference],
                  device=self.device)
        self.grid.build(self.points, self.cell_width)
        wp.launch(
            kn.build_neighbor_list,
            self.n,
            inputs=[
                self.grid.id, self.points, self.radius, self.max_radius, self.skin, self.box,
                self.table, self._scratch, self.clock, self.errors,
            ],
            device=self.device,
        )
        wp.launch(kn.copy_contact_rows, self.n, inputs=[self._scratch, self.table, self.rebuild_flag, self.rebuilds],
                  device=self.device)

    def pairs(self) -> np.ndarray:
        """All listed pairs (i, j), i < j, as an int array of shape (M, 2) (host copy)."""
        count = self.table.count.numpy()
        partner = self.table.partner.numpy()[: self.n * self.capacity].reshape(self.n, self.capacity)
        listed = np.arange(self.capacity)[None, :] < count[:, None]
        rows = np.nonzero(listed)[0]
        return np.stack([rows, partner[listed].astype(np.int64)], axis=1)
