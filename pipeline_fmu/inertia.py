"""Inertia of one flexible body in the floating frame of reference (seed paper eq. 23-25).

A material point at distance xi along body k (nodes i, j) sits at

    x(xi) = r_i + R_i p(xi),    p = xi e1 + Psi(xi) q_e,

with Psi the cubic interface-mode shapes of :mod:`.body` (axial linear; transverse
H1 = 3s^2 - 2s^3 for the tip displacement, H2 = L (s^3 - s^2) for the tip rotation). Its
acceleration is exact in the node accelerations qdd = [a_i, alpha_i, a_j, alpha_j]
(global, spatial) plus the quadratic velocity terms:

    xdd = L(q) qdd + a_v,     L = [I, -(R_i p)~, 0, 0] + R_i Psi B,
    a_v = w_i x (w_i x R_i p) + 2 w_i x (R_i Psi qd_e) + R_i Psi (qdd_e)_v,

where B is the interface-mode matrix of body.py (qd_e = B qd) and (qdd_e)_v the part of
qdd_e that is quadratic in the velocities (centrifugal and Coriolis terms of u = R_i^T d,
and the rate of the rotation-vector Jacobian for psi). Integrated with 4 Gauss points
(exact for the cubic shape products), this gives the body's consistent mass M = sum m L^T L
(eq. 25 for a straight body) and the quadratic velocity force Q_v = sum L^T m a_v (eq. 23).
Dropping Q_v (``qv=False``) gives the plain co-rotational inertia the paper warns about.

Added mass acts on the normal acceleration: m_g = m I + Ca rho A (I - t t^T), t the chord.
The small rotary inertia of the pipe wall is lumped at the nodes (thin-wall tube: polar
m D^2/4, transverse m D^2/8 per unit length) so that torsion carries mass.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .body import elastic_coordinates, interface_B
from .rotations import d_jac_left_inv_T, jac_inv_coefficients, jac_left_inv, log, log_to, skew

_GX = np.array([-0.8611363115940526, -0.3399810435848563, 0.3399810435848563,
                0.8611363115940526])
_GW = np.array([0.3478548451374538, 0.6521451548625461, 0.6521451548625461,
                0.3478548451374538])


@njit(cache=True)
def mode_shapes(s: float, L: float) -> np.ndarray:
    """Psi (3x6): local displacement at s = xi / L for q_e = [u (3); psi (3)]."""
    P = np.zeros((3, 6))
    H1 = 3.0 * s * s - 2.0 * s ** 3
    H2 = L * (s ** 3 - s * s)
    P[0, 0] = s
    P[1, 1] = H1
    P[1, 5] = H2
    P[2, 2] = H1
    P[2, 4] = -H2
    return P


@njit(cache=True)
def body_inertia(ri, Ri, rj, Rj, vi, wi, vj, wj, L, m, ma, qv):
    """Mass M (12x12) and quadratic velocity force Qv (12) of one body.
    m: structural mass per length [kg/m], ma: added mass per length (normal) [kg/m]."""
    RiT = Ri.T
    qe, d = elastic_coordinates(ri, Ri, rj, Rj, L)
    psi = qe[3:].copy()
    B = interface_B(Ri, d, psi)
    qd = np.empty(12)
    qd[0:3] = vi
    qd[3:6] = wi
    qd[6:9] = vj
    qd[9:12] = wj
    qde = B @ qd
    # velocity part of qdd_e
    ddot = vj - vi
    qdde_v = np.zeros(6)
    if qv:
        qdde_v[:3] = RiT @ (-2.0 * np.cross(wi, ddot) + np.cross(wi, np.cross(wi, d)))
        phid = RiT @ (wj - wi)
        Jinv = jac_left_inv(psi)
        psid = Jinv @ phid
        phidd_v = -(RiT @ np.cross(wi, wj))
        Dm = d_jac_left_inv_T(psi, phid) + skew(phid)  # d(J^-1 m)/dpsi at m = phid
        qdde_v[3:] = Jinv @ phidd_v + Dm @ psid
    t = d / np.sqrt(d @ d)
    Mg = m * np.eye(3) + ma * (np.eye(3) - np.outer(t, t))
    M = np.zeros((12, 12))
    Qv = np.zeros(12)
    for g in range(4):
        s = 0.5 * (_GX[g] + 1.0)
        wgt = 0.5 * _GW[g] * L
        P = mode_shapes(s, L)
        p = P @ qe
        p[0] += s * L
        rho = Ri @ p
        Lg = Ri @ P @ B
        Lg[:, 0:3] += np.eye(3)
        Lg[:, 3:6] -= skew(rho)
        M += wgt * (Lg.T @ Mg @ Lg)
        if qv:
            av = np.cross(wi, np.cross(wi, rho)) + 2.0 * np.cross(wi, Ri @ (P @ qde)) \
                + Ri @ (P @ qdde_v)
            Qv += wgt * (Lg.T @ (Mg @ av))
    return M, Qv


@njit(cache=True)
def chain_inertia(r, R, v, w, L, m, ma, qv):
    """All bodies: M (N,12,12), Qv (N,12)."""
    nb = L.shape[0]
    M = np.empty((nb, 12, 12))
    Qv = np.empty((nb, 12))
    for k in range(nb):
        Mk, Qk = body_inertia(r[k], R[k], r[k + 1], R[k + 1], v[k], w[k], v[k + 1], w[k + 1],
                              L[k], m[k], ma[k], qv)
        M[k] = Mk
        Qv[k] = Qk
    return M, Qv


@njit(cache=True, inline="always")
def node_rotary_inertia(Rk, wk, Jl, qv, J, gyro):
    """Lumped rotary inertia of one node: J = R diag(Jl) R^T (3,3) and the gyroscopic
    moment w x (J w) (3,; zero unless ``qv``), written into ``J`` and ``gyro``. Jl (3,) in
    the node frame [kg.m^2]."""
    for i in range(3):
        for j in range(3):
            J[i, j] = (Rk[i, 0] * Jl[0] * Rk[j, 0] + Rk[i, 1] * Jl[1] * Rk[j, 1]
                       + Rk[i, 2] * Jl[2] * Rk[j, 2])
    if qv:
        Jw0 = J[0, 0] * wk[0] + J[0, 1] * wk[1] + J[0, 2] * wk[2]
        Jw1 = J[1, 0] * wk[0] + J[1, 1] * wk[1] + J[1, 2] * wk[2]
        Jw2 = J[2, 0] * wk[0] + J[2, 1] * wk[1] + J[2, 2] * wk[2]
        gyro[0] = wk[1] * Jw2 - wk[2] * Jw1
        gyro[1] = wk[2] * Jw0 - wk[0] * Jw2
        gyro[2] = wk[0] * Jw1 - wk[1] * Jw0
    else:
        gyro[0] = gyro[1] = gyro[2] = 0.0


@njit(cache=True)
def nodal_rotary_inertia(R, w, J_loc, qv):
    """Lumped rotary inertia per node: J = R diag(J_loc) R^T (N+1,3,3) and the gyroscopic
    moment w x (J w) (N+1,3). J_loc (N+1,3) in the node frame [kg.m^2]."""
    n = R.shape[0]
    J = np.empty((n, 3, 3))
    gyro = np.zeros((n, 3))
    for k in range(n):
        node_rotary_inertia(R[k], w[k], J_loc[k], qv, J[k], gyro[k])
    return J, gyro


@njit(cache=True)
def reference_shapes(L: float) -> np.ndarray:
    """L_loc (4,3,12) at the Gauss points of the undeformed body, local frame:
    xdd_loc = L_loc qdd_loc for small elastic deformation (q_e = 0)."""
    Bl = np.zeros((6, 12))
    Bl[0:3, 0:3] = -np.eye(3)
    e1 = np.zeros(3)
    e1[0] = L
    Bl[0:3, 3:6] = skew(e1)
    Bl[0:3, 6:9] = np.eye(3)
    Bl[3:6, 3:6] = -np.eye(3)
    Bl[3:6, 9:12] = np.eye(3)
    out = np.zeros((4, 3, 12))
    for g in range(4):
        s = 0.5 * (_GX[g] + 1.0)
        P = mode_shapes(s, L)
        Lg = P @ Bl
        p = np.zeros(3)
        p[0] = s * L
        Lg[:, 0:3] += np.eye(3)
        Lg[:, 3:6] -= skew(p)
        out[g] = Lg
    return out


@njit(cache=True)
def reference_mass(L: float, m: float, ma: float) -> np.ndarray:
    """M_FEM (12x12): the consistent mass of the undeformed body in its own frame, with
    added mass on the two transverse directions (the seed paper's M_FEM of eq. 25)."""
    Ls = reference_shapes(L)
    Mg = np.diag(np.array([m, m + ma, m + ma]))
    M = np.zeros((12, 12))
    for g in range(4):
        M += 0.5 * _GW[g] * L * (Ls[g].T @ Mg @ Ls[g])
    return M


@njit(cache=True, inline="always")
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True)
def reference_gauss_data(L: float) -> tuple[np.ndarray, np.ndarray]:
    """Per Gauss point: Psi (4,3,6) and L_loc^T (4,12,3) (contiguous, for the kernels)."""
    Ls = reference_shapes(L)
    P = np.empty((4, 3, 6))
    LT = np.empty((4, 12, 3))
    for g in range(4):
        P[g] = mode_shapes(0.5 * (_GX[g] + 1.0), L)
        LT[g] = Ls[g].T
    return P, LT


