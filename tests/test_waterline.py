"""The wetted-part kernels of pipeline_fmu.waterline against pure-numpy/scipy readings.

The oracle here integrates p(s) phi(h(s)) with scipy.integrate.quad (adaptive, told the
band edges), phi being the section wet proportion as the module docstring defines it, and
differentiates by central differences; it shares no code with the kernels' piecewise
Gauss rule. Smoothness is shown numerically: the derivative of a rod's nodal loads has no
jump when the waterline crosses a node (the largest change between neighbouring samples
halves with the sample spacing), where an exact split at the crossing jumps.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from pipeline_fmu.waterline import (NQ_MAX, node_surface_heights, quadrature_scratch,
                                    spread_wetted_damping, wetted_added_mass,
                                    section_wet_fraction, spread_wetted_load, surface_height,
                                    waterline_crossing, wetted_hermite_weights,
                                    wetted_length, wetted_mass_integrals, wetted_quadrature)
from pipeline_fmu.waves import WaveField, regular_wave

NO_WAVES = (np.zeros(0),) * 6


def wave_arrays(field: WaveField):
    return (field.amplitude, field.omega, field.k, np.cos(field.direction),
            np.sin(field.direction), field.phase)


# ---------------------------------------------------------------------- numpy oracle
def phi_np(h, delta):
    """Section wet proportion: 1 below -delta, 0 above +delta, cubic smoothstep between."""
    x = np.clip(np.asarray(h, float) / delta, -1.0, 1.0)
    return 0.5 - 0.75 * x + 0.25 * x**3


def shapes_np(s):
    s = np.asarray(s, float)
    return np.array([1 - 3 * s**2 + 2 * s**3, s * (1 - s) ** 2, 3 * s**2 - 2 * s**3,
                     -(s**2) * (1 - s)])


def oracle_integral(p, hi, hj, delta):
    """int_0^1 p(s) phi(hi + (hj - hi) s) ds by adaptive quadrature split at the band edges."""
    pts = []
    if hj != hi:
        for e in (-delta, delta):
            s = (e - hi) / (hj - hi)
            if 0.0 < s < 1.0:
                pts.append(s)
    val, _ = quad(lambda s: p(s) * phi_np(hi + (hj - hi) * s, delta), 0.0, 1.0,
                  points=pts or None, epsabs=1e-15, epsrel=1e-13, limit=200)
    return val


def oracle_weights(hi, hj, delta):
    W = np.array([oracle_integral(lambda s, m=m: shapes_np(s)[m], hi, hj, delta)
                  for m in range(4)])
    eps = 1e-6
    dWi = (np.array([oracle_integral(lambda s, m=m: shapes_np(s)[m], hi + eps, hj, delta)
                     for m in range(4)]) -
           np.array([oracle_integral(lambda s, m=m: shapes_np(s)[m], hi - eps, hj, delta)
                     for m in range(4)])) / (2 * eps)
    dWj = (np.array([oracle_integral(lambda s, m=m: shapes_np(s)[m], hi, hj + eps, delta)
                     for m in range(4)]) -
           np.array([oracle_integral(lambda s, m=m: shapes_np(s)[m], hi, hj - eps, delta)
                     for m in range(4)])) / (2 * eps)
    return W, dWi, dWj


def kernel_weights(hi, hj, delta):
    qs, qw, qv = quadrature_scratch()
    W, dWi, dWj = np.zeros(4), np.zeros(4), np.zeros(4)
    f, sc = wetted_hermite_weights(hi, hj, delta, qs, qw, qv, W, dWi, dWj)
    return W, dWi, dWj, f, sc


# ---------------------------------------------------------------------- section
def test_section_wet_fraction_is_c1_and_antisymmetric():
    delta = 0.2
    for h in np.linspace(-0.3, 0.3, 61):
        ph, dph = section_wet_fraction(h, delta)
        assert ph == pytest.approx(float(phi_np(h, delta)), abs=1e-15)
        ph2, _ = section_wet_fraction(-h, delta)
        assert ph + ph2 == pytest.approx(1.0, abs=1e-15)
        e = 1e-7
        fd = (section_wet_fraction(h + e, delta)[0]
              - section_wet_fraction(h - e, delta)[0]) / (2 * e)
        # central differences, measured: 6.7e-10 off the band edges; on an edge, where
        # phi'' jumps, the difference itself errs by e phi''-jump / 4 (measured 9.4e-7)
        on_edge = abs(abs(h) - delta) < 1e-9
        assert dph == pytest.approx(fd, abs=1e-5 if on_edge else 1e-8)
    # derivative continuous at the band edges (C1)
    assert section_wet_fraction(delta * (1 - 1e-12), delta)[1] == pytest.approx(0.0, abs=1e-9)
    assert section_wet_fraction(-delta * (1 - 1e-12), delta)[1] == pytest.approx(0.0, abs=1e-9)


# ---------------------------------------------------------------------- body weights
CASES = [(-3.0, -1.0), (1.0, 2.0), (-1.0, 1.0), (-0.05, 0.1), (0.3, -0.7), (0.0, 0.0),
         (-0.1, -0.1), (0.12, 0.12), (-0.2, 0.2), (-0.25, 0.15), (0.05, 0.051),
         (-4.0, 0.19), (2.0, -0.19), (1e-14, -1e-14)]


@pytest.mark.parametrize("hi,hj", CASES)
def test_hermite_weights_match_oracle(hi, hj):
    delta = 0.2
    W, dWi, dWj, f, sc = kernel_weights(hi, hj, delta)
    Wo, dWio, dWjo = oracle_weights(hi, hj, delta)
    np.testing.assert_allclose(W, Wo, rtol=0, atol=1e-13)
    # central differences of the oracle: truncation ~ eps^2 phi''' ~ 1e-9
    np.testing.assert_allclose(dWi, dWio, rtol=0, atol=2e-7)
    np.testing.assert_allclose(dWj, dWjo, rtol=0, atol=2e-7)
    fo = oracle_integral(lambda s: 1.0 + 0 * s, hi, hj, delta)
    assert f == pytest.approx(fo, abs=1e-13)
    assert f == pytest.approx(W[0] + W[2], abs=1e-15)
    if fo > 1e-9:
        sco = oracle_integral(lambda s: s, hi, hj, delta) / fo
        assert sc == pytest.approx(sco, abs=1e-11)


def test_fully_wet_and_dry_limits():
    W, dWi, dWj, f, sc = kernel_weights(-2.0, -1.0, 0.2)
    np.testing.assert_allclose(W, [0.5, 1 / 12, 0.5, -1 / 12], rtol=0, atol=1e-15)
    assert np.all(dWi == 0.0) and np.all(dWj == 0.0) and f == pytest.approx(1.0, abs=1e-15)
    W, dWi, dWj, f, sc = kernel_weights(1.0, 2.0, 0.2)
    assert np.all(W == 0.0) and f == 0.0


def test_quadrature_is_exact_to_degree_six():
    qs, qw, qv = quadrature_scratch()
    for hi, hj in [(-1.0, 1.0), (-0.1, 0.15), (0.5, -3.0)]:
        n = wetted_quadrature(hi, hj, 0.2, qs, qw, qv)
        assert n <= NQ_MAX
        for deg in range(7):
            val = float(np.sum(qw[:n] * qs[:n] ** deg))
            assert val == pytest.approx(oracle_integral(lambda s: s**deg, hi, hj, 0.2),
                                        abs=2e-15)


def test_mass_integrals_match_consistent_mass_and_oracle():
    qs, qw, qv = quadrature_scratch()
    Hm, Am = np.zeros((4, 4)), np.zeros((2, 2))
    f = wetted_mass_integrals(-3.0, -2.0, 0.2, qs, qw, qv, Hm, Am)
    full = np.array([[13 / 35, 11 / 210, 9 / 70, -13 / 420],
                     [11 / 210, 1 / 105, 13 / 420, -1 / 140],
                     [9 / 70, 13 / 420, 13 / 35, -11 / 210],
                     [-13 / 420, -1 / 140, -11 / 210, 1 / 105]])
    np.testing.assert_allclose(Hm, full, rtol=0, atol=1e-15)
    np.testing.assert_allclose(Am, [[1 / 3, 1 / 6], [1 / 6, 1 / 3]], rtol=0, atol=1e-15)
    assert f == pytest.approx(1.0, abs=1e-15)
    hi, hj = -0.6, 0.9
    wetted_mass_integrals(hi, hj, 0.2, qs, qw, qv, Hm, Am)
    for a in range(4):
        for b in range(4):
            o = oracle_integral(lambda s: shapes_np(s)[a] * shapes_np(s)[b], hi, hj, 0.2)
            assert Hm[a, b] == pytest.approx(o, abs=1e-14)
    lin = lambda s: np.array([1 - s, s])  # noqa: E731
    for a in range(2):
        for b in range(2):
            o = oracle_integral(lambda s: lin(s)[a] * lin(s)[b], hi, hj, 0.2)
            assert Am[a, b] == pytest.approx(o, abs=1e-14)


# ---------------------------------------------------------------------- a vertical rod
def rod_nodes(n_bodies, length, top_z):
    z = top_z - np.linspace(0.0, length, n_bodies + 1)
    r = np.zeros((n_bodies + 1, 3))
    r[:, 2] = z
    return r


def test_vertical_rod_wetted_length_is_exact_for_every_body_count():
    """Straight rod, calm water: sum L_k f_k is the immersed length to rounding, whatever
    the number of bodies and wherever the waterline sits relative to the nodes (the band
    lies inside the rod)."""
    length, delta = 20.0, 0.15
    qs, qw, qv = quadrature_scratch()
    h = np.zeros(41)
    gh = np.zeros((41, 3))
    for n_b in (1, 3, 7, 40):
        for top in np.linspace(1.0, 18.5, 71):
            r = rod_nodes(n_b, length, top)
            hh = np.zeros(n_b + 1)
            gg = np.zeros((n_b + 1, 3))
            wl = wetted_length(r, np.full(n_b, length / n_b), np.full(n_b, delta), 0.0,
                               *NO_WAVES, hh, gg, qs, qw, qv)
            assert wl == pytest.approx(length - top, abs=2e-13 * length)
    del h, gh


def kinked_line(top_z):
    """Two 5 m bodies at 45 deg, then two 5 m vertical bodies: the slope changes at node 2,
    which is at the surface for top_z = 10 sin(45 deg) = 7.0711 m."""
    c = math.sqrt(0.5)
    r = np.zeros((5, 3))
    r[1] = [5 * c, 0.0, -5 * c]
    r[2] = [10 * c, 0.0, -10 * c]
    r[3] = [10 * c, 0.0, -10 * c - 5.0]
    r[4] = [10 * c, 0.0, -10 * c - 10.0]
    r[:, 2] += top_z
    return r


def rod_nodal_buoyancy(r, delta, b=1.0):
    """Vertical nodal forces (N+1,) of a buoyancy b per wetted length and their derivative
    by a rigid vertical shift of the line, from the kernels."""
    n = r.shape[0]
    F = np.zeros(n)
    dF = np.zeros(n)
    L = np.linalg.norm(np.diff(r, axis=0), axis=1)
    for k in range(n - 1):
        W, dWi, dWj, f, _ = kernel_weights(r[k, 2], r[k + 1, 2], delta)
        F[k] += b * L[k] * W[0]
        F[k + 1] += b * L[k] * W[2]
        dF[k] += b * L[k] * (dWi[0] + dWj[0])  # dh/dzeta = 1 at both nodes
        dF[k + 1] += b * L[k] * (dWi[2] + dWj[2])
    return F, dF


def sharp_split_nodal(r, b=1.0):
    """Exact split at the crossing (the model the kernels smooth), Hermite force shapes
    N1 = 1 - 3s^2 + 2s^3, N3 = 3s^2 - 2s^3 integrated in closed form."""
    n = r.shape[0]
    F = np.zeros(n)
    for k in range(n - 1):
        zi, zj = r[k, 2], r[k + 1, 2]
        L = float(np.linalg.norm(r[k + 1] - r[k]))
        lo, hi = min(zi, zj), max(zi, zj)
        wet_top = min(hi, 0.0)
        if wet_top <= lo:
            continue
        # wetted interval in s (0 at node k): z = zi + (zj - zi) s
        s_a, s_b = sorted([(lo - zi) / (zj - zi), (wet_top - zi) / (zj - zi)])
        i1 = lambda s: s - s**3 + s**4 / 2  # noqa: E731
        i3 = lambda s: s**3 - s**4 / 2  # noqa: E731
        F[k] += b * L * (i1(s_b) - i1(s_a))
        F[k + 1] += b * L * (i3(s_b) - i3(s_a))
    return F


def test_loads_derivative_has_no_jump_when_the_waterline_crosses_a_node():
    """Move a line whose slope changes at a node (45 deg above it, vertical below) up
    through the surface. The exact split at the crossing gives a total buoyancy whose
    derivative jumps from sqrt(2) b to b when the node crosses (the wetted length grows at
    1/sin(inclination)). With the kernels every nodal force's derivative matches central
    differences, and its largest change between neighbouring samples halves when the
    spacing halves: no jump (C1); the total moves from sqrt(2) b to b across the band."""
    delta = 0.15
    zc = 10 * math.sqrt(0.5)
    e = 1e-6
    tot = lambda top: sharp_split_nodal(kinked_line(top)).sum()  # noqa: E731
    d_below = (tot(zc - e) - tot(zc - 3 * e)) / (2 * e)
    d_above = (tot(zc + 3 * e) - tot(zc + e)) / (2 * e)
    assert d_below == pytest.approx(-math.sqrt(2.0), abs=1e-6)  # node still wet: 45 deg
    assert d_above == pytest.approx(-1.0, abs=1e-6)
    jumps = []
    for step in (2e-3, 1e-3, 5e-4):
        tops = np.arange(zc - 0.4, zc + 0.4, step)
        dFs = []
        for i, top in enumerate(tops):
            F, dF = rod_nodal_buoyancy(kinked_line(top), delta)
            dFs.append(dF)
            if i % 50 == 0:
                Fp, _ = rod_nodal_buoyancy(kinked_line(top + e), delta)
                Fm, _ = rod_nodal_buoyancy(kinked_line(top - e), delta)
                np.testing.assert_allclose(dF, (Fp - Fm) / (2 * e), rtol=0, atol=1e-7)
        dFs = np.array(dFs)
        jumps.append(float(np.max(np.abs(np.diff(dFs, axis=0)))))
        tot_d = dFs.sum(axis=1)
        assert tot_d[0] == pytest.approx(-math.sqrt(2.0), abs=1e-12)
        assert tot_d[-1] == pytest.approx(-1.0, abs=1e-12)
    # Lipschitz derivative: the largest sample-to-sample change is proportional to the step
    assert jumps[0] / jumps[1] == pytest.approx(2.0, rel=0.05)
    assert jumps[1] / jumps[2] == pytest.approx(2.0, rel=0.05)
    assert jumps[2] < 0.01 * (math.sqrt(2.0) - 1.0) * 10


def test_smooth_and_sharp_agree_away_from_the_band():
    """Where no band edge is near a node the kernels' total equals the exact split's (to
    rounding) and the nodal shares differ only by the band's redistribution."""
    for top in (3.0, 5.5, 9.0, 12.0):
        F_s, _ = rod_nodal_buoyancy(kinked_line(top), 0.15)
        F_x = sharp_split_nodal(kinked_line(top))
        assert F_s.sum() == pytest.approx(F_x.sum(), abs=1e-12)
        # the band moves b delta^2/10 p'(s*)/h'^2 between the two nodes of the crossing
        # body (measured at most 1.3e-3 of the 5 N total per body here)
        np.testing.assert_allclose(F_s, F_x, rtol=0, atol=1.5e-2)


