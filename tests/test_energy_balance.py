"""Energy balance of a vibrated run in the elastic, frictionless limit (no dissipation).

KE + PE + stored elastic energy changes by exactly the work of the container's inertial
force (container frame), integrated as sum 1/2 (F_n + F_{n+1}) . (x_{n+1} - x_n), the
increments the integrator uses, up to the integrator's error in each contact. The statistics
book that error as W_diss (Eq. 15 on the integrator's own increments, onset step included), so
the host-side residual must equal -W_diss to round-off.

Measured residual / work at dt_fraction 0.02, 0.01, 0.005: 8.9e-7, 6.4e-6, -1.4e-6
(docs/statistics.md). The layer is chaotic, so each dt gives another
collision sequence and the sum of signed per-collision errors does not fall monotonically; the
per-collision error itself falls as dt^2 (tests/test_elastic_limit.py).
"""

import numpy as np
import pytest

import warpdem

from energy import mechanical_energy
from util import D


def test_vibration_work_balances_mechanical_energy(device):
    elastic = {"restitution": 1.0, "static_friction": 0.0, "dynamic_friction": 0.0}
    edge = 5 * D - 1e-9
    cfg = {"container": {"size": [edge, edge, 12 * D], "periodic": [True, True], "lid": True},
           "vibration": {"gamma": 3.0, "frequency": 400.0},
           "interactions": {"particle_particle": elastic, "particle_wall": elastic},
           "particles": {"layers": [{"diameter": D, "count": 3}], "delta": 0.002, "jitter": 0.0008, "seed": 2},
           # float64 history: W_diss is checked to equal the integrator's error to 1e-9 of the input work
           # (with S_prev in float32 its rounding in each dS is booked too: 1.1e-8)
           "precision": {"history": "float64"}}
    sim = warpdem.Simulation(cfg, device=device, statistics=True)
    vib = sim.config.vibration
    m = sim.masses
    e0 = mechanical_energy(sim)
    work = 0.0
    z_old = sim.state()["position_unwrapped"][:, 2]
    f_old = -m * float(vib.acceleration(0.0))
    steps = int(2 * vib.period / sim.dt)
    wall_steps = pair_steps = 0
    for _ in range(steps):
        sim.step(1)
        wall_steps += int((sim.contacts.walls.overlap.numpy() > 0).any())
        pair_steps += int((sim.contacts.pairs.overlap.numpy() > 0).any())
        z = sim.state()["position_unwrapped"][:, 2]
        f = -m * float(vib.acceleration(sim.time))
        work += float(np.sum(0.5 * (f_old + f) * (z - z_old)))
        z_old, f_old = z.copy(), f
    residual = mechanical_energy(sim) - e0 - work
    # a few times the largest of the three measured dt (6.4e-6), 6x the default-dt value
    assert abs(residual) < 1e-5 * abs(work), f"work {work:.3e} J, residual {residual:.3e} J"
    sim.statistics.sample()
    budget = sim.statistics.energy_budget()
    assert budget["cumulative_input_work"] == pytest.approx(work, rel=1e-9), "the kernels book the same input work"
    booked = budget["cumulative_dissipated_work"]
    assert abs(residual + booked) < 1e-9 * abs(work), "the residual is the integrator error booked as W_diss"
    contact_duration_steps = sim.contact_time / sim.dt
    assert wall_steps > 10 * contact_duration_steps, "the layer must hit the floor repeatedly"
    assert pair_steps > 10 * contact_duration_steps, "and collide with each other"
    print(f"work {work:.4e} J, residual {residual:.3e} J ({residual / work:.2e}), booked W_diss {booked / work:.2e}, "
          f"wall/pair contact steps {wall_steps}/{pair_steps} of {steps}")