@njit(cache=True)
def _mv(A, x, out):
    """out = A x for 3x3 A (scalar code: BLAS calls dominate at this size)."""
    for i in range(3):
        out[i] = A[i, 0] * x[0] + A[i, 1] * x[1] + A[i, 2] * x[2]


@njit(cache=True, inline="always")
def _mtv(A, x, out):
    """out = A^T x for 3x3 A."""
    for i in range(3):
        out[i] = A[0, i] * x[0] + A[1, i] * x[1] + A[2, i] * x[2]


@njit(cache=True, inline="always")
def _jinv_apply(psi, a, x, out):
    """out = J^-1(psi) x = x - psi x x / 2 + a psi x (psi x x) (J^-1 of rotations.py)."""
    c0 = psi[1] * x[2] - psi[2] * x[1]  # psi x x, then psi x (psi x x), in scalars
    c1 = psi[2] * x[0] - psi[0] * x[2]
    c2 = psi[0] * x[1] - psi[1] * x[0]
    out[0] = x[0] - 0.5 * c0 + a * (psi[1] * c2 - psi[2] * c1)
    out[1] = x[1] - 0.5 * c1 + a * (psi[2] * c0 - psi[0] * c2)
    out[2] = x[2] - 0.5 * c2 + a * (psi[0] * c1 - psi[1] * c0)


