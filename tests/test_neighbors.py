"""Verlet list = brute force; rebuild criterion; history survives rebuilds; overflow is an error."""

import numpy as np
import pytest
import warp as wp

import warpdem
from warpdem.kernels import errors as kerr
from warpdem.kernels.errors import ErrorFlags
from warpdem.kernels.state import Box
from warpdem.contacts import Contacts, listed_mask
from warpdem.neighbors import NeighborList

from util import D, config


def _flags(device):
    f = ErrorFlags()
    f.raised = wp.zeros(kerr.NUM_ERROR_CODES, dtype=wp.int32, device=device)
    f.particle = wp.zeros(kerr.NUM_ERROR_CODES, dtype=wp.int32, device=device)
    f.step = wp.zeros(kerr.NUM_ERROR_CODES, dtype=wp.int64, device=device)
    f.value = wp.zeros(kerr.NUM_ERROR_CODES, dtype=wp.float64, device=device)
    return f


def build_list(x, r, lengths, periodic, skin, device, capacity=200, balanced=False):
    box = Box()
    box.lengths = wp.vec3d(*lengths)
    box.periodic = wp.vec3i(int(periodic[0]), int(periodic[1]), 0)
    radius = wp.array(r, dtype=wp.float64, device=device)
    errors = _flags(device)
    nl = NeighborList(radius, box, skin=skin, contacts=Contacts(len(r), capacity, device), device=device)
    nl.balanced.fill_(int(balanced))
    pos = wp.array(x, dtype=wp.vec3d, device=device)
    nl.update(pos)
    return nl, pos, errors


def brute_force(x, r, lengths, periodic, skin):
    dx = x[:, None, :] - x[None, :, :]
    for axis in range(2):
        if periodic[axis]:
            dx[..., axis] -= lengths[axis] * np.round(dx[..., axis] / lengths[axis])
    dist = np.linalg.norm(dx, axis=2)
    cutoff = r[:, None] + r[None, :] + skin
    i, j = np.nonzero(np.triu(dist < cutoff, k=1))
    return {(int(a), int(b)) for a, b in zip(i, j)}


@pytest.mark.parametrize("balanced", [False, True])
@pytest.mark.parametrize("periodic", [(False, False), (True, False), (True, True)])
def test_list_equals_brute_force(periodic, balanced, rng, device):
    """Every pair within the cutoff is listed once, in the row that owns it: the lower index's, or
    (``balanced``, after a spatial reordering) the lower's when i + j is even, else the higher's."""
    lengths = (2.0e-3, 1.6e-3, 2.0e-3)
    n = 800
    r = rng.uniform(0.5, 1.5, n) * 0.5 * D / 1.5  # size ratio 3
    x = rng.uniform(0, 1, (n, 3)) * lengths
    x[:, 2] = rng.uniform(-0.3e-3, 1.0e-3, n)  # some centres at or below the floor
    # unwrapped coordinates on periodic axes: shift some particles by whole box lengths
    for axis in range(2):
        if periodic[axis]:
            x[:, axis] += lengths[axis] * rng.integers(-2, 3, n)
    skin = 0.2 * r.min() * 2
    nl, _, errors = build_list(x, r, lengths, periodic, skin, device, balanced=balanced)
    listed = {tuple(p) for p in nl.pairs().tolist()}
    expected = brute_force(x, r, lengths, periodic, skin)
    assert len(expected) > 300, "the test must exercise many pairs"
    assert listed == expected
    assert len(nl.pairs()) == len(expected)  # none listed twice
    view = nl.contacts.pair_view()
    used = listed_mask(view)
    rows, partners = np.nonzero(used)[0], view["partner"][used]
    owner_is_lower = rows < partners
    expected_owner = ((rows + partners) % 2 == 0) if balanced else np.ones(len(rows), bool)
    np.testing.assert_array_equal(owner_is_lower, expected_owner)
    assert errors.raised.numpy().sum() == 0


