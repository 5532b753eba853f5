"""The verdicts of tools/stiffness_check.py (issue 15's criteria for a softened spring)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))

from stiffness_check import compare  # noqa: E402


def run(**kw):
    base = {"label": "isotropic", "temporal": "f/2", "wavelength": 2.5e-3, "takeoff_phase": 0.15, "sampling": 0.005}
    return {**base, **kw}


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
