"""What float32 storage would do: round one group of state to float32 (and back) after every step.

    python tools/precision_study.py [--part settled vibrated collision] [--cycles 4] [--jobs 2] [--variants ...]

All on the CPU; about 10 minutes with the default 2 processes (the vibrated part is most of it).
The engine stays float64; after every ``sim.step(1)`` the chosen arrays are rounded to float32
in place by a small Warp kernel, so the next step reads them as float32 storage would hand them
over (the arithmetic inside the step stays float64). Variants:

- ``float64``: nothing rounded (the reference);
- ``float64 + 1e-12 m`` (particle 0 moved along x at the start) and ``float64 + 1e-12 m b`` (the
  last particle moved along y): nothing rounded; the run-to-run spread a chaotic layer shows
  anyway (in the collisions, one sphere moved along the normal: a shift of its onset phase);
- ``positions``, ``velocities`` (and spins): the particle state;
- ``F_n``, ``S_prev``, ``F_t``: one contact-history field (``normal_force``, ``overlap``,
  ``tangential_force``) of both the pair and the wall table (``sim.contacts.pairs`` / ``.walls``);
- ``history``: all three together;
- ``float64 + 1e-12 m all`` (and ``... b``, quickstart part only): every particle moved by a random
  vector of components up to 1e-12 m (seeds 1, 2): a perturbation of every contact at once;
- ``float32 storage``: not an emulation, the engine itself with ``precision.history: float32``
  (history, rolling moment included, stored as float32 in both tables), started from the same
  float64 checkpoint (``load_checkpoint(..., convert_precision=True)`` rounds it once);
  ``float32 storage + 1e-12 m``: the same with particle 0 moved (the float32 engine's own spread).

``--variants`` runs a subset (``float64``, the reference, always runs first).

Parts:

1. ``settled``: 3 lattice layers of 0.16 mm spheres (48 particles, periodic), settled as
   tests/test_static_layer.py does, then 1e4 undamped steps per variant from the same
   checkpoint: time-averaged floor force / weight, the largest and the final change of the
   mechanical energy (KE + PE + stored elastic) over the stored elastic energy, and the largest
   position difference to the float64 run at the end.
2. ``vibrated``: a soft periodic mono layer (E = 1e6 Pa, 0.16 mm, 5 x 5 x 4 = 100 spheres,
   friction and e = 0.9 as default, Gamma 3.5 at 50 Hz, 29,358 steps a cycle, statistics on),
   settled, then ``--cycles`` drive cycles per variant from the same checkpoint: the drive phase
   of each take-off (the floor force falls through 5% of the weight, interpolated between
   samples every 20 steps, and stays below it for more than 5% of a period), the largest
   centre-of-mass height difference to float64 in each cycle, the energy-budget residual
   (KE + PE + W_diss - KE_0 - PE_0 - W_in, over W_in; docs/statistics.md) at the end of each
   cycle, W_diss / W_in and the largest position difference at the end.
3. ``quickstart``: the quickstart layer (``configs/quickstart.yaml``: 567 spheres of 0.16 mm in 7
   lattice layers, periodic, Gamma 2.5 at 200 Hz after a one-cycle ramp, 73,400 steps a cycle,
   statistics on; it takes off and lands once a cycle), ``--cycles`` cycles from the lattice start
   per variant, stepped 100 steps at a time: the take-off phase of each flight (as in part 2, from
   the floor force sampled every 100 steps), the largest centre-of-mass height difference to
   float64 in each cycle, and the energy residual / W_in at the end of each cycle.
4. ``collision``: head-on pairs and floor impacts at 0.01, 0.1, 1 m/s x 10 random onset
   phases, e = 0.9 and 0.5, frictionless, gravity off: the largest change of the restitution
   against the float64 run of the same impacts (S_prev enters the unloading branch); and
   oblique frictional floor impacts (v_t = 0.5 v_n): the change of the rebound slip velocity.
"""

import argparse
import time
from pathlib import Path

import numpy as np
import warp as wp

wp.config.log_level = wp.LOG_WARNING

import warpdem  # noqa: E402
from warpdem.checkpoint import load_checkpoint, save_checkpoint  # noqa: E402

D = 1.6e-4
EDGE = 5 * D - 1e-9
CFG = {"container": {"size": [EDGE, EDGE, 20 * D], "periodic": [True, True], "lid": False},
       "particles": {"layers": [{"diameter": D, "count": 3}], "delta": 0.005, "jitter": 0.002, "seed": 3}}

