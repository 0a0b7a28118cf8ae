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

import numpy as np
from numba import njit

from .body import elastic_coordinates, interface_B
from .rotations import _a_coef, d_jac_left_inv_T, jac_left_inv, log, skew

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


@njit(cache=True)
def nodal_rotary_inertia(R, w, J_loc, qv):
    """Lumped rotary inertia per node: J = R diag(J_loc) R^T (N+1,3,3) and the gyroscopic
    moment w x (J w) (N+1,3). J_loc (N+1,3) in the node frame [kg.m^2]."""
    n = R.shape[0]
    J = np.empty((n, 3, 3))
    gyro = np.zeros((n, 3))
    Jw = np.empty(3)
    for k in range(n):
        Rk = R[k]
        for i in range(3):
            for j in range(3):
                J[k, i, j] = (Rk[i, 0] * J_loc[k, 0] * Rk[j, 0] + Rk[i, 1] * J_loc[k, 1] * Rk[j, 1]
                              + Rk[i, 2] * J_loc[k, 2] * Rk[j, 2])
        if qv:
            for i in range(3):
                Jw[i] = J[k, i, 0] * w[k, 0] + J[k, i, 1] * w[k, 1] + J[k, i, 2] * w[k, 2]
            _cross(w[k], Jw, gyro[k])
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


@njit(cache=True)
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


@njit(cache=True)
def _mtv(A, x, out):
    """out = A^T x for 3x3 A."""
    for i in range(3):
        out[i] = A[0, i] * x[0] + A[1, i] * x[1] + A[2, i] * x[2]


@njit(cache=True)
def _jinv_apply(psi, a, x, out):
    """out = J^-1(psi) x = x - psi x x / 2 + a psi x (psi x x) (J^-1 of rotations.py)."""
    c1 = np.empty(3)
    c2 = np.empty(3)
    _cross(psi, x, c1)
    _cross(psi, c1, c2)
    for i in range(3):
        out[i] = x[i] - 0.5 * c1[i] + a * c2[i]


@njit(cache=True)
def _shape_apply(s, L, x, out):
    """out = Psi(s) x for the 3x6 mode shapes of :func:`mode_shapes`."""
    H1 = 3.0 * s * s - 2.0 * s ** 3
    H2 = L * (s ** 3 - s * s)
    out[0] = s * x[0]
    out[1] = H1 * x[1] + H2 * x[5]
    out[2] = H1 * x[2] - H2 * x[4]


@njit(cache=True)
def chain_inertia_rotated(r, R, v, w, L, m, ma, M0, Pg, LgT, qv):
    """Fast inertia, the paper's eq. 25: M = [R_i] M_FEM [R_i]^T per body (M0 (N,12,12)
    from :func:`reference_mass`), and the quadratic velocity force from the exact
    acceleration field (as in :func:`body_inertia`) projected with the undeformed shapes
    (LgT (N,4,12,3) from :func:`reference_gauss_data`; Pg is kept in the signature for
    callers, the shapes are applied in closed form). Differs from :func:`body_inertia` by
    terms of the order of the elastic deformation within a body. Written in scalar code
    on 3-vectors: it runs once per body and Newton iteration, and small-matrix products
    through BLAS cost more than the arithmetic."""
    nb = L.shape[0]
    M = np.empty((nb, 12, 12))
    Qv = np.zeros((nb, 12))
    T3 = np.empty((3, 3))
    d = np.empty(3)
    qe = np.empty(6)
    qde = np.empty(6)
    qdde_v = np.empty(6)
    psi = np.empty(3)
    c1 = np.empty(3)
    c2 = np.empty(3)
    t3 = np.empty(3)
    t4 = np.empty(3)
    phid = np.empty(3)
    psid = np.empty(3)
    wl = np.empty(3)
    p = np.empty(3)
    Pq = np.empty(3)
    avl = np.empty(3)
    ql = np.empty(12)
    Rrel = np.empty((3, 3))
    for k in range(nb):
        Ri = R[k]
        Rj = R[k + 1]
        # M = [Ri] M0 [Ri]^T block by block (3x3): Ri (M0_ab Ri^T)
        for a in range(4):
            for b in range(4):
                for i in range(3):
                    for j in range(3):
                        acc = 0.0
                        for l in range(3):
                            acc += M0[k, 3 * a + i, 3 * b + l] * Ri[j, l]
                        T3[i, j] = acc
                for i in range(3):
                    for j in range(3):
                        M[k, 3 * a + i, 3 * b + j] = (Ri[i, 0] * T3[0, j] + Ri[i, 1] * T3[1, j]
                                                      + Ri[i, 2] * T3[2, j])
        if not qv:
            continue
        Lk = L[k]
        for i in range(3):
            d[i] = r[k + 1, i] - r[k, i]
        _mtv(Ri, d, t3)
        qe[0] = t3[0] - Lk
        qe[1] = t3[1]
        qe[2] = t3[2]
        for i in range(3):
            for j in range(3):
                Rrel[i, j] = Ri[0, i] * Rj[0, j] + Ri[1, i] * Rj[1, j] + Ri[2, i] * Rj[2, j]
        lg = log(Rrel)
        for i in range(3):
            psi[i] = lg[i]
            qe[3 + i] = lg[i]
        a_coef, ap_th = _a_coef(np.sqrt(psi[0] ** 2 + psi[1] ** 2 + psi[2] ** 2))
        wi = w[k]
        wj = w[k + 1]
        # qd_e = B qd: [R_i^T (v_j - v_i + d x w_i); J^-1 R_i^T (w_j - w_i)]
        _cross(d, wi, c1)
        for i in range(3):
            t3[i] = v[k + 1, i] - v[k, i] + c1[i]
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
            t4[i] = v[k + 1, i] - v[k, i]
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
        mt = m[k] + ma[k]
        for i in range(12):
            ql[i] = 0.0
        for g in range(4):
            s = 0.5 * (_GX[g] + 1.0)
            wgt = 0.5 * _GW[g] * Lk
            _shape_apply(s, Lk, qe, p)
            p[0] += s * Lk
            _cross(wl, p, c1)
            _cross(wl, c1, c2)
            _shape_apply(s, Lk, qde, Pq)
            _cross(wl, Pq, c1)
            _shape_apply(s, Lk, qdde_v, Pq)
            avl[0] = (c2[0] + 2.0 * c1[0] + Pq[0]) * wgt * m[k]
            avl[1] = (c2[1] + 2.0 * c1[1] + Pq[1]) * wgt * mt
            avl[2] = (c2[2] + 2.0 * c1[2] + Pq[2]) * wgt * mt
            LT = LgT[k, g]
            for i in range(12):
                ql[i] += LT[i, 0] * avl[0] + LT[i, 1] * avl[1] + LT[i, 2] * avl[2]
        for a in range(4):
            _mv(Ri, ql[3 * a:3 * a + 3], c1)
            Qv[k, 3 * a] = c1[0]
            Qv[k, 3 * a + 1] = c1[1]
            Qv[k, 3 * a + 2] = c1[2]
    return M, Qv