def test_rebuild_ignores_common_motion_but_catches_relative_motion(rng):
    lengths = (2e-3, 2e-3, 2e-3)
    x = rng.uniform(0.2e-3, 1.8e-3, (50, 3))
    r = np.full(50, 0.4 * D)
    skin = 1e-5
    nl, pos, _ = build_list(x, r, lengths, (False, False), skin, "cpu")
    assert nl.rebuilds.numpy()[0] == 1
    shifted = x + np.array([0, 0, 5 * skin])  # the whole layer flies: no rebuild
    pos.assign(wp.array(shifted, dtype=wp.vec3d, device="cpu"))
    nl.update(pos)
    assert nl.rebuilds.numpy()[0] == 1
    moved = shifted.copy()
    moved[7, 0] += 0.6 * skin  # one particle moves > skin/2 relative to the mean (0.588 skin)
    pos.assign(wp.array(moved, dtype=wp.vec3d, device="cpu"))
    nl.update(pos)
    assert nl.rebuilds.numpy()[0] == 2


@pytest.mark.parametrize("n", [1, 255, 70_001])
def test_displacement_sum_is_exact_and_repeatable(n, rng, device):
    """The two-stage tiled sum of position - reference (the rebuild test's common motion) equals the
    float64 sum to rounding, for sizes below one tile, and past one tile of partial sums (70,001
    particles: 274 blocks), and gives the same bits when repeated."""
    from warpdem.kernels import neighbors as kn

    x = rng.normal(size=(n, 3)) * 1e-3
    ref = rng.normal(size=(n, 3)) * 1e-3
    pos_d, ref_d = wp.array(x, dtype=wp.vec3d, device=device), wp.array(ref, dtype=wp.vec3d, device=device)
    block = int(kn.SUM_BLOCK)
    blocks = -(-n // block)
    partial = wp.zeros(blocks, dtype=wp.vec3d, device=device)
    results = []
    for _ in range(2):
        out = wp.zeros(1, dtype=wp.vec3d, device=device)
        wp.launch_tiled(kn.displacement_block_sums, dim=[blocks], inputs=[pos_d, ref_d, partial], block_dim=block,
                        device=device)
        wp.launch_tiled(kn.displacement_total, dim=[1], inputs=[partial, out], block_dim=block, device=device)
        results.append(out.numpy()[0])
    expected = np.sum(x - ref, axis=0)
    scale = np.abs(x - ref).sum(axis=0)
    assert np.all(np.abs(results[0] - expected) <= 1e-14 * scale)
    assert np.array_equal(results[0], results[1])


def _imploding_cloud(device, **neighbors):
    """200 spheres of 0.16 mm in a ball of 6.5 d, moving towards its centre at up to 1 m/s (no gravity):
    the cloud compacts, so the neighbour rows and the cells fill up during the run."""
    rng = np.random.default_rng(5)
    centre = np.full(3, 10 * D)
    x = []
    while len(x) < 200:
        p = centre + rng.uniform(-6.5 * D, 6.5 * D, 3)
        if np.linalg.norm(p - centre) < 6.5 * D and all(np.linalg.norm(p - q) > 1.05 * D for q in x):
            x.append(p)
    x = np.array(x)
    v = -(x - centre) / (6.5 * D)  # m/s
    sim = warpdem.Simulation.from_particles(config((20 * D,) * 3, neighbors=neighbors), positions=x,
                                            diameters=np.full(len(x), D), velocities=v, device=device)
    return sim


def test_tables_grow_mid_run_and_match_a_run_that_never_grew(device):
    """Rows of 2 slots: longer rows spill into the pool, which starts empty; a rebuild that overflows it
    halts the step, the pool grows and the step is finished. The trajectory is that of a run whose
    rows were long enough from the start (bitwise on the CPU, where the kernels run in order; to
    rounding on a GPU, whose atomics add in any order). The cells fill up too: the sorted cell list
    has no per-cell capacity."""
    small = _imploding_cloud(device, capacity=2)
    large = _imploding_cloud(device, capacity=64)
    steps = 6000
    small.step(steps)
    large.step(steps)
    grown = small.neighbors.growths
    assert any(rebuilds > 1 for *_, rebuilds in grown), f"no growth after the first rebuild: {grown}"
    assert large.neighbors.growths == [] and large.neighbors.spill == 0
    assert [table for table, *_ in grown] == ["pair spill slots"] * len(grown)
    sizes = [new for _, _, new, _ in grown]
    assert sizes == sorted(sizes) and small.neighbors.spill == sizes[-1] > 0
    count = small.contacts.pairs.count.numpy()
    assert np.maximum(count - 2, 0).sum() <= small.neighbors.spill, "the pool holds every long row's excess"
    np.testing.assert_array_equal(count, large.contacts.pairs.count.numpy())
    listed = np.arange(count.max())[None, :] < count[:, None]
    for name in ("partner", "overlap", "normal_force", "tangential_force"):  # the same rows, slot by slot
        width = count.max()
        np.testing.assert_array_equal(small.contacts.pair_view()[name][:, :width][listed],
                                      large.contacts.pair_view()[name][:, :width][listed], err_msg=name)
    assert small.steps == large.steps == steps
    assert small.neighbor_rebuilds == large.neighbor_rebuilds > 3
    a, b = small.state(), large.state()
    longest = int(small.contacts.pairs.count.numpy().max())
    assert longest > 4, "the cloud must compact into rows longer than the starting tables"
    for key in ("position", "velocity", "angular_velocity"):
        if wp.get_device(device).is_cpu:
            np.testing.assert_array_equal(a[key], b[key])
        else:
            np.testing.assert_allclose(a[key], b[key], rtol=0, atol=1e-9 * np.abs(b[key]).max())


def test_multi_step_graphs_split_chunks_exactly():
    """A chunk of k steps replays k // n graphs of n steps, then k % n one-step graphs; nothing is lost."""
    from warpdem.integrator import graph_launches

    for k in (1, 15, 16, 17, 100, 999):
        for n in (1, 4, 16):
            plan = graph_launches(k, n)
            assert sum(size * launches for size, launches in plan) == k
            assert all(launches > 0 for _, launches in plan)
            assert [size for size, _ in plan] == sorted({size for size, _ in plan}, reverse=True)
    assert graph_launches(100, 16) == [(16, 6), (1, 4)]
    sim = _imploding_cloud("cpu", capacity=64)
    for bad in (0, -3, 2.5, True, None, "8", float("inf")):
        with pytest.raises(ValueError, match="steps_per_graph"):
            sim.steps_per_graph = bad
    sim.steps_per_graph = 8
    assert sim.steps_per_graph == 8


@pytest.mark.parametrize("fails", ["capture", "instantiation", "every capture"])
def test_failed_multi_step_capture_falls_back_to_one_step_graphs(monkeypatch, caplog, fails):
    """A 16-step graph that fails (in its capture, or at its first launch, where CUDA instantiates
    it) hands its steps to one-step graphs, not to plain launches; if one-step captures fail too,
    graphs go off. Either way the run is the same, bit for bit, as one without graphs. Graphs are
    emulated on the CPU: a "graph" runs its steps when launched."""
    from warpdem.integrator import Integrator

    launched = []

    class Graph:
        def __init__(self, integrator, size, kwargs):
            self.integrator, self.size, self.kwargs, self.runs = integrator, size, kwargs, 0

        def launch(self):
            if self.runs == 0 and (fails == "instantiation" and self.size > 1):
                raise RuntimeError("emulated: instantiation failed")
            self.runs += 1
            launched.append(self.size)
            for _ in range(self.size):
                self.integrator.launch_step(**self.kwargs)

    def capture(self, size, drive, damping_rate, stats):
        if fails == "every capture" or (fails == "capture" and size > 1):
            raise RuntimeError("emulated: too many nodes")
        return Graph(self, size, {"drive": drive, "damping_rate": damping_rate, "stats": stats})

    monkeypatch.setattr(Integrator, "_capture", capture)
    monkeypatch.setattr(wp, "capture_launch", lambda graph: graph.launch())
    emulated = _imploding_cloud("cpu", capacity=64)
    emulated.integrator.uses_graph = True
    emulated.steps_per_graph = 16
    plain = _imploding_cloud("cpu", capacity=64)
    with caplog.at_level("WARNING", logger="warpdem"):
        emulated.step(100)
    plain.step(100)
    assert emulated.steps_per_graph == 1
    assert any("16 steps failed" in r.getMessage() for r in caplog.records)
    if fails == "every capture":
        assert not emulated.integrator.uses_graph and launched == []
        assert any("kernel-by-kernel" in r.getMessage() for r in caplog.records)
    else:
        assert emulated.integrator.uses_graph
        assert launched == [1] * 100, "every step, the failed 16-step graph's included, ran as a one-step graph"
    assert emulated.steps == plain.steps == 100
    a, b = emulated.state(), plain.state()
    for key in ("position", "velocity", "angular_velocity"):
        np.testing.assert_array_equal(a[key], b[key])


def test_multi_step_graph_with_growth_matches_one_step_graphs(device):
    """On a GPU, 16 steps to a graph (so a halted rebuild sits inside a graph launch, and the chunk of
    the error-check interval ends on a remainder) follows the one-step-graph run to rounding."""
    if wp.get_device(device).is_cpu:
        pytest.skip("CUDA graphs only: the CPU launches kernel by kernel")
    many = _imploding_cloud(device, capacity=2)
    many.steps_per_graph = 16
    one = _imploding_cloud(device, capacity=2)
    steps = 3001
    many.step(steps)
    one.step(steps)
    assert many.uses_graph and one.uses_graph
    assert many.steps == one.steps == steps
    assert len(many.neighbors.growths) > 0 and many.neighbor_rebuilds == one.neighbor_rebuilds
    a, b = many.state(), one.state()
    for key in ("position", "velocity", "angular_velocity"):
        np.testing.assert_allclose(a[key], b[key], rtol=0, atol=1e-9 * np.abs(b[key]).max())


def test_contact_rows_start_compact():
    """Without a configured capacity the pair table starts at INITIAL_CAPACITY slots, not the worst case."""
    from warpdem.neighbors import INITIAL_CAPACITY, estimate_capacity

    sim = _imploding_cloud("cpu")
    assert sim.neighbors.capacity == INITIAL_CAPACITY < estimate_capacity(np.full(200, D), sim.skin)


def _stacked_pair(skin, steps, rolling=0.0):
    """Sphere B resting on A, A sliding on the floor; a distant bystander C forces rebuilds.

    Returns the simulation and the pair's tangential force and rolling moment per step.
    """
    pp = {"restitution": 0.9, "static_friction": 0.5, "dynamic_friction": 0.45, "rolling_resistance": rolling}
    cfg = config((30 * D, 6 * D, 6 * D), gravity=9.81, lid=False, neighbors={"skin": skin}, pp=pp)
    pos = np.array([[2 * D, 3 * D, 0.5 * D], [2 * D, 3 * D, 1.5 * D], [20 * D, 3 * D, 3 * D]])
    vel = np.array([[0.01, 0, 0], [0.0, 0, 0], [0.2, 0, 0]])
    sim = warpdem.Simulation.from_particles(cfg, positions=pos, diameters=[D, D, D], velocities=vel,
                                            device="cpu", overlap_tolerance=1e-3)
    forces, moments = [], []
    for _ in range(steps):
        sim.step(1)
        table = sim.pair_contacts(open_only=False)
        k = int(np.flatnonzero((table["pairs"] == (0, 1)).all(axis=1))[0])
        forces.append(table["tangential_force"][k])
        if rolling:
            moments.append(table["rolling_torque"][k])
    return sim, np.array(forces), np.array(moments)


@pytest.mark.parametrize("rolling", [0.0, 0.1])
def test_history_is_continuous_across_rebuilds(rolling):
    steps = 1500
    frequent, f1, m1 = _stacked_pair(skin=2e-7, steps=steps, rolling=rolling)
    rare, f2, m2 = _stacked_pair(skin=0.5 * D, steps=steps, rolling=rolling)
    assert frequent.neighbor_rebuilds >= 10, "the test must cross several rebuilds"
    assert rare.neighbor_rebuilds == 1
    assert np.abs(f2).max() > 1e-9, "the pair must carry a tangential force"
    np.testing.assert_allclose(f1, f2, rtol=0, atol=1e-12 * np.abs(f2).max())
    if rolling:
        assert np.abs(m2).max() > 0, "the pair must carry a rolling moment"
        np.testing.assert_allclose(m1, m2, rtol=0, atol=1e-12 * np.abs(m2).max())


def test_contact_layout_host_twin_matches_the_kernels():
    """The host view (warpdem.contacts.slot_index) reads the slots where the kernels wrote them."""
    from warpdem.contacts import convert_layout, slot_index

    rng = np.random.default_rng(3)
    x = rng.uniform(0.5 * D, 5.5 * D, size=(40, 3))
    r = np.full(40, 0.5 * D)
    nl, _, _ = build_list(x, r, (6 * D, 6 * D, 6 * D), (False, False), 0.5 * D, "cpu", capacity=30)
    view = nl.contacts.pair_view()
    listed = np.arange(30)[None, :] < view["count"][:, None]
    pairs = {(int(i), int(j)) for i, j in zip(np.nonzero(listed)[0], view["partner"][listed])}
    assert pairs == set(map(tuple, brute_force(x, r, (6 * D,) * 3, (False, False), 0.5 * D)))
    flat = np.arange(40 * 30)
    back = convert_layout(convert_layout(flat, 40, 30, "slot-major", "row-major"), 40, 30, "row-major", "slot-major")
    np.testing.assert_array_equal(back, flat)
    assert slot_index(40, 30)[7, 2] == 2 * 40 + 7 and slot_index(40, 30, "row-major")[7, 2] == 7 * 30 + 2


def test_grown_table_checkpoint_resumes_bitwise(tmp_path):
    """A checkpoint written after the pair table's spill pool grew restores into a fresh table without
    a pool and resumes bitwise (the checkpoint's sizes are taken)."""
    from warpdem.checkpoint import load_checkpoint, save_checkpoint

    whole = _imploding_cloud("cpu", capacity=2)
    whole.step(6000)
    first = _imploding_cloud("cpu", capacity=2)
    first.step(3000)
    assert first.neighbors.spill > 0, "the spill pool must have grown before the checkpoint"
    save_checkpoint(first, tmp_path / "grown.npz")
    resumed = _imploding_cloud("cpu", capacity=2)
    load_checkpoint(resumed, tmp_path / "grown.npz")
    assert (resumed.neighbors.capacity, resumed.neighbors.spill) == (2, first.neighbors.spill)
    resumed.step(3000)
    for key in ("position", "velocity", "angular_velocity"):
        np.testing.assert_array_equal(resumed.state()[key], whole.state()[key])


def test_checkpoint_sizes_are_taken_even_when_the_totals_agree(tmp_path):
    """Rows of 6 slots without a pool (as an older run whose rows grew) against rows of 2 with a pool of
    4 N: the same number of slots, laid out differently. The checkpoint's sizes are restored, and the
    resumed run lists the same pairs and follows the original bitwise."""
    from warpdem.checkpoint import load_checkpoint, save_checkpoint

    wide = _imploding_cloud("cpu", capacity=2)
    wide.contacts.resize(6)
    wide.step(3000)
    assert int(wide.contacts.pairs.count.numpy().max()) > 2, "some rows must use slots past the second"
    save_checkpoint(wide, tmp_path / "wide.npz")
    pooled = _imploding_cloud("cpu", capacity=2)
    pooled.contacts.resize(spill=4 * pooled.n)
    assert pooled.contacts.capacity * pooled.n + pooled.contacts.spill == 6 * wide.n
    load_checkpoint(pooled, tmp_path / "wide.npz")
    assert (pooled.neighbors.capacity, pooled.neighbors.spill) == (6, 0)
    np.testing.assert_array_equal(pooled.neighbors.pairs(), wide.neighbors.pairs())
    wide.step(2000)
    pooled.step(2000)
    np.testing.assert_array_equal(pooled.state()["position"], wide.state()["position"])