VIB_EDGE = 6 * D - 1e-9
VIB_CFG = {"container": {"size": [VIB_EDGE, VIB_EDGE, 30 * D], "periodic": [True, True], "lid": False},
           "materials": {"particle": {"youngs_modulus": 1.0e6}},
           "vibration": {"gamma": 3.5, "frequency": 50.0},
           "particles": {"layers": [{"diameter": D, "count": 4}], "delta": 0.005, "jitter": 0.002, "seed": 5}}

HISTORY = {"F_n": ("normal_force",), "S_prev": ("overlap",), "F_t": ("tangential_force",),
           "history": ("normal_force", "overlap", "tangential_force")}
PERTURBED = "float64 + 1e-12 m"  # particle 0 moved along x
PERTURBED_B = "float64 + 1e-12 m b"  # the last particle moved along y
PERTURBATION = 1e-12  # m
FLOAT32 = "float32 storage"  # the engine with precision.history: float32
FLOAT32_PERTURBED = "float32 storage + 1e-12 m"  # and particle 0 moved along x
JITTERED = ("float64 + 1e-12 m all", "float64 + 1e-12 m all b")  # every particle moved (seeds 1, 2)


@wp.kernel
def _round_scalar(a: wp.array(dtype=wp.float64)):
    i = wp.tid()
    a[i] = wp.float64(wp.float32(a[i]))


@wp.kernel
def _round_vec(a: wp.array(dtype=wp.vec3d)):
    i = wp.tid()
    v = a[i]
    a[i] = wp.vec3d(wp.float64(wp.float32(v[0])), wp.float64(wp.float32(v[1])), wp.float64(wp.float32(v[2])))


def to_float32(arr):
    """Round a float64 or vec3d device array to float32 and back, in place."""
    kernel = _round_vec if arr.dtype == wp.vec3d else _round_scalar
    wp.launch(kernel, arr.shape[0], inputs=[arr], device=arr.device)


def rounded_arrays(sim, variant):
    """The arrays the variant stores in float32 (looked up every step: only public attributes)."""
    if variant == "positions":
        return [sim.particle_state.position]
    if variant == "velocities":
        return [sim.particle_state.velocity, sim.particle_state.angular_velocity]
    fields = HISTORY.get(variant, ())
    return [getattr(table, f) for table in (sim.contacts.pairs, sim.contacts.walls) for f in fields]


def perturb(sim, particle=0, axis=0):
    """Move one particle (the user's index; -1: the last) by PERTURBATION along ``axis``."""
    x = sim.particle_state.position.numpy()
    device_index = int(np.flatnonzero(sim.order.user_ids == particle % sim.n)[0])  # spatial reordering
    x[device_index, axis] += PERTURBATION
    sim.particle_state.position.assign(wp.array(x, dtype=wp.vec3d, device=sim.device))


def with_precision(cfg, variant):
    """The config of a variant: FLOAT32 stores the contact history in float32, the others in float64."""
    return dict(cfg, precision={"history": "float32" if variant.startswith(FLOAT32) else "float64"})


def jitter(sim, seed):
    """Move every particle by a random vector of components uniform in +-PERTURBATION."""
    x = sim.particle_state.position.numpy()
    x += np.random.default_rng(seed).uniform(-PERTURBATION, PERTURBATION, x.shape)
    sim.particle_state.position.assign(wp.array(x, dtype=wp.vec3d, device=sim.device))


def start(cfg, path, variant, statistics=False):
    sim = warpdem.Simulation(with_precision(cfg, variant), device="cpu", statistics=statistics)
    load_checkpoint(sim, path, convert_precision=True)  # the float64 checkpoint; FLOAT32 rounds its history once
    if variant in (PERTURBED, FLOAT32_PERTURBED):
        perturb(sim)
    elif variant == PERTURBED_B:
        perturb(sim, -1, 1)
    return sim


#: The variants to run (``--variants``); None: all of each part.
SELECTED = None


def chosen(variants):
    """The part's variants that were asked for, float64 (the reference) first."""
    if SELECTED is None:
        return variants
    return tuple(v for v in variants if v == "float64" or v in SELECTED)


def run_variants(fn, variants, jobs, *args):
    """fn(variant, *args) for every variant, in ``jobs`` processes (CPU runs are deterministic)."""
    if jobs <= 1:
        return [fn(v, *args) for v in variants]
    import multiprocessing

    with multiprocessing.get_context("spawn").Pool(jobs) as pool:
        return pool.starmap(fn, [(v, *args) for v in variants])


