"""Batched impact experiments: many independent collisions in one simulation (gravity off).

Each sphere (or pair) gets its own impact speed and a random initial gap of up to one
step of travel, so the contact starts at a random phase of the time step.
"""

import numpy as np

import warpdem

from util import D, config


def _precision(precision):
    return {} if precision is None else {"precision": {"history": precision}}


def wall_impacts(speeds, *, e=0.9, phases=25, seed=0, dt_fraction=None, model="hysteretic", friction=(0.0, 0.0),
                 tangential=None, device="cpu", statistics=False, precision=None):
    """Spheres of diameter D fired at the floor. Returns (v_in, v_out, sim), velocities (M, 3).

    ``friction`` is (mu_s, mu_d); ``tangential`` (M,) adds a velocity along x. The run ends after every sphere has
    left the floor; with ``statistics`` the simulation books the contact work (``sim.statistics``);
    ``precision``: storage of the contact history ("float32" / "float64"; None: the default).
    """
    rng = np.random.default_rng(seed)
    speeds = np.repeat(np.asarray(speeds, float), phases)
    m = len(speeds)
    side = int(np.ceil(np.sqrt(m)))
    edge = (side + 1) * 3 * D
    pw = {"restitution": e, "static_friction": friction[0], "dynamic_friction": friction[1], "model": model}
    time = {} if dt_fraction is None else {"dt_fraction": dt_fraction}
    cfg = config((edge, edge, 4 * D), pw=pw, time=time, lid=False, **_precision(precision))
    probe = warpdem.Simulation.from_particles(cfg, positions=[[edge / 2, edge / 2, D]], diameters=[D], device=device)
    dt = probe.dt
    xy = 3 * D * (1 + np.array([(a, b) for a in range(side) for b in range(side)][:m], float))
    gap = (1.0 + rng.random(m)) * speeds * dt
    z = 0.5 * D + gap
    v = np.zeros((m, 3))
    v[:, 2] = -speeds
    if tangential is not None:
        v[:, 0] = np.repeat(np.asarray(tangential, float), phases) if len(tangential) * phases == m else tangential
    sim = warpdem.Simulation.from_particles(cfg, positions=np.column_stack([xy, z]), diameters=np.full(m, D),
                                            velocities=v, device=device, statistics=statistics)
    steps = int(np.ceil((3.0 * sim.contact_time) / dt)) + 4
    sim.step(steps)
    # small e: the last part of the rebound runs on the soft 1e-3 K_l floor line (up to ~16 t_c)
    for _ in range(12):
        if not (sim.contacts.walls.overlap.numpy() > 0).any():
            break
        sim.step(steps)
    assert not (sim.contacts.walls.overlap.numpy() > 0).any(), "some sphere is still on the floor"
    return v, sim.state()["velocity"], sim


def pair_impacts(speeds, *, ratio=1.0, e=0.9, phases=25, seed=0, dt_fraction=None, model="hysteretic", device="cpu",
                 statistics=False, species=(0, 0), precision=None):
    """Head-on pairs along x (diameters D and D/ratio, species ``species``). Returns (v_in, v_out, masses, sim).

    ``precision``: storage of the contact history ("float32" / "float64"; None: the default)."""
    rng = np.random.default_rng(seed)
    speeds = np.repeat(np.asarray(speeds, float), phases)
    m = len(speeds)
    d2 = D / ratio
    edge_y = (m + 1) * 2 * D
    pp = {"restitution": e, "static_friction": 0.0, "dynamic_friction": 0.0, "model": model}
    time = {} if dt_fraction is None else {"dt_fraction": dt_fraction}
    cfg = config((8 * D, edge_y, 4 * D), pp=pp, time=time, **_precision(precision))
    probe = warpdem.Simulation.from_particles(cfg, positions=[[4 * D, D, 2 * D], [6 * D, D, 2 * D]],
                                              diameters=[D, d2], device=device)
    dt = probe.dt
    y = 2 * D * (1 + np.arange(m))
    gap = (1.0 + rng.random(m)) * speeds * dt  # closing speed = speeds
    xa = np.full(m, 3.0 * D)
    xb = xa + 0.5 * (D + d2) + gap
    pos = np.concatenate([np.column_stack([xa, y, np.full(m, 2 * D)]), np.column_stack([xb, y, np.full(m, 2 * D)])])
    diam = np.concatenate([np.full(m, D), np.full(m, d2)])
    vel = np.zeros((2 * m, 3))
    # unequal velocities so the centre-of-mass frame moves: +0.7 v and -0.3 v
    vel[:m, 0] = 0.7 * speeds
    vel[m:, 0] = -0.3 * speeds
    sim = warpdem.Simulation.from_particles(cfg, positions=pos, diameters=diam, velocities=vel, device=device,
                                            statistics=statistics, species=np.repeat(species, m))
    sim.step(int(np.ceil(3.0 * sim.contact_time / dt)) + 4)
    assert not (sim.contacts.pairs.overlap.numpy() > 0).any(), "some pair is still in contact"
    masses = sim.masses
    return vel, sim.state()["velocity"], masses, sim
