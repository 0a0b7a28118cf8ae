"""The wetted part of a body that crosses the water surface, as compiled kernels.

Frame and units: global frame, z up, z = 0 at mean water level (MWL), SI units. The free
surface is z = eta(x, y, t), the elevation of the scene's Airy components (amplitude a_i,
angular frequency w_i, wavenumber k_i, direction cosines cos b_i, sin b_i, phase p_i, the
arrays of :class:`pipeline_fmu.waves.WaveField`; no components = calm water, eta = 0):

    eta = sum_i a_i cos(theta_i),  theta_i = k_i (x cos b_i + y sin b_i) - w_i t + p_i.

A point's **height above the surface** is h = z - eta(x, y, t) (negative = under water).

The wet proportion of a cross-section
-------------------------------------
A pipe of diameter D whose centreline is at height h is fully wet for h <= -D/2 and dry
for h >= D/2. Between, the section's wet proportion is the C1 cubic smoothstep

    phi(h) = 1/2 - 3 x / 4 + x^3 / 4,   x = h / delta,  delta = D/2  (half band),
    phi'(h) = -3 (1 - x^2) / (4 delta),

(phi = 1 below the band, 0 above; phi' = 0 at both band edges). It is antisymmetric,
phi(h) + phi(-h) = 1, so along a straight piece of line on which h is linear the band
neither adds nor removes wetted length: integral phi ds = exact wetted length of the sharp
cut whenever the band lies inside that piece. A horizontal pipe at h = 0 is half wet. For
a horizontal pipe it is within 0.039 of the exact circular-segment proportion
(acos(x) - x sqrt(1 - x^2)) / pi (largest difference, at x = +-0.53; docs/waterline.md);
for an inclined pipe the true transition is narrower (D/2 times the cosine of the
inclination), which this band smears without changing the integral.

The wetted integrals of a body
------------------------------
Body k joins nodes i = k and j = k + 1; s in [0, 1] runs along its chord. h is taken as
linear between the node heights h_i, h_j (exact in calm water; in waves the error is at
most a (k L)^2 / 8 for a body of length L, 5e-3 a for L = lambda / 30). For a polynomial
p(s) the kernels here give

    I[p]       = integral_0^1 p(s) phi(h(s)) ds,
    dI/dh_i    = integral_0^1 p(s) (1 - s) phi'(h(s)) ds,   dI/dh_j = ... s phi' ...

*exactly* (to rounding) for deg p <= 6: [0, 1] is cut at the band edges into a wet piece
(phi = 1: 4-point Gauss-Legendre, exact to degree 7), a band piece (p phi has degree <= 9:
5-point Gauss-Legendre) and a dry piece (nothing). :func:`wetted_quadrature` returns the
points s_g, the weights w_g for I and v_g for the derivatives (I = sum w_g p(s_g),
dI/dh_i = sum v_g (1 - s_g) p(s_g), dI/dh_j = sum v_g s_g p(s_g)).

Smoothness: phi is C1, so every I is a C1 function of (h_i, h_j), hence of the node
positions (h is smooth in them); the second derivative jumps where a band edge crosses a
point of the line. In particular nothing jumps, in the load or its tangent, when the
waterline crosses a node: the cut points move continuously and the integrand is
continuous across them. (A load that switches on a body's midpoint height jumps itself;
an exact split at the crossing is C0 only: its derivative jumps when a node crosses where
the line's slope or body length changes.)

What the loads need (see docs/waterline.md for the assembly):

* :func:`wetted_hermite_weights`: the four integrals of the Hermite interface shapes,
  W = [int N1 phi, int s(1-s)^2 phi, int N3 phi, -int s^2(1-s) phi] (all wet: [1/2, 1/12,
  1/2, -1/12], the weights of :func:`pipeline_fmu.loads.spread_body_load`), with their
  h-derivatives, the wetted fraction f = W0 + W2 and the wetted centroid;
* :func:`spread_wetted_load`: a uniform load per length given as qL (its total if the
  whole body were wet) to the 12 interface coordinates over the wetted part only, and its
  stiffness -dQ/dx including the terms through h (the waterline moving along the body);
* :func:`wetted_mass_integrals`: int H_a H_b phi ds of the Hermite shapes and
  int N_a N_b phi ds of the linear ones, and :func:`wetted_added_mass`: the body-frame
  added mass of the wetted part (normal and axial) from them;
* :func:`spread_wetted_damping`: the velocity derivative of a wetted load (drag) taken on
  the structure's velocity at the wetted centroid;
* :func:`surface_height` / :func:`node_surface_heights`: h and dh/dr at points or nodes;
* :func:`waterline_crossing` and :func:`wetted_length`: outputs of a line.

Everything writes into arrays the caller owns and allocates nothing.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .loads import current_at, line_load_body, morison_drag_to
from .stretching import stretched_kinematics_at
from .waves import water_kinematics_at

# Gauss-Legendre on [-1, 1]: 4 points (exact to degree 7), 5 points (to degree 9)
_X4, _W4 = np.polynomial.legendre.leggauss(4)
_X5, _W5 = np.polynomial.legendre.leggauss(5)
GL4_X = np.ascontiguousarray(_X4)
GL4_W = np.ascontiguousarray(_W4)
GL5_X = np.ascontiguousarray(_X5)
GL5_W = np.ascontiguousarray(_W5)

NQ_MAX = 9  # most points wetted_quadrature writes (4 wet + 5 band)

# the two transverse planes of a body (frame x along the chord): the coordinates of
# (displacement_i, slope_i, displacement_j, slope_j) among [u_i, th_i, u_j, th_j] and the
# signs of the slopes (y: v' = th_z; z: w' = -th_y)
_PLANE_DOF = np.array([[1, 5, 7, 11], [2, 4, 8, 10]])
_PLANE_SIGN = np.array([[1.0, 1.0, 1.0, 1.0], [1.0, -1.0, 1.0, -1.0]])


def quadrature_scratch() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Work arrays (s, w, v), each (NQ_MAX,), for the wetted kernels (allocate once)."""
    return np.zeros(NQ_MAX), np.zeros(NQ_MAX), np.zeros(NQ_MAX)


