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


def test_absent_walls_take_no_slots_and_change_nothing():
    """A sphere pressed into the floor and the y = 0 wall, sliding along x: in a closed box (six wall
    columns) and in one periodic along x (four: floor, lid, y = 0, y = Ly) it moves bitwise alike,
    the absent walls' columns read zero, and they take no device memory."""
    from warpdem.contacts import table_bytes
    from warpdem.kernels.ids import Wall

    squeeze = 0.5 * D * (1.0 - 2e-3)  # centre 0.2% of a radius inside both planes
    sims = []
    for periodic in ((False, False), (True, False)):
        cfg = warpdem.SimulationConfig.from_mapping(config((6 * D, 6 * D, 6 * D), gravity=9.81, periodic=periodic))
        sim = warpdem.Simulation.from_particles(cfg, positions=[[3 * D, squeeze, squeeze]], diameters=[D],
                                                velocities=[[0.02, 0.0, 0.0]], overlap_tolerance=0.01, device="cpu")
        sim.step(10)  # still pressed into both planes
        sims.append(sim)
    closed, open_x = sims
    assert closed.contacts.wall_ids == tuple(Wall)
    assert open_x.contacts.wall_ids == (Wall.FLOOR, Wall.LID, Wall.Y_LOW, Wall.Y_HIGH)
    assert open_x.contacts.walls.capacity == 4
    a, b = closed.state(), open_x.state()
    for key in ("position_unwrapped", "velocity", "angular_velocity", "force"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    view = open_x.contacts.wall_view()
    assert view["overlap"].shape == (1, 6)
    touching = {w for w in Wall if view["overlap"][0, w] > 0}
    assert touching == {Wall.FLOOR, Wall.Y_LOW}, touching
    for name, values in closed.contacts.wall_view().items():
        np.testing.assert_array_equal(values, view[name], err_msg=name)
    floor, side = closed.wall_forces()["floor"], closed.wall_forces()["y_low"]
    assert floor[2] < 0 and side[1] < 0, "the sphere pushes the floor down and the y = 0 wall outwards"
    for name, force in open_x.wall_forces().items():
        np.testing.assert_array_equal(force, closed.wall_forces()[name], err_msg=name)
    two_slots = table_bytes(1, 2, precision=closed.contacts.precision) - table_bytes(1, 0, precision=closed.contacts.precision)
    assert closed.memory_bytes() - open_x.memory_bytes() == two_slots
    assert closed.floor_contacts() == open_x.floor_contacts() == 1
    with pytest.raises(ValueError, match="no x_low wall"):
        open_x.contacts.wall_column(Wall.X_LOW)
    for sim in sims:
        sim.step(390)  # released from both planes, rolling and sliding along x
    a, b = closed.state(), open_x.state()
    assert a["velocity"][0, 1] > 0 and a["velocity"][0, 2] > 0, "bounced off the floor and the y = 0 wall"
    for key in ("position_unwrapped", "velocity", "angular_velocity", "force"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
