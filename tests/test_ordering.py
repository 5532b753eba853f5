"""Spatial reordering (warpdem.ordering): the particles move in memory, the physics and the user's
numbering do not."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

import warpdem
from warpdem.bench import build
from warpdem.checkpoint import load_checkpoint, save_checkpoint
from warpdem.contacts import listed_mask

from util import D, config


def _agitated_bed(sort_interval, *, statistics=False, seed=7):
    """150 frictional spheres of 0.8-1.2 x 0.16 mm on a jittered lattice of spacing 1.25 d, in a random
    order, with random velocities up to 0.5 m/s and spins up to 500 rad/s, in a periodic 7.5 d cell on
    a floor vibrated at Gamma 2: contacts open, close and slide from the first steps, and a small skin
    (0.02 d) rebuilds the list every few dozen steps."""
    rng = np.random.default_rng(seed)
    g = (np.arange(6) + 0.5) * 1.25 * D
    x = np.stack(np.meshgrid(g, g, g[:5], indexing="ij"), axis=-1).reshape(-1, 3)[:150]
    x += rng.uniform(-0.05 * D, 0.05 * D, x.shape)
    x = x[rng.permutation(len(x))]
    v = rng.uniform(-0.5, 0.5, x.shape)
    w = rng.uniform(-500.0, 500.0, x.shape)
    d = D * rng.uniform(0.8, 1.2, len(x))
    cfg = config((7.5 * D, 7.5 * D, 12 * D), periodic=(True, True), gravity=9.81, lid=False,
                 neighbors={"skin": 0.02 * D, "sort_interval": sort_interval},
                 vibration={"gamma": 2.0, "frequency": 60.0}, guard={"check_interval": 25})
    return warpdem.Simulation.from_particles(cfg, positions=x, diameters=d, velocities=v, angular_velocities=w,
                                             device="cpu", statistics=statistics)


def _pair_history(sim):
    """{(a, b): (F_n, S, F_t on a)} of every open pair contact, a < b in the user's numbering."""
    t = sim.pair_contacts()
    return {tuple(map(int, p)): (fn, s, ft) for p, fn, s, ft in
            zip(t["pairs"], t["normal_force"], t["overlap"], t["tangential_force"])}


def test_sorting_puts_spatial_neighbours_together():
    """After the sort at construction, the particles of a listed pair sit close in memory (in the user's
    random order they are N/3 apart on average; 150 particles: a third of that), and the public state is still in the user's order."""
    sim = _agitated_bed(sort_interval=100)
    unsorted = _agitated_bed(sort_interval=0)
    ids = sim.order.user_ids
    assert not np.array_equal(ids, np.arange(sim.n)) and np.array_equal(np.sort(ids), np.arange(sim.n))
    np.testing.assert_array_equal(sim.state()["position_unwrapped"], unsorted.state()["position_unwrapped"])
    np.testing.assert_array_equal(sim.state()["diameter"], unsorted.state()["diameter"])
    def index_gap(s):  # mean index distance of the pairs closer than 2 d, in device order
        pairs = cKDTree(s.particle_state.position.numpy()).query_pairs(2.0 * D, output_type="ndarray")
        return np.abs(np.diff(pairs, axis=1)).mean()

    gap_sorted, gap_user = index_gap(sim), index_gap(unsorted)
    assert gap_user > 0.25 * sim.n and gap_sorted < 0.4 * gap_user, (gap_sorted, gap_user)


def _owner_is_row(rows, partners, balanced):
    """Whether each listed pair sits in the row that owns it (kernels.neighbors.owns_pair)."""
    lower = rows < partners
    return lower == ((rows + partners) % 2 == 0) if balanced else lower


def _listed(sim):
    """(rows, partners, closed) of every listed slot, row by row in slot order (device numbering)."""
    view = sim.contacts.pair_view()
    listed = listed_mask(view)
    return np.nonzero(listed)[0], view["partner"][listed].astype(np.int64), view["overlap"][listed] != 0


def _listed_reversed(sim):
    """Listed pairs stored in the row of the partner that does not own them (after a reordering,
    until the rebuild that follows it)."""
    rows, partners, _ = _listed(sim)
    return int((~_owner_is_row(rows, partners, int(sim.neighbors.balanced.numpy()[0]))).sum())


def test_a_reordering_rebuilds_into_balanced_rows_with_closed_contacts_first():
    """A reordering forces one rebuild at the next step; from then on each pair sits in the row its
    index parity gives it, and every row lists its closed contacts before its other partners."""
    sim = build("mixed", 0.002, "cpu")  # a random bed at rest, about 5 closed contacts a particle
    sim.step(20)
    rows, partners, _ = _listed(sim)
    assert _owner_is_row(rows, partners, False).all()
    sim.adopt_order(np.random.default_rng(3).permutation(sim.n))
    assert _listed_reversed(sim) > 0.3 * len(rows)  # the permuted rows keep their pairs, about half in the wrong row
    before = sim.neighbor_rebuilds
    sim.step(1)
    assert sim.neighbor_rebuilds == before + 1
    rows, partners, closed = _listed(sim)
    assert _owner_is_row(rows, partners, True).all() and _listed_reversed(sim) == 0
    assert closed.sum() > 2 * sim.n
    for r in np.unique(rows):  # closed contacts first: no closed slot after an open one in a row
        c = closed[rows == r]
        assert not (np.diff(c.astype(int)) > 0).any(), r


