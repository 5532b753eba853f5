"""The sliding-dissipation series through checkpoints, H5MD observables and the analysis summary."""

import json
from pathlib import Path

import h5py
import numpy as np
import yaml

import warpdem
from warpdem.checkpoint import load_checkpoint, save_checkpoint
from warpdem.cli import main
from warpdem.config import load_mapping

from util import D

ROOT = Path(__file__).resolve().parents[1]
CFG = {"container": {"size": [6 * D, 6 * D, 10 * D]}, "vibration": {"gamma": 3.0, "frequency": 300.0},
       "particles": {"layers": [{"diameter": D, "count": 2}, {"diameter": 0.5 * D, "count": 1, "species": 1}],
                     "delta": 0.002, "jitter": 0.0008, "seed": 9}}


def _agitated():
    from warpdem.layers import particles_from_config

    cfg = warpdem.SimulationConfig.from_mapping(CFG)
    p = particles_from_config(cfg)
    v = np.random.default_rng(3).normal(0, 0.05, p["positions"].shape)
    return warpdem.Simulation.from_particles(cfg, positions=p["positions"], diameters=p["diameters"],
                                             velocities=v, species=p["species"], device="cpu", statistics=True)


def test_sliding_work_resumes_bitwise_mid_interval(tmp_path):
    reference = _agitated()
    reference.step(1000)
    reference.statistics.sample()
    reference.step(3000)
    first = _agitated()
    first.step(1000)
    first.statistics.sample()
    first.step(1500)  # checkpoint inside an interval: the device accumulator holds 1500 steps
    save_checkpoint(first, tmp_path / "c.npz")
    resumed = _agitated()
    load_checkpoint(resumed, tmp_path / "c.npz")
    resumed.step(1500)
    a, b = reference.statistics.sample(), resumed.statistics.sample()
    assert a.sliding_work.sum() > 0, "the agitated packing slides"
    assert np.array_equal(a.sliding_work, b.sliding_work)
    assert reference.statistics.cumulative_sliding == resumed.statistics.cumulative_sliding


def test_sliding_series_reach_observables_and_analysis_summary(tmp_path):
    mapping = load_mapping(ROOT / "configs" / "quickstart.yaml")
    mapping["vibration"] = {"gamma": 2.5, "frequency": 400.0}
    mapping["particles"]["layers"] = [{"diameter": 1.6e-4, "count": 2, "species": 0},
                                      {"diameter": 1.6e-4, "count": 1, "species": 1}]
    mapping["time"] = {"cycles": 1.0}
    mapping["output"] = {"snapshots_per_cycle": 4, "observables_per_cycle": 16, "checkpoint_every_cycles": 1.0}
    mapping["statistics"] = True
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(mapping))
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    with h5py.File(out / "trajectory.h5md") as f:
        st = f["observables/statistics"]
        assert st["sliding_power/value"].attrs["unit"] == "W"
        assert st["mean_sliding_power_species_1/value"].attrs["unit"] == "W"
        species = st["sliding_power_species_0/value"][()] + st["sliding_power_species_1/value"][()]
        total = st["sliding_power/value"][()]
        np.testing.assert_allclose(species, total, rtol=1e-12, atol=1e-30)
        slide = st["cumulative_sliding_work/value"][()]
        diss = st["cumulative_dissipated_work/value"][()]
    assert 0 < slide[-1] < diss[-1], "sliding friction is a part of W_diss"
    assert np.all(np.diff(slide) >= 0), "sliding work only accumulates"
    assert main(["analyze", str(out), "--frames", "phase"]) == 0
    energy = json.loads((out / "analysis" / "summary.json").read_text())["energy"]
    assert energy["cumulative_sliding_work"] == slide[-1]
    assert energy["cumulative_dissipated_work"] == diss[-1]


def test_checkpoint_from_before_the_sliding_series_resumes_with_it_at_zero(tmp_path):
    sim = _agitated()
    sim.step(500)
    save_checkpoint(sim, tmp_path / "new.npz")
    data = dict(np.load(tmp_path / "new.npz"))
    del data["stats_work_slide"]  # what a checkpoint written before the series holds
    meta = json.loads(bytes(data["meta"]).decode())
    del meta["statistics"]["cumulative_sliding"]
    data["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(tmp_path / "old.npz", **data)
    resumed = _agitated()
    load_checkpoint(resumed, tmp_path / "old.npz")
    resumed.step(500)
    sim.step(500)
    a, b = sim.statistics.sample(), resumed.statistics.sample()
    assert np.array_equal(a.dissipated_work, b.dissipated_work), "everything else resumes bitwise"
    assert 0 < b.sliding_work.sum() < a.sliding_work.sum(), "sliding work restarted from zero at the resume"
