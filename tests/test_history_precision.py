"""Storage precision of the contact history (config ``precision.history``, docs/model.md "Precision").

The history fields (F_n, S_prev, F_t, M_r) of the pair and wall tables are stored as float32 or
float64; the kernels compute in float64 either way. Float32 storage must be exactly "float64
arithmetic with every stored history value rounded to float32", cost restitution less than a
1e-12 m shift of the contact onset does, resume bitwise from its own checkpoints and take the
bytes its dtypes say. (The float64 path against the engine before this option:
``tools/trajectory_diff.py``, bitwise equal, docs/model.md.)
"""

import numpy as np
import pytest
import warp as wp

import warpdem
from warpdem.checkpoint import CheckpointError, load_checkpoint, read_meta, save_checkpoint
from warpdem.config import physics_hash
from warpdem.contacts import CONTACT_FIELDS, Contacts, held_fields, table_bytes
from warpdem.errors import ConfigError

from impacts import pair_impacts, wall_impacts
from util import D, config

HISTORY = [f.name for f in CONTACT_FIELDS if f.history]
DTYPES = {"float64": {"scalar": wp.float64, "vector": wp.vec3d}, "float32": {"scalar": wp.float32, "vector": wp.vec3f}}


def _bed(precision, *, rolling=0.2, statistics=True, seed=11):
    """100 frictional spheres of 0.9-1.02 x 0.16 mm on a lattice of spacing 1.05 d, random order, velocities
    up to 2 m/s and spins up to 3000 rad/s, in a periodic 5.25 d cell on a floor vibrated at Gamma 2,
    rolling resistance on: contacts open, close, slide and roll from the first steps; the small skin
    (0.02 d) rebuilds the list every few dozen steps and the particles are sorted in memory every 60
    steps (pairs change rows)."""
    rng = np.random.default_rng(seed)
    g = (np.arange(5) + 0.5) * 1.05 * D
    x = np.stack(np.meshgrid(g, g, g[:4], indexing="ij"), axis=-1).reshape(-1, 3)
    x = x[rng.permutation(len(x))]
    v = rng.uniform(-2.0, 2.0, x.shape)
    w = rng.uniform(-3000.0, 3000.0, x.shape)
    d = D * rng.uniform(0.9, 1.02, len(x))
    interactions = {k: {"rolling_resistance": rolling} for k in ("particle_particle", "particle_wall")}
    cfg = config((5.25 * D, 5.25 * D, 12 * D), periodic=(True, True), gravity=9.81, lid=False,
                 neighbors={"skin": 0.02 * D, "sort_interval": 60}, interactions=interactions,
                 vibration={"gamma": 2.0, "frequency": 60.0}, guard={"check_interval": 25},
                 precision={"history": precision})
    return warpdem.Simulation.from_particles(cfg, positions=x, diameters=d, velocities=v, angular_velocities=w,
                                             device="cpu", statistics=statistics)


def _tables(sim):
    return (sim.contacts.pairs, sim.contacts.scratch, sim.contacts.walls)


def test_tables_allocate_the_dtypes_they_say():
    for precision in ("float64", "float32"):
        contacts = Contacts(10, 4, "cpu", pair_rolling=True, wall_rolling=True, precision=precision)
        for table in (contacts.pairs, contacts.scratch, contacts.walls):
            assert table.count.dtype == wp.int32
            for f in CONTACT_FIELDS:
                want = wp.int32 if not f.history else DTYPES[precision][f.kind]
                assert getattr(table, f.name).dtype == want == f.dtype(precision), (precision, f.name)
        sim = _bed(precision, statistics=False)
        assert sim.contacts.precision == precision
        assert sim.contacts.pairs.normal_force.dtype == DTYPES[precision]["scalar"]
        assert sim.contacts.walls.tangential_force.dtype == DTYPES[precision]["vector"]
        assert sim.particle_state.velocity.dtype == wp.vec3d  # the particle state stays float64
        # the host views hand out float64 whatever the storage
        assert sim.pair_contacts()["overlap"].dtype == np.float64
    with pytest.raises(ConfigError, match="precision.history"):
        warpdem.SimulationConfig.from_mapping({"precision": {"history": "float16"}})