def advance(sim, variant):
    sim.step(1)
    for arr in rounded_arrays(sim, variant):
        to_float32(arr)


def energy(sim):
    return sum(sim.kinetic_energy()) + sim.potential_energy() + sim.stored_elastic_energy()


# ------------------------------------------------------------------------------------ settled layer
SETTLED_VARIANTS = ("float64", PERTURBED, PERTURBED_B, "positions", "velocities", "F_n", "S_prev", "F_t", "history",
                    FLOAT32)


def settled_run(variant, path, steps=10_000):
    sim = start(CFG, path, variant)
    weight = float(sim.masses.sum() * 9.81)
    e0, reservoir = energy(sim), sum(sim.kinetic_energy()) + sim.stored_elastic_energy()
    floor, worst = [], 0.0
    for k in range(steps):
        advance(sim, variant)
        floor.append(-sim.wall_forces()["floor"][2])
        if k % 250 == 0:
            worst = max(worst, energy(sim) - e0)
    return {"floor": float(np.mean(floor) / weight), "gain": worst / reservoir,
            "final": (energy(sim) - e0) / reservoir, "x": sim.state()["position_unwrapped"]}


def settled_part(jobs):
    path = "/tmp/precision_settled.npz"
    settled = warpdem.Simulation(with_precision(CFG, "float64"), device="cpu")
    settled.settle(0.003, damping_rate=3000.0)
    save_checkpoint(settled, path)
    print("settled layer: 48 spheres, 1e4 undamped steps per variant")
    print(f"{'variant':20s} {'floor/weight':>13s} {'max dE/E_stored':>16s} {'final dE/E_stored':>18s} "
          f"{'max |dx|/D vs float64':>22s}")
    variants = chosen(SETTLED_VARIANTS)
    results = run_variants(settled_run, variants, jobs, path)
    ref = results[0]["x"]
    for variant, r in zip(variants, results):
        dx = float(np.abs(r["x"] - ref).max() / D)
        print(f"{variant:20s} {r['floor']:13.7f} {r['gain']:16.3e} {r['final']:18.3e} {dx:22.3e}", flush=True)


# ---------------------------------------------------------------------------------- vibrated layer
VIBRATED_VARIANTS = ("float64", PERTURBED, PERTURBED_B, "velocities", "F_n", "S_prev", "F_t", "history", FLOAT32,
                     FLOAT32_PERTURBED)
SAMPLE_EVERY = 20  # steps between samples of the floor force and the centre of mass
EARLY = 3  # flights compared one by one (before chaos has separated the runs)


def takeoff_phases(t, floor, weight, period, phase0):
    """(time, drive phase [deg]) at the start of each flight: the floor force falls through 5% of the
    weight (interpolated between samples) and stays below it for more than 5% of a period."""
    level = 0.05 * weight
    off = floor < level
    phases, k, n = [], 1, len(off)
    while k < n:
        if off[k] and not off[k - 1]:
            j = k
            while j < n and off[j]:
                j += 1
            if t[min(j, n - 1)] - t[k] > 0.05 * period:
                a = (floor[k - 1] - level) / (floor[k - 1] - floor[k])
                tk = t[k - 1] + a * (t[k] - t[k - 1])
                phases.append((tk, np.degrees((2 * np.pi * tk / period + phase0) % (2 * np.pi))))
            k = j
        else:
            k += 1
    return phases