@njit(cache=True)
def section_wet_fraction(h: float, delta: float) -> tuple[float, float]:
    """Wet proportion phi of a section whose centreline is at height h [m] above the
    surface, and d phi / dh [1/m]: the C1 cubic smoothstep over |h| < delta (delta > 0,
    the half band, D/2 for a pipe of diameter D)."""
    if h <= -delta:
        return 1.0, 0.0
    if h >= delta:
        return 0.0, 0.0
    x = h / delta
    return 0.5 - 0.75 * x + 0.25 * x * x * x, -0.75 * (1.0 - x * x) / delta


@njit(cache=True)
def wetted_quadrature(hi: float, hj: float, delta: float, qs: np.ndarray, qw: np.ndarray,
                      qv: np.ndarray) -> int:
    """Quadrature of the wetted part of a body with node heights hi, hj [m] above the
    surface (h linear along the chord, half band ``delta`` > 0 [m]).

    Writes n <= NQ_MAX points qs[:n] in [0, 1] (chord parameter from node i), weights
    qw[:n] for int p phi ds and qv[:n] for int p phi' ds [1/m]; returns n. Exact for
    polynomials p of degree <= 6 (module docstring). A dry body gives n = 0."""
    dh = hj - hi
    if dh != 0.0:
        a = (-delta - hi) / dh
        b = (delta - hi) / dh
        if a > b:
            a, b = b, a
        p1 = min(max(a, 0.0), 1.0)
        p2 = min(max(b, 0.0), 1.0)
    else:
        p1 = 0.0
        p2 = 1.0
    n = 0
    for piece in range(3):
        if piece == 0:
            lo, hi_ = 0.0, p1
        elif piece == 1:
            lo, hi_ = p1, p2
        else:
            lo, hi_ = p2, 1.0
        if hi_ <= lo:
            continue
        half = 0.5 * (hi_ - lo)
        mid = 0.5 * (hi_ + lo)
        hm = hi + dh * mid
        if hm >= delta:
            continue  # dry piece
        if hm <= -delta:  # wet piece: phi = 1, phi' = 0
            for g in range(4):
                qs[n] = mid + half * GL4_X[g]
                qw[n] = half * GL4_W[g]
                qv[n] = 0.0
                n += 1
        else:  # band piece
            for g in range(5):
                sg = mid + half * GL5_X[g]
                ph, dph = section_wet_fraction(hi + dh * sg, delta)
                qs[n] = sg
                qw[n] = half * GL5_W[g] * ph
                qv[n] = half * GL5_W[g] * dph
                n += 1
    return n


@njit(cache=True)
def wetted_hermite_weights(hi: float, hj: float, delta: float, qs: np.ndarray,
                           qw: np.ndarray, qv: np.ndarray, W: np.ndarray, dWi: np.ndarray,
                           dWj: np.ndarray) -> tuple[float, float]:
    """The Hermite load weights of the wetted part of a body (node heights hi, hj [m],
    half band delta [m]); scratch qs, qw, qv (NQ_MAX,).

    W (4,) = [int N1 phi, int s(1-s)^2 phi, int N3 phi, -int s^2(1-s) phi] over s in [0, 1]
    (N1 = 1 - 3s^2 + 2s^3, N3 = 3s^2 - 2s^3); dWi, dWj (4,) their derivatives by hi, hj
    [1/m]. Returns (f, s_c): the wetted fraction f = int phi ds = W0 + W2 and the wetted
    centroid s_c = int s phi / int phi (0.5 when dry), where to evaluate the kinematics.
    All wet: W = [1/2, 1/12, 1/2, -1/12], f = 1, s_c = 1/2."""
    n = wetted_quadrature(hi, hj, delta, qs, qw, qv)
    for m in range(4):
        W[m] = 0.0
        dWi[m] = 0.0
        dWj[m] = 0.0
    f = 0.0
    fs = 0.0
    for g in range(n):
        s = qs[g]
        s2 = s * s
        p0 = 1.0 - 3.0 * s2 + 2.0 * s2 * s
        p1 = s * (1.0 - s) * (1.0 - s)
        p2 = 3.0 * s2 - 2.0 * s2 * s
        p3 = -s2 * (1.0 - s)
        w = qw[g]
        vi = qv[g] * (1.0 - s)
        vj = qv[g] * s
        W[0] += w * p0
        W[1] += w * p1
        W[2] += w * p2
        W[3] += w * p3
        dWi[0] += vi * p0
        dWi[1] += vi * p1
        dWi[2] += vi * p2
        dWi[3] += vi * p3
        dWj[0] += vj * p0
        dWj[1] += vj * p1
        dWj[2] += vj * p2
        dWj[3] += vj * p3
        f += w
        fs += w * s
    return f, (fs / f if f > 0.0 else 0.5)


