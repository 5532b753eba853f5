"""The vibrated layer as a completely inelastic ball (validation.md section B).

A ball rests on a plate that moves as ``z_p = b sin(Omega t)``. It leaves the plate when the
plate's acceleration reaches ``-g``, flies freely under gravity, and on landing takes the plate's
velocity (restitution 0). If the plate is then still accelerating downward faster than ``g``
(``Gamma sin(phase) >= 1``) the ball leaves again at once, with the plate's velocity; otherwise it
rides on the plate until the next phase ``arcsin(1/Gamma)``.

Units used throughout this module (all dimensionless):

- ``gamma``: ``Gamma = b Omega^2 / g`` (Eq. 22 of the paper);
- phases: the drive phase ``Omega t`` in radians, 0 where the plate passes its mid position
  moving up (warpdem's ``s(t) = b sin(Omega t)`` with ``vibration.phase = 0``, no ramp);
  "mod 2 pi" phases are in ``[0, 2 pi)``;
- durations (flight times): drive periods ``T = 2 pi / Omega``;
- heights: ``g / Omega^2``.

With these units the ball's height above the plate, ``tau`` radians after a take-off at phase
``p`` (ball and plate at the same height and speed), is

    G(tau) = Gamma sin p + Gamma cos p tau - tau^2 / 2 - Gamma sin(p + tau)

and the flight lasts until the first positive root of ``G``. Everything below is solved
numerically from this equation (root bracketing on a grid, then Brent's method); the few
closed forms it reproduces are quoted in the docstrings and checked in
``tests/test_inelastic_ball.py``:

- take-off from rest at ``arcsin(1/Gamma)``;
- a flight from that take-off lasts ``k`` periods at ``Gamma = sqrt(1 + (k pi)^2)``
  (3.297 for one period, 6.362 for two);
- the one-flight-per-period orbit (take-off at ``arccos(pi/Gamma)``, flight exactly ``T``)
  loses stability to alternating long and short flights where the return map's slope
  ``1 - sqrt(Gamma^2 - pi^2)`` reaches -1, at ``sqrt(4 + pi^2) = 3.724``;
- the short flight shrinks to nothing where the flight from ``arcsin(1/Gamma)`` lands exactly
  at the end ``pi - arcsin(1/Gamma)`` of the take-off window, one period later
  (``Gamma = 4.60``): above it the ball lands once every two periods.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

TWO_PI = 2.0 * math.pi
_GRID = 1e-3          # [rad] grid on which the first landing is bracketed
_BLOCK = 8192         # grid points evaluated at a time


def takeoff_phase(gamma: float) -> float:
    """Phase [rad] at which a ball resting on the plate leaves it: ``arcsin(1/Gamma)``.

    Raises ``ValueError`` for ``Gamma <= 1`` (the ball never leaves the plate).
    """
    gamma = float(gamma)
    if not gamma > 1.0:
        raise ValueError(f"no take-off for Gamma = {gamma} <= 1")
    return math.asin(1.0 / gamma)


def in_takeoff_window(gamma: float, phase: float) -> bool:
    """Whether the plate accelerates downward at least as fast as gravity at ``phase`` [rad],
    ``Gamma sin(phase) >= 1``: a ball landing then leaves again at once."""
    return float(gamma) * math.sin(phase) >= 1.0


def height_above_plate(gamma: float, takeoff: float, tau):
    """The ball's height above the plate [g / Omega^2], ``tau`` [rad] after a take-off at phase
    ``takeoff`` [rad] with the plate's velocity (``G(tau)`` of the module docstring)."""
    tau = np.asarray(tau, dtype=float)
    # sin p + cos p tau - sin(p + tau) = sin p (1 - cos tau) + cos p (tau - sin tau), written so
    # that short flights keep their digits
    t2 = tau * tau
    tau_minus_sin = np.where(tau < 1e-2, tau * t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0)), tau - np.sin(tau))
    return (2.0 * gamma * math.sin(takeoff) * np.sin(0.5 * tau) ** 2 + gamma * math.cos(takeoff) * tau_minus_sin
            - 0.5 * t2)


