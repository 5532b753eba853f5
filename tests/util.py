"""Helpers for building small test systems (SI units)."""

import numpy as np

D = 1.6e-4  # the paper's large diameter [m]


def frictionless(e=0.9, model="hysteretic"):
    return {"restitution": e, "static_friction": 0.0, "dynamic_friction": 0.0, "model": model}


def config(size=(0.005, 0.005, 0.005), *, gravity=0.0, pp=None, pw=None, periodic=(False, False), lid=True,
           **sections):
    cfg = {"container": {"size": list(size), "periodic": list(periodic), "lid": lid}, "gravity": gravity}
    interactions = {}
    if pp is not None:
        interactions["particle_particle"] = pp
    if pw is not None:
        interactions["particle_wall"] = pw
    if interactions:
        cfg["interactions"] = interactions
    cfg.update(sections)
    return cfg


def grid_xy(count, spacing, origin):
    """count lateral positions on a square grid [m], shape (count, 2)."""
    side = int(np.ceil(np.sqrt(count)))
    ij = np.array([(a, b) for a in range(side) for b in range(side)][:count], dtype=float)
    return origin + ij * spacing
