"""Container motion s(t): exact derivatives, and the inertial force of the container frame."""

import math

import numpy as np
import pytest

import warpdem
from warpdem.container import Vibration

from util import D, config


@pytest.mark.parametrize("ramp", [0.0, 2.0])
def test_host_motion_derivatives_are_exact(ramp):
    vib = Vibration.from_gamma(2.9, 20.0, phase=0.7, ramp_cycles=ramp)
    assert vib.amplitude == pytest.approx(1.8e-3, rel=0.01)  # model.md: b = 1.8 mm at (2.9, 20 Hz)
    assert vib.gamma() == pytest.approx(2.9, rel=1e-12)
    assert vib.displacement(0.0) == 0.0
    t = np.linspace(0.001, 0.2, 400)
    h = 1e-7
    np.testing.assert_allclose(vib.velocity(t), (vib.displacement(t + h) - vib.displacement(t - h)) / (2 * h),
                               rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(vib.acceleration(t), (vib.velocity(t + h) - vib.velocity(t - h)) / (2 * h),
                               rtol=1e-6, atol=1e-5)
    if ramp:
        assert vib.velocity(0.0) == 0.0 and vib.displacement(2.5 * vib.period) != 0.0


@pytest.mark.parametrize("ramp", [0.0, 1.0])
def test_free_particle_stays_at_rest_in_the_lab(ramp, device):
    """g = 0: a particle at rest relative to the container moves in the lab at the constant s'(0)."""
    vib = {"amplitude": 2e-5, "frequency": 400.0, "phase": 0.3, "ramp_cycles": ramp}
    cfg = config((6 * D, 6 * D, 6 * D), vibration=vib)
    z0 = 3 * D
    sim = warpdem.Simulation.from_particles(cfg, positions=[[3 * D, 3 * D, z0]], diameters=[0.5 * D], device=device)
    sim.step(20_000)
    host = sim.config.vibration
    t = sim.time
    z_expected = z0 + host.velocity(0.0) * t - host.displacement(t)
    v_expected = host.velocity(0.0) - host.velocity(t)
    s = sim.state()
    # velocity Verlet is exact to O((Omega dt)^2) ~ 3e-8 here; a float32 time would give ~5e-4
    assert abs(s["position"][0, 2] - z_expected) < 1e-7 * host.amplitude
    assert s["velocity"][0, 2] == pytest.approx(float(v_expected), abs=1e-7 * host.amplitude * host.omega)
    assert t == 20_000 * sim.dt


def test_time_is_float64_step_count():
    cfg = config((6 * D,) * 3)
    sim = warpdem.Simulation.from_particles(cfg, positions=[[3 * D, 3 * D, 3 * D]], diameters=[D], device="cpu")
    sim.step(12345)
    assert sim.steps == 12345 and sim.time == 12345 * sim.dt
    assert int(sim.clock.numpy()[0]) == 12345
    assert math.isclose(sim.dt, sim.config.time.dt_fraction * sim.contact_time)