@njit(cache=True)
def wetted_mass_integrals(hi: float, hj: float, delta: float, qs: np.ndarray, qw: np.ndarray,
                          qv: np.ndarray, Hm: np.ndarray, Am: np.ndarray) -> float:
    """Mass integrals of the wetted part of a body (node heights hi, hj [m], half band
    delta [m]); scratch qs, qw, qv (NQ_MAX,).

    Hm (4,4) = int H_a H_b phi ds with the dimensionless Hermite shapes
    H = [N1, s(1-s)^2, N3, -s^2(1-s)] (transverse displacement = H0 v_i + L H1 v_i' + H2 v_j
    + L H3 v_j'); Am (2,2) = int N_a N_b phi ds with the linear shapes N = [1 - s, s]
    (axial). The normal added mass of the body is then m_a L Hm (scaled by L per slope
    index), the axial one m_a,ax L Am, exactly (degree 6). Returns the wetted fraction.
    All wet: Hm = [[13/35, 11/210, 9/70, -13/420], [., 1/105, 13/420, -1/140],
    [., ., 13/35, -11/210], [., ., ., 1/105]], Am = [[1/3, 1/6], [1/6, 1/3]]."""
    n = wetted_quadrature(hi, hj, delta, qs, qw, qv)
    for a in range(4):
        for b in range(4):
            Hm[a, b] = 0.0
    for a in range(2):
        for b in range(2):
            Am[a, b] = 0.0
    f = 0.0
    for g in range(n):
        s = qs[g]
        s2 = s * s
        w = qw[g]
        h0 = 1.0 - 3.0 * s2 + 2.0 * s2 * s
        h1 = s * (1.0 - s) * (1.0 - s)
        h2 = 3.0 * s2 - 2.0 * s2 * s
        h3 = -s2 * (1.0 - s)
        for a in range(4):
            ha = h0 if a == 0 else (h1 if a == 1 else (h2 if a == 2 else h3))
            for b in range(4):
                hb = h0 if b == 0 else (h1 if b == 1 else (h2 if b == 2 else h3))
                Hm[a, b] += w * ha * hb
        Am[0, 0] += w * (1.0 - s) * (1.0 - s)
        Am[0, 1] += w * (1.0 - s) * s
        Am[1, 1] += w * s * s
        f += w
    Am[1, 0] = Am[0, 1]
    return f


@njit(cache=True)
def wetted_added_mass(L: float, ma_normal: float, ma_axial: float, Hm: np.ndarray,
                      Am: np.ndarray, M: np.ndarray) -> None:
    """Add the added mass of the wetted part of an undeformed body to M (12,12), in the
    body frame and the coordinates of :func:`pipeline_fmu.inertia.reference_mass`
    ([u_i, th_i, u_j, th_j], x along the chord). Hm, Am from :func:`wetted_mass_integrals`;
    ma_normal, ma_axial [kg/m] (Ca rho pi D^2/4 and its axial counterpart). The
    transverse planes use the Hermite shapes: y with (v_i, th_z,i, v_j, th_z,j) and
    weights (1, L, 1, L), z with (w_i, th_y,i, w_j, th_y,j) and (1, -L, 1, -L); axial x
    with (u_i, u_j) and the linear shapes. All wet, ma_axial = 0, it equals
    reference_mass(L, 0, ma_normal); rotate it like M0 (M = [R_i] M [R_i]^T)."""
    cn = ma_normal * L
    for plane in range(2):
        for a in range(4):
            sa = _PLANE_SIGN[plane, a] * (L if a % 2 == 1 else 1.0)
            for b in range(4):
                sb = _PLANE_SIGN[plane, b] * (L if b % 2 == 1 else 1.0)
                M[_PLANE_DOF[plane, a], _PLANE_DOF[plane, b]] += cn * sa * sb * Hm[a, b]
    ca = ma_axial * L
    M[0, 0] += ca * Am[0, 0]
    M[0, 6] += ca * Am[0, 1]
    M[6, 0] += ca * Am[1, 0]
    M[6, 6] += ca * Am[1, 1]


@njit(cache=True)
def spread_wetted_damping(d: np.ndarray, Jv: np.ndarray, W: np.ndarray, s_c: float,
                          C: np.ndarray) -> None:
    """Add C = -dQ/dv (12,12, translational velocity columns) of a wetted load spread by
    :func:`spread_wetted_load` whose qL depends on the relative velocity
    v_rel = u_w - ((1 - s_c) v_i + s_c v_j), the structure's velocity at the wetted
    centroid s_c; Jv (3,3) = d qL / d v_rel."""
    for a in range(3):
        a1 = (a + 1) % 3
        a2 = (a + 2) % 3
        for b in range(3):
            XM = d[a1] * Jv[a2, b] - d[a2] * Jv[a1, b]  # (d~ Jv)[a, b]
            for m in range(2):
                F = W[2 * m] * Jv[a, b]
                Mm = W[2 * m + 1] * XM
                C[6 * m + a, b] += (1.0 - s_c) * F
                C[6 * m + a, 6 + b] += s_c * F
                C[6 * m + 3 + a, b] += (1.0 - s_c) * Mm
                C[6 * m + 3 + a, 6 + b] += s_c * Mm


