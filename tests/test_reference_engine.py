"""The straightforward reference engine (warpdem.reference_engine): the engine's physics by another
design (a hash-grid query every step, one thread per particle, full list), Newton's third law to the
bit, no silent overflow of its contact rows, and a refusal of what it does not do."""

import numpy as np
import pytest

import warpdem
from warpdem.bench import _mixed_particles
from warpdem.contacts import listed_mask
from warpdem.errors import ContactCapacityError, SimulationError
from warpdem.reference_engine import ReferenceEngine

from util import D, config

EDGE = 0.0012  # one random tile of the bench's "mixed" bed: 392 spheres of 0.16 mm, ~5 contacts each


def _bed(*, model="hysteretic", speed=0.0, spin=0.0, lift=0.0, gravity=9.81, gamma=4.0, frequency=400.0, seed=3):
    """The bench's mixed bed (random, at rest on the floor under gravity, periodic sides, scrambled order),
    float64 history; ``speed`` [m/s] / ``spin`` [rad/s]: uniform random velocities and spins up to that,
    ``lift`` [m]: raised off the floor."""
    positions, diameters, species, width = _mixed_particles("mixed", EDGE)
    positions = positions + np.array([0.0, 0.0, lift])
    rng = np.random.default_rng(seed)
    cfg = {"container": {"size": [width, width, 0.12], "periodic": [True, True]}, "gravity": gravity,
           "vibration": {"gamma": gamma, "frequency": frequency}, "precision": {"history": "float64"}}
    if model != "hysteretic":
        cfg["interactions"] = {"particle_particle": {"model": model}, "particle_wall": {"model": model}}
    return warpdem.Simulation.from_particles(
        cfg, positions=positions, diameters=diameters, species=species, device="cpu", overlap_tolerance=1e-4,
        velocities=rng.uniform(-speed, speed, positions.shape),
        angular_velocities=rng.uniform(-spin, spin, positions.shape))


def _seam_contacts(contacts, position, width):
    """Open contacts whose wrapped centres lie more than half the box apart along x or y (found across the seam)."""
    dx = np.abs(position[contacts["pairs"][:, 0], :2] - position[contacts["pairs"][:, 1], :2])
    return int(np.sum((dx > 0.5 * width).any(axis=1)))


@pytest.mark.parametrize("case", ["settled", "agitated", "spring_dashpot"])
def test_reference_follows_the_engine(case):
    """Settled: the mixed bed vibrated at Gamma 4, 400 Hz (pressed on the floor); agitated: the same bed
    with random velocities up to 0.2 m/s and spins up to 2000 rad/s, so contacts open, close and slide;
    spring_dashpot: agitated with the other normal model. Over 400 steps after the copy, positions agree
    with the engine's to 1e-9 d and velocities to 1e-6 of the largest, and the open contacts (hundreds
    across the periodic seam) are the same pairs with the same history to 1e-6."""
    agitated = case != "settled"
    sim = _bed(model="spring_dashpot" if case == "spring_dashpot" else "hysteretic",
               speed=0.2 if agitated else 0.0, spin=2000.0 if agitated else 0.0)
    sim.step(50)
    ref = ReferenceEngine.from_simulation(sim)
    width = sim.config.box.lengths[0]
    start = set(map(tuple, sim.pair_contacts()["pairs"]))
    assert _seam_contacts(sim.pair_contacts(), sim.state()["position"], width) > 50
    slid = 0
    for _ in range(4):
        sim.step(100)
        ref.step(100)
        a, b = sim.state(), ref.state()
        assert np.abs(b["position_unwrapped"] - a["position_unwrapped"]).max() < 1e-9 * D
        assert np.abs(b["velocity"] - a["velocity"]).max() < 1e-6 * np.abs(a["velocity"]).max()
        assert np.abs(b["angular_velocity"] - a["angular_velocity"]).max() < 1e-6 * np.abs(a["angular_velocity"]).max()
        ca, cb = sim.pair_contacts(), ref.pair_contacts()
        np.testing.assert_array_equal(cb["pairs"], ca["pairs"])
        np.testing.assert_array_equal(cb["sliding"], ca["sliding"])
        scale = np.abs(ca["normal_force"]).max()
        assert np.abs(cb["normal_force"] - ca["normal_force"]).max() < 1e-6 * scale
        assert np.abs(cb["tangential_force"] - ca["tangential_force"]).max() < 1e-6 * scale
        assert _seam_contacts(cb, a["position"], width) > 10
        slid += int(cb["sliding"].sum())
    if agitated:  # the run went through openings, closings and slips, not only a loaded network
        end = set(map(tuple, ref.pair_contacts()["pairs"]))
        assert len(start - end) > 50 and len(end - start) > 50
        assert slid > 0


