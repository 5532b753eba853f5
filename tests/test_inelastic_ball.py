"""The completely inelastic ball (warpdem.inelastic_ball) against the closed forms of
validation.md section B. Phases in rad, durations in drive periods."""

import math

import numpy as np
import pytest

from warpdem import inelastic_ball as ib


def test_takeoff_from_rest_is_where_the_plate_decelerates_at_g():
    for gamma in (1.2, 2.0, 2.9, 5.0):
        p = ib.takeoff_phase(gamma)
        assert gamma * math.sin(p) == pytest.approx(1.0, abs=1e-12)   # plate acceleration -g
        assert 0.0 < p < 0.5 * math.pi                                 # while the plate rises
    with pytest.raises(ValueError):
        ib.takeoff_phase(1.0)


def test_the_ball_stays_above_the_plate_and_lands_moving_down_relative_to_it():
    for gamma, takeoff in ((2.0, None), (4.2, None), (4.2, 1.2), (6.0, None)):
        p = ib.takeoff_phase(gamma) if takeoff is None else takeoff
        tau_l = ib.flight_phase(gamma, p)
        tau = np.linspace(1e-4, tau_l - 1e-4, 20001)
        assert np.all(ib.height_above_plate(gamma, p, tau) > 0.0)
        assert abs(float(ib.height_above_plate(gamma, p, tau_l))) < 1e-9
        # relative velocity at landing: ball (Gamma cos p - tau) minus plate Gamma cos(p + tau) < 0
        assert gamma * math.cos(p) - tau_l - gamma * math.cos(p + tau_l) < -1e-3


@pytest.mark.parametrize("periods", [1, 2])
def test_flight_from_rest_lasts_whole_periods_at_the_closed_form_gamma(periods):
    expected = math.sqrt(1.0 + (periods * math.pi) ** 2)      # 3.297 and 6.362
    assert ib.gamma_flight_periods(periods) == pytest.approx(expected, abs=1e-6)
    assert ib.flight_time(expected) == pytest.approx(periods, abs=1e-6)
    assert ib.flight_time(expected - 0.05) < periods - 1e-3 < periods + 1e-3 < ib.flight_time(expected + 0.05)


def test_below_one_period_every_takeoff_is_from_rest():
    for gamma in (1.5, 2.5, 3.2):
        f = ib.flights(gamma, count=6, transient=20)
        assert np.allclose(f.takeoff, math.asin(1.0 / gamma), atol=1e-12)
        assert np.all(f.duration < 1.0)
        assert np.ptp(f.duration) < 1e-9


def test_one_flight_per_period_then_period_doubling_at_3_72():
    # one-period orbit: take-off at arccos(pi / Gamma), slope 1 - sqrt(Gamma^2 - pi^2)
    for gamma in (3.4, 3.6):
        assert ib.one_period_orbit_takeoff(gamma) == pytest.approx(math.acos(math.pi / gamma), abs=1e-9)
        assert ib.return_map_slope(gamma) == pytest.approx(1.0 - math.sqrt(gamma**2 - math.pi**2), abs=1e-5)
        f = ib.flights(gamma, count=8, transient=300)
        assert np.allclose(f.duration, 1.0, atol=1e-6)
    gamma_pd = ib.period_doubling_gamma()
    assert gamma_pd == pytest.approx(math.sqrt(4.0 + math.pi**2), abs=1e-6)
    assert 3.71 < gamma_pd < 3.73                                   # section B: 3.72
    # just above it: long and short flights alternate, together two periods
    f = ib.flights(3.85, count=8, transient=300)
    long_, short = f.duration[0::2], f.duration[1::2]
    if long_[0] < short[0]:
        long_, short = short, long_
    assert np.ptp(long_) < 1e-6 and np.ptp(short) < 1e-6
    assert long_[0] - short[0] > 0.1
    assert long_[0] + short[0] == pytest.approx(2.0, abs=1e-6)


def test_short_flight_vanishes_near_4_60():
    gamma_v = ib.short_flight_vanishing_gamma()
    assert gamma_v == pytest.approx(4.60, abs=0.01)
    below = ib.flights(gamma_v - 0.005, count=8, transient=300).distinct_durations(1e-6)
    above = ib.flights(gamma_v + 0.005, count=8, transient=300)
    assert len(below) == 2 and 0.0 < below[0] < 0.3            # a short flight, shrinking
    assert len(above.distinct_durations(1e-6)) == 1              # one flight ...
    assert np.allclose(above.takeoff, math.asin(1.0 / (gamma_v + 0.005)), atol=1e-12)  # ... from rest
    assert 1.0 < above.duration[0] < 2.0                         # one landing every 2T


def test_second_period_doubling_above_flight_2T():
    assert ib.period_doubling_gamma(2) == pytest.approx(math.sqrt(4.0 + 4.0 * math.pi**2), abs=1e-6)
    assert np.allclose(ib.flights(6.5, count=6, transient=300).duration, 2.0, atol=1e-6)
    assert np.ptp(ib.flights(7.0, count=6, transient=300).duration) > 0.1