@njit(cache=True)
def surface_height(x: float, y: float, z: float, t: float, amplitude: np.ndarray,
                   omega: np.ndarray, k: np.ndarray, cos_dir: np.ndarray,
                   sin_dir: np.ndarray, phase: np.ndarray, grad: np.ndarray) -> float:
    """Height h = z - eta(x, y, t) [m] of a point above the free surface, and its gradient
    grad (3,) = dh/d(x, y, z) = (-d eta/dx, -d eta/dy, 1). No components: calm water."""
    eta = 0.0
    ex = 0.0
    ey = 0.0
    for i in range(amplitude.shape[0]):
        ai = amplitude[i]
        if ai == 0.0:
            continue
        theta = k[i] * (x * cos_dir[i] + y * sin_dir[i]) - omega[i] * t + phase[i]
        eta += ai * math.cos(theta)
        sn = ai * k[i] * math.sin(theta)
        ex -= sn * cos_dir[i]
        ey -= sn * sin_dir[i]
    grad[0] = -ex
    grad[1] = -ey
    grad[2] = 1.0
    return z - eta


@njit(cache=True)
def node_surface_heights(r: np.ndarray, t: float, amplitude: np.ndarray, omega: np.ndarray,
                         k: np.ndarray, cos_dir: np.ndarray, sin_dir: np.ndarray,
                         phase: np.ndarray, h: np.ndarray, gh: np.ndarray) -> None:
    """:func:`surface_height` at every node r (N+1,3) into h (N+1,) and gh (N+1,3): one
    surface evaluation per node and Newton iteration (the bodies share their nodes)."""
    for n in range(r.shape[0]):
        h[n] = surface_height(r[n, 0], r[n, 1], r[n, 2], t, amplitude, omega, k, cos_dir,
                              sin_dir, phase, gh[n])


@njit(cache=True)
def spread_wetted_load(d: np.ndarray, qL: np.ndarray, Jd: np.ndarray, W: np.ndarray,
                       dWi: np.ndarray, dWj: np.ndarray, gi: np.ndarray, gj: np.ndarray,
                       tangent: bool, Q: np.ndarray, K: np.ndarray) -> None:
    """Add a uniform load over the wetted part of a body to its 12 interface coordinates
    [r_i, th_i, r_j, th_j].

    d (3) = r_j - r_i; qL (3) [N] the load per length times the body length (the total if
    the whole body were wet), Jd (3,3) = d qL / d d; W, dWi, dWj (4) from
    :func:`wetted_hermite_weights`; gi, gj (3) = dh/dr at nodes i, j
    (:func:`surface_height`). Adds Q (12) += [W0 qL, W1 d x qL, W2 qL, W3 d x qL] and, with
    ``tangent``, K (12,12) += -dQ/dx on the translational columns (through d and through
    the node heights, i.e. the waterline moving along the body)."""
    c0 = d[1] * qL[2] - d[2] * qL[1]
    c1 = d[2] * qL[0] - d[0] * qL[2]
    c2 = d[0] * qL[1] - d[1] * qL[0]
    for a in range(3):
        Q[a] += W[0] * qL[a]
        Q[6 + a] += W[2] * qL[a]
    Q[3] += W[1] * c0
    Q[4] += W[1] * c1
    Q[5] += W[1] * c2
    Q[9] += W[3] * c0
    Q[10] += W[3] * c1
    Q[11] += W[3] * c2
    if not tangent:
        return
    for a in range(3):
        a1 = (a + 1) % 3
        a2 = (a + 2) % 3
        ca = c0 if a == 0 else (c1 if a == 1 else c2)
        for b in range(3):
            # X = d(d x qL)/dd = d~ Jd - qL~
            X = d[a1] * Jd[a2, b] - d[a2] * Jd[a1, b]
            if b == a1:
                X += qL[a2]
            elif b == a2:
                X -= qL[a1]
            for m in range(2):  # m = 0: node i block rows, 1: node j
                wF = W[2 * m]
                wM = W[2 * m + 1]
                # dQ/dr_i = -(d-part) + h_i part; dQ/dr_j = +(d-part) + h_j part
                dFi = -wF * Jd[a, b] + qL[a] * dWi[2 * m] * gi[b]
                dFj = wF * Jd[a, b] + qL[a] * dWj[2 * m] * gj[b]
                dMi = -wM * X + ca * dWi[2 * m + 1] * gi[b]
                dMj = wM * X + ca * dWj[2 * m + 1] * gj[b]
                K[6 * m + a, b] -= dFi
                K[6 * m + a, 6 + b] -= dFj
                K[6 * m + 3 + a, b] -= dMi
                K[6 * m + 3 + a, 6 + b] -= dMj


