"""The verdicts of tools/stiffness_check.py (issue 15's criteria for a softened spring)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))

import math  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from stiffness_check import circular, compare  # noqa: E402


def run(**kw):
    base = {"label": "isotropic", "temporal": "f/2", "wavelength": 2.5e-3, "takeoff_phase": 0.15, "sampling": 0.005}
    base.update(kw)
    base.setdefault("takeoff_branches", [base["takeoff_phase"]] * 2)
    return base


def test_a_soft_run_within_every_tolerance_passes():
    verdict = compare(run(), run(wavelength=2.5e-3 * 1.04, takeoff_phase=0.165))
    assert all(ok for _, ok in verdict.values()), verdict


def test_each_criterion_fails_on_its_own():
    assert not compare(run(), run(wavelength=2.5e-3 * 0.94))["wavelength within 5%"][1]
    assert not compare(run(), run(takeoff_phase=0.175))["take-off within 0.02 T"][1]
    assert not compare(run(), run(label="stripes"))["same pattern"][1]
    assert not compare(run(), run(temporal="f/4"))["same temporal response"][1]


def test_take_off_phases_compare_across_the_period_boundary():
    value, ok = compare(run(takeoff_phase=0.995), run(takeoff_phase=0.008))["take-off within 0.02 T"]
    assert ok and value.startswith("0.0130")


def test_a_take_off_the_sampling_cannot_resolve_is_not_a_pass():
    value, ok = compare(run(sampling=0.0625), run(sampling=0.0625))["take-off within 0.02 T"]
    assert not ok and "unresolved" in value
    assert not compare(run(sampling=0.015), run(sampling=0.015))["take-off within 0.02 T"][1]  # > 0.01 T


def test_period_doubled_take_offs_are_compared_branch_by_branch():
    """Same mean phase, but the soft run's alternate flights leave 0.06 T apart, the stiff run's 0.01 T."""
    ref = run(takeoff_phase=0.15, takeoff_branches=[0.145, 0.155])
    soft = run(takeoff_phase=0.15, takeoff_branches=[0.12, 0.18])
    assert not compare(ref, soft)["take-off within 0.02 T"][1]


def test_runs_without_take_offs_or_landing_responses():
    assert compare(run(takeoff_phase=math.nan), run(takeoff_phase=math.nan))["take-off within 0.02 T"] == \
        ("neither leaves the floor", True)
    assert not compare(run(), run(takeoff_phase=math.nan))["take-off within 0.02 T"][1]
    value, ok = compare(run(temporal="none"), run(temporal="none"))["same temporal response"]
    assert not ok and "neither has one" in value


def test_circular_statistics():
    mean, spread = circular([0.99, 0.01, 0.0])
    assert min(mean, 1 - mean) < 1e-12 and spread == pytest.approx(0.0082, abs=5e-4)
    mean, spread = circular(np.full(5, 0.3))  # identical phases: spread 0, not NaN
    assert mean == pytest.approx(0.3) and spread == pytest.approx(0.0, abs=1e-6)
    assert all(math.isnan(v) for v in circular([]))