# ---------------------------------------------------------------------- spread + tangent
def oracle_spread(ri, rj, qL_fun, delta, waves):
    """Q (12) by the oracle weights: [W0 qL, W1 d x qL, W2 qL, W3 d x qL]."""
    d = rj - ri
    hi = ri[2] - float(waves.elevation(ri, 0.7)[0])
    hj = rj[2] - float(waves.elevation(rj, 0.7)[0])
    W = np.array([oracle_integral(lambda s, m=m: shapes_np(s)[m], hi, hj, delta)
                  for m in range(4)])
    qL = qL_fun(d)
    c = np.cross(d, qL)
    return np.concatenate([W[0] * qL, W[1] * c, W[2] * qL, W[3] * c])


@pytest.mark.parametrize("zi,zj", [(0.9, -2.0), (-0.05, 0.1), (-3.0, -1.0), (0.3, -0.2)])
def test_spread_wetted_load_tangent_matches_finite_differences(zi, zj):
    waves = regular_wave(2.0, 9.0, direction=0.3)
    wa = wave_arrays(waves)
    delta = 0.25
    B = np.array([[0.3, -0.1, 0.2], [0.05, 0.4, -0.3], [0.1, 0.2, 0.5]]) * 100.0
    q0 = np.array([0.0, 0.0, 800.0])

    def qL_fun(d):  # a load depending on the chord (drag-like) plus a dead part
        return q0 * np.linalg.norm(d) + B @ d

    ri = np.array([1.0, 2.0, zi])
    rj = np.array([4.0, 1.5, zj])
    t = 0.7
    gi, gj = np.zeros(3), np.zeros(3)
    hi = surface_height(*ri, t, *wa, gi)
    hj = surface_height(*rj, t, *wa, gj)
    W, dWi, dWj, _, _ = kernel_weights(hi, hj, delta)
    d = rj - ri
    ell = np.linalg.norm(d)
    Jd = np.outer(q0, d / ell) + B
    Q = np.zeros(12)
    K = np.zeros((12, 12))
    spread_wetted_load(d, qL_fun(d), Jd, W, dWi, dWj, gi, gj, True, Q, K)
    np.testing.assert_allclose(Q, oracle_spread(ri, rj, qL_fun, delta, waves), rtol=0,
                               atol=1e-9 * np.abs(Q).max())
    eps = 1e-6
    for col, (node, c) in enumerate([(0, 0), (0, 1), (0, 2)] + [(1, 0), (1, 1), (1, 2)]):
        rp = [ri.copy(), rj.copy()]
        rm = [ri.copy(), rj.copy()]
        rp[node][c] += eps
        rm[node][c] -= eps
        fd = -(oracle_spread(*rp, qL_fun, delta, waves)
               - oracle_spread(*rm, qL_fun, delta, waves)) / (2 * eps)
        kcol = K[:, 6 * node + c]
        np.testing.assert_allclose(kcol, fd, rtol=0, atol=1e-5 * max(1.0, np.abs(fd).max()))
    # rotation columns untouched (the loads do not depend on the node rotations)
    assert np.all(K[:, 3:6] == 0.0) and np.all(K[:, 9:12] == 0.0)