@njit(cache=True)
def _chord_height(ri: np.ndarray, rj: np.ndarray, lam: float, t: float, amplitude, omega, k,
                  cos_dir, sin_dir, phase, grad) -> tuple[float, float]:
    """h at r_i + lam (r_j - r_i) and dh/dlam."""
    x = ri[0] + lam * (rj[0] - ri[0])
    y = ri[1] + lam * (rj[1] - ri[1])
    z = ri[2] + lam * (rj[2] - ri[2])
    h = surface_height(x, y, z, t, amplitude, omega, k, cos_dir, sin_dir, phase, grad)
    dh = 0.0
    for c in range(3):
        dh += grad[c] * (rj[c] - ri[c])
    return h, dh


@njit(cache=True)
def waterline_crossing(r: np.ndarray, s_nodes: np.ndarray, t: float, amplitude: np.ndarray,
                       omega: np.ndarray, k: np.ndarray, cos_dir: np.ndarray,
                       sin_dir: np.ndarray, phase: np.ndarray, pos: np.ndarray,
                       grad: np.ndarray) -> tuple[int, float]:
    """The first crossing of the free surface going down the line from node 0.

    r (N+1,3) node positions, s_nodes (N+1,) unstretched arc lengths [m]. Finds the first
    body k whose node heights change sign (h_k > 0 >= h_k+1 or h_k < 0 <= h_k+1; a node
    exactly on the surface counts for the body below it), then the point of its chord
    where h = 0 (Newton from the linear estimate, kept inside the bracket; 1e-12 m).
    Writes the position into pos (3) and returns (k, arc length [m], proportional along
    the body); (-1, nan) if the line does not cross. grad (3) is scratch."""
    n = r.shape[0]
    h0 = surface_height(r[0, 0], r[0, 1], r[0, 2], t, amplitude, omega, k, cos_dir, sin_dir,
                        phase, grad)
    if h0 == 0.0:
        for c in range(3):
            pos[c] = r[0, c]
        return 0, s_nodes[0]
    for b in range(n - 1):
        h1 = surface_height(r[b + 1, 0], r[b + 1, 1], r[b + 1, 2], t, amplitude, omega, k,
                            cos_dir, sin_dir, phase, grad)
        if (h0 > 0.0 and h1 <= 0.0) or (h0 < 0.0 and h1 >= 0.0):
            lo, hi = 0.0, 1.0
            hlo = h0
            lam = h0 / (h0 - h1)
            for _ in range(50):
                h, dh = _chord_height(r[b], r[b + 1], lam, t, amplitude, omega, k, cos_dir,
                                      sin_dir, phase, grad)
                if (h > 0.0) == (hlo > 0.0):
                    lo = lam
                else:
                    hi = lam
                if abs(h) <= 1e-12:
                    break
                step = lam - h / dh if dh != 0.0 else 0.5 * (lo + hi)
                lam = step if lo < step < hi else 0.5 * (lo + hi)
            for c in range(3):
                pos[c] = r[b, c] + lam * (r[b + 1, c] - r[b, c])
            return b, s_nodes[b] + lam * (s_nodes[b + 1] - s_nodes[b])
        h0 = h1
    for c in range(3):
        pos[c] = math.nan
    return -1, math.nan


@njit(cache=True)
def wetted_length(r: np.ndarray, L: np.ndarray, delta: np.ndarray, t: float,
                  amplitude: np.ndarray, omega: np.ndarray, k: np.ndarray,
                  cos_dir: np.ndarray, sin_dir: np.ndarray, phase: np.ndarray,
                  h: np.ndarray, gh: np.ndarray, qs: np.ndarray, qw: np.ndarray,
                  qv: np.ndarray) -> float:
    """Wetted (unstretched) length of the line [m]: sum over bodies of L_k times the wetted
    fraction, with the half band delta (N,) per body; h (N+1,), gh (N+1,3) and qs, qw, qv
    (NQ_MAX,) are scratch."""
    node_surface_heights(r, t, amplitude, omega, k, cos_dir, sin_dir, phase, h, gh)
    total = 0.0
    for b in range(L.shape[0]):
        m = wetted_quadrature(h[b], h[b + 1], delta[b], qs, qw, qv)
        f = 0.0
        for g in range(m):
            f += qw[g]
        total += L[b] * f
    return total


# ----------------------------------------------------------------------------------------
# the band classification of the compiled assembly (pipeline_fmu.assembly.assemble)
# ----------------------------------------------------------------------------------------

BAND_BELOW, BAND_IN, BAND_ABOVE = 0, 1, 2


class WaterlineScratch(NamedTuple):
    """Work arrays of the wetted loads in the compiled assembly (allocated once per line,
    :func:`waterline_scratch`)."""

    h: np.ndarray  # (N+1,) node heights above the surface [m]
    gh: np.ndarray  # (N+1,3) their gradients dh/dr
    qs: np.ndarray  # (NQ_MAX,) quadrature points
    qw: np.ndarray  # (NQ_MAX,)
    qv: np.ndarray  # (NQ_MAX,)
    W: np.ndarray  # (4,) wetted Hermite weights
    dWi: np.ndarray  # (4,)
    dWj: np.ndarray  # (4,)
    Hm: np.ndarray  # (4,4) wetted mass integrals
    Am: np.ndarray  # (2,2)
    Mw: np.ndarray  # (12,12) body-frame mass of a body in the band
    rc: np.ndarray  # (3,) wetted centroid
    qL: np.ndarray  # (3,) wetted load per body length
    uw: np.ndarray  # (3,) water velocity at the centroid
    aw: np.ndarray  # (3,)
    U: np.ndarray  # (3,) current at the centroid
    Qd: np.ndarray  # (3,) drag
    Jd: np.ndarray  # (3,3) d qL / d d
    Jv: np.ndarray  # (3,3) d qL / d v_rel