@njit(cache=True, inline="always")
def _shape_apply(s, L, x, out):
    """out = Psi(s) x for the 3x6 mode shapes of :func:`mode_shapes`."""
    H1 = 3.0 * s * s - 2.0 * s ** 3
    H2 = L * (s ** 3 - s * s)
    out[0] = s * x[0]
    out[1] = H1 * x[1] + H2 * x[5]
    out[2] = H1 * x[2] - H2 * x[4]


class InertiaScratch(NamedTuple):
    """Work arrays of :func:`body_inertia_rotated` and :func:`rotated_mass_apply`."""

    T3: np.ndarray  # (3,3)
    Rrel: np.ndarray  # (3,3)
    d: np.ndarray  # (3,)
    qe: np.ndarray  # (6,)
    qde: np.ndarray  # (6,)
    qdde_v: np.ndarray  # (6,)
    psi: np.ndarray  # (3,)
    c1: np.ndarray  # (3,)
    c2: np.ndarray  # (3,)
    t3: np.ndarray  # (3,)
    t4: np.ndarray  # (3,)
    phid: np.ndarray  # (3,)
    psid: np.ndarray  # (3,)
    wl: np.ndarray  # (3,)
    p: np.ndarray  # (3,)
    Pq: np.ndarray  # (3,)
    avl: np.ndarray  # (3,)
    ql: np.ndarray  # (12,)
    y: np.ndarray  # (12,)
    z: np.ndarray  # (12,)


def inertia_scratch() -> InertiaScratch:
    v3 = lambda: np.empty(3)  # noqa: E731
    return InertiaScratch(np.empty((3, 3)), np.empty((3, 3)), v3(), np.empty(6), np.empty(6),
                          np.empty(6), v3(), v3(), v3(), v3(), v3(), v3(), v3(), v3(), v3(),
                          v3(), v3(), np.empty(12), np.empty(12), np.empty(12))


