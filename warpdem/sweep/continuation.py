"""Continuation chains: a point starts from the previous point's final state.

The previous point's ``final_state.npz`` (positions, velocities and spins in the container
frame, diameters, species) becomes this point's ``initial_state.npz``, its ``particles.file``.
A config's particle file is checked like ``Simulation.from_particles``, with an overlap tolerance
of about the resting overlap under the layer's weight (:func:`warpdem.validation.validate_particles`,
``materials.default_overlap_tolerance``), while a vibrated layer
that ends in contact with the floor carries overlaps of 1e-8 m (1e-4 of the radius). So the
overlaps beyond half of that tolerance are taken out first, by the smallest moves that do it
(:func:`separate_overlaps`); the largest move is recorded in the point's ``point.json``
(``continuation.max_shift`` [m]). What does not carry over: the contact history (tangential
springs, the hysteretic branch) and the drive phase (each point's clock starts at 0, so chain
points should run whole cycles). docs/sweeps.md discusses it.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .records import FINAL_STATE, INITIAL_STATE
#: Overlaps left after separation, as a fraction of the radius (wall) or of r_i + r_j (pairs).
TARGET = 2.5e-7


def separate_overlaps(positions, diameters, box, target=TARGET, iterations=200):
    """Positions [m] with wall and pair overlaps reduced to ``target``; (positions, largest move [m])."""
    from scipy.spatial import cKDTree

    x0 = np.asarray(positions, float)
    x = x0.copy()
    r = 0.5 * np.asarray(diameters, float)
    points, normals, enabled = box.wall_planes()
    lengths = np.asarray(box.lengths, float)
    periodic = np.array([box.periodic[0], box.periodic[1], False])

    def walls():
        for k in np.flatnonzero(enabled):
            excess = r - (x - points[k]) @ normals[k] - target * r
            hit = excess > 0
            x[hit] += excess[hit, None] * normals[k]

    walls()
    for _ in range(iterations):
        wrapped = x.copy()
        span = np.ptp(x, axis=0) + 4 * r.max() + 1.0
        boxsize = np.where(periodic, lengths, span * 3)
        for axis in range(3):
            wrapped[:, axis] = (np.mod(wrapped[:, axis], lengths[axis]) if periodic[axis]
                                else wrapped[:, axis] - x[:, axis].min() + 2 * r.max())
        wrapped = np.minimum(wrapped, np.nextafter(boxsize, 0))
        pairs = cKDTree(wrapped, boxsize=boxsize).query_pairs(r=float(2 * r.max()), output_type="ndarray")
        if not len(pairs):
            break
        i, j = pairs[:, 0], pairs[:, 1]
        dx = wrapped[i] - wrapped[j]
        dx -= boxsize * np.round(dx / boxsize) * periodic
        dist = np.linalg.norm(dx, axis=1)
        excess = r[i] + r[j] - dist - target * (r[i] + r[j])
        bad = excess > 0
        if not bad.any():
            break
        push = (0.5 * excess[bad] / np.maximum(dist[bad], 1e-300))[:, None] * dx[bad]
        move = np.zeros_like(x)
        np.add.at(move, i[bad], push)
        np.add.at(move, j[bad], -push)
        x += move
        walls()
    return x, float(np.max(np.linalg.norm(x - x0, axis=1))) if len(x) else 0.0


def _target(config, diameters) -> float:
    """Half the overlap tolerance that the particle file will be checked with (validate_particles)."""
    try:
        from ..materials import default_overlap_tolerance

        tol = default_overlap_tolerance(diameters, config.particle_material, config.wall_material, config.gravity)
    except (ImportError, TypeError):  # an older or newer signature: the historical 1e-6
        tol = 1e-6
    return max(0.5 * float(tol), 1e-9)


def prepare(previous_folder, folder, mapping) -> tuple[str, float]:
    """Write ``folder/initial_state.npz`` from the previous point's final state; (path, largest move [m])."""
    from ..config import SimulationConfig

    folder = Path(folder)
    target = folder / INITIAL_STATE
    source = Path(previous_folder) / FINAL_STATE
    probe = dict(mapping)
    probe["particles"] = {"file": str(source)}
    config = SimulationConfig.from_mapping(probe)
    with np.load(source) as z:
        state = {k: z[k] for k in z.files if k != "max_shift"}
    state["positions"], shift = separate_overlaps(state["positions"], state["diameters"], config.box,
                                                  target=_target(config, state["diameters"]))
    tmp = folder / (INITIAL_STATE + ".tmp.npz")
    state["max_shift"] = np.float64(shift)  # [m], read back by a resumed point
    np.savez(tmp, **state)
    os.replace(tmp, target)
    return str(target), shift
