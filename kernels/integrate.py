"""Velocity-Verlet integration of translation and rotation (spheres: no orientation needed).

Per step: :func:`kick_drift` (half kick with the forces of t, full drift), clock
advance, forces at t + dt from the new positions and the mid-step velocities, then
:func:`kick` (second half kick), which also checks for blow-ups.
"""

import warp as wp

from .drive import Drive, container_acceleration
from .errors import NONFINITE, RUNAWAY_SPEED, ErrorFlags, raise_error
from .neighbors import halted
from .state import ParticleModel, ParticleState
from .stats import ContactStats


@wp.kernel
def kick_drift(
    model: ParticleModel, state: ParticleState, dt: wp.float64, drive: Drive, clock: wp.array(dtype=wp.int64),
    stats: ContactStats, halt: wp.array(dtype=wp.int32),
):
    """First half kick and drift; books the inertial-force work 1/2 (F(t) + F(t+dt)) . dx.

    Every kernel of the step returns at once while ``halt`` is set (kernels.neighbors.halted).
    """
    if halted(halt):
        return
    i = wp.tid()
    half = wp.float64(0.5) * dt
    v = state.velocity[i] + (half * model.inv_mass[i]) * state.force[i]
    state.velocity[i] = v
    state.angular_velocity[i] = (
        state.angular_velocity[i] + (half * model.inv_inertia[i]) * state.torque[i]
    )
    state.position[i] = state.position[i] + dt * v
    if stats.enabled != 0:
        t = wp.float64(clock[0]) * dt
        a_sum = container_acceleration(drive, t) + container_acceleration(drive, t + dt)
        stats.input_work[i] = stats.input_work[i] - wp.float64(0.5) * model.mass[i] * a_sum * dt * v[2]


@wp.kernel
def advance_clock(clock: wp.array(dtype=wp.int64), halt: wp.array(dtype=wp.int32)):
    if halted(halt):
        return
    clock[0] = clock[0] + wp.int64(1)


@wp.kernel
def kick(
    model: ParticleModel,
    state: ParticleState,
    dt: wp.float64,
    speed_limit: wp.float64,
    clock: wp.array(dtype=wp.int64),
    errors: ErrorFlags,
    halt: wp.array(dtype=wp.int32),
):
    """Second half kick; flags non-finite state and speeds above speed_limit [m/s]."""
    if halted(halt):
        return
    i = wp.tid()
    half = wp.float64(0.5) * dt
    v = state.velocity[i] + (half * model.inv_mass[i]) * state.force[i]
    w = state.angular_velocity[i] + (half * model.inv_inertia[i]) * state.torque[i]
    state.velocity[i] = v
    state.angular_velocity[i] = w
    x = state.position[i]
    check = wp.dot(v, v) + wp.dot(w, w) + wp.dot(x, x)
    if not wp.isfinite(check):
        raise_error(errors, NONFINITE, i, clock[0], wp.float64(0.0))
    else:
        speed = wp.length(v)
        if speed > speed_limit:
            raise_error(errors, RUNAWAY_SPEED, i, clock[0], speed)
