"""Device-side error flags, raised inside kernels and read by the host every few steps.

A raised flag makes the state invalid; the host turns it into a Python exception. A full contact
row or cell bucket is not an error: the neighbour list halts the step before a truncated list is
used and the host grows the table (``kernels.neighbors``, ``warpdem.integrator``).
"""

import warp as wp

NONFINITE = wp.constant(0)  # NaN or inf in a velocity or position
RUNAWAY_SPEED = wp.constant(1)  # |v| above the configured limit
WALL_PENETRATION = wp.constant(2)  # overlap with a wall beyond a fraction of the radius
NUM_ERROR_CODES = 3


@wp.struct
class ErrorFlags:
    """One entry per error code: the first event of that kind, with its own particle, step and value."""

    raised: wp.array(dtype=wp.int32)  # 1 once the error occurred
    particle: wp.array(dtype=wp.int32)  # the particle of the first event
    step: wp.array(dtype=wp.int64)  # its step
    value: wp.array(dtype=wp.float64)  # its offending value (speed, overlap ratio, count)


@wp.func
def raise_error(errors: ErrorFlags, code: wp.int32, particle: wp.int32, step: wp.int64, value: wp.float64):
    """Record an event; only the first one per code is kept (the thread that sets the flag).

    Steps are launched in order, so the kept event is of the earliest step; among the threads of
    one step any one may win (the lowest index on the CPU, which runs them in order).
    """
    if wp.atomic_cas(errors.raised, code, 0, 1) == 0:
        errors.particle[code] = particle
        errors.step[code] = step
        errors.value[code] = value
