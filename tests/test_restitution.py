"""Restitution of the hysteretic law: e = sqrt(K_l/K_u) for walls and pairs (validation.md A)."""

import logging

import numpy as np
import pytest

import warpdem
from warpdem.materials import hysteretic_restitution

from impacts import pair_impacts, wall_impacts
from util import D, config

SPEEDS = [0.01, 0.1, 1.0]
TOL = 0.005  # 0.5 %, worst case over 25 random contact-onset phases


@pytest.mark.parametrize("e", [0.5, 0.7, 0.9, 1.0])
def test_wall_restitution_at_default_dt(e, device):
    v_in, v_out, _ = wall_impacts(SPEEDS, e=e, device=device)
    ratio = -v_out[:, 2] / v_in[:, 2]
    assert np.max(np.abs(ratio / e - 1)) < TOL, f"worst {np.max(np.abs(ratio / e - 1)):.2e}"
    # independent of the impact speed (no speed-dependent bias beyond the phase scatter)
    per_speed = ratio.reshape(len(SPEEDS), -1).mean(axis=1)
    assert np.ptp(per_speed) / e < TOL


@pytest.mark.parametrize("ratio", [1.0, 2.0, 3.0])
@pytest.mark.parametrize("e", [0.5, 0.9, 1.0])
def test_pair_restitution_and_momentum(e, ratio, device):
    v_in, v_out, m, _ = pair_impacts(SPEEDS, ratio=ratio, e=e, device=device)
    k = len(v_in) // 2
    rel_in = v_in[:k, 0] - v_in[k:, 0]
    rel_out = v_out[:k, 0] - v_out[k:, 0]
    measured = -rel_out / rel_in
    assert np.max(np.abs(measured / e - 1)) < TOL, f"worst {np.max(np.abs(measured / e - 1)):.2e}"
    p_in = m[:k, None] * v_in[:k] + m[k:, None] * v_in[k:]
    p_out = m[:k, None] * v_out[:k] + m[k:, None] * v_out[k:]
    scale = np.abs(m[:k] * v_in[:k, 0]).max()
    assert np.max(np.abs(p_out - p_in)) < 1e-12 * scale, "momentum is conserved to round-off"
    assert np.abs(v_out[:, 1:]).max() == 0.0, "head-on: no transverse motion"


def test_spring_dashpot_restitution_converges_first_order():
    """The dashpot force jumps to c v at contact onset, so this model is first order in dt.

    Measured (docs/model.md): at dt = t_c/50 the mean error is -0.4 % (e = 0.5) and the worst
    phase +2.0 %; e = 0.9 stays within 0.5 %. The mean error falls with dt.
    """
    errs = {}
    for fraction in (0.02, 0.005):
        v_in, v_out, _ = wall_impacts(SPEEDS, e=0.5, model="spring_dashpot", dt_fraction=fraction)
        errs[fraction] = -v_out[:, 2] / v_in[:, 2] / 0.5 - 1
    assert abs(errs[0.02].mean()) < 0.006 and np.abs(errs[0.02]).max() < 0.03
    assert abs(errs[0.005].mean()) < 0.5 * abs(errs[0.02].mean())
    v_in, v_out, _ = wall_impacts(SPEEDS, e=0.9, model="spring_dashpot")
    assert np.max(np.abs(-v_out[:, 2] / v_in[:, 2] / 0.9 - 1)) < TOL


@pytest.mark.parametrize("e", [0.01, 0.1])
def test_small_restitution_resolved_by_the_automatic_step(e):
    """Unloading is stiffer than loading by 1/e^2; below e = 0.5 the automatic step shrinks by e/0.5.

    The law's own restitution includes the 1e-3 floor branch (e_law = 0.0332 for e = 0.01,
    0.1048 for e = 0.1; warpdem.materials.hysteretic_restitution). Measured worst |e/e_law - 1|
    over 75 onset phases: 7e-6 (0.01) and 8.9e-5 (0.1); with the loading-branch step t_c/50 it was
    1.1 (0.01: measured 0.032-0.070) and 8.1e-3 (0.1).
    """
    v_in, v_out, sim = wall_impacts(SPEEDS, e=e)
    ratio = -v_out[:, 2] / v_in[:, 2]
    e_law = hysteretic_restitution(e)
    assert np.max(np.abs(ratio / e_law - 1)) < 5e-4, f"worst {np.max(np.abs(ratio / e_law - 1)):.2e}"
    assert np.min(np.abs(ratio / e - 1)) > 0.04, "the floor branch is resolved, not a time-step artefact"
    # the unloading half period e t_c holds as many steps as t_c/50 holds at e = 0.5
    assert sim.dt == pytest.approx(sim.config.time.dt_fraction * e / 0.5 * sim.contact_time, rel=1e-12)



def test_explicit_step_too_long_for_the_unloading_branch_warns(caplog):
    cfg = config((6 * D,) * 3, pw={"restitution": 0.05, "static_friction": 0.0, "dynamic_friction": 0.0})
    with caplog.at_level(logging.WARNING, logger="warpdem"):
        auto = warpdem.Simulation.from_particles(cfg, positions=[[3 * D] * 3], diameters=[D], device="cpu")
    assert "unloading branch" not in caplog.text
    cfg["time"] = {"dt": 2 * auto.dt}
    with caplog.at_level(logging.WARNING, logger="warpdem"):
        warpdem.Simulation.from_particles(cfg, positions=[[3 * D] * 3], diameters=[D], device="cpu")
    assert "unloading branch" in caplog.text
