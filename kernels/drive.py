"""Container motion s(t) along z, evaluated in float64 from the integer step count.

s(t) = r(t) b [sin(Omega t + phi) - sin(phi)], so s(0) = 0, with the optional ramp
r(t) = (1 - cos(pi t / T_r)) / 2 for t < T_r and 1 afterwards. The derivatives are
exact derivatives of this s(t). The host twin is :mod:`warpdem.container`.
"""

import warp as wp


@wp.struct
class Drive:
    amplitude: wp.float64  # b [m]
    omega: wp.float64  # 2 pi f [rad/s]
    phase: wp.float64  # phi [rad]
    ramp_time: wp.float64  # T_r [s]; 0 = no ramp


@wp.func
def ramp_factors(d: Drive, t: wp.float64):
    """r, dr/dt, d2r/dt2 of the amplitude ramp."""
    r = wp.float64(1.0)
    dr = wp.float64(0.0)
    ddr = wp.float64(0.0)
    if d.ramp_time > wp.float64(0.0) and t < d.ramp_time:
        a = wp.float64(wp.pi) / d.ramp_time
        r = wp.float64(0.5) * (wp.float64(1.0) - wp.cos(a * t))
        dr = wp.float64(0.5) * a * wp.sin(a * t)
        ddr = wp.float64(0.5) * a * a * wp.cos(a * t)
    return r, dr, ddr


@wp.func
def container_acceleration(d: Drive, t: wp.float64):
    """d2s/dt2 [m/s^2] at time t [s]."""
    r, dr, ddr = ramp_factors(d, t)
    arg = d.omega * t + d.phase
    g = wp.sin(arg) - wp.sin(d.phase)
    dg = d.omega * wp.cos(arg)
    ddg = -d.omega * d.omega * wp.sin(arg)
    return d.amplitude * (ddr * g + wp.float64(2.0) * dr * dg + r * ddg)