@njit(cache=True, inline="always")
def rotated_mass(M0k, Ri, M):
    """M (12x12) = [R_i] M0 [R_i]^T block by block (3x3): R_i (M0_ab R_i^T), the paper's
    eq. 25 (M0 from :func:`reference_mass`)."""
    for a in range(4):
        for b in range(4):
            for i in range(3):
                t0 = M0k[3 * a + i, 3 * b] * Ri[0, 0] + M0k[3 * a + i, 3 * b + 1] * Ri[0, 1] \
                    + M0k[3 * a + i, 3 * b + 2] * Ri[0, 2]
                t1 = M0k[3 * a + i, 3 * b] * Ri[1, 0] + M0k[3 * a + i, 3 * b + 1] * Ri[1, 1] \
                    + M0k[3 * a + i, 3 * b + 2] * Ri[1, 2]
                t2 = M0k[3 * a + i, 3 * b] * Ri[2, 0] + M0k[3 * a + i, 3 * b + 1] * Ri[2, 1] \
                    + M0k[3 * a + i, 3 * b + 2] * Ri[2, 2]
                M[3 * a + i, 3 * b] = t0
                M[3 * a + i, 3 * b + 1] = t1
                M[3 * a + i, 3 * b + 2] = t2
            for j in range(3):
                c0 = M[3 * a, 3 * b + j]
                c1 = M[3 * a + 1, 3 * b + j]
                c2 = M[3 * a + 2, 3 * b + j]
                for i in range(3):
                    M[3 * a + i, 3 * b + j] = Ri[i, 0] * c0 + Ri[i, 1] * c1 + Ri[i, 2] * c2


@njit(cache=True, inline="always")
def rotated_mass_apply(M0k, Ri, x, out, s):
    """out (12) = [R_i] M0 [R_i]^T x without forming the matrix (3 small products)."""
    y = s.y
    z = s.z
    for a in range(4):
        for i in range(3):
            y[3 * a + i] = Ri[0, i] * x[3 * a] + Ri[1, i] * x[3 * a + 1] + Ri[2, i] * x[3 * a + 2]
    for i in range(12):
        acc = 0.0
        for j in range(12):
            acc += M0k[i, j] * y[j]
        z[i] = acc
    for a in range(4):
        for i in range(3):
            out[3 * a + i] = Ri[i, 0] * z[3 * a] + Ri[i, 1] * z[3 * a + 1] + Ri[i, 2] * z[3 * a + 2]