def test_byte_count_follows_the_dtype():
    """float64 slots: partner 4 + F_n 8 + S 8 + F_t 24 + sliding 4 (+ M_r 24) = 48 (72) B; float32 28 (40) B."""
    for precision, (plain, rolling) in {"float64": (48, 72), "float32": (28, 40)}.items():
        assert table_bytes(10, 3, False, precision) == 10 * 4 + 30 * plain
        assert table_bytes(10, 3, True, precision) == 10 * 4 + 30 * rolling
        contacts = Contacts(10, 3, "cpu", pair_rolling=True, precision=precision)
        allocated = sum(getattr(t, name).size * wp.types.type_size_in_bytes(getattr(t, name).dtype)
                        for t in (contacts.pairs, contacts.scratch, contacts.walls) for name in held_fields(t))
        assert contacts.nbytes() == allocated == 2 * (40 + 30 * rolling) + 40 + 60 * plain, precision
    a, b = _bed("float64", rolling=0.0, statistics=False), _bed("float32", rolling=0.0, statistics=False)
    slots = a.n * (2 * a.neighbors.capacity + len(a.contacts.wall_ids)) + 2 * a.contacts.spill  # its walls only
    assert a.neighbors.capacity == b.neighbors.capacity
    assert a.memory_bytes() - b.memory_bytes() == 20 * slots


def _round_history(sim):
    """Round every stored history value of a float64 simulation to float32 and back, in place."""
    for table in _tables(sim):
        for name in HISTORY:
            if name == "rolling_torque" and not table.rolling:
                continue
            arr = getattr(table, name)
            arr.assign(arr.numpy().astype(np.float32).astype(np.float64))


def test_float32_storage_is_float64_arithmetic_with_rounded_history():
    """Bitwise, over 400 steps (rebuilds, spatial sorts, sliding, rolling, statistics): the float32 engine
    equals the float64 engine whose history is rounded to float32 after every step (the emulation of
    tools/precision_study.py, here with M_r too). So float32 storage changes nothing but the stored values,
    and the float64 arithmetic of the kernels is the same in both."""
    fp32, emulated = _bed("float32"), _bed("float64")
    _round_history(emulated)  # the forces of t = 0 wrote history too
    for _ in range(400):
        fp32.step(1)
        emulated.step(1)
        _round_history(emulated)
    assert fp32.neighbor_rebuilds > 5 and fp32.neighbor_rebuilds == emulated.neighbor_rebuilds
    a, b = fp32.state(), emulated.state()
    for key in ("position_unwrapped", "velocity", "angular_velocity"):
        assert np.array_equal(a[key], b[key]), key
    ta, tb = fp32.pair_contacts(), emulated.pair_contacts()
    assert len(ta["pairs"]) > 10 and (ta["sliding"] == 1).any() and np.abs(ta["rolling_torque"]).max() > 0
    for key in ta:
        assert np.array_equal(ta[key], tb[key]), key
    for name in HISTORY:
        assert np.array_equal(fp32.contacts.wall_view()[name], emulated.contacts.wall_view()[name]), name
    sa, sb = fp32.statistics.sample(), emulated.statistics.sample()
    assert np.array_equal(sa.dissipated_work, sb.dissipated_work) and sa.rolling_work.sum() > 0
    assert np.array_equal(sa.rolling_work, sb.rolling_work)
    # and the float32 run is not the float64 one: rounding the history changes the trajectory a little
    plain = _bed("float64")
    plain.step(400)
    fp32_chunked = _bed("float32")
    fp32_chunked.step(400)
    dx = np.abs(plain.state()["position_unwrapped"] - fp32_chunked.state()["position_unwrapped"]).max() / D
    assert 0 < dx < 1e-3, dx


#: Largest change of the restitution coefficient float32 storage may cause. Measured (docs/model.md):
#: 9.4e-7 (pairs, e = 0.5); a 1e-12 m shift of the contact onset moves it by 3e-6, the law's own
#: onset-phase scatter at the default step is 5e-4.
RESTITUTION_SHIFT = 2e-6


@pytest.mark.parametrize("e", [0.5, 0.9])
def test_float32_storage_moves_restitution_less_than_an_onset_shift(e):
    speeds = [0.01, 0.1, 1.0]
    out = {}
    for precision in ("float64", "float32"):
        v_in, v_out, _ = wall_impacts(speeds, e=e, phases=10, precision=precision)
        wall = -v_out[:, 2] / v_in[:, 2]
        v_in, v_out, _, _ = pair_impacts(speeds, e=e, phases=10, precision=precision)
        k = len(v_in) // 2
        pair = -(v_out[:k, 0] - v_out[k:, 0]) / (v_in[:k, 0] - v_in[k:, 0])
        out[precision] = np.concatenate([wall, pair])
    shift = np.abs(out["float32"] / out["float64"] - 1)
    assert 0 < shift.max() < RESTITUTION_SHIFT, shift.max()
    assert np.abs(out["float32"] / e - 1).max() < 0.005  # still the law (tests/test_restitution.py's bound)