# ---------------------------------------------------------------------- surface, outputs
def test_surface_height_and_gradient_match_wavefield():
    waves = regular_wave(3.0, 11.0, direction=0.4, depth=80.0, phase=0.3)
    wa = wave_arrays(waves)
    g = np.zeros(3)
    for p in ([0.0, 0.0, 1.0], [12.0, -7.0, -2.0], [40.0, 3.0, 0.5]):
        p = np.array(p)
        h = surface_height(*p, 2.3, *wa, g)
        assert h == pytest.approx(p[2] - waves.elevation(p, 2.3)[0], abs=1e-13)
        e = 1e-5
        for c in range(2):
            dp = np.zeros(3)
            dp[c] = e
            fd = -(waves.elevation(p + dp, 2.3)[0] - waves.elevation(p - dp, 2.3)[0]) / (2 * e)
            assert g[c] == pytest.approx(fd, abs=1e-8)
        assert g[2] == 1.0
    r = np.array([[0.0, 0.0, 3.0], [5.0, 1.0, -1.0], [9.0, 2.0, -4.0]])
    h = np.zeros(3)
    gh = np.zeros((3, 3))
    node_surface_heights(r, 2.3, *wa, h, gh)
    np.testing.assert_allclose(h, r[:, 2] - waves.elevation(r, 2.3), rtol=0, atol=1e-13)


