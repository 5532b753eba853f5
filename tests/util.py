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


def quick_mapping(layers=2, *, gamma=2.5, frequency=400.0, cycles=0.3, name=None, **output):
    """The quickstart cell (9 x 9 spheres of 0.16 mm a layer, periodic 1.6 mm) with ``layers``
    lattice layers at Gamma ``gamma``, ``frequency`` [Hz], for ``cycles``: about 10k steps a cycle
    at 400 Hz. ``output`` keys override the small defaults (4 frames, 16 samples a cycle,
    checkpoints every 0.1 cycle)."""
    from pathlib import Path

    from warpdem.config import load_mapping

    m = load_mapping(Path(__file__).resolve().parents[1] / "configs" / "quickstart.yaml")
    if name is not None:
        m["name"] = name
    m["vibration"] = {"gamma": gamma, "frequency": frequency}
    m["particles"]["layers"] = [{"diameter": D, "count": layers, "species": 0}]
    m["time"] = {"cycles": cycles}
    m["output"] = {"snapshots_per_cycle": 4, "observables_per_cycle": 16, "checkpoint_every_cycles": 0.1, **output}
    return m


def write_config(tmp_path, mapping, name="config.yaml"):
    """``mapping`` as a YAML file in ``tmp_path``; returns its path."""
    import yaml

    path = tmp_path / name
    path.write_text(yaml.safe_dump(mapping))
    return path
