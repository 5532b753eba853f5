"""Checkpoint and restart: a resumed CPU run is bitwise identical to an uninterrupted one.

On CUDA the force and statistics sums are atomics and the cell list is filled by atomics, so
their order (and, with three or more terms, their round-off) changes from run to run: two
uninterrupted GPU runs need not agree bitwise, and a collision sequence amplifies the difference.
There the checkpoint round trip is still checked bitwise (save, load into a fresh simulation,
save again: every array equal), and the resumed run against the uninterrupted one over a few
steps, before round-off can grow, to a tolerance far below what a lost contact history gives.
The driver test (kill during a checkpoint write) is host logic over the same calls: CPU only.
"""

import zipfile

import numpy as np
import pytest
import warp as wp

import warpdem
from warpdem.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from warpdem.contacts import listed_mask, slot_index

from util import D

CFG = {"container": {"size": [6 * D, 6 * D, 10 * D]}, "vibration": {"gamma": 3.0, "frequency": 300.0},
       "particles": {"layers": [{"diameter": D, "count": 2}, {"diameter": 0.5 * D, "count": 1, "species": 1}],
                     "delta": 0.002, "jitter": 0.0008, "seed": 9},
       "neighbors": {"skin": 1e-6}}  # small skin: the window crosses several rebuilds


def _agitated(rolling=0.0, device="cpu"):
    """The lattice of CFG with random velocities (0.05 m/s), so that particles move apart."""
    from warpdem.layers import particles_from_config

    mapping = dict(CFG)
    if rolling:
        mapping["interactions"] = {k: {"rolling_resistance": rolling} for k in ("particle_particle", "particle_wall")}
    cfg = warpdem.SimulationConfig.from_mapping(mapping)
    p = particles_from_config(cfg)
    v = np.random.default_rng(3).normal(0, 0.05, p["positions"].shape)
    return warpdem.Simulation.from_particles(cfg, positions=p["positions"], diameters=p["diameters"],
                                             velocities=v, species=p["species"], device=device, statistics=True)


def _differing_arrays(a, b):
    """Names of the arrays (metadata included) that differ between two checkpoint files."""
    with np.load(a) as x, np.load(b) as y:
        assert sorted(x.files) == sorted(y.files)
        return [name for name in x.files if not np.array_equal(x[name], y[name])]


#: CUDA (module docstring): the checkpoint is taken at CUDA_SAVE_STEP, while ~45 pair contacts are
#: closed, and the resumed run is compared with the uninterrupted one CUDA_STEPS steps later:
#: largest position difference [d] and velocity difference [of the largest speed]. Reordered sums
#: differ at ~1e-16; a history array lost on loading (zeroed, or the overlaps halved) gives, measured
#: on CPU from that checkpoint, 1.8e-7 to 1e-4 d and 1.2e-3 to 0.33 (the rolling torque the least).
CUDA_SAVE_STEP = 250
CUDA_STEPS = 20
CUDA_POSITION_TOLERANCE = 1e-9
CUDA_VELOCITY_TOLERANCE = 1e-9


def _save_and_resume(tmp_path, rolling, device, step):
    """(first, resumed): a run stepped to ``step`` and checkpointed, and a fresh one loaded from it."""
    first = _agitated(rolling, device)
    first.step(step)
    save_checkpoint(first, tmp_path / "c.npz")
    resumed = _agitated(rolling, device)
    meta = load_checkpoint(resumed, tmp_path / "c.npz")
    assert meta["step"] == step and resumed.steps == step
    # on every device: the round trip restores every checkpointed array bit for bit
    save_checkpoint(resumed, tmp_path / "again.npz")
    assert _differing_arrays(tmp_path / "c.npz", tmp_path / "again.npz") == []
    return first, resumed


@pytest.mark.parametrize("rolling", [0.0, 0.2])
def test_resume_is_bitwise_identical(tmp_path, rolling, device):
    if not wp.get_device(device).is_cpu:
        # CUDA: atomics reorder the sums (module docstring), so the resumed run matches the
        # uninterrupted one (first, continued) to round-off over a few steps, not bitwise
        first, resumed = _save_and_resume(tmp_path, rolling, device, CUDA_SAVE_STEP)
        assert first.open_contacts()[1].sum() > 20, "the checkpoint must hold closed contacts"
        first.step(CUDA_STEPS)
        resumed.step(CUDA_STEPS)
        a, b = first.state(), resumed.state()
        drift = np.abs(a["position_unwrapped"] - b["position_unwrapped"]).max() / D
        kick = np.abs(a["velocity"] - b["velocity"]).max() / np.abs(a["velocity"]).max()
        print(f"{device}: resumed against uninterrupted after {CUDA_STEPS} steps: positions {drift:.1e} d, "
              f"velocities {kick:.1e}")
        assert drift < CUDA_POSITION_TOLERANCE and kick < CUDA_VELOCITY_TOLERANCE, (drift, kick)
        rebuilds = resumed.neighbor_rebuilds
        resumed.step(3500)  # and it runs on across rebuilds, booking its work
        assert resumed.neighbor_rebuilds > rebuilds + 2
        if rolling:
            assert resumed.statistics.sample().rolling_work.sum() > 0
        return
    reference = _agitated(rolling, device)
    reference.step(6000)
    _, resumed = _save_and_resume(tmp_path, rolling, device, 2500)
    resumed.step(3500)
    assert reference.neighbor_rebuilds > 2, "the run must cross neighbour-list rebuilds"
    a, b = reference.state(), resumed.state()
    for key in a:
        assert np.array_equal(a[key], b[key]), key
    # every listed contact's history (the slots beyond a row's count, never read, are saved as zeros)
    va, vb = reference.contacts.pair_view(), resumed.contacts.pair_view()
    np.testing.assert_array_equal(va["count"], vb["count"])
    listed = listed_mask(va)
    for name in ("partner", "normal_force", "overlap", "tangential_force", "sliding") + (("rolling_torque",) if rolling else ()):
        assert np.array_equal(va[name][listed], vb[name][listed]), name
    sa, sb = reference.statistics.sample(), resumed.statistics.sample()
    assert np.array_equal(sa.dissipated_work, sb.dissipated_work)
    if rolling:
        assert sa.rolling_work.sum() > 0 and np.array_equal(sa.rolling_work, sb.rolling_work)