def test_waterline_crossing_calm_and_in_waves():
    # inclined straight line from (0, 0, 14) down at 30 deg below horizontal, 10 bodies of 6 m
    n = 10
    s = np.linspace(0.0, 60.0, n + 1)
    tdir = np.array([math.cos(math.radians(30)), 0.0, -math.sin(math.radians(30))])
    r = np.array([0.0, 0.0, 14.0]) + s[:, None] * tdir
    pos = np.zeros(3)
    g = np.zeros(3)
    k, arc = waterline_crossing(r, s, 0.0, *NO_WAVES, pos, g)
    assert arc == pytest.approx(28.0, abs=1e-12) and k == 4  # z = 14 - s/2 = 0 at s = 28
    np.testing.assert_allclose(pos, r[0] + 28.0 * tdir, atol=1e-12)
    waves = regular_wave(4.0, 8.0, direction=0.0)
    wa = wave_arrays(waves)
    for t in np.linspace(0.0, 8.0, 9):
        k, arc = waterline_crossing(r, s, t, *wa, pos, g)
        assert k >= 0
        assert pos[2] == pytest.approx(waves.elevation(pos, t)[0], abs=1e-10)
        np.testing.assert_allclose(pos, r[0] + arc * tdir, atol=1e-9)
    # a line entirely above the water does not cross
    k, arc = waterline_crossing(r + [0, 0, 100.0], s, 0.0, *NO_WAVES, pos, g)
    assert k == -1 and math.isnan(arc)