@pytest.mark.parametrize("shuffle", [False, True])
def test_reordered_run_follows_the_plain_run(shuffle):
    """Reordering changes only the order of floating-point sums: over 3,000 steps with rebuilds between
    reorderings, positions agree to 1e-9 d and every open contact carries the same history. The spatial
    sort runs every 50 steps; ``shuffle`` also puts the particles in a random device order every 50
    steps, so that about half the pairs sit in the wrong row at the next rebuild and must be found
    in their partner's row and turned round. Each reordering is followed by a rebuild, so the
    reordered run rebuilds more often (measured: 120 rebuilds against 79)."""
    rng = np.random.default_rng(1)
    moved, plain = _agitated_bed(sort_interval=50), _agitated_bed(sort_interval=0)
    reversed_pairs = compared = sliding = 0
    for k in range(60):
        if shuffle and k % 2:
            moved.adopt_order(rng.permutation(moved.n))
            reversed_pairs += _listed_reversed(moved)
        moved.step(50)
        plain.step(50)
        ha, hb = _pair_history(moved), _pair_history(plain)  # every open contact, after a rebuild or not
        assert ha.keys() == hb.keys(), k
        for key, (fn, s, ft) in hb.items():
            fn2, s2, ft2 = ha[key]
            assert abs(fn2 - fn) <= 1e-6 * abs(fn) and abs(s2 - s) <= 1e-6 * abs(s), (k, key)
            assert np.abs(ft2 - ft).max() <= 1e-6 * np.linalg.norm(ft) + 1e-15, (k, key)
            sliding += int(np.linalg.norm(ft) > 0.3 * fn)
        compared += len(hb)
    assert moved.order.sorts >= 60
    assert not shuffle or reversed_pairs > 100, reversed_pairs  # measured: 232
    assert plain.neighbor_rebuilds > 20
    assert moved.neighbor_rebuilds >= moved.order.sorts  # a reordering is followed by a rebuild
    assert compared > 100 and sliding > 20, (compared, sliding)  # measured: 141 and 113
    a, b = moved.state(), plain.state()
    assert np.abs(a["position_unwrapped"] - b["position_unwrapped"]).max() < 1e-9 * D
    speed = np.abs(b["velocity"]).max()
    np.testing.assert_allclose(a["velocity"], b["velocity"], rtol=0, atol=1e-7 * speed)


def test_sorted_statistics_are_in_the_users_order():
    """Per-particle statistics accumulated across sorts come back in the user's numbering."""
    sorted_, plain = _agitated_bed(50, statistics=True), _agitated_bed(0, statistics=True)
    for sim in (sorted_, plain):
        sim.statistics.reset()
        sim.step(1000)
    a, b = sorted_.statistics.sample(), plain.statistics.sample()
    assert sorted_.order.sorts > 10
    assert b.wall_collisions.sum() > 0 and np.abs(b.dissipated_work).max() > 0
    np.testing.assert_array_equal(a.pair_collisions.sum(), b.pair_collisions.sum())
    np.testing.assert_array_equal(a.wall_collisions, b.wall_collisions)
    np.testing.assert_allclose(a.dissipated_work, b.dissipated_work, rtol=0, atol=1e-6 * np.abs(b.dissipated_work).max())


@pytest.mark.parametrize("at", [775, 800])
def test_sorted_checkpoint_resumes_bitwise(tmp_path, at):
    """A checkpoint holds the device order; a fresh simulation adopts it and resumes bit for bit, also
    when saved just after a sort (at 800: the rebuild, rehome and balanced flags still pending)."""
    whole = _agitated_bed(50)
    whole.step(1500)
    first = _agitated_bed(50)
    first.step(at)
    save_checkpoint(first, tmp_path / "sorted.npz")
    resumed = _agitated_bed(50)
    load_checkpoint(resumed, tmp_path / "sorted.npz")
    np.testing.assert_array_equal(resumed.order.user_ids, first.order.user_ids)
    resumed.step(1500 - at)
    for key in ("position_unwrapped", "velocity", "angular_velocity", "force"):
        np.testing.assert_array_equal(resumed.state()[key], whole.state()[key])


def test_errors_name_the_users_particle():
    """A blow-up is reported with the particle's index in the user's numbering."""
    sim = _agitated_bed(100)
    user = 17
    device_index = int(np.flatnonzero(sim.order.user_ids == user)[0])
    assert device_index != user
    v = sim.particle_state.velocity.numpy()
    v[device_index] = (0.0, 0.0, 1.0e4)  # far above the speed limit
    sim.particle_state.velocity.assign(v)
    with pytest.raises(warpdem.SimulationError, match=f"particle {user}\\b"):
        sim.step(30)


def test_sweep_final_state_from_a_sorted_checkpoint_is_in_the_users_order(tmp_path):
    """A sweep point killed after its end checkpoint gets its final state rebuilt from the checkpoint;
    with sorting on, that checkpoint is in device order, and the rebuilt state must be the user's."""
    from warpdem.sweep import worker

    from util import quick_mapping

    m = quick_mapping(2, cycles=0.05)
    m["neighbors"] = {"sort_interval": 50}
    result = warpdem.run_case(m, device="cpu", run_dir=tmp_path / "p", analyze=False)
    with np.load(tmp_path / "p" / "checkpoint.npz") as ck:
        assert not np.array_equal(ck["particle_ids"], np.arange(len(ck["particle_ids"])))
    worker._state_from_folder(tmp_path / "p")
    with np.load(tmp_path / "p" / worker.FINAL_STATE) as f:
        np.testing.assert_array_equal(f["positions"], result.state["position_unwrapped"])
        np.testing.assert_array_equal(f["velocities"], result.state["velocity"])
        np.testing.assert_array_equal(f["diameters"], result.state["diameter"])