def test_resume_with_changed_physics_is_refused(tmp_path):
    sim = warpdem.Simulation(CFG, device="cpu")
    sim.step(10)
    save_checkpoint(sim, tmp_path / "c.npz")
    changed = dict(CFG, interactions={"particle_particle": {"restitution": 0.8}})
    with pytest.raises(CheckpointError, match="different physics config"):
        load_checkpoint(warpdem.Simulation(changed, device="cpu"), tmp_path / "c.npz")
    assert not (tmp_path / "c.npz.tmp").exists()


class _Killed(BaseException):
    """Stands for a SIGKILL: nothing after it runs."""


def test_trajectory_is_never_ahead_of_the_checkpoint(tmp_path, monkeypatch):
    """A kill while checkpoint.npz.tmp is being written leaves trajectory.h5md at (or before) the
    previous checkpoint, never ahead of it; resume then reproduces the uninterrupted run."""
    import yaml
    from pathlib import Path

    from warpdem import driver
    from warpdem.checkpoint import read_meta
    from warpdem.config import load_mapping
    from warpdem.h5md import Trajectory

    mapping = load_mapping(Path(__file__).resolve().parents[1] / "configs" / "quickstart.yaml")
    mapping["vibration"] = {"gamma": 2.5, "frequency": 400.0}
    mapping["particles"]["layers"] = [{"diameter": D, "count": 2, "species": 0}]
    mapping["time"] = {"cycles": 0.75}
    mapping["output"] = {"snapshots_per_cycle": 8, "observables_per_cycle": 16, "checkpoint_every_cycles": 0.25}
    config = warpdem.SimulationConfig.from_mapping(yaml.safe_load(yaml.safe_dump(mapping)))

    reference = driver.Run(config, tmp_path / "reference", device="cpu", quiet=True)
    reference.execute()

    real_save, saved = driver.save_checkpoint, []

    def save_then_die(sim, path, **kwargs):
        if len(saved) == 1:  # the second checkpoint: killed while the temporary file is being written
            Path(str(path) + ".tmp").write_bytes(b"partial npz")
            raise _Killed
        saved.append(sim.steps)
        return real_save(sim, path, **kwargs)

    monkeypatch.setattr(driver, "save_checkpoint", save_then_die)
    with pytest.raises(_Killed):
        driver.Run(config, tmp_path / "killed", device="cpu", quiet=True).execute()
    monkeypatch.setattr(driver, "save_checkpoint", real_save)
    killed = tmp_path / "killed"
    assert (killed / "checkpoint.npz.tmp").exists()
    checkpoint_step = read_meta(killed / "checkpoint.npz")["step"]
    assert checkpoint_step == saved[0] > 0
    with Trajectory(killed) as traj:  # complete, and not ahead of the checkpoint
        assert traj.n_frames >= 2 and traj.step.max() <= checkpoint_step
        assert np.all(np.isfinite(traj.positions[traj.n_frames - 1]))
    driver.Run.resume(killed, device="cpu", quiet=True).execute()
    with Trajectory(killed) as a, Trajectory(tmp_path / "reference") as b:
        np.testing.assert_array_equal(a.step, b.step)
        for k in range(b.n_frames):
            np.testing.assert_array_equal(a.positions[k], b.positions[k])


def test_checkpoint_is_compressed_and_keeps_only_listed_slots(tmp_path):
    """The file is a compressed .npz whose pair slots beyond each row's count are zero (the live tables
    keep theirs: saving changes nothing in the simulation), so it is smaller than its arrays."""
    sim = _agitated()
    sim.step(3000)  # rows have shrunk and grown across rebuilds: stale values sit beyond some counts
    before = {name: getattr(sim.contacts.pairs, name).numpy().copy() for name in ("normal_force", "tangential_force")}
    path = save_checkpoint(sim, tmp_path / "c.npz")
    count = sim.contacts.pairs.count.numpy()
    index = slot_index(sim.n, sim.contacts.capacity)  # this bed spills nothing: 8 slots a row
    assert sim.contacts.spill == 0 and count.max() <= sim.contacts.capacity
    unused = index[~listed_mask({"partner": index, "count": count})]
    with np.load(path) as data:
        raw = sum(data[name].nbytes for name in data.files)
        saved_fn, saved_ft = data["pair_normal_force"], data["pair_tangential_force"]
        assert all(info.compress_type == zipfile.ZIP_DEFLATED for info in data.zip.infolist())
    assert np.all(saved_fn[unused] == 0) and np.all(saved_ft[unused] == 0)
    assert np.any(before["normal_force"][unused] != 0), "the run must leave stale history beyond some counts"
    for name, values in before.items():
        assert np.array_equal(getattr(sim.contacts.pairs, name).numpy(), values), name
    assert path.stat().st_size < 0.5 * raw