def test_wetted_length_of_an_inclined_line_in_calm_water():
    n = 12
    s = np.linspace(0.0, 60.0, n + 1)
    tdir = np.array([math.cos(0.4), 0.0, -math.sin(0.4)])
    r = np.array([0.0, 0.0, 7.0]) + s[:, None] * tdir
    qs, qw, qv = quadrature_scratch()
    wl = wetted_length(r, np.diff(s), np.full(n, 0.2), 0.0, *NO_WAVES, np.zeros(n + 1),
                       np.zeros((n + 1, 3)), qs, qw, qv)
    assert wl == pytest.approx(60.0 - 7.0 / math.sin(0.4), abs=1e-12)


# ---------------------------------------------------------------------- added mass, damping
def undeformed_shapes_np(s, L):
    """Ls (3,12): displacement at s of the undeformed straight body (frame x along the
    chord) for [du_i, dth_i, du_j, dth_j], derived for the test from the floating frame
    (x = r_i + R_i (s L e1 + Psi q_e)): Hermite transverse, linear axial."""
    N1, N2 = 1 - 3 * s**2 + 2 * s**3, L * s * (1 - s) ** 2
    N3, N4 = 3 * s**2 - 2 * s**3, -L * s**2 * (1 - s)
    Ls = np.zeros((3, 12))
    Ls[0, 0], Ls[0, 6] = 1 - s, s
    Ls[1, 1], Ls[1, 5], Ls[1, 7], Ls[1, 11] = N1, N2, N3, N4
    Ls[2, 2], Ls[2, 4], Ls[2, 8], Ls[2, 10] = N1, -N2, N3, -N4
    return Ls