def _pair_copies(ref):
    """Both copies of every open contact of the current table: (row, slot) and the partner's matching slot."""
    view = ref.contact_view()
    rows, slots = np.nonzero(listed_mask(view))
    partners = view["partner"][rows, slots]
    where = {(int(r), int(p)): (r, s) for r, s, p in zip(rows, slots, partners)}
    mirror = np.array([where[(int(p), int(r))] for r, p in zip(rows, partners)])
    return view, (rows, slots), (mirror[:, 0], mirror[:, 1])


def test_pair_forces_cancel_exactly_in_free_flight():
    """Gravity off, the bed lifted 5 d off the floor with random velocities: only pair forces act. While
    contacts are open, the two copies of each contact's history are exact negations (equal F_n, S and
    sliding flag, opposite F_t, bitwise), the forces add up to zero within 1e-12 of sum |F| (the order of
    the per-particle sums only), and the momentum stays at its start to 1e-12 of sum m |v|."""
    sim = _bed(speed=0.2, spin=2000.0, lift=5 * D, gravity=0.0, gamma=0.0)
    ref = ReferenceEngine.from_simulation(sim)
    mass = sim.model.mass.numpy()[np.argsort(ref.user_ids)]  # the user's order
    p0 = (mass[:, None] * ref.state()["velocity"]).sum(axis=0)
    momentum_scale = (mass * np.linalg.norm(ref.state()["velocity"], axis=1)).sum()
    for _ in range(5):
        ref.step(40)
        view, (r, s), (mr, ms) = _pair_copies(ref)
        assert len(r) > 500  # open contacts, both copies
        for name in ("normal_force", "overlap", "sliding"):
            np.testing.assert_array_equal(view[name][r, s], view[name][mr, ms])
        np.testing.assert_array_equal(view["tangential_force"][r, s], -view["tangential_force"][mr, ms])
        assert np.abs(view["tangential_force"][r, s]).max() > 0
        force = ref.state()["force"]
        total = np.abs(force.sum(axis=0)).max()
        assert total < 1e-12 * np.linalg.norm(force, axis=1).sum()
        p = (mass[:, None] * ref.state()["velocity"]).sum(axis=0)
        assert np.abs(p - p0).max() < 1e-12 * momentum_scale


def _three_in_a_row(**kw):
    """A sphere at rest between two that approach it head-on at 0.1 m/s from 1e-3 d away: both touch it within
    about 25 steps, in the same step, and stay in contact for about 50."""
    x = np.array([[1.0, 3.0, 3.0], [3.0, 3.0, 3.0], [5.0, 3.0, 3.0]]) * D
    v = np.array([[0.1, 0, 0], [0, 0, 0], [-0.1, 0, 0]])
    cfg = config((6 * D, 6 * D, 6 * D), periodic=(True, True), **kw)
    return warpdem.Simulation.from_particles(cfg, positions=x, diameters=np.full(3, 1.999 * D), velocities=v,
                                             device="cpu")


def test_a_full_contact_row_stops_with_a_clear_error():
    sim = _three_in_a_row()
    ref = ReferenceEngine.from_simulation(sim, capacity=1)
    with pytest.raises(ContactCapacityError, match=r"particle 1 touched 2 partners .* more than the 1 slots") as info:
        ref.step(200)
    assert (info.value.particle, info.value.needed, info.value.capacity) == (1, 2, 1)
    with pytest.raises(SimulationError, match="stopped on an error"):
        ref.step(1)
    ReferenceEngine.from_simulation(sim, capacity=2).step(200)  # room for both: runs
    # a copied history that does not fit is refused at once
    while len(sim.pair_contacts()["pairs"]) < 2:
        sim.step(1)
    with pytest.raises(ContactCapacityError, match="pass capacity >= 2"):
        ReferenceEngine.from_simulation(sim, capacity=1)


@pytest.mark.parametrize("what", ["rolling_pp", "rolling_pw", "statistics"])
def test_what_the_reference_does_not_do_is_refused(what):
    if what == "statistics":
        sim = warpdem.Simulation.from_particles(config(), positions=np.array([[1e-3, 1e-3, 1e-3]]),
                                                diameters=np.array([D]), device="cpu", statistics=True)
        match = "statistics"
    else:
        key = "pp" if what == "rolling_pp" else "pw"
        inter = {"restitution": 0.9, "rolling_resistance": 0.1}
        sim = warpdem.Simulation.from_particles(config(**{key: inter}), positions=np.array([[1e-3, 1e-3, 1e-3]]),
                                                diameters=np.array([D]), device="cpu")
        match = "rolling_resistance must be 0"
    with pytest.raises(ValueError, match=match):
        ReferenceEngine.from_simulation(sim)