def flight_phase(gamma: float, takeoff: float | None = None) -> float:
    """Duration [rad of drive phase] of the flight that starts at phase ``takeoff`` [rad]
    (default ``arcsin(1/Gamma)``) with the plate's velocity; 0 if the ball cannot rise."""
    gamma = float(gamma)
    p = takeoff_phase(gamma) if takeoff is None else float(takeoff)

    def g(tau):
        return float(height_above_plate(gamma, p, tau))

    # Very short flights (take-off near the end of the window): look below the grid first.
    if g(_GRID) <= 0.0:
        lo = 1e-9
        if g(lo) <= 0.0:
            return 0.0
        return brentq(g, lo, _GRID, xtol=1e-14, rtol=1e-14)
    start = _GRID
    # the ball's parabola falls below any plate position before tau = 2 Gamma + 4
    limit = 2.0 * gamma + 4.0
    while start < limit:
        tau = start + _GRID * np.arange(_BLOCK)
        below = np.nonzero(height_above_plate(gamma, p, tau) <= 0.0)[0]
        if below.size:
            k = below[0]
            if k == 0:
                return brentq(g, start - _GRID, start, xtol=1e-14, rtol=1e-14)
            return brentq(g, tau[k - 1], tau[k], xtol=1e-14, rtol=1e-14)
        start = tau[-1] + _GRID
    raise RuntimeError(f"no landing found for Gamma {gamma}, take-off {p}")  # pragma: no cover


def flight_time(gamma: float, takeoff: float | None = None) -> float:
    """Flight duration [drive periods] from a take-off at phase ``takeoff`` [rad] (default
    ``arcsin(1/Gamma)``, the take-off of a ball resting on the plate) with the plate's velocity."""
    return flight_phase(gamma, takeoff) / TWO_PI


def next_takeoff(gamma: float, landing: float) -> float:
    """Absolute phase [rad] of the take-off that follows a landing at absolute phase ``landing``
    [rad]: the landing itself if it falls in the take-off window, else the next
    ``arcsin(1/Gamma) + 2 pi k``."""
    p0 = takeoff_phase(gamma)
    wrapped = landing % TWO_PI
    if in_takeoff_window(gamma, wrapped):
        return landing
    return landing - wrapped + (p0 if wrapped < p0 else TWO_PI + p0)


@dataclass
class Flights:
    """Successive flights, one entry per flight: take-off and landing phases [rad, mod 2 pi],
    durations [drive periods], take-off times ``start`` [drive periods since t = 0], and
    ``gamma``. For a simulated layer (:func:`flights_from_contacts`) ``hops`` counts the short
    airborne spells (bounces) between the previous landing and each take-off; the ball has none."""

    gamma: float
    takeoff: np.ndarray
    landing: np.ndarray
    duration: np.ndarray
    start: np.ndarray
    hops: np.ndarray | None = None

    def distinct_durations(self, tol: float = 1e-6) -> np.ndarray:
        """Sorted distinct flight durations [periods], values within ``tol`` merged."""
        values = np.sort(self.duration)
        keep = [values[0]]
        for v in values[1:]:
            if v - keep[-1] > tol:
                keep.append(v)
        return np.array(keep)


def flights(gamma: float, count: int = 16, transient: int = 200) -> Flights:
    """Iterate the ball from rest on the plate (first take-off at ``arcsin(1/Gamma)``): skip
    ``transient`` flights, then return the next ``count`` (:class:`Flights`)."""
    gamma = float(gamma)
    p = takeoff_phase(gamma)
    rows = []
    for i in range(transient + count):
        tau = flight_phase(gamma, p)
        landing = p + tau
        if i >= transient:
            rows.append((p % TWO_PI, landing % TWO_PI, tau / TWO_PI, p / TWO_PI))
        if tau == 0.0:     # no flight (take-off at the window's very end): ride to the next window
            p = landing - landing % TWO_PI + TWO_PI + takeoff_phase(gamma)
        else:
            p = next_takeoff(gamma, landing)
    takeoff, landing, duration, start = (np.array(c) for c in zip(*rows))
    return Flights(gamma, takeoff, landing, duration, start, np.zeros(len(rows), dtype=int))


def one_period_orbit_takeoff(gamma: float, periods: int = 1) -> float:
    """Take-off phase [rad] of the orbit with one flight of exactly ``periods`` drive periods and
    immediate re-take-off on landing (exists for ``Gamma >= sqrt(1 + (periods pi)^2)``); found
    numerically as the root of ``flight_time(Gamma, p) = periods`` in the take-off window.
    The closed form is ``arccos(periods pi / Gamma)``."""
    p0 = takeoff_phase(gamma)
    return brentq(lambda p: flight_time(gamma, p) - periods, p0, 0.5 * math.pi, xtol=1e-13)


def return_map_slope(gamma: float, periods: int = 1, h: float = 1e-6) -> float:
    """d(next take-off)/d(take-off) at the ``periods``-period orbit (central difference, step ``h``
    [rad]). The orbit is stable while the slope is above -1; the closed form is
    ``1 - sqrt(Gamma^2 - (periods pi)^2)``."""
    p = one_period_orbit_takeoff(gamma, periods)
    return ((p + h + flight_phase(gamma, p + h)) - (p - h + flight_phase(gamma, p - h))) / (2.0 * h)


