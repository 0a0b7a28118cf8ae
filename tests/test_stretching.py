"""Stretched wave kinematics (pipeline_fmu.stretching) against DNV-RP-C205's forms.

The closed forms at the crest and the trough are computed here from the formulas of
DNV-RP-C205 (Oct 2010) Table 3-1 (Airy) and 3.3.3 (vertical stretching, linear
extrapolation, Wheeler z_s = (z - eta)/(1 + eta/d)), with the wavenumber from the
dispersion relation solved here by brentq; the sum of components is checked against a
plain numpy reading of the same formulas.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from pipeline_fmu.stretching import stretched_kinematics, stretching_code
from pipeline_fmu.waves import irregular_wave, regular_wave
from ulps import assert_close_ulps

G = 9.81


def k_of(omega, depth):
    if math.isinf(depth):
        return omega**2 / G
    return brentq(lambda k: G * k * math.tanh(k * depth) - omega**2, 1e-9, 10.0,
                  xtol=1e-15, rtol=1e-15)


def airy_factors(k, depth, z):
    """C(z) = cosh(k(z+h))/sinh(kh), S(z) = sinh(k(z+h))/sinh(kh) (deep: e^{kz})."""
    if math.isinf(depth):
        return math.exp(k * z), math.exp(k * z)
    return (math.cosh(k * (z + depth)) / math.sinh(k * depth),
            math.sinh(k * (z + depth)) / math.sinh(k * depth))


def coth(x):
    return 1.0 if math.isinf(x) else 1.0 / math.tanh(x)


@pytest.mark.parametrize("depth", [50.0, math.inf])
@pytest.mark.parametrize("where", ["crest", "trough"])
def test_regular_wave_crest_and_trough_closed_forms(depth, where):
    Hw, T = 6.0, 9.0
    a, w = Hw / 2, 2 * math.pi / T
    k = k_of(w, depth)
    field = regular_wave(Hw, T, depth=depth)
    # crest at x = 0, t = 0 (theta = 0); trough half a period later (theta = -pi)
    t = 0.0 if where == "crest" else T / 2
    sgn = 1.0 if where == "crest" else -1.0  # cos(theta)
    eta = sgn * a
    kh = k * depth
    for z in (eta, 0.5 * eta, 0.0, -2.0, -10.0, eta + 1.0):
        p = np.array([[0.0, 0.0, z]])
        zc = min(z, eta)
        expect = {}
        # none: Airy below 0, the z = 0 values above (no clamping at eta)
        C, S = airy_factors(k, depth, min(z, 0.0))
        expect["none"] = (a * w * C * sgn, -a * w * w * S * sgn)
        # extrapolation: Airy below 0; coth(kh) + k z and 1 + k z coth(kh) above, to eta
        if zc > 0.0:
            C, S = coth(kh) + k * zc, 1.0 + k * zc * coth(kh)
        else:
            C, S = airy_factors(k, depth, zc)
        expect["extrapolation"] = (a * w * C * sgn, -a * w * w * S * sgn)
        # Wheeler: Airy at z_s = (z - eta)/(1 + eta/h)
        zs = (zc - eta) / (1.0 + (0.0 if math.isinf(depth) else eta / depth))
        C, S = airy_factors(k, depth, zs)
        expect["wheeler"] = (a * w * C * sgn, -a * w * w * S * sgn)
        for method, (u, az) in expect.items():
            vel, acc, e = stretched_kinematics(field, p, t, method)
            assert e[0] == pytest.approx(eta, abs=1e-12)
            assert vel[0, 0] == pytest.approx(u, rel=1e-12, abs=1e-13), (method, z)
            assert acc[0, 2] == pytest.approx(az, rel=1e-12, abs=1e-13), (method, z)
            # at crest and trough sin(theta) = 0: no vertical velocity, no horizontal
            # acceleration
            assert abs(vel[0, 2]) < 1e-12 and abs(acc[0, 0]) < 1e-12


def test_named_values_at_the_crest():
    """The numbers an engineer checks by hand, H = 6 m, T = 9 s, deep water:
    a w = 2.0944 m/s, k = w^2/g = 0.049683 rad/m, k a = 0.14905. Crest surface: none and
    Wheeler give a w (the z = 0 value), extrapolation a w (1 + k a) = 2.4066 m/s. Under the
    crest at z = 0 Wheeler gives a w e^{-k a} = 1.8044 m/s."""
    field = regular_wave(6.0, 9.0)
    aw = 3.0 * 2 * math.pi / 9.0
    k = (2 * math.pi / 9.0) ** 2 / G
    p = np.array([[0.0, 0.0, 3.0], [0.0, 0.0, 0.0]])
    u_n = stretched_kinematics(field, p, 0.0, "none")[0][:, 0]
    u_e = stretched_kinematics(field, p, 0.0, "extrapolation")[0][:, 0]
    u_w = stretched_kinematics(field, p, 0.0, "wheeler")[0][:, 0]
    assert u_n[0] == pytest.approx(aw, rel=1e-13) and u_w[0] == pytest.approx(aw, rel=1e-13)
    assert u_e[0] == pytest.approx(aw * (1 + 3.0 * k), rel=1e-13)
    assert u_e[0] == pytest.approx(2.4066, abs=1e-4)
    assert u_w[1] == pytest.approx(aw * math.exp(-3.0 * k), rel=1e-13)
    assert u_w[1] == pytest.approx(1.8044, abs=1e-4)


def oracle_sum(field, p, t, method):
    """numpy reading: total eta, then every component at the same stretched z."""
    a, w, k = field.amplitude, field.omega, field.k
    cb, sb = np.cos(field.direction), np.sin(field.direction)
    h = field.depth
    out_v, out_a = [], []
    for x, y, z in p:
        th = k * (x * cb + y * sb) - w * t + field.phase
        eta = float(np.sum(a * np.cos(th)))
        zc = min(z, eta)
        if method == "none":
            ze = min(z, 0.0)
        elif method == "wheeler":
            ze = (zc - eta) / (1 + eta / h)
        else:
            ze = zc
        if method == "vertical" and ze > 0:
            C = 1 / np.tanh(k * h) + k * ze
            S = 1 + k * ze / np.tanh(k * h)
        else:
            C = np.cosh(k * (ze + h)) / np.sinh(k * h)
            S = np.sinh(k * (ze + h)) / np.sinh(k * h)
        uh = a * w * C * np.cos(th)
        ah = a * w * w * C * np.sin(th)
        out_v.append([np.sum(uh * cb), np.sum(uh * sb), np.sum(a * w * S * np.sin(th))])
        out_a.append([np.sum(ah * cb), np.sum(ah * sb), -np.sum(a * w * w * S * np.cos(th))])
    return np.array(out_v), np.array(out_a)


@pytest.mark.parametrize("method", ["none", "vertical", "wheeler"])
def test_jonswap_sum_matches_numpy_reading(method):
    field = irregular_wave(4.0, 10.0, gamma=3.3, direction=0.2, depth=120.0,
                           n_components=60, seed=3)
    rng = np.random.default_rng(7)
    p = np.column_stack([rng.uniform(-50, 50, 40), rng.uniform(-20, 20, 40),
                         rng.uniform(-6, 4, 40)])
    for t in (0.0, 13.7):
        vel, acc, _ = stretched_kinematics(field, p, t, method)
        ov, oa = oracle_sum(field, p, t, method)
        # cosh/sinh against the kernel's exponential form: a few ulp of the largest term
        np.testing.assert_allclose(vel, ov, rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(acc, oa, rtol=1e-11, atol=1e-12)


def test_none_is_todays_kinematics():
    field = irregular_wave(3.0, 8.0, depth=200.0, n_components=40, seed=1)
    rng = np.random.default_rng(2)
    p = np.column_stack([rng.uniform(-50, 50, 30), np.zeros(30), rng.uniform(-20, 5, 30)])
    vel, acc, _ = stretched_kinematics(field, p, 4.2, "none")
    v0, a0 = field.kinematics(p, 4.2)
    assert_close_ulps(vel, v0)
    assert_close_ulps(acc, a0)


def test_wheeler_keeps_the_seabed_and_maps_the_surface_to_z0():
    field = regular_wave(8.0, 12.0, depth=40.0, phase=0.4)
    for t in np.linspace(0.0, 12.0, 7):
        eta = float(field.elevation([0.0, 0.0], t)[0])
        v_s, a_s, _ = stretched_kinematics(field, [[0.0, 0.0, eta]], t, "wheeler")
        v_0, a_0 = field.kinematics([[0.0, 0.0, 0.0]], t)
        np.testing.assert_allclose(v_s, v_0, rtol=1e-12, atol=1e-14)
        v_b, _, _ = stretched_kinematics(field, [[0.0, 0.0, -40.0]], t, "wheeler")
        v_b0, _ = field.kinematics([[0.0, 0.0, -40.0]], t)
        np.testing.assert_allclose(v_b, v_b0, rtol=1e-12, atol=1e-14)
        # above the surface: the surface value (continuous for wet-proportion weighting)
        v_up, _, _ = stretched_kinematics(field, [[0.0, 0.0, eta + 2.0]], t, "wheeler")
        np.testing.assert_allclose(v_up, v_s, rtol=0, atol=0)


def test_extrapolation_is_c1_at_mean_water_level():
    field = regular_wave(6.0, 10.0, depth=60.0)
    t = 0.3  # near the crest: eta > 0
    e = 1e-6
    v_p = stretched_kinematics(field, [[0.0, 0.0, e]], t, "extrapolation")[0][0, 0]
    v_0 = stretched_kinematics(field, [[0.0, 0.0, 0.0]], t, "extrapolation")[0][0, 0]
    v_m = stretched_kinematics(field, [[0.0, 0.0, -e]], t, "extrapolation")[0][0, 0]
    assert (v_p - v_0) / e == pytest.approx((v_0 - v_m) / e, rel=1e-4)


def test_unknown_method_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown stretching 'linear'; expected one of "
                                         "none, vertical, wheeler"):
        stretching_code("linear")


def test_vertical_is_linear_extrapolation():
    """Issue 12's "vertical" is linear extrapolation (code 1); DNV's name "extrapolation"
    is accepted for it."""
    assert stretching_code("vertical") == stretching_code("extrapolation") == 1