def vibrated_run(variant, path, cycles, cfg=VIB_CFG):
    sim = start(cfg, path, variant, statistics=True)
    period = sim.config.vibration.period
    steps = int(round(cycles * period / sim.dt))
    weight = float(sim.masses.sum() * 9.81)
    t, zc, floor, residuals = [], [], [], []
    per_cycle = int(round(period / sim.dt))
    for k in range(1, steps + 1):
        advance(sim, variant)
        if k % SAMPLE_EVERY == 0:
            t.append(sim.time)
            zc.append(float(sim.particle_state.position.numpy()[:, 2].mean()))
            floor.append(-sim.wall_forces()["floor"][2])
        # the budget at the end of each cycle and of the run (unless that is within 1% of a cycle end)
        if k % per_cycle == 0 or (k == steps and k - per_cycle * (k // per_cycle) > per_cycle // 100):
            sim.statistics.sample()
            budget = sim.statistics.energy_budget()
            residuals.append(budget["energy_residual"] / budget["cumulative_input_work"])
    t, zc, floor = np.array(t), np.array(zc), np.array(floor)
    return {"t": t, "zc": zc, "floor": floor, "weight": weight, "period": period,
            "takeoff": takeoff_phases(t, floor, weight, period, sim.config.vibration.phase),
            "residual": residuals[-1], "residuals": residuals,
            "diss": budget["cumulative_dissipated_work"] / budget["cumulative_input_work"],
            "x": sim.state()["position_unwrapped"]}


def vibrated_part(cycles, jobs):
    path = "/tmp/precision_vibrated.npz"
    settled = warpdem.Simulation(with_precision(VIB_CFG, "float64"), device="cpu", statistics=True)
    settled.settle(0.01, damping_rate=3000.0)
    save_checkpoint(settled, path)
    period = settled.config.vibration.period
    print(f"vibrated layer: {settled.n} spheres, E = 1e6 Pa, Gamma 3.5, 50 Hz, dt = {settled.dt:.3g} s, "
          f"{cycles:g} cycles ({int(round(cycles * period / settled.dt))} steps) per variant")
    t0 = time.perf_counter()
    variants = chosen(VIBRATED_VARIANTS)
    results = run_variants(vibrated_run, variants, jobs, path, cycles)
    print(f"({time.perf_counter() - t0:.0f} s for {len(results)} runs in {jobs} processes)")
    ref = results[0]
    ref_phases = np.array([p for _, p in ref["takeoff"]])
    cycle = np.floor(ref["t"] / period - 1e-9).astype(int)
    ncyc = int(cycle.max()) + 1
    print("take-off phase [deg] of each flight; max |difference| to float64 over the first EARLY flights")
    for variant, r in zip(variants, results):
        phases = np.array([p for _, p in r["takeoff"]])
        k = min(EARLY, len(phases), len(ref_phases))
        dphase = np.max(np.abs(phases[:k] - ref_phases[:k])) if k else float("nan")
        print(f"  {variant:20s} [{' '.join(f'{p:.3f}' for p in phases)}]  {dphase:.2e}")
    print("max |z_com - z_com,float64| / D in each cycle")
    for variant, r in zip(variants, results):
        dz = np.abs(r["zc"] - ref["zc"]) / D
        print(f"  {variant:20s} " + " ".join(f"{dz[cycle == c].max():9.1e}" for c in range(ncyc)))
    print("energy residual / W_in at the end of each cycle; W_diss / W_in and max |x - x_float64| / D at the end")
    for variant, r in zip(variants, results):
        dx = float(np.abs(r["x"] - ref["x"]).max() / D)
        print(f"  {variant:20s} " + " ".join(f"{v:10.3e}" for v in r["residuals"]) + f"   {r['diss']:.4f}  {dx:.2e}",
              flush=True)


# --------------------------------------------------------------------------------- quickstart layer
QUICKSTART = Path(__file__).resolve().parents[1] / "configs" / "quickstart.yaml"
LAYER_VARIANTS = ("float64", PERTURBED, PERTURBED_B, *JITTERED, FLOAT32, FLOAT32_PERTURBED)
LAYER_CHUNK = 100  # steps between samples


def layer_run(variant, cycles):
    from warpdem.config import load_mapping

    sim = warpdem.Simulation(with_precision(load_mapping(QUICKSTART), variant), device="cpu", statistics=True)
    if variant in (PERTURBED, FLOAT32_PERTURBED):
        perturb(sim)
    elif variant == PERTURBED_B:
        perturb(sim, -1, 1)
    elif variant in JITTERED:
        jitter(sim, 1 + JITTERED.index(variant))
    period = sim.config.vibration.period
    per_cycle = int(round(period / sim.dt))
    chunks = int(round(cycles * per_cycle / LAYER_CHUNK))
    weight = float(sim.masses.sum() * 9.81)
    t, zc, floor, residuals, diss = [], [], [], [], []
    for k in range(1, chunks + 1):
        sim.step(LAYER_CHUNK)
        t.append(sim.time)
        zc.append(float(sim.state()["position_unwrapped"][:, 2].mean()))
        floor.append(-sim.wall_forces()["floor"][2])
        if (k * LAYER_CHUNK) // per_cycle > ((k - 1) * LAYER_CHUNK) // per_cycle or k == chunks:
            sim.statistics.sample()
            budget = sim.statistics.energy_budget()
            residuals.append(budget["energy_residual"] / budget["cumulative_input_work"])
            diss.append(budget["cumulative_dissipated_work"] / budget["cumulative_input_work"])
    t, zc, floor = np.array(t), np.array(zc), np.array(floor)
    return {"t": t, "zc": zc, "period": period, "residuals": residuals, "diss": diss,
            "takeoff": takeoff_phases(t, floor, weight, period, sim.config.vibration.phase)}


def layer_part(cycles, jobs):
    variants = chosen(LAYER_VARIANTS)
    print(f"quickstart layer: {QUICKSTART.name}, {cycles:g} cycles per variant, statistics on")
    t0 = time.perf_counter()
    results = run_variants(layer_run, variants, jobs, cycles)
    print(f"({time.perf_counter() - t0:.0f} s for {len(results)} runs in {jobs} processes)")
    ref = results[0]
    cycle = np.floor(ref["t"] / ref["period"] - 1e-9).astype(int)
    ref_phases = np.array([p for _, p in ref["takeoff"]])
    print("take-off phase [deg] of each flight; max |difference| to float64 over the flights")
    for variant, r in zip(variants, results):
        phases = np.array([p for _, p in r["takeoff"]])
        k = min(len(phases), len(ref_phases))
        dphase = np.max(np.abs(phases[:k] - ref_phases[:k])) if k else float("nan")
        print(f"  {variant:26s} [{' '.join(f'{p:.4f}' for p in phases)}]  {dphase:.2e}")
    print("max |z_com - z_com,float64| / D in each cycle")
    for variant, r in zip(variants, results):
        dz = np.abs(r["zc"] - ref["zc"]) / D
        print(f"  {variant:26s} " + " ".join(f"{dz[cycle == c].max():9.1e}" for c in range(int(cycle.max()) + 1)))
    print("energy residual / W_in at the end of each cycle")
    for variant, r in zip(variants, results):
        print(f"  {variant:26s} " + " ".join(f"{v:10.3e}" for v in r["residuals"]), flush=True)
    print("W_diss / W_in at the end of each cycle")
    for variant, r in zip(variants, results):
        print(f"  {variant:26s} " + " ".join(f"{v:10.6f}" for v in r["diss"]), flush=True)


# ------------------------------------------------------------------------------ isolated collisions
COLLISION_VARIANTS = ("float64", PERTURBED, "F_n", "S_prev", "F_t", "history", FLOAT32)
SPEEDS = (0.01, 0.1, 1.0)


def collision_sims(e, variant, phases=10, seed=0):
    """Head-on pairs along x and floor impacts, each at its own onset phase of the step."""
    rng = np.random.default_rng(seed)
    speeds = np.repeat(np.asarray(SPEEDS, float), phases)
    m = len(speeds)
    law = {"restitution": e, "static_friction": 0.0, "dynamic_friction": 0.0}
    pair_cfg = with_precision({"container": {"size": [8 * D, (m + 1) * 2 * D, 4 * D], "periodic": [False, False],
                                             "lid": True},
                               "gravity": 0.0, "interactions": {"particle_particle": law, "particle_wall": law}}, variant)
    probe = warpdem.Simulation.from_particles(pair_cfg, positions=[[4 * D, D, 2 * D]], diameters=[D], device="cpu")
    dt = probe.dt
    y = 2 * D * (1 + np.arange(m))
    xa = np.full(m, 3.0 * D)
    xb = xa + D + (1.0 + rng.random(m)) * speeds * dt
    pos = np.concatenate([np.column_stack([xa, y, np.full(m, 2 * D)]), np.column_stack([xb, y, np.full(m, 2 * D)])])
    vel = np.zeros((2 * m, 3))
    vel[:m, 0], vel[m:, 0] = 0.7 * speeds, -0.3 * speeds
    pair = warpdem.Simulation.from_particles(pair_cfg, positions=pos, diameters=np.full(2 * m, D), velocities=vel,
                                             device="cpu")
    side = int(np.ceil(np.sqrt(m)))
    edge = (side + 1) * 3 * D
    wall_cfg = with_precision({"container": {"size": [edge, edge, 4 * D], "periodic": [False, False], "lid": False},
                               "gravity": 0.0, "interactions": {"particle_particle": law, "particle_wall": law}}, variant)
    xy = 3 * D * (1 + np.array([(a, b) for a in range(side) for b in range(side)][:m], float))
    z = 0.5 * D + (1.0 + rng.random(m)) * speeds * dt
    vw = np.zeros((m, 3))
    vw[:, 2] = -speeds
    wall = warpdem.Simulation.from_particles(wall_cfg, positions=np.column_stack([xy, z]), diameters=np.full(m, D),
                                             velocities=vw, device="cpu")
    # oblique frictional floor impacts, v_t = 0.5 v_n (stick, then slip): F_t carries the history
    rough = dict(law, static_friction=0.5, dynamic_friction=0.45)
    oblique_cfg = dict(wall_cfg, interactions={"particle_particle": rough, "particle_wall": rough})
    vo = vw.copy()
    vo[:, 0] = 0.5 * speeds
    oblique = warpdem.Simulation.from_particles(oblique_cfg, positions=np.column_stack([xy, z]),
                                                diameters=np.full(m, D), velocities=vo, device="cpu")
    for sim in (pair, wall, oblique):
        if variant == PERTURBED:  # along the contact normal: a shift of the onset phase
            perturb(sim, 0, 0 if sim is pair else 2)
        for _ in range(int(np.ceil(3.0 * sim.contact_time / sim.dt)) + 4):
            advance(sim, variant)
        table = sim.contacts.pairs if sim is pair else sim.contacts.walls
        assert not (table.overlap.numpy() > 0).any(), "a contact is still closed"
    # in the user's order (the device order is spatially sorted)
    vp, vw_out = pair.state()["velocity"], wall.state()["velocity"]
    e_pair = -(vp[:m, 0] - vp[m:, 0]) / (vel[:m, 0] - vel[m:, 0])
    e_wall = -vw_out[:, 2] / vw[:, 2]
    # rebound contact-point slip velocity v_x - r w_y, over the incoming tangential speed
    v_ob, w_ob = oblique.state()["velocity"], oblique.state()["angular_velocity"]
    slip = (v_ob[:, 0] - 0.5 * D * w_ob[:, 1]) / vo[:, 0]
    return e_pair, e_wall, slip


def collision_part():
    print("isolated collisions: 3 speeds x 10 onset phases; head-on pairs (equal spheres) and floor impacts,\n"
          "frictionless; oblique frictional floor impacts (v_t = 0.5 v_n, mu 0.5/0.45): rebound slip velocity")
    print(f"{'e':>4s} {'variant':20s} {'pair max |e/e64 - 1|':>21s} {'wall max |e/e64 - 1|':>21s} "
          f"{'oblique max |d slip|/v_t':>25s} {'pair max |e/e_law-1|':>21s} {'wall max |e/e_law-1|':>21s}")
    from warpdem.materials import hysteretic_restitution
    for e in (0.9, 0.5):
        ref = None
        for variant in chosen(COLLISION_VARIANTS):
            ep, ew, slip = collision_sims(e, variant)
            ref = (ep, ew, slip) if ref is None else ref
            dp = float(np.max(np.abs(ep / ref[0] - 1)))
            dw = float(np.max(np.abs(ew / ref[1] - 1)))
            ds = float(np.max(np.abs(slip - ref[2])))
            law = float(np.max(np.abs(ep / hysteretic_restitution(e) - 1)))
            wall_law = float(np.max(np.abs(ew / hysteretic_restitution(e) - 1)))
            print(f"{e:4.1f} {variant:20s} {dp:21.3e} {dw:21.3e} {ds:25.3e} {law:21.3e} {wall_law:21.3e}", flush=True)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", nargs="+", choices=("settled", "vibrated", "quickstart", "collision"),
                        default=["settled", "vibrated", "collision"])
    parser.add_argument("--cycles", type=float, default=4.0, help="drive cycles of the vibrated and quickstart layers")
    parser.add_argument("--jobs", type=int, default=2, help="variants run in this many processes")
    parser.add_argument("--variants", nargs="+", default=None,
                        help=f"variants to run besides float64 (e.g. '{PERTURBED}' '{FLOAT32}'); default: all")
    args = parser.parse_args()
    SELECTED = args.variants
    for part in args.part:
        t0 = time.perf_counter()
        if part == "settled":
            settled_part(args.jobs)
        elif part == "vibrated":
            vibrated_part(args.cycles, args.jobs)
        elif part == "quickstart":
            layer_part(args.cycles, args.jobs)
        else:
            collision_part()
        print(f"({part}: {time.perf_counter() - t0:.0f} s)\n", flush=True)
