"""The hysteretic normal law and the Coulomb tangential law on prescribed histories."""

import numpy as np
import pytest
import warp as wp

from warpdem.kernels.contact_laws import coulomb_tangential, hysteretic_normal
from warpdem.materials import hysteretic_restitution


@wp.kernel
def _run_normal(overlaps: wp.array(dtype=wp.float64), k: wp.float64, e: wp.float64, out: wp.array(dtype=wp.float64)):
    F = wp.float64(0.0)
    S_prev = wp.float64(0.0)
    for n in range(overlaps.shape[0]):
        F = hysteretic_normal(overlaps[n], S_prev, F, k, e)
        S_prev = overlaps[n]
        out[n] = F


def normal_history(overlaps, k=8000.0, e=0.9):
    s = wp.array(np.asarray(overlaps, float), dtype=wp.float64, device="cpu")
    out = wp.zeros(len(overlaps), dtype=wp.float64, device="cpu")
    wp.launch(_run_normal, 1, inputs=[s, k, e, out], device="cpu")
    return out.numpy()


K, E, SMAX = 8000.0, 0.9, 1.0e-7


def test_loading_follows_k_l():
    s = np.linspace(0, SMAX, 201)[1:]
    F = normal_history(s, K, E)
    np.testing.assert_allclose(F, K * s, rtol=1e-12)


def test_unloading_slope_and_floor_meeting_point():
    up = np.linspace(0, SMAX, 101)[1:]
    down = np.linspace(SMAX, 0, 20001)[1:]
    F = normal_history(np.concatenate([up, down]), K, E)[len(up):]
    k_u = K / E**2
    line = K * SMAX - k_u * (SMAX - down)
    floor = 1e-3 * K * down
    np.testing.assert_allclose(F, np.maximum(line, floor), rtol=1e-9, atol=1e-12 * K * SMAX)
    # the unloading line meets the floor at S_max (1 - e^2) / (1 - 1e-3 e^2)
    s_meet = SMAX * (1 - E**2) / (1 - 1e-3 * E**2)
    on_floor = np.isclose(F, floor, rtol=1e-9)
    first_floor = down[np.argmax(on_floor)]
    assert abs(first_floor - s_meet) <= (down[0] - down[1]) * 1.01
    assert np.all(F[down > 0] > 0), "the force is never attractive or zero while overlapping"


def test_partial_unload_reloads_on_k_u_line_up_to_envelope():
    up = np.linspace(0, SMAX, 101)[1:]
    s_low = 0.7 * SMAX
    down = np.linspace(SMAX, s_low, 301)[1:]
    reload = np.linspace(s_low, 1.5 * SMAX, 801)[1:]
    F = normal_history(np.concatenate([up, down, reload]), K, E)
    F_reload = F[len(up) + len(down):]
    k_u = K / E**2
    F_low = K * SMAX - k_u * (SMAX - s_low)
    expected = np.minimum(F_low + k_u * (reload - s_low), K * reload)
    np.testing.assert_allclose(F_reload, expected, rtol=1e-9)
    # and it rejoins the envelope exactly where the K_u line crosses K_l S: at S_max
    rejoined = reload[np.argmax(np.isclose(F_reload, K * reload, rtol=1e-12))]
    assert abs(rejoined - SMAX) < 2 * (reload[1] - reload[0])


@pytest.mark.parametrize("e", [0.9, 0.5, 0.1])
def test_energy_recovered_in_a_full_cycle_is_e_law_squared(e):
    """Work recovered on unloading / work stored on loading: e^2 along K_u plus the 1e-3 floor
    line's share, hysteretic_restitution(e)^2 (1 + 4.4e-5 times e^2 at e = 0.9, 1.098 at 0.1).
    Measured against the closed form: 1.1e-11 (0.9), 9.9e-11 (0.5), 4.5e-9 (0.1)."""
    up = np.linspace(0, SMAX, 20001)
    down = np.linspace(SMAX, 0, 200001)
    F_up = normal_history(up[1:], K, e)
    F_down = normal_history(np.concatenate([up[1:], down[1:]]), K, e)[len(up) - 1:]
    w_in = np.trapezoid(np.concatenate([[0], F_up]), up)
    w_out = -np.trapezoid(np.concatenate([[F_up[-1]], F_down]), down)
    assert w_out / w_in == pytest.approx(hysteretic_restitution(e) ** 2, rel=2e-8)


@wp.kernel
def _run_tangential(increments: wp.array(dtype=wp.vec3d), fn: wp.float64, kt: wp.float64, mus: wp.float64,
                    mud: wp.float64, out: wp.array(dtype=wp.vec3d), sliding: wp.array(dtype=wp.int32)):
    ft = wp.vec3d(wp.float64(0.0), wp.float64(0.0), wp.float64(0.0))
    s = wp.int32(0)
    for n in range(increments.shape[0]):
        ft, s = coulomb_tangential(ft, increments[n], kt, fn, mus, mud, s)
        out[n] = ft
        sliding[n] = s


def test_tangential_stick_slip_and_restick():
    fn, kt, mus, mud = 1e-4, 8000.0, 0.5, 0.45
    step = 1e-11
    incs = np.zeros((4000, 3))
    incs[:2000, 0] = step  # push until it slides
    incs[2000:, 0] = -step  # reverse
    d = wp.array(incs, dtype=wp.vec3d, device="cpu")
    out = wp.zeros(len(incs), dtype=wp.vec3d, device="cpu")
    sl = wp.zeros(len(incs), dtype=wp.int32, device="cpu")
    wp.launch(_run_tangential, 1, inputs=[d, fn, kt, mus, mud, out, sl], device="cpu")
    F, s = out.numpy()[:, 0], sl.numpy()
    # sticking: F = -kt * displacement until |F| exceeds mu_s fn
    n_stick = int(mus * fn / (kt * step))
    np.testing.assert_allclose(F[: n_stick - 1], -kt * step * np.arange(1, n_stick), rtol=1e-9)
    assert s[n_stick - 2] == 0 and s[n_stick + 1] == 1
    assert F[1999] == pytest.approx(-mud * fn, rel=1e-12)
    # on reversal it sticks at once and unloads elastically with slope kt
    assert s[2000] == 0
    assert F[2000] - F[1999] == pytest.approx(kt * step, rel=1e-9)