def gamma_flight_periods(periods: float = 1.0) -> float:
    """Gamma at which the flight from rest (take-off ``arcsin(1/Gamma)``) lasts ``periods`` drive
    periods, solved numerically (closed form for whole periods: ``sqrt(1 + (periods pi)^2)``)."""
    return brentq(lambda g: flight_time(g) - periods, 1.0 + 1e-9, 60.0, xtol=1e-12)


def period_doubling_gamma(periods: int = 1) -> float:
    """Gamma at which the ``periods``-period orbit period-doubles (slope of the return map = -1),
    solved numerically; 3.724 for ``periods = 1`` (closed form ``sqrt(4 + pi^2)``)."""
    start = math.sqrt(1.0 + (periods * math.pi) ** 2) + 1e-6
    return brentq(lambda g: return_map_slope(g, periods) + 1.0, start, start + 2.0, xtol=1e-10)


def short_flight_vanishing_gamma() -> float:
    """Gamma above which the short flight of the period-doubled orbit vanishes (one landing every
    two periods), solved numerically: the flight from ``arcsin(1/Gamma)`` lands exactly at the end
    ``pi - arcsin(1/Gamma)`` of the next take-off window, 4.60."""
    def miss(g):
        p0 = takeoff_phase(g)
        return p0 + flight_phase(g) - (3.0 * math.pi - p0)
    return brentq(miss, 4.0, 6.0, xtol=1e-12)


def flights_from_series(time, airborne, period: float, *, gamma: float = float("nan"), min_flight: float = 0.1,
                        drive_phase: float = 0.0) -> Flights:
    """Flights of a simulated layer from a sampled yes/no series "the layer is off the floor".

    Args:
        time: sample times [s], increasing.
        airborne: bool per sample (see :func:`flights_from_contacts`, :func:`flights_from_floor_force`).
        period: drive period [s].
        gamma: recorded in the result.
        min_flight: shortest airborne spell [drive periods] that counts as a flight; shorter spells
            (the layer bouncing, a few grains rattling) are counted in ``hops``.
        drive_phase: the drive's phase offset phi [rad] (``vibration.phase``), so that phases
            are those of ``sin(Omega t + phi)`` as in this module.

    A take-off is halfway between the last sample on the floor and the first off it, a landing
    halfway between the last off and the next on it: the times are good to half a sampling
    interval. Spells cut by the ends of the series are dropped. Returns :class:`Flights` (phases in
    rad mod 2 pi, durations and ``start`` in drive periods).
    """
    t = np.asarray(time, dtype=float)
    air = np.asarray(airborne, dtype=bool)
    change = np.diff(air.astype(np.int8))
    ups = np.nonzero(change == 1)[0] + 1       # first airborne sample of a spell
    downs = np.nonzero(change == -1)[0] + 1    # first sample back on the floor
    rows, hops = [], 0
    for u in ups:
        later = downs[downs > u]
        if not later.size:
            break
        dn = later[0]
        t_up, t_down = 0.5 * (t[u - 1] + t[u]), 0.5 * (t[dn - 1] + t[dn])
        if (t_down - t_up) / period < min_flight:
            hops += 1
            continue
        phase_up = TWO_PI * t_up / period + drive_phase
        phase_down = TWO_PI * t_down / period + drive_phase
        rows.append((phase_up % TWO_PI, phase_down % TWO_PI, (t_down - t_up) / period, phase_up / TWO_PI, hops))
        hops = 0
    if not rows:
        empty = np.zeros(0)
        return Flights(float(gamma), empty, empty, empty, empty, np.zeros(0, dtype=int))
    takeoff, landing, duration, start, hop = (np.array(c) for c in zip(*rows))
    return Flights(float(gamma), takeoff, landing, duration, start, hop.astype(int))


def flights_from_contacts(time, floor_contacts, period: float, **kwargs) -> Flights:
    """Flights of a simulated layer from its floor-contact counts (``Simulation.floor_contacts()``):
    off the floor when no particle touches it (overlap > 0). With the hysteretic law a contact that
    has unloaded keeps a residual overlap on its 1e-3 K_l branch, so this take-off comes later than
    the one of :func:`flights_from_floor_force` (docs/validation.md). Keywords as
    :func:`flights_from_series`."""
    return flights_from_series(time, np.asarray(floor_contacts) == 0, period, **kwargs)


def flights_from_floor_force(time, floor_force, weight: float, period: float, *, threshold: float = 0.01,
                             **kwargs) -> Flights:
    """Flights of a simulated layer from its floor force [N] (normal force on the floor): off the
    floor while it is below ``threshold`` x ``weight`` [N]. The ball's force ``M g (1 - Gamma sin
    phase)`` falls through 1% of the weight 0.01 / (2 pi Gamma cos(arcsin(1/Gamma))) periods before
    its take-off (0.0014 periods at Gamma 1.5, less above). Keywords as :func:`flights_from_series`."""
    return flights_from_series(time, np.asarray(floor_force) < threshold * weight, period, **kwargs)