def waterline_scratch(n_bodies: int) -> WaterlineScratch:
    nn = int(n_bodies) + 1
    z = np.zeros
    return WaterlineScratch(z(nn), z((nn, 3)), z(NQ_MAX), z(NQ_MAX), z(NQ_MAX), z(4), z(4),
                            z(4), z((4, 4)), z((2, 2)), z((12, 12)), z(3), z(3), z(3), z(3),
                            z(3), z(3), z((3, 3)), z((3, 3)))


@njit(cache=True)
def near_surface_heights(r: np.ndarray, t: float, z_cut: float, calm: bool,
                         amplitude: np.ndarray,
                         omega: np.ndarray, k: np.ndarray, cos_dir: np.ndarray,
                         sin_dir: np.ndarray, phase: np.ndarray, h: np.ndarray,
                         gh: np.ndarray) -> None:
    """h (N+1,) and gh (N+1,3) as :func:`node_surface_heights`, but only at the nodes of
    bodies that reach above z_cut [m] (a node above it or next to one); a body wholly
    below z_cut = -(sum of the wave amplitudes + the largest half band) is below the band
    wherever the surface is, and its nodes keep h = z (not read). Calm water (``calm``, or
    no components): h = z, gh = e_z at every node, no trigonometry."""
    n = r.shape[0]
    calm = calm or amplitude.shape[0] == 0
    for m in range(n):
        near = r[m, 2] > z_cut or (m > 0 and r[m - 1, 2] > z_cut) \
            or (m < n - 1 and r[m + 1, 2] > z_cut)
        if calm or not near:
            h[m] = r[m, 2]
            gh[m, 0] = 0.0
            gh[m, 1] = 0.0
            gh[m, 2] = 1.0
        else:
            h[m] = surface_height(r[m, 0], r[m, 1], r[m, 2], t, amplitude, omega, k, cos_dir,
                                  sin_dir, phase, gh[m])


@njit(cache=True)
def body_band(zi: float, zj: float, hi: float, hj: float, half_band: float,
              z_cut: float) -> int:
    """BAND_BELOW if a body (node heights zi, zj [m]; heights above the surface hi, hj)
    lies below the band (max h <= -half_band, or both nodes below z_cut, where hi, hj are
    not read), BAND_ABOVE if above it (min h >= half_band), else BAND_IN."""
    if zi <= z_cut and zj <= z_cut:
        return BAND_BELOW
    if max(hi, hj) <= -half_band:
        return BAND_BELOW
    if min(hi, hj) >= half_band:
        return BAND_ABOVE
    return BAND_IN


