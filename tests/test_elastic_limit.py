"""e = 1, mu = 0, g = 0: energy is conserved up to the integrator's error (validation.md A)."""

import numpy as np

import warpdem

from impacts import pair_impacts, wall_impacts
from energy import mechanical_energy
from util import D, config


def _per_collision_error(dt_fraction):
    # float64 history: the integrator's convergence in dt is measured; float32 rounding adds a floor (a
    # halved step gave 1.29e-4 -> 4.30e-5, a factor 3.0 instead of the > 3 asserted)
    v_in, v_out, _ = wall_impacts([0.01, 0.1, 1.0], e=1.0, dt_fraction=dt_fraction, precision="float64")
    wall = np.abs(np.sum(v_out**2, axis=1) / np.sum(v_in**2, axis=1) - 1)
    vp_in, vp_out, m, _ = pair_impacts([0.01, 0.1, 1.0], e=1.0, ratio=2.0, dt_fraction=dt_fraction,
                                       precision="float64")
    ke = lambda v: np.sum(m[:, None] * v**2, axis=1)  # noqa: E731
    k = len(m) // 2
    pair = np.abs((ke(vp_out)[:k] + ke(vp_out)[k:]) / (ke(vp_in)[:k] + ke(vp_in)[k:]) - 1)
    return max(wall.max(), pair.max())


def test_single_collisions_conserve_energy_and_converge():
    default = warpdem.SimulationConfig().time.dt_fraction
    err = _per_collision_error(default)
    err_half = _per_collision_error(default / 2)
    assert err < 1e-3, f"worst energy error per collision {err:.2e}"
    assert err_half < err / 3, f"halving dt: {err:.2e} -> {err_half:.2e}"


def test_free_flight_is_exact():
    cfg = config((4 * D,) * 3, pp={"restitution": 1.0, "static_friction": 0.0, "dynamic_friction": 0.0})
    sim = warpdem.Simulation.from_particles(cfg, positions=[[2 * D, 2 * D, 2 * D]], diameters=[D],
                                            velocities=[[0.01, -0.02, 0.005]], angular_velocities=[[3, 2, 1]],
                                            device="cpu")
    e0 = sum(sim.kinetic_energy())
    sim.step(500)
    assert sum(sim.kinetic_energy()) == e0


def _open_contacts(sim):
    """Identities of the open contacts: wall slots as -1 - slot, pairs as i * N + j."""
    walls = np.flatnonzero(sim.contacts.wall_view()["overlap"].ravel() > 0)
    view = sim.contacts.pair_view()
    pairs = sim.neighbors.pairs()
    n, overlap = sim.n, view["overlap"]
    listed = np.arange(overlap.shape[1])[None, :] < view["count"][:, None]
    is_open = overlap[listed] > 0
    return np.concatenate([-1 - walls, pairs[is_open, 0] * n + pairs[is_open, 1]])


def test_elastic_gas_energy_drift_consistent_with_per_collision_error(rng):
    elastic = {"restitution": 1.0, "static_friction": 0.0, "dynamic_friction": 0.0}
    edge = 8 * D
    cfg = config((edge,) * 3, pp=elastic, pw=elastic)
    g = (np.arange(3) + 0.5) * edge / 3
    x = np.array([(a, b, c) for a in g for b in g for c in g])
    v = rng.normal(0, 0.5, x.shape)
    sim = warpdem.Simulation.from_particles(cfg, positions=x, diameters=np.full(len(x), D), velocities=v,
                                            device="cpu")
    e0 = mechanical_energy(sim)
    collisions = 0
    was_open = _open_contacts(sim)
    for _ in range(8000):
        sim.step(1)
        now_open = _open_contacts(sim)
        collisions += len(np.setdiff1d(now_open, was_open))
        was_open = now_open
    drift = abs(mechanical_energy(sim) / e0 - 1)
    per_collision = _per_collision_error(sim.config.time.dt_fraction)  # worst, of the impact energy
    assert collisions > 20, "the gas must collide"
    assert sim.neighbor_rebuilds > 1, "the gas moves far enough to rebuild the list"
    # measured (27 collisions): drift 2.2e-5 of E0, i.e. 8.3e-7 of E0 per collision, against a worst
    # single-collision error of 1.3e-4 of the impact energy, ~1.3e-4 E0/N = 4.8e-6 E0 here
    assert drift < 1e-4, f"energy drift {drift:.2e}"
    assert drift / collisions < per_collision / sim.n, "no collision errs more than an isolated one"
    print(f"elastic gas: {collisions} collisions, drift {drift:.2e} of E0, {drift / collisions:.2e} per collision; "
          f"bound per collision {per_collision / sim.n:.2e}")
