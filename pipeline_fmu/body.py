"""One flexible body: the floating-frame-of-reference beam of docs/method.md, in 3-D.

Body k joins interface nodes i = k and j = k+1. Its floating frame is rigidly attached to
node i (position r_i, orientation R_i). Its elastic coordinates are the 6 static interface
(constraint) modes of node j, expressed in that frame:

    q_e = [ u ; psi ] = [ R_i^T (r_j - r_i) - L e1 ;  log(R_i^T R_j) ]

and the elastic energy is that of the clamped-free Euler-Bernoulli beam whose deflection
is the cubic interface-mode shape:

    V = 1/2 EA/L e^2 + 1/2 q_e^T K_b q_e,     e = u_x + 1/2 q_e^T G_0 q_e,

with K_b the bending and torsion part of the clamped-free stiffness (12EI/L^3, -+6EI/L^2,
4EI/L per plane; GJ/L) and G_0 the consistent geometric matrix (6/5L, -+1/10, 2L/15). The
term 1/2 q^T G_0 q = int 1/2 (v'^2 + w'^2) dx is the axial shortening due to bending of the
mode shape ("bowing"). The seed paper's quadratic energy 1/2 q^T K_e q drops it; then a
body bent by theta shows an artificial axial strain of about -theta^2/6 measured in its
root frame, i.e. an axial force EA theta^2/6, which for steel pipe (EA/T ~ 1e4) exceeds the
real tension once a body turns by about one degree. With the bowing term a uniformly bent
body carries no axial force, and the Hessian (EA/L) a a^T + N G_0 + K_b (a = e_x + G_0 q,
N = EA e / L the axial force) contains the beam-column geometric stiffness N G_0. Still 6
interface modes per body, as in the paper's eq. 15 with the modes of ref. [13].

Generalized coordinates per node are [r (3, global, m); spatial rotation increment (3,
global, rad)], so the 12-vector of a body is [r_i, pi_i, r_j, pi_j]. The internal force
vector g (12) is the gradient of the elastic energy in those coordinates (N and N.m,
global frame): equilibrium reads  sum_bodies g = external loads. The tangent is the exact
derivative of g under the update r <- r + dr, R <- exp(dpi~) R (material part B^T K_e B
plus the geometric part at fixed modal force); it is not symmetric away from equilibrium.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .rotations import jac_inv_coefficients, jac_left_inv, log, log_to, skew


@njit(cache=True)
def bending_stiffness(L: float, EIy: float, EIz: float, GJ: float) -> np.ndarray:
    """K_b (6x6): bending and torsion of the clamped-free beam, local frame (x along the
    undeformed axis); the axial term is in :func:`modal_forces`."""
    K = np.zeros((6, 6))
    K[1, 1] = 12.0 * EIz / L**3
    K[1, 5] = K[5, 1] = -6.0 * EIz / L**2
    K[5, 5] = 4.0 * EIz / L
    K[2, 2] = 12.0 * EIy / L**3
    K[2, 4] = K[4, 2] = 6.0 * EIy / L**2
    K[4, 4] = 4.0 * EIy / L
    K[3, 3] = GJ / L
    return K


@njit(cache=True)
def bowing_matrix(L: float) -> np.ndarray:
    """G_0 (6x6) with 1/2 q^T G_0 q = int_0^L 1/2 (v'^2 + w'^2) dx of the cubic mode shape."""
    G = np.zeros((6, 6))
    G[1, 1] = G[2, 2] = 6.0 / (5.0 * L)
    G[4, 4] = G[5, 5] = 2.0 * L / 15.0
    G[1, 5] = G[5, 1] = -0.1
    G[2, 4] = G[4, 2] = 0.1
    return G


@njit(cache=True)
def modal_forces(q, L, EA, EIy, EIz, GJ):
    """Modal force f = dV/dq (6, local: [n; m]) and Hessian d2V/dq2 (6x6)."""
    Kb = bending_stiffness(L, EIy, EIz, GJ)
    G0 = bowing_matrix(L)
    a = G0 @ q
    a[0] += 1.0
    e = q[0] + 0.5 * (q @ (G0 @ q))
    N = EA * e / L
    f = N * a + Kb @ q
    H = (EA / L) * np.outer(a, a) + N * G0 + Kb
    return f, H


@njit(cache=True)
def interface_B(Ri, d, psi):
    """B (6x12): dq_e = B [dr_i, dpi_i, dr_j, dpi_j] for q_e = [R_i^T d - L e1; psi]."""
    RiT = Ri.T
    B = np.zeros((6, 12))
    B[0:3, 0:3] = -RiT
    B[0:3, 3:6] = RiT @ skew(d)
    B[0:3, 6:9] = RiT
    JR = jac_left_inv(psi) @ RiT
    B[3:6, 3:6] = -JR
    B[3:6, 9:12] = JR
    return B


@njit(cache=True)
def elastic_coordinates(ri, Ri, rj, Rj, L):
    """q_e = [R_i^T (r_j - r_i) - L e1; log(R_i^T R_j)] (6,) and the chord d = r_j - r_i."""
    d = rj - ri
    RiT = Ri.T
    q = np.empty(6)
    q[:3] = RiT @ d
    q[0] -= L
    q[3:] = log(RiT @ Rj)
    return q, d


class BodyScratch(NamedTuple):
    """Work arrays of :func:`body_internal` (allocated once, reused for every body)."""

    d: np.ndarray  # (3,) chord r_j - r_i
    Rrel: np.ndarray  # (3,3) R_i^T R_j
    psi: np.ndarray  # (3,)
    q: np.ndarray  # (6,) elastic coordinates
    a: np.ndarray  # (6,)
    f: np.ndarray  # (6,) modal force [n; m] (local), an output
    H: np.ndarray  # (6,6)
    Jinv: np.ndarray  # (3,3)
    Nw: np.ndarray  # (3,)
    Mw: np.ndarray  # (3,)
    Jm: np.ndarray  # (3,)
    B: np.ndarray  # (6,12) interface-mode matrix, an output when built
    JR: np.ndarray  # (3,3)
    HB: np.ndarray  # (6,12)
    Dm: np.ndarray  # (3,3)
    T: np.ndarray  # (3,3)
    E: np.ndarray  # (3,3)


def body_scratch() -> BodyScratch:
    return BodyScratch(np.empty(3), np.empty((3, 3)), np.empty(3), np.empty(6), np.empty(6),
                       np.empty(6), np.empty((6, 6)), np.empty((3, 3)), np.empty(3),
                       np.empty(3), np.empty(3), np.zeros((6, 12)), np.empty((3, 3)),
                       np.empty((6, 12)), np.empty((3, 3)), np.empty((3, 3)),
                       np.empty((3, 3)))


@njit(cache=True)
def body_internal(ri, Ri, rj, Rj, L, EA, EIy, EIz, GJ, tangent, need_B, s, g, Kt):
    """Internal force g (12) of one body and, if ``tangent``, its tangent Kt (12x12),
    written into ``g`` and ``Kt``; the modal force f = dV/dq_e (6, local: [n; m], the force
    and moment conjugate to the tip displacement and rotation) into ``s.f`` and, if
    ``tangent`` or ``need_B``, the interface-mode matrix B into ``s.B``. ``s`` is a
    :class:`BodyScratch`; nothing is allocated.

    The same algebra as :func:`modal_forces` and :func:`interface_B` (the readable form),
    written in scalar loops: this runs once per body and Newton iteration, and at 3x3 and
    6x12 the allocations and BLAS calls of the matrix form cost ten times the arithmetic.
    tests/test_body.py checks g against the energy of an independent oracle and Kt
    against finite differences of g."""
    d = s.d
    Rrel = s.Rrel
    psi = s.psi
    q = s.q
    for i in range(3):
        d[i] = rj[i] - ri[i]
    u0 = Ri[0, 0] * d[0] + Ri[1, 0] * d[1] + Ri[2, 0] * d[2]
    u1 = Ri[0, 1] * d[0] + Ri[1, 1] * d[1] + Ri[2, 1] * d[2]
    u2 = Ri[0, 2] * d[0] + Ri[1, 2] * d[1] + Ri[2, 2] * d[2]
    for i in range(3):
        for j in range(3):
            Rrel[i, j] = Ri[0, i] * Rj[0, j] + Ri[1, i] * Rj[1, j] + Ri[2, i] * Rj[2, j]
    log_to(Rrel, psi)
    q[0] = u0 - L
    q[1] = u1
    q[2] = u2
    q[3] = psi[0]
    q[4] = psi[1]
    q[5] = psi[2]

    # modal force f = N a + Kb q and Hessian H = EA/L a a^T + N G0 + Kb, with the bowing
    # matrix G0 and the bending/torsion stiffness Kb (bowing_matrix, bending_stiffness)
    # entry by entry
    g11 = 6.0 / (5.0 * L)
    g44 = 2.0 * L / 15.0
    a = s.a
    a[0] = 0.0
    a[1] = g11 * q[1] - 0.1 * q[5]
    a[2] = g11 * q[2] + 0.1 * q[4]
    a[3] = 0.0
    a[4] = 0.1 * q[2] + g44 * q[4]
    a[5] = -0.1 * q[1] + g44 * q[5]
    qGq = q[1] * a[1] + q[2] * a[2] + q[4] * a[4] + q[5] * a[5]
    e = q[0] + 0.5 * qGq
    a[0] += 1.0
    Nax = EA * e / L
    kz1 = 12.0 * EIz / L**3
    kz2 = -6.0 * EIz / L**2
    kz3 = 4.0 * EIz / L
    ky1 = 12.0 * EIy / L**3
    ky2 = 6.0 * EIy / L**2
    ky3 = 4.0 * EIy / L
    kt = GJ / L
    f = s.f
    f[0] = Nax * a[0]
    f[1] = Nax * a[1] + kz1 * q[1] + kz2 * q[5]
    f[2] = Nax * a[2] + ky1 * q[2] + ky2 * q[4]
    f[3] = Nax * a[3] + kt * q[3]
    f[4] = Nax * a[4] + ky2 * q[2] + ky3 * q[4]
    f[5] = Nax * a[5] + kz2 * q[1] + kz3 * q[5]

    # J^-1(psi) = I - psi~/2 + c (psi psi^T - |psi|^2 I)
    pp = psi[0] * psi[0] + psi[1] * psi[1] + psi[2] * psi[2]
    c, cp_th = jac_inv_coefficients(np.sqrt(pp))
    Jinv = s.Jinv
    for i in range(3):
        for j in range(3):
            Jinv[i, j] = c * psi[i] * psi[j] + ((1.0 - c * pp) if i == j else 0.0)
    Jinv[0, 1] += 0.5 * psi[2]
    Jinv[0, 2] -= 0.5 * psi[1]
    Jinv[1, 0] -= 0.5 * psi[2]
    Jinv[1, 2] += 0.5 * psi[0]
    Jinv[2, 0] += 0.5 * psi[1]
    Jinv[2, 1] -= 0.5 * psi[0]
    m0, m1, m2 = f[3], f[4], f[5]
    Nw = s.Nw
    Mw = s.Mw
    Jm = s.Jm
    for i in range(3):
        Nw[i] = Ri[i, 0] * f[0] + Ri[i, 1] * f[1] + Ri[i, 2] * f[2]
        Jm[i] = Jinv[0, i] * m0 + Jinv[1, i] * m1 + Jinv[2, i] * m2
    for i in range(3):
        Mw[i] = Ri[i, 0] * Jm[0] + Ri[i, 1] * Jm[1] + Ri[i, 2] * Jm[2]
    dN0 = d[1] * Nw[2] - d[2] * Nw[1]
    dN1 = d[2] * Nw[0] - d[0] * Nw[2]
    dN2 = d[0] * Nw[1] - d[1] * Nw[0]
    g[0], g[1], g[2] = -Nw[0], -Nw[1], -Nw[2]
    g[3], g[4], g[5] = -dN0 - Mw[0], -dN1 - Mw[1], -dN2 - Mw[2]
    g[6], g[7], g[8] = Nw[0], Nw[1], Nw[2]
    g[9], g[10], g[11] = Mw[0], Mw[1], Mw[2]
    if not (tangent or need_B):
        return

    # B (6x12) of interface_B: rows u = [-Ri^T, Ri^T d~, Ri^T, 0], rows psi = [0, -JR, 0, JR]
    B = s.B
    JR = s.JR
    for i in range(3):
        for j in range(3):
            B[i, j] = -Ri[j, i]
            B[i, 6 + j] = Ri[j, i]
            JR[i, j] = Jinv[i, 0] * Ri[j, 0] + Jinv[i, 1] * Ri[j, 1] + Jinv[i, 2] * Ri[j, 2]
            B[3 + i, 3 + j] = -JR[i, j]
            B[3 + i, 9 + j] = JR[i, j]
    for i in range(3):  # (Ri^T d~)[i, :] = (Ri[:, i] x ...) : row i = -(d x Ri[:, i])^T
        B[i, 3] = Ri[1, i] * d[2] - Ri[2, i] * d[1]
        B[i, 4] = Ri[2, i] * d[0] - Ri[0, i] * d[2]
        B[i, 5] = Ri[0, i] * d[1] - Ri[1, i] * d[0]
    if not tangent:
        return
    H = s.H
    for i in range(6):
        for j in range(6):
            H[i, j] = (EA / L) * a[i] * a[j]
    H[1, 1] += Nax * g11 + kz1
    H[2, 2] += Nax * g11 + ky1
    H[4, 4] += Nax * g44 + ky3
    H[5, 5] += Nax * g44 + kz3
    H[1, 5] += -0.1 * Nax + kz2
    H[5, 1] += -0.1 * Nax + kz2
    H[2, 4] += 0.1 * Nax + ky2
    H[4, 2] += 0.1 * Nax + ky2
    H[3, 3] += kt
    HB = s.HB
    for i in range(6):
        for j in range(12):
            HB[i, j] = 0.0
        for k in range(6):
            h = H[i, k]
            if h != 0.0:
                for j in range(12):
                    HB[i, j] += h * B[k, j]
    for i in range(12):
        for j in range(12):
            Kt[i, j] = 0.0
    for k in range(6):
        for i in range(12):
            b = B[k, i]
            if b != 0.0:
                for j in range(12):
                    Kt[i, j] += b * HB[k, j]

    # geometric part: derivative of B^T f at fixed f (see interface_B for the blocks)
    # Dm = d(J^-T(psi) m)/dpsi (rotations.d_jac_left_inv_T), E = Ri Dm JR
    pm = psi[0] * m0 + psi[1] * m1 + psi[2] * m2
    Dm = s.Dm
    mm = f[3:]
    for i in range(3):
        ppm = psi[i] * pm - mm[i] * pp
        for j in range(3):
            Dm[i, j] = ppm * psi[j] * cp_th + c * ((pm if i == j else 0.0) + psi[i] * mm[j]
                                                  - 2.0 * mm[i] * psi[j])
    Dm[0, 1] += 0.5 * m2
    Dm[0, 2] -= 0.5 * m1
    Dm[1, 0] -= 0.5 * m2
    Dm[1, 2] += 0.5 * m0
    Dm[2, 0] += 0.5 * m1
    Dm[2, 1] -= 0.5 * m0
    T = s.T
    for i in range(3):
        for j in range(3):
            T[i, j] = Dm[i, 0] * JR[0, j] + Dm[i, 1] * JR[1, j] + Dm[i, 2] * JR[2, j]
    E = s.E
    for i in range(3):
        for j in range(3):
            E[i, j] = Ri[i, 0] * T[0, j] + Ri[i, 1] * T[1, j] + Ri[i, 2] * T[2, j]
    dN = d[0] * Nw[0] + d[1] * Nw[1] + d[2] * Nw[2]
    for i in range(3):
        for j in range(3):
            # skew(N)[i, j] = -eps_ijk N_k ; d~ N~ = N d^T - (d.N) I
            Nt = _skew_entry(Nw, i, j)
            Mt = _skew_entry(Mw, i, j)
            dtNt = Nw[i] * d[j] - (dN if i == j else 0.0)
            Kt[i, 3 + j] += Nt
            Kt[3 + i, j] -= Nt
            Kt[3 + i, 3 + j] += dtNt + Mt + E[i, j]
            Kt[3 + i, 6 + j] += Nt
            Kt[3 + i, 9 + j] -= E[i, j]
            Kt[6 + i, 3 + j] -= Nt
            Kt[9 + i, 3 + j] += -Mt - E[i, j]
            Kt[9 + i, 9 + j] += E[i, j]


def body_state(ri, Ri, rj, Rj, L, EA, EIy, EIz, GJ):
    """Internal force g (12), tangent Kt (12x12) and modal force f (6) of one body, as new
    arrays (the allocating front door of :func:`body_internal`)."""
    s = body_scratch()
    g = np.empty(12)
    Kt = np.empty((12, 12))
    body_internal(np.ascontiguousarray(ri, dtype=np.float64),
                  np.ascontiguousarray(Ri, dtype=np.float64),
                  np.ascontiguousarray(rj, dtype=np.float64),
                  np.ascontiguousarray(Rj, dtype=np.float64), float(L), float(EA),
                  float(EIy), float(EIz), float(GJ), True, True, s, g, Kt)
    return g, Kt, s.f.copy()


@njit(cache=True)
def _skew_entry(v, i, j):
    """(v~)[i, j]."""
    if i == j:
        return 0.0
    if i == 0:
        return -v[2] if j == 1 else v[1]
    if i == 1:
        return v[2] if j == 0 else -v[0]
    return -v[1] if j == 0 else v[0]


@njit(cache=True)
def chain_energy(r, R, props) -> float:
    """Total elastic energy of the bodies [J]."""
    total = 0.0
    for k in range(props.shape[0]):
        L, EA, EIy, EIz, GJ = props[k, 0], props[k, 1], props[k, 2], props[k, 3], props[k, 4]
        q, _ = elastic_coordinates(r[k], R[k], r[k + 1], R[k + 1], L)
        e = q[0] + 0.5 * (q @ (bowing_matrix(L) @ q))
        total += 0.5 * EA / L * e * e + 0.5 * (q @ (bending_stiffness(L, EIy, EIz, GJ) @ q))
    return total


def chain_internal(r, R, props):
    """All bodies at once (allocating; for tests and set-up, the time step assembles body
    by body). r (N+1,3), R (N+1,3,3), props (N,5) = [L, EA, EIy, EIz, GJ].
    Returns g (N,12), Kt (N,12,12), f (N,6)."""
    nb = props.shape[0]
    g = np.empty((nb, 12))
    Kt = np.empty((nb, 12, 12))
    f = np.empty((nb, 6))
    s = body_scratch()
    r = np.ascontiguousarray(r, dtype=np.float64)
    R = np.ascontiguousarray(R, dtype=np.float64)
    for k in range(nb):
        p = props[k]
        body_internal(r[k], R[k], r[k + 1], R[k + 1], float(p[0]), float(p[1]), float(p[2]),
                      float(p[3]), float(p[4]), True, True, s, g[k], Kt[k])
        f[k] = s.f
    return g, Kt, f


def section_results(r: np.ndarray, Fb: np.ndarray, EI: np.ndarray) -> dict[str, np.ndarray]:
    """Section results at both ends of every body from its end forces.

    ``Fb`` (N,12) is the body's out-of-balance vector: internal forces minus its share of
    the distributed loads (plus inertia in dynamics), i.e. the finite-element "end forces"
    K u - f_eq. Subtracting the consistent load share is what makes the end values true
    section forces (a pinned end shows no bending moment, and no fixed-end moment of the
    lumped weight is reported as bending).

    Returns arrays of shape (N,): ``tension_i``, ``tension_j`` the effective tension at
    each end [N] (submerged weight is applied, so the axial force is the effective
    tension), ``tension`` their mean; ``force_i/j`` and ``moment_i/j`` (N,3) [N, N.m,
    global] that the part of the line *below* the section exerts on the part *above*;
    ``bending_i``, ``bending_j`` the bending moment magnitudes (torsion removed) [N.m] and
    ``curvature_i``, ``curvature_j`` = bending / EI [1/m].
    """
    d = r[1:] - r[:-1]
    t = d / np.linalg.norm(d, axis=1)[:, None]
    f_i, f_j = -Fb[:, 0:3], Fb[:, 6:9]
    m_i, m_j = -Fb[:, 3:6], Fb[:, 9:12]
    dot = lambda a, b: np.einsum("ij,ij->i", a, b)  # noqa: E731
    t_i, t_j = dot(f_i, t), dot(f_j, t)
    bend_i = np.linalg.norm(m_i - dot(m_i, t)[:, None] * t, axis=1)
    bend_j = np.linalg.norm(m_j - dot(m_j, t)[:, None] * t, axis=1)
    return {
        "tension": 0.5 * (t_i + t_j), "tension_i": t_i, "tension_j": t_j,
        "force_i": f_i, "force_j": f_j, "moment_i": m_i, "moment_j": m_j,
        "bending_i": bend_i, "bending_j": bend_j,
        "curvature_i": bend_i / EI, "curvature_j": bend_j / EI,
    }