@njit(cache=True)
def band_body_loads(static: bool, band: int, d: np.ndarray, ri: np.ndarray, vi: np.ndarray,
                    vj: np.ndarray, t: float, L: float, w_dead: float, buoy: float,
                    half_band: float, D: float, cdn: float, cdt: float, ca: float,
                    rho: float, cur_depths: np.ndarray, cur_vel: np.ndarray,
                    cur_scale: float, drag_on: bool, has_waves: bool, amplitude: np.ndarray,
                    omega: np.ndarray, k: np.ndarray, cos_dir: np.ndarray,
                    sin_dir: np.ndarray, phase: np.ndarray, depth: float, method: int,
                    hi: float, hj: float, gi: np.ndarray, gj: np.ndarray, scale: float,
                    tangent: bool, ls, wl: WaterlineScratch, Q: np.ndarray, K: np.ndarray,
                    C: np.ndarray) -> tuple[float, float]:
    """The distributed loads of a body that is not below the band (``band`` BAND_IN or
    BAND_ABOVE), added to Q (12) and, with ``tangent``, K = -dQ/dx and C = -dQ/dv
    (12x12), in the layout of :func:`pipeline_fmu.loads.spread_add`.

    Every such body carries its dead weight w_dead [N/m] (the dry weight m g) along -z
    over its whole length. In the band it also gets, over its wetted part only (the
    weights of :func:`wetted_hermite_weights` at the node heights hi, hj with gradients
    gi, gj; :func:`spread_wetted_load`, with the waterline's own stiffness): the buoyancy
    buoy [N/m] along +z; in statics (``static``) the steady current's drag at the wetted
    centroid r_c (times ``scale``, like the weights; above z = 0 the current of z = 0,
    where the profile starts); in dynamics Morison drag on the
    relative velocity u_w + U - v(s_c) at r_c (v(s_c) the structure's velocity there,
    damping by :func:`spread_wetted_damping`) and the Froude-Krylov plus hydrodynamic-mass
    inertia (1 + Ca) rho A a_w,n, with the wave kinematics at r_c stretched by ``method``
    (:mod:`pipeline_fmu.stretching`; code 0 = today's :func:`waves.water_kinematics_at`).
    ``ls`` is a :class:`pipeline_fmu.loads.LoadScratch`. Returns (f, s_c), the wetted
    fraction and centroid (0, 0.5 above the band)."""
    line_load_body(d, 0.0, w_dead, L, D, cdn, cdt, 0.0, cur_depths, cur_vel, scale, tangent,
                   ls, Q, K)
    if band != BAND_IN:
        return 0.0, 0.5
    W = wl.W
    f, s_c = wetted_hermite_weights(hi, hj, half_band, wl.qs, wl.qw, wl.qv, W, wl.dWi,
                                    wl.dWj)
    qL = wl.qL
    Jd = wl.Jd
    Jv = wl.Jv
    for a in range(3):
        qL[a] = 0.0
        for b in range(3):
            Jd[a, b] = 0.0
            Jv[a, b] = 0.0
    qL[2] = scale * buoy * L
    rc = wl.rc
    for a in range(3):
        rc[a] = ri[a] + s_c * d[a]
    cn = 0.5 * rho * cdn * D
    ct = 0.5 * rho * cdt * np.pi * D
    U = wl.U
    if static:
        if cur_depths.shape[0] > 0 and rho > 0.0:
            current_at(min(rc[2], 0.0), cur_depths, cur_vel, 1.0, U)
            if U[0] * U[0] + U[1] * U[1] + U[2] * U[2] > 0.0:
                morison_drag_to(d, U, cn, ct, wl.Qd, Jd, Jv, tangent)
                for a in range(3):
                    qL[a] += scale * wl.Qd[a]
                    for b in range(3):
                        Jd[a, b] *= scale
        spread_wetted_load(d, qL, Jd, W, wl.dWi, wl.dWj, gi, gj, tangent, Q, K)
        return f, s_c
    uw = wl.uw
    aw = wl.aw
    if has_waves:
        if method == 0:
            water_kinematics_at(rc[0], rc[1], rc[2], t, amplitude, omega, k, cos_dir, sin_dir,
                                phase, depth, uw, aw)
        else:
            stretched_kinematics_at(rc[0], rc[1], rc[2], t, amplitude, omega, k, cos_dir,
                                    sin_dir, phase, depth, method, uw, aw)
    else:
        for a in range(3):
            uw[a] = 0.0
            aw[a] = 0.0
    vrel = wl.Qd  # reused: the relative velocity, then nothing else
    for a in range(3):
        vrel[a] = uw[a] - ((1.0 - s_c) * vi[a] + s_c * vj[a])
    if cur_depths.shape[0] > 0:
        current_at(min(rc[2], 0.0), cur_depths, cur_vel, cur_scale, U)
        for a in range(3):
            vrel[a] += U[a]
    if rho > 0.0 and drag_on and vrel[0] ** 2 + vrel[1] ** 2 + vrel[2] ** 2 > 0.0:
        Qb = ls.Qb
        morison_drag_to(d, vrel, cn, ct, Qb, Jd, Jv, tangent)
        for a in range(3):
            qL[a] += Qb[a]
    a2 = aw[0] ** 2 + aw[1] ** 2 + aw[2] ** 2
    if rho > 0.0 and a2 > 0.0:
        ell = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        tv = ls.t
        for a in range(3):
            tv[a] = d[a] / ell
        cfk = (1.0 + ca) * rho * 0.25 * np.pi * D ** 2 * L
        at = aw[0] * tv[0] + aw[1] * tv[1] + aw[2] * tv[2]
        for a in range(3):
            qL[a] += cfk * (aw[a] - at * tv[a])
            if tangent:
                for b in range(3):
                    an_b = aw[b] - at * tv[b]
                    Pn = (1.0 if a == b else 0.0) - tv[a] * tv[b]
                    Jd[a, b] -= cfk * (tv[a] * an_b + at * Pn) / ell
    spread_wetted_load(d, qL, Jd, W, wl.dWi, wl.dWj, gi, gj, tangent, Q, K)
    if tangent:
        spread_wetted_damping(d, Jv, W, s_c, C)
    return f, s_c


@njit(cache=True)
def band_body_mass(L: float, M0_dry: np.ndarray, ma_normal: float, hi: float, hj: float,
                   half_band: float, wl: WaterlineScratch) -> float:
    """wl.Mw (12,12) = the body-frame mass of a body in the band: its dry mass M0_dry
    (:func:`pipeline_fmu.inertia.reference_mass` with no added mass) plus the normal added
    mass ma_normal [kg/m] of its wetted part (:func:`wetted_added_mass`). Returns the
    wetted fraction."""
    f = wetted_mass_integrals(hi, hj, half_band, wl.qs, wl.qw, wl.qv, wl.Hm, wl.Am)
    Mw = wl.Mw
    for a in range(12):
        for b in range(12):
            Mw[a, b] = M0_dry[a, b]
    wetted_added_mass(L, ma_normal, 0.0, wl.Hm, wl.Am, Mw)
    return f


# ----------------------------------------------------------------------------------------
# outputs of a line state
# ----------------------------------------------------------------------------------------

NO_WATERLINE = -1.0  # waterline arc length [m] of a line that does not cross the surface


