"""Spatial reordering: particles sorted by cell in device memory, the user's numbering kept outside.

Neighbours in space are made neighbours in memory, so that the threads of a warp read their
partners' positions, velocities and radii from a few cache lines instead of scattered ones
(a vibrated layer mixes quickly, and a user's particle file can be in any order). With
``neighbors.sort_interval`` > 0 (off by default: no gain was measured on an H100, docs/model.md),
every that many steps (at the first error check after each multiple of it, and once when the
simulation is built) the particles are sorted by the cell list's bucket order, index order
within a bucket (a stable sort, so CPU runs stay bitwise reproducible), and every per-particle
array moves with them: the model (radius, mass, ...), the state, the neighbour list's reference
positions, the pair and wall contact histories (partners renumbered) and the statistics
accumulators.

:class:`ParticleOrder` records which of the user's particles sits at each device index
(``ids``). Everything public is in the user's numbering: ``Simulation.state()``, frames,
statistics, error messages; a checkpoint stores ``ids`` beside the device-order arrays, so a
resumed run continues in the same memory order (bitwise on the CPU).
"""

from __future__ import annotations

import numpy as np
import warp as wp

from .kernels import ordering as ko


class ParticleOrder:
    """Device index <-> user index of N particles, and the schedule of the spatial sort.

    Args:
        n: particles; device: Warp device;
        interval: steps between sorts (0: never sort; the device order stays the user's).
    """

    def __init__(self, n: int, device, interval: int):
        self.n, self.device, self.interval = int(n), device, int(interval)
        self.ids = wp.array(np.arange(self.n, dtype=np.int32), dtype=wp.int32, device=device)
        self._ids = np.arange(self.n)
        self.sorts = 0  # sorts applied so far (the one at construction included)

    @property
    def user_ids(self) -> np.ndarray:
        """ids[s]: the user's index of the particle at device index s (host copy)."""
        return self._ids.copy()

    def to_user(self, values: np.ndarray) -> np.ndarray:
        """Per-particle values (device order along axis 0) in the user's order."""
        out = np.empty_like(values)
        out[self._ids] = values
        return out

    def user_index(self, device_index: int) -> int:
        """The user's index of the particle at a device index (error reports)."""
        return int(self._ids[device_index])

    def due(self, step_before: int, step_after: int) -> bool:
        """Whether a sort falls in the steps (step_before, step_after]: a multiple of the interval passed."""
        return self.interval > 0 and step_after // self.interval > step_before // self.interval

    def arrays(self) -> dict:
        """What a checkpoint must hold to resume in this memory order."""
        return {"particle_ids": self.ids}

    def apply(self, perm: wp.array, *, arrays, blocks=(), contacts=None, neighbors=None):
        """Move every particle from device index perm[s] to s.

        ``arrays``: (N,) device arrays gathered in place; ``blocks``: (array, width) pairs of
        row-major (N, width) arrays; ``contacts`` (warpdem.contacts.Contacts) and ``neighbors``
        (warpdem.neighbors.NeighborList) are carried along. Captured CUDA graphs stay valid: every
        array keeps its buffer.
        """
        dev = self.device
        perm = wp.clone(perm)  # the caller's permutation may alias a scratch that the gathers below reuse
        inverse = wp.empty(self.n, dtype=wp.int32, device=dev)
        wp.launch(ko.invert, self.n, inputs=[perm, inverse], device=dev)
        for array in arrays:
            moved = wp.empty_like(array)
            wp.launch(ko.gather, self.n, inputs=[array, perm, moved], device=dev)
            wp.copy(array, moved)
        for array, width in blocks:
            moved = wp.empty_like(array)
            wp.launch(ko.gather_blocks, (self.n, int(width)), inputs=[array, perm, int(width), moved], device=dev)
            wp.copy(array, moved)
        if contacts is not None:
            contacts.permute(perm, inverse)
        if neighbors is not None:
            neighbors.permuted(perm, ko.gather)
        ids = wp.empty_like(self.ids)
        wp.launch(ko.gather, self.n, inputs=[self.ids, perm, ids], device=dev)
        wp.copy(self.ids, ids)
        self._ids = self.ids.numpy().astype(np.int64)
        self.sorts += 1
