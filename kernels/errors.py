"""Device-side error flags, raised inside kernels and read by the host every few steps.

A raised flag makes the state invalid; the host turns it into a Python exception.
"""

import warp as wp

NONFINITE = wp.constant(0)  # NaN or inf in a velocity or position
RUNAWAY_SPEED = wp.constant(1)  # |v| above the configured limit
WALL_PENETRATION = wp.constant(2)  # overlap with a wall beyond a fraction of the radius
NEIGHBOR_OVERFLOW = wp.constant(3)  # more partners than the contact table holds
CELL_OVERFLOW = wp.constant(4)  # more particles in one cell bucket than it holds
NUM_ERROR_CODES = 5

INT_SENTINEL = 2147483647


@wp.struct
class ErrorFlags:
    """One entry per error code."""

    raised: wp.array(dtype=wp.int32)  # 1 once the error occurred
    particle: wp.array(dtype=wp.int32)  # lowest offending particle index
    step: wp.array(dtype=wp.int32)  # first step at which it occurred
    value: wp.array(dtype=wp.float64)  # largest offending value (speed, overlap ratio, count)


@wp.func
def raise_error(errors: ErrorFlags, code: wp.int32, particle: wp.int32, step: wp.int32, value: wp.float64):
    errors.raised[code] = 1
    wp.atomic_min(errors.particle, code, particle)
    wp.atomic_min(errors.step, code, step)
    wp.atomic_max(errors.value, code, value)
