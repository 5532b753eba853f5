"""What float32 would do to a settled layer: round one group of state to float32 after every step.

    python tools/precision_study.py

Settles 3 lattice layers of 0.16 mm spheres (48 particles, periodic) as tests/test_static_layer.py
does, then runs 1e4 undamped steps per variant, each from the same settled state:
float64 (as implemented); positions rounded to float32 (resolution ~1e-10 m at z ~ 0.3 mm,
~2e-9 m at 2 cm); velocities and spins rounded; contact history (F_n, F_t) rounded. Prints the time-averaged floor force / weight and the largest
mechanical-energy change relative to the stored elastic energy.
"""

import numpy as np
import warp as wp

wp.config.log_level = wp.LOG_WARNING

import warpdem  # noqa: E402
from warpdem.checkpoint import load_checkpoint, save_checkpoint  # noqa: E402

D = 1.6e-4
EDGE = 5 * D - 1e-9
CFG = {"container": {"size": [EDGE, EDGE, 20 * D], "periodic": [True, True], "lid": False},
       "particles": {"layers": [{"diameter": D, "count": 3}], "delta": 0.005, "jitter": 0.002, "seed": 3}}


def f32(arr):
    arr.assign(wp.array(arr.numpy().astype(np.float32).astype(np.float64), dtype=arr.dtype, device=arr.device))


def energy(sim):
    return sum(sim.kinetic_energy()) + sim.potential_energy() + sim.stored_elastic_energy()


def run(variant, path, steps=10_000):
    sim = warpdem.Simulation(CFG, device="cpu")
    load_checkpoint(sim, path)
    weight = float(sim.model.mass.numpy().sum() * 9.81)
    e0, reservoir = energy(sim), sum(sim.kinetic_energy()) + sim.stored_elastic_energy()
    floor, worst = [], 0.0
    for k in range(steps):
        sim.step(1)
        if variant == "positions":
            f32(sim.particle_state.position)
        elif variant == "velocities":
            f32(sim.particle_state.velocity)
            f32(sim.particle_state.angular_velocity)
        elif variant == "history":
            for arr in (sim.contacts.pairs.normal_force, sim.contacts.pairs.tangential_force,
                        sim.contacts.walls.normal_force, sim.contacts.walls.tangential_force):
                f32(arr)
        floor.append(-sim.wall_forces()["floor"][2])
        if k % 250 == 0:
            worst = max(worst, energy(sim) - e0)
    return float(np.mean(floor) / weight), worst / reservoir


if __name__ == "__main__":
    settled = warpdem.Simulation(CFG, device="cpu")
    settled.settle(0.003, damping_rate=3000.0)
    save_checkpoint(settled, "/tmp/precision_settled.npz")
    print(f"{'variant':12s} {'floor/weight':>14s} {'max energy gain / stored':>26s}")
    for variant in ("float64", "positions", "velocities", "history"):
        ratio, gain = run(variant, "/tmp/precision_settled.npz")
        print(f"{variant:12s} {ratio:14.7f} {gain:26.3e}", flush=True)