def test_wetted_added_mass_all_wet_is_the_reference_mass():
    from pipeline_fmu.inertia import reference_mass

    qs, qw, qv = quadrature_scratch()
    Hm, Am = np.zeros((4, 4)), np.zeros((2, 2))
    wetted_mass_integrals(-5.0, -3.0, 0.2, qs, qw, qv, Hm, Am)
    for L, ma in ((7.3, 120.0), (18.35, 61.5)):
        M = np.zeros((12, 12))
        wetted_added_mass(L, ma, 0.0, Hm, Am, M)
        ref = reference_mass(L, 0.0, ma)
        np.testing.assert_allclose(M, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
        # the axial part: reference_mass(L, m, -m) is the structural mass on x only
        Mx = np.zeros((12, 12))
        wetted_added_mass(L, 0.0, 40.0, Hm, Am, Mx)
        refx = reference_mass(L, 40.0, -40.0)
        np.testing.assert_allclose(Mx, refx, rtol=0, atol=1e-12 * np.abs(refx).max())


def test_wetted_added_mass_partly_wet_matches_oracle():
    L, ma, max_ = 6.0, 80.0, 25.0
    qs, qw, qv = quadrature_scratch()
    Hm, Am = np.zeros((4, 4)), np.zeros((2, 2))
    hi, hj = -2.5, 1.7
    wetted_mass_integrals(hi, hj, 0.2, qs, qw, qv, Hm, Am)
    M = np.zeros((12, 12))
    wetted_added_mass(L, ma, max_, Hm, Am, M)
    Mg = np.diag([max_, ma, ma])
    oracle = np.zeros((12, 12))
    for a in range(12):
        for b in range(a, 12):
            val = oracle_integral(lambda s: L * (undeformed_shapes_np(s, L).T @ Mg
                                                 @ undeformed_shapes_np(s, L))[a, b],
                                  hi, hj, 0.2)
            oracle[a, b] = oracle[b, a] = val
    np.testing.assert_allclose(M, oracle, rtol=0, atol=1e-12 * np.abs(oracle).max())


def test_spread_wetted_damping_matches_finite_differences():
    d = np.array([3.0, -1.0, -4.0])
    W, _, _, f, sc = kernel_weights(0.8, -3.2, 0.25)
    B = np.array([[2.0, 0.3, -0.1], [0.3, 1.5, 0.2], [-0.1, 0.2, 3.0]])
    u = np.array([0.4, 0.1, -0.2])

    def Q_of(vi, vj):
        vrel = u - ((1 - sc) * vi + sc * vj)
        qL = B @ vrel * np.linalg.norm(vrel)  # quadratic drag-like
        c = np.cross(d, qL)
        return np.concatenate([W[0] * qL, W[1] * c, W[2] * qL, W[3] * c])

    vi, vj = np.array([0.1, 0.0, 0.3]), np.array([-0.2, 0.1, 0.0])
    vrel = u - ((1 - sc) * vi + sc * vj)
    n = np.linalg.norm(vrel)
    Jv = B * n + np.outer(B @ vrel, vrel / n)
    C = np.zeros((12, 12))
    spread_wetted_damping(d, Jv, W, sc, C)
    e = 1e-7
    for node in range(2):
        for c in range(3):
            p = [vi.copy(), vj.copy()]
            m = [vi.copy(), vj.copy()]
            p[node][c] += e
            m[node][c] -= e
            fd = -(Q_of(*p) - Q_of(*m)) / (2 * e)
            np.testing.assert_allclose(C[:, 6 * node + c], fd, rtol=0, atol=1e-7)
