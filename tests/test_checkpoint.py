"""Checkpoint and restart: a resumed CPU run is bitwise identical to an uninterrupted one."""

import numpy as np
import pytest

import warpdem
from warpdem.checkpoint import CheckpointError, load_checkpoint, save_checkpoint

from util import D

CFG = {"container": {"size": [6 * D, 6 * D, 10 * D]}, "vibration": {"gamma": 3.0, "frequency": 300.0},
       "particles": {"layers": [{"diameter": D, "count": 2}, {"diameter": 0.5 * D, "count": 1, "species": 1}],
                     "delta": 0.002, "jitter": 0.0008, "seed": 9},
       "neighbors": {"skin": 1e-6}}  # small skin: the window crosses several rebuilds


def _agitated(rolling=0.0):
    """The lattice of CFG with random velocities (0.05 m/s), so that particles move apart."""
    from warpdem.layers import particles_from_config

    mapping = dict(CFG)
    if rolling:
        mapping["interactions"] = {k: {"rolling_resistance": rolling} for k in ("particle_particle", "particle_wall")}
    cfg = warpdem.SimulationConfig.from_mapping(mapping)
    p = particles_from_config(cfg)
    v = np.random.default_rng(3).normal(0, 0.05, p["positions"].shape)
    return warpdem.Simulation.from_particles(cfg, positions=p["positions"], diameters=p["diameters"],
                                             velocities=v, species=p["species"], device="cpu", statistics=True)


@pytest.mark.parametrize("rolling", [0.0, 0.2])
def test_resume_is_bitwise_identical(tmp_path, rolling):
    reference = _agitated(rolling)
    reference.step(6000)
    first = _agitated(rolling)
    first.step(2500)
    save_checkpoint(first, tmp_path / "c.npz")
    resumed = _agitated(rolling)
    meta = load_checkpoint(resumed, tmp_path / "c.npz")
    assert meta["step"] == 2500 and resumed.steps == 2500
    resumed.step(3500)
    assert reference.neighbor_rebuilds > 2, "the run must cross neighbour-list rebuilds"
    a, b = reference.state(), resumed.state()
    for key in a:
        assert np.array_equal(a[key], b[key]), key
    assert np.array_equal(reference.contacts.pairs.tangential_force.numpy(),
                          resumed.contacts.pairs.tangential_force.numpy())
    sa, sb = reference.statistics.sample(), resumed.statistics.sample()
    assert np.array_equal(sa.dissipated_work, sb.dissipated_work)
    if rolling:
        assert np.array_equal(reference.contacts.pairs.rolling_torque.numpy(),
                              resumed.contacts.pairs.rolling_torque.numpy())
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