@njit(cache=True, inline="always")
def quadratic_velocity_force(r_i, Ri, r_j, Rj, vi, wi, vj, wj, Lk, mk, mak, LgTk, s, Qv):
    """The quadratic velocity force Q_v (12, written into ``Qv``) of one body, from the
    exact acceleration field (as in :func:`body_inertia`) projected with the undeformed
    shapes (LgTk (4,12,3) from :func:`reference_gauss_data`). Scalar code on 3-vectors:
    small-matrix products through BLAS cost more than the arithmetic."""
    d = s.d
    qe = s.qe
    qde = s.qde
    qdde_v = s.qdde_v
    psi = s.psi
    c1 = s.c1
    c2 = s.c2
    t3 = s.t3
    t4 = s.t4
    phid = s.phid
    psid = s.psid
    wl = s.wl
    p = s.p
    Pq = s.Pq
    avl = s.avl
    ql = s.ql
    Rrel = s.Rrel
    for i in range(3):
        d[i] = r_j[i] - r_i[i]
    _mtv(Ri, d, t3)
    qe[0] = t3[0] - Lk
    qe[1] = t3[1]
    qe[2] = t3[2]
    for i in range(3):
        for j in range(3):
            Rrel[i, j] = Ri[0, i] * Rj[0, j] + Ri[1, i] * Rj[1, j] + Ri[2, i] * Rj[2, j]
    log_to(Rrel, psi)
    for i in range(3):
        qe[3 + i] = psi[i]
    a_coef, ap_th = jac_inv_coefficients(np.sqrt(psi[0] ** 2 + psi[1] ** 2 + psi[2] ** 2))
    # qd_e = B qd: [R_i^T (v_j - v_i + d x w_i); J^-1 R_i^T (w_j - w_i)]
    _cross(d, wi, c1)
    for i in range(3):
        t3[i] = vj[i] - vi[i] + c1[i]
        t4[i] = wj[i] - wi[i]
    _mtv(Ri, t3, c2)
    qde[0], qde[1], qde[2] = c2[0], c2[1], c2[2]
    _mtv(Ri, t4, phid)
    _jinv_apply(psi, a_coef, phid, psid)
    qde[3], qde[4], qde[5] = psid[0], psid[1], psid[2]
    # velocity part of qdd_e
    _cross(wi, d, c1)
    _cross(wi, c1, c2)
    for i in range(3):
        t4[i] = vj[i] - vi[i]
    _cross(wi, t4, c1)
    for i in range(3):
        t3[i] = c2[i] - 2.0 * c1[i]
    _mtv(Ri, t3, c1)
    qdde_v[0], qdde_v[1], qdde_v[2] = c1[0], c1[1], c1[2]
    _cross(wi, wj, c1)
    _mtv(Ri, c1, t3)
    _jinv_apply(psi, a_coef, t3, t4)
    # d(J^-T(psi) m)/dpsi at m = phid (rotations.d_jac_left_inv_T), applied to psid
    pm = psi[0] * phid[0] + psi[1] * phid[1] + psi[2] * phid[2]
    pp = psi[0] ** 2 + psi[1] ** 2 + psi[2] ** 2
    px = psi[0] * psid[0] + psi[1] * psid[1] + psi[2] * psid[2]
    mx = phid[0] * psid[0] + phid[1] * psid[1] + phid[2] * psid[2]
    _cross(phid, psid, c2)
    for i in range(3):
        ppm = psi[i] * pm - phid[i] * pp
        qdde_v[3 + i] = (-t4[i] + 0.5 * c2[i] + ppm * px * ap_th
                         + a_coef * (pm * psid[i] + psi[i] * mx - 2.0 * phid[i] * px))
    _mtv(Ri, wi, wl)
    mt = mk + mak
    for i in range(12):
        ql[i] = 0.0
    for g in range(4):
        sg = 0.5 * (_GX[g] + 1.0)
        wgt = 0.5 * _GW[g] * Lk
        _shape_apply(sg, Lk, qe, p)
        p[0] += sg * Lk
        _cross(wl, p, c1)
        _cross(wl, c1, c2)
        _shape_apply(sg, Lk, qde, Pq)
        _cross(wl, Pq, c1)
        _shape_apply(sg, Lk, qdde_v, Pq)
        avl[0] = (c2[0] + 2.0 * c1[0] + Pq[0]) * wgt * mk
        avl[1] = (c2[1] + 2.0 * c1[1] + Pq[1]) * wgt * mt
        avl[2] = (c2[2] + 2.0 * c1[2] + Pq[2]) * wgt * mt
        LT = LgTk[g]
        for i in range(12):
            ql[i] += LT[i, 0] * avl[0] + LT[i, 1] * avl[1] + LT[i, 2] * avl[2]
    for a in range(4):
        for i in range(3):
            Qv[3 * a + i] = Ri[i, 0] * ql[3 * a] + Ri[i, 1] * ql[3 * a + 1] \
                + Ri[i, 2] * ql[3 * a + 2]


def chain_inertia_rotated(r, R, v, w, L, m, ma, M0, Pg, LgT, qv):
    """Fast inertia of every body (allocating; for tests, the time step assembles body by
    body): the paper's eq. 25, M = [R_i] M_FEM [R_i]^T per body (M0 (N,12,12) from
    :func:`reference_mass`, :func:`rotated_mass`), and the quadratic velocity force
    (:func:`quadratic_velocity_force`; LgT (N,4,12,3) from :func:`reference_gauss_data`;
    Pg is kept in the signature for callers, the shapes are applied in closed form).
    Differs from :func:`body_inertia` by terms of the order of the elastic deformation
    within a body. Returns M (N,12,12), Qv (N,12)."""
    nb = L.shape[0]
    M = np.empty((nb, 12, 12))
    Qv = np.zeros((nb, 12))
    s = inertia_scratch()
    f = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
    r, R, v, w, M0, LgT = f(r), f(R), f(v), f(w), f(M0), f(LgT)
    for k in range(nb):
        rotated_mass(M0[k], R[k], M[k])
        if qv:
            quadratic_velocity_force(r[k], R[k], r[k + 1], R[k + 1], v[k], w[k], v[k + 1],
                                     w[k + 1], float(L[k]), float(m[k]), float(ma[k]), LgT[k],
                                     s, Qv[k])
    return M, Qv
