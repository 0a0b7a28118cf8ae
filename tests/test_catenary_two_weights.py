"""The two-weight catenary (pipeline_fmu.catenary_two_weights) against an independently
solved boundary value problem and against the closed form of a riser hang-off lifted out
of the water.

The BVP is the extensible cable written from first principles and solved by
scipy.integrate.solve_bvp, with the waterline arc length as an unknown parameter: the dry
and the wet part are each mapped onto tau in [0, 1], joined by continuity of x, z and V
(H is a parameter), the dry part ending on the surface. It shares nothing with the closed
forms but the physics; its start is a straight line.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_bvp

from pipeline_fmu.catenary import solve_catenary
from pipeline_fmu.catenary_two_weights import segment, solve_two_weight_catenary

G = 9.81
# the bundled riser, models/scr_1000m.toml: 10 3/4 in x 20.6 mm steel, empty
D, T_WALL = 0.2731, 0.0206
A_STEEL = math.pi / 4 * (D**2 - (D - 2 * T_WALL) ** 2)
MASS = 7850.0 * A_STEEL
EA_RISER = 207e9 * A_STEEL
W_DRY = MASS * G
W_SUB = (MASS - 1025.0 * math.pi * D**2 / 4) * G


def cable_rhs(w, H, c, y, scale):
    x, z, V = y
    T = np.sqrt(H * H + V * V)
    f = 1.0 + c * T
    return np.vstack([scale * H / T * f, -scale * V / T * f, -scale * w * np.ones_like(V)])


def bvp_two_weight(top_z, X, Zb, L, w_dry, w_sub, EA, z_s=0.0, touchdown=False,
                   guess_H=1.0, guess_sa=None, guess_st=None):
    """Solve the two-part cable as a BVP in nondimensional form (lengths / L, forces /
    (|w| L)). Returns (H, s_a, s_t or None, callable s -> (x, z, T))."""
    Fr = max(abs(w_sub), w_dry) * L
    wd, ws = w_dry * L / Fr, w_sub * L / Fr
    c = 0.0 if math.isinf(EA) else Fr / EA
    zt, zb, zs, Xn = top_z / L, Zb / L, z_s / L, X / L
    tau = np.linspace(0.0, 1.0, 201)
    sa0 = (guess_sa or 0.1 * L) / L
    st0 = (guess_st or L) / L

    def fun(t, y, p):
        H, sa = p[0], p[1]
        st = p[2] if touchdown else 1.0
        return np.vstack([cable_rhs(wd, H, c, y[0:3], sa),
                          cable_rhs(ws, H, c, y[3:6], st - sa)])

    def bc(ya, yb, p):
        H, sa = p[0], p[1]
        out = [ya[0], ya[1] - zt, yb[1] - zs, ya[3] - yb[0], ya[4] - yb[1], ya[5] - yb[2]]
        if touchdown:
            st = p[2]
            out += [yb[4] - zb, yb[5], yb[3] + (1.0 - st) * (1.0 + c * H) - Xn]
        else:
            out += [yb[3] - Xn, yb[4] - zb]
        return np.array(out)

    # start: straight lines top -> surface -> bottom (or the guessed touchdown point)
    x_end = Xn - (1.0 - st0) if touchdown else Xn
    x_wl = x_end * (zt - zs) / (zt - zb)
    y0 = np.zeros((6, tau.size))
    y0[0] = x_wl * tau
    y0[1] = zt + (zs - zt) * tau
    y0[2] = guess_H * (zt - zs) / max(x_wl, 1e-3) + 0.0 * tau
    y0[3] = x_wl + (x_end - x_wl) * tau
    y0[4] = zs + (zb - zs) * tau
    y0[5] = guess_H * (zs - zb) / max(x_end - x_wl, 1e-3) * (1.0 - tau if touchdown else 1.0)
    p0 = [guess_H, sa0] + ([st0] if touchdown else [])
    sol = solve_bvp(fun, bc, tau, y0, p=p0, tol=1e-10, max_nodes=200000)
    assert sol.success, sol.message
    H, sa = sol.p[0], sol.p[1]
    st = sol.p[2] if touchdown else 1.0

    def at(s):
        s = np.asarray(s, float) / L
        out = np.empty((3, s.size))
        dry = s <= sa
        y1 = sol.sol(s[dry] / sa)
        out[0, dry], out[1, dry] = y1[0], y1[1]
        out[2, dry] = np.hypot(H, y1[2])
        wet = ~dry
        sw = np.minimum(s[wet], st)
        y2 = sol.sol((sw - sa) / (st - sa))
        out[0, wet] = y2[3] + np.maximum(s[wet] - st, 0.0) * (1.0 + c * H)
        out[1, wet] = y2[4]
        out[2, wet] = np.hypot(H, y2[5])
        return out[0] * L, out[1] * L, out[2] * Fr

    return H * Fr, sa * L, (st * L if touchdown else None), at


def test_segment_is_exact_for_zero_and_either_sign_of_weight():
    s = np.linspace(0.0, 30.0, 7)
    c = 1e-7
    # w -> 0: a straight line along the start tangent
    u0, z0, T0, _ = segment(s, 3000.0, 4000.0, 0.0, c)
    np.testing.assert_allclose(u0, s * 0.6 * (1 + c * 5000.0), rtol=1e-14)
    np.testing.assert_allclose(z0, -s * 0.8 * (1 + c * 5000.0), rtol=1e-14)
    for w in (1e-9, -1e-9):
        u, z, _, _ = segment(s, 3000.0, 4000.0, w, c)
        np.testing.assert_allclose(u, u0, rtol=1e-11)
        np.testing.assert_allclose(z, z0, rtol=1e-11)
    # buoyant part against the ODE by a fine RK4-free check: finite differences of u, z
    for w in (250.0, -250.0):
        sd = np.linspace(0.0, 40.0, 40001)
        u, z, T, V = segment(sd, 3000.0, 4000.0, w, c)
        du = np.gradient(u, sd)
        dz = np.gradient(z, sd)
        np.testing.assert_allclose(du[1:-1], (3000.0 / T * (1 + c * T))[1:-1], atol=1e-8)
        np.testing.assert_allclose(dz[1:-1], (-V / T * (1 + c * T))[1:-1], atol=1e-8)


def test_riser_lifted_out_of_the_water_matches_the_bvp():
    top = np.array([0.0, 0.0, 5.0])
    bottom = np.array([-1200.0, 0.0, -1000.0])
    cat = solve_two_weight_catenary(top, bottom, 1835.0, W_DRY, W_SUB, EA_RISER,
                                    seabed_z=-1000.0)
    ref = solve_catenary(top, bottom, 1835.0, W_SUB, EA_RISER, seabed_z=-1000.0)
    Fr = W_DRY * 1835.0
    H, sa, st, at = bvp_two_weight(5.0, 1200.0, -1000.0, 1835.0, W_DRY, W_SUB, EA_RISER,
                                   touchdown=True, guess_H=ref.H / Fr, guess_sa=5.0,
                                   guess_st=ref.touchdown)
    # measured: H 2.4e-13 relative, dry length 4e-11 m, touchdown 1.3e-10 m, positions
    # 2.0e-10 m, tension 3.8e-13 relative (the BVP's tolerance 1e-10)
    assert cat.H == pytest.approx(H, rel=3e-12)
    assert cat.dry_length == pytest.approx(sa, abs=5e-10)
    assert cat.touchdown == pytest.approx(st, abs=2e-9)
    s = np.linspace(0.0, 1835.0, 367)
    st_cat = cat.evaluate(s)
    x, z, T = at(s)
    np.testing.assert_allclose(-st_cat.positions[:, 0], x, rtol=0, atol=2e-9)
    np.testing.assert_allclose(st_cat.positions[:, 2], z, rtol=0, atol=2e-9)
    np.testing.assert_allclose(st_cat.tension, T, rtol=4e-12)


def test_floating_hose_matches_the_bvp():
    """A buoyant hose (w_sub = -200 N/m, dry 400 N/m) from a hang-off 10 m above the water
    to an anchor 40 m below, 97 m long over a 94.3 m chord: a dry sag and a wet hog, one
    crossing. (With more than ~98 m the dry part would sag to the surface: the hose then
    floats along it, which a two-weight catenary does not describe.)"""
    top, bottom, L = np.array([0.0, 0.0, 10.0]), np.array([-80.0, 0.0, -40.0]), 97.0
    cat = solve_two_weight_catenary(top, bottom, L, 400.0, -200.0, 5e7)
    H, sa, _, at = bvp_two_weight(10.0, 80.0, -40.0, L, 400.0, -200.0, 5e7,
                                  guess_H=0.3, guess_sa=15.0)
    # measured: H 6e-14 relative, dry length 2.4e-13 m, positions 2e-13 m, tension 7e-14
    assert cat.H == pytest.approx(H, rel=1e-12)
    assert cat.dry_length == pytest.approx(sa, abs=3e-12)
    s = np.linspace(0.0, L, 98)
    st = cat.evaluate(s)
    x, z, T = at(s)
    np.testing.assert_allclose(-st.positions[:, 0], x, rtol=0, atol=3e-12)
    np.testing.assert_allclose(st.positions[:, 2], z, rtol=0, atol=3e-12)
    np.testing.assert_allclose(st.tension, T, rtol=1e-12)
    # the wet part hogs: its vertical force grows downwards (buoyancy)
    assert cat.V_waterline > 0.0 and st.tension[-1] > cat.waterline_tension


def test_riser_hang_off_lifted_5m_closed_form():
    """The issue's check. The bundled riser's hang-off lifted from z = 0 to z = +5 m:
    along a cable dT/dz = w / (1 + T/EA), so against the same lift with the submerged
    weight everywhere the top tension grows by the emerged metres' extra weight
    (w_dry - w_sub) 5 m / (1 + T/EA) plus the change of the horizontal tension H.
    Measured: 2946.08 N against (w_dry - w_sub) 5 = 2945.07 N; the difference is
    +1.76 N from H (the heavier top lifts 1.7 mm more line off the seabed: the
    "small geometry change", 0.06 %) and -0.75 N from the stretch (T/EA = 2.5e-4)."""
    bottom = np.array([-1200.0, 0.0, -1000.0])
    lifted = np.array([0.0, 0.0, 5.0])
    two = solve_two_weight_catenary(lifted, bottom, 1835.0, W_DRY, W_SUB, EA_RISER,
                                    seabed_z=-1000.0)
    one = solve_catenary(lifted, bottom, 1835.0, W_SUB, EA_RISER, seabed_z=-1000.0)
    dT = two.top_tension - one.top_tension
    closed = (W_DRY - W_SUB) * 5.0
    assert closed == pytest.approx(2945.07, abs=0.01)
    # the exact cable identity, with the small geometry change named
    refined = closed / (1.0 + two.top_tension / EA_RISER) + (two.H - one.H)
    assert dT == pytest.approx(refined, abs=0.01)  # measured 0.0009 N
    assert abs(two.H - one.H) < 1e-3 * closed  # measured 1.76 N = 6e-4
    assert dT == pytest.approx(closed, rel=2e-3)  # measured 3.4e-4
    # and at z_top = 0 the two-weight catenary is the one-weight one
    at0 = solve_two_weight_catenary([0.0, 0.0, 0.0], bottom, 1835.0, W_DRY, W_SUB,
                                    EA_RISER, seabed_z=-1000.0)
    ref0 = solve_catenary([0.0, 0.0, 0.0], bottom, 1835.0, W_SUB, EA_RISER,
                          seabed_z=-1000.0)
    assert at0.dry_length == 0.0
    assert at0.top_tension == pytest.approx(ref0.top_tension, rel=1e-12)
    # the top tension exceeds the waterline tension by the dry weight of the 5 m in air
    assert two.top_tension - two.waterline_tension == pytest.approx(
        W_DRY * 5.0 / (1.0 + two.top_tension / EA_RISER), rel=1e-5)


@pytest.mark.parametrize("kwargs, phrase", [
    (dict(top=[0, 0, -1.0]), "top end must be at or above the surface"),
    (dict(bottom=[0, 0, -1000.0]), "vertically aligned"),
    (dict(w_dry=-1.0), "w_dry must be positive"),
    (dict(length=float("nan")), "length must be positive"),
    (dict(length=3000.0), "slack on the seabed"),
])
def test_bad_input_is_a_clear_error(kwargs, phrase):
    args = dict(top=[0.0, 0.0, 5.0], bottom=[-1200.0, 0.0, -1000.0], length=1835.0,
                w_dry=W_DRY, w_sub=W_SUB, EA=EA_RISER, seabed_z=-1000.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=phrase):
        solve_two_weight_catenary(**args)