def test_float32_checkpoint_resumes_bitwise_and_other_precision_is_refused(tmp_path):
    reference = _bed("float32")
    reference.step(600)
    first = _bed("float32")
    first.step(250)
    save_checkpoint(first, tmp_path / "c.npz")
    meta = read_meta(tmp_path / "c.npz")
    assert meta["history_precision"] == "float32"
    with np.load(tmp_path / "c.npz") as data:
        assert data["pair_normal_force"].dtype == np.float32 and data["wall_tangential_force"].dtype == np.float32
    resumed = _bed("float32")
    load_checkpoint(resumed, tmp_path / "c.npz")
    resumed.step(350)
    assert reference.neighbor_rebuilds > 5
    a, b = reference.state(), resumed.state()
    for key in a:
        assert np.array_equal(a[key], b[key]), key
    for name in HISTORY:
        assert np.array_equal(getattr(reference.contacts.pairs, name).numpy(),
                              getattr(resumed.contacts.pairs, name).numpy()), name
    assert np.array_equal(reference.statistics.sample().dissipated_work, resumed.statistics.sample().dissipated_work)
    with pytest.raises(CheckpointError, match="stores the contact history in float32, this simulation in float64"):
        load_checkpoint(_bed("float64"), tmp_path / "c.npz")
    save_checkpoint(_bed("float64"), tmp_path / "d.npz")
    with pytest.raises(CheckpointError, match="stores the contact history in float64, this simulation in float32"):
        load_checkpoint(_bed("float32"), tmp_path / "d.npz")


def test_converting_a_checkpoint_rounds_the_history_once_and_is_logged(tmp_path, caplog):
    """Asked for (``convert_precision``), a float64 checkpoint loads into a float32 simulation: the history
    is rounded to nearest, everything else is as saved, and an INFO line says so."""
    source = _bed("float64")
    source.step(150)
    save_checkpoint(source, tmp_path / "c.npz")
    target = _bed("float32")
    with caplog.at_level("INFO", logger="warpdem.checkpoint"):
        load_checkpoint(target, tmp_path / "c.npz", convert_precision=True)
    assert "converted from float64 to float32" in caplog.text
    for name in HISTORY:
        want = getattr(source.contacts.pairs, name).numpy()
        got = getattr(target.contacts.pairs, name).numpy()
        assert got.dtype == np.float32 and np.array_equal(got, want.astype(np.float32)), name
    assert np.abs(source.contacts.pairs.overlap.numpy()).max() > 0
    assert np.array_equal(target.state()["velocity"], source.state()["velocity"])
    changed = _bed("float32", rolling=0.1)  # and the rest of the physics must still match
    with pytest.raises(CheckpointError, match="different physics config"):
        load_checkpoint(changed, tmp_path / "c.npz", convert_precision=True)


def test_precision_is_physics():
    """The precision changes results, so it is in the physics hash (float64, the storage of every version
    before the key existed, leaves the hash of such a config as it was)."""
    a = warpdem.SimulationConfig.from_mapping({"precision": {"history": "float64"}})
    b = warpdem.SimulationConfig.from_mapping({"precision": {"history": "float32"}})
    assert physics_hash(a) != physics_hash(b)


def test_a_run_folder_from_before_the_key_resumes_with_float64_history(tmp_path, capsys):
    """A folder written before ``precision.history`` existed has no key in its config.yaml and none in its
    checkpoint; it stored float64 and resumes so, although the default is now float32."""
    import json

    import yaml

    from warpdem.cli import main
    from util import quick_mapping, write_config

    mapping = quick_mapping(2, cycles=0.2, checkpoint_every_cycles=0.1)
    mapping["precision"] = {"history": "float64"}
    out = tmp_path / "out"
    assert main(["run", str(write_config(tmp_path, mapping)), "--out", str(out), "--quiet"]) == 0
    # take the key out of both, as an older version wrote them
    text = (out / "config.yaml").read_text()
    header = "".join(line for line in text.splitlines(keepends=True) if line.startswith("#"))
    config = yaml.safe_load(text)
    assert config.pop("precision") == {"history": "float64"}
    (out / "config.yaml").write_text(header + yaml.safe_dump(config))
    with np.load(out / "checkpoint.npz") as data:
        arrays = {name: data[name] for name in data.files}
    meta = json.loads(bytes(arrays["meta"]).decode())
    assert meta.pop("history_precision") == "float64" and arrays["pair_normal_force"].dtype == np.float64
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(out / "checkpoint.npz", **arrays)
    assert main(["run", "--resume", str(out), "--set", "time.cycles=0.3", "--quiet"]) == 0
    assert yaml.safe_load((out / "config.yaml").read_text())["precision"] == {"history": "float64"}
    # and asking for float32 at a resume is refused with the reason
    capsys.readouterr()
    assert main(["run", "--resume", str(out), "--set", "time.cycles=0.4", "--set", "precision.history=float32",
                 "--quiet"]) != 0
    assert "stores the contact history in float64, the config asks for float32" in capsys.readouterr().err
