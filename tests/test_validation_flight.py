"""A small vibrated mono layer against the completely inelastic ball (validation.md section B;
docs/validation.md part 1): its flights period-double between Gamma 3 and 4.2, and it leaves the
floor at the ball's take-off phase arcsin(1/Gamma).

The layer is the one of tools/flight_scan.py (same functions): 252 spheres of 0.16 mm, seven
layers deep (N = 7 as in the paper), poured into a periodic cell 6 diameters wide, shaken at 60 Hz
(f* = f sqrt(h/g) = 0.64, inside the range of validation.md section C) from rest relative to the
container.

Stiffness: E = 1e6 Pa instead of the paper's 1e8 (K_l = E d = 160 N/m, t_c = 3.4e-5 s, dt =
t_c/50 = 6.8e-7 s, 24,465 steps a cycle instead of 244,653), so that the two runs (15 periods)
take about two minutes of CPU (the three tests of this file: 106 s on the 2-core machine, 2026-12-18,
`pytest tests/test_validation_flight.py --durations=0`, beside two niced runs; the limit is 3 minutes). A linear spring's dynamics depend on the stiffness only through t_c / T
(here 2e-3). The take-off from rest does not move measurably with it: 0.0873, 0.0875 and 0.0825
periods at E = 1e6, 1e7 and 1e8 (Gamma 2, e = 0.5; ball 0.0833). The take-off after a landing
does: it lags the ball by 0.041-0.066 periods at E = 1e6, 0.026-0.040 at 1e7 and 0.009-0.019 at 1e8
(the landed contacts must unload through their residual overlap; docs/validation.md), which is
why the take-off test uses the take-off from rest, and why the flights below are compared with
the ball's with a 0.25-period margin.

Restitution: e = 0.5 (particle-particle and particle-wall) instead of the paper's 0.9. With 0.9
a seven-deep layer is not inelastic enough to behave like the ball: dropped on the floor at
0.15 m/s it rebounds with 0.30-0.41 of its speed (two packings; 0.19 with e = 0.5), and at Gamma
4.2 it keeps one flight per cycle (0.78-0.86 periods, no alternation) instead of period-doubling.
With e = 0.5 its flights alternate as the ball's do (docs/validation.md, part 1).
"""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from warpdem import inelastic_ball as ib

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
import flight_scan  # noqa: E402

pytestmark = pytest.mark.slow

FREQUENCY = 60.0          # [Hz]
YOUNGS_MODULUS = 1e6      # [Pa], see the module docstring
RESTITUTION = 0.5
CYCLES = {3.0: 7.0, 4.2: 8.0}      # run length [periods] at each Gamma
# [periods] discarded before the flights are compared. At 4.2 the alternation grows over the first
# periods: between successive flights after 2 T it was 0.17-0.49 T, after 4 T 0.26-0.51 T, in four
# packings (seeds 1-4 of flight_scan.gas, 2026-12-17); a 2 T transient left a 0.17 T step in one.
TRANSIENT = {3.0: 4.0, 4.2: 4.0}


@pytest.fixture(scope="module")
def runs():
    """Floor-contact and floor-force series of the layer at Gamma 3 and 4.2 (one settled packing)."""
    import warp as wp

    wp.config.log_level = wp.LOG_WARNING
    config = flight_scan.base_config(6.0, youngs_modulus=YOUNGS_MODULUS, restitution=RESTITUTION)
    state = flight_scan.settled_layer(config, flight_scan.gas(6.0, 7.0))
    return {g: flight_scan.vibrate(config, state, gamma=g, frequency=FREQUENCY, cycles=c, samples_per_cycle=200)
            for g, c in CYCLES.items()}


def _flights(series, gamma):
    keep = series["time"] >= TRANSIENT[gamma] * series["period"]
    return ib.flights_from_contacts(series["time"][keep], series["floor_contacts"][keep], series["period"],
                                    gamma=gamma)


def test_flights_period_double_between_gamma_3_and_4_2(runs):
    """Ball: equal flights of 0.950 T at Gamma 3; alternating 1.167 T and 0.742 T at 4.2."""
    equal = _flights(runs[3.0], 3.0)
    assert len(equal.duration) >= 3
    assert np.all(np.abs(np.diff(equal.duration)) < 0.1), equal.duration
    assert np.allclose(np.diff(equal.start), 1.0, atol=0.1), equal.start    # one flight a cycle

    doubled = _flights(runs[4.2], 4.2)
    assert len(doubled.duration) >= 3
    steps = np.diff(doubled.duration)
    assert np.all(np.abs(steps) > 0.2), doubled.duration                   # long, short, long ...
    assert np.all(steps[1:] * steps[:-1] < 0), doubled.duration            # ... alternating
    long_at = 0 if doubled.duration[0] > doubled.duration[1] else 1
    longs, shorts = doubled.duration[long_at::2], doubled.duration[1 - long_at::2]
    ball = sorted(ib.flights(4.2, count=2, transient=300).duration)             # 0.742, 1.167
    # the layer's flights are shorter than the ball's by its take-off lag (module docstring)
    assert np.allclose(longs, ball[1], atol=0.25) and np.allclose(shorts, ball[0], atol=0.25), doubled.duration
    assert np.allclose(doubled.start[2:] - doubled.start[:-2], 2.0, atol=0.1), doubled.start  # period 2T


@pytest.mark.parametrize("gamma", [3.0, 4.2])
def test_takeoff_from_rest_at_arcsin_one_over_gamma(runs, gamma):
    """The settled layer leaves the floor (floor force below 1% of its weight) at the ball's
    take-off phase arcsin(1/Gamma) / 2 pi (0.0541 and 0.0383 periods), within 0.03 periods."""
    series = runs[gamma]
    f = ib.flights_from_floor_force(series["time"], series["floor_force"], series["weight"], series["period"],
                                    gamma=gamma)
    first = f.start[0]
    assert first < 0.5                         # the first flight starts in the first cycle
    assert first == pytest.approx(ib.takeoff_phase(gamma) / (2 * math.pi), abs=0.03)