@njit(cache=True)
def waterline_outputs_to(r: np.ndarray, s_nodes: np.ndarray, L: np.ndarray,
                         half_band: np.ndarray, w_dry: np.ndarray, w_sub: np.ndarray,
                         t: float, amplitude: np.ndarray,
                         omega: np.ndarray, k: np.ndarray, cos_dir: np.ndarray,
                         sin_dir: np.ndarray, phase: np.ndarray, tension: np.ndarray,
                         bending: np.ndarray, wl: WaterlineScratch, out: np.ndarray) -> None:
    """The waterline outputs of one line state into out (7,): [arc length of the first
    crossing going down from the top (:func:`waterline_crossing`; NO_WATERLINE if the line
    does not cross), its x, y, z, the wetted length (:func:`wetted_length`), the effective
    tension and the bending moment there]. The tension is carried from each node of the
    crossing body to the waterline with the weight per length of the node's side, dry
    w_dry above the surface, submerged w_sub below (N,) [N/m] (dT = w dz: exact for a
    cable in still water, where the tension's slope changes at the waterline), and the two
    estimates averaged; the bending moment is linear in arc length between the node values
    ``tension``, ``bending`` (N+1,). Without a crossing the position, tension and bending
    are 0. Units m, m, N, N.m; ``wl`` scratch."""
    pos = wl.rc
    b, arc = waterline_crossing(r, s_nodes, t, amplitude, omega, k, cos_dir, sin_dir, phase,
                                pos, wl.qL)
    out[4] = wetted_length(r, L, half_band, t, amplitude, omega, k, cos_dir, sin_dir, phase,
                           wl.h, wl.gh, wl.qs, wl.qw, wl.qv)
    if b < 0:
        out[0] = NO_WATERLINE
        out[1] = 0.0
        out[2] = 0.0
        out[3] = 0.0
        out[5] = 0.0
        out[6] = 0.0
        return
    ds = s_nodes[b + 1] - s_nodes[b]
    lam = (arc - s_nodes[b]) / ds if ds > 0.0 else 0.0
    out[0] = arc
    out[1] = pos[0]
    out[2] = pos[1]
    out[3] = pos[2]
    zw = pos[2]
    g = wl.qL
    wi = w_dry[b] if surface_height(r[b, 0], r[b, 1], r[b, 2], t, amplitude, omega, k,
                                    cos_dir, sin_dir, phase, g) > 0.0 else w_sub[b]
    wj = w_dry[b] if surface_height(r[b + 1, 0], r[b + 1, 1], r[b + 1, 2], t, amplitude,
                                    omega, k, cos_dir, sin_dir, phase, g) > 0.0 else w_sub[b]
    out[5] = 0.5 * ((tension[b] + wi * (zw - r[b, 2]))
                    + (tension[b + 1] + wj * (zw - r[b + 1, 2])))
    out[6] = bending[b] + lam * (bending[b + 1] - bending[b])


@njit(cache=True)
def waterline_series_to(position: np.ndarray, times: np.ndarray, s_nodes: np.ndarray,
                        L: np.ndarray, half_band: np.ndarray, w_dry: np.ndarray,
                        w_sub: np.ndarray, amplitude: np.ndarray,
                        omega: np.ndarray, k: np.ndarray, cos_dir: np.ndarray,
                        sin_dir: np.ndarray, phase: np.ndarray, tension: np.ndarray,
                        bending: np.ndarray, wl: WaterlineScratch, out: np.ndarray) -> None:
    """:func:`waterline_outputs_to` for every recorded state: position (n,N+1,3) at times
    (n,), tension and bending (n,N+1), into out (n,7). Rows with non-finite positions (not
    reached) are NaN."""
    for i in range(position.shape[0]):
        ok = True
        for m in range(position.shape[1]):
            for c in range(3):
                if not np.isfinite(position[i, m, c]):
                    ok = False
        if not ok:
            for c in range(7):
                out[i, c] = np.nan
            continue
        waterline_outputs_to(position[i], s_nodes, L, half_band, w_dry, w_sub, times[i],
                             amplitude, omega, k, cos_dir, sin_dir, phase, tension[i],
                             bending[i], wl, out[i])


def line_waterline(model, r: np.ndarray, t: float, tension: np.ndarray,
                   bending: np.ndarray, waves=None) -> np.ndarray:
    """The waterline outputs (7,) of :func:`waterline_outputs_to` for a
    :class:`pipeline_fmu.line.LineModel` at node positions r (N+1,3) and time t [s] in
    ``waves`` (a :class:`pipeline_fmu.waves.WaveField`, None = calm water)."""
    if waves is not None and waves.n_components > 0:
        wa = tuple(np.ascontiguousarray(a, dtype=float) for a in (
            waves.amplitude, waves.omega, waves.k, np.cos(waves.direction),
            np.sin(waves.direction), waves.phase))
    else:
        wa = tuple(np.zeros(0) for _ in range(6))
    out = np.zeros(7)
    c = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
    w_dry = model.mass * model.scene.environment.gravity
    waterline_outputs_to(c(r), c(model.s), c(model.L), c(0.5 * np.asarray(model.diameter)),
                         c(w_dry), c(model.w_sub), float(t), *wa, c(tension), c(bending),
                         waterline_scratch(model.n_bodies), out)
    return out
