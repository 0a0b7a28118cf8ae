"""The planar reduction of a chain step: 3 unknowns per node instead of 6.

When the line, its loads and its motion lie in one vertical plane (unit normal n, in-plane
horizontal direction h = n x z), the equations of a :class:`ChainSystem` decouple: the
in-plane unknowns (translation along h and z, rotation about n) do not drive the
out-of-plane ones (translation along n, rotations about h and z), and the right-hand side
has no out-of-plane part. With the per-node basis (global frame, 6x3)

    T = [[h, z, 0], [0, 0, n]]      (x_k = T y_k, y = [u_h, u_z, theta_n])

the system reduces by Galerkin projection with Tb = diag(T, T) (12x6):

    K_r = Tb^T K_k Tb (6x6),  r_r = Tb^T r_k,  S_r = T^T S_k T (3x3),  s_r = T^T s_k,

which is exact when the system decouples: its solution lifted back, x = T y, solves the
full system with the out-of-plane increments exactly zero. The end conditions reduce too:
each end's prescribed local directions (columns of E where fix) span a subspace P; P must
split the plane (the projector onto P maps in-plane vectors into the plane), and the reduced
basis is the eigenbasis of T^T P T (a 2x2 block for the translations, 1x1 for the rotation
about n) with the prescribed values projected onto it. An end whose prescribed subspace or
prescribed motion leaves the plane makes the solve raise :class:`NotPlanarError`.

The 3-DOF Riccati kernel fuses the reduction into the sweep (no reduced arrays are
stored) and solves its 3x3 systems by Gaussian elimination with partial pivoting written
out (LAPACK's call overhead dominates at that size). Callers see a normal
:class:`ChainSolution` of the full system (``backward_error``, ``F``, reactions).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .base import ChainSolution, ChainSystem, LinearSolver
from .riccati import end_solve, finish, top_parametrisation


class NotPlanarError(ValueError):
    """The system handed to the planar solver is not planar (an end condition or its
    prescribed motion leaves the plane)."""


def plane_basis(normal: np.ndarray) -> np.ndarray:
    """The per-node in-plane basis T (6,3), global frame: columns [h; 0], [z; 0], [0; n]
    with z = (0, 0, 1) and h = n x z (the plane's horizontal direction). ``normal`` must be
    a horizontal unit vector (the normal of a vertical plane)."""
    n = np.asarray(normal, float)
    n = n / np.linalg.norm(n)
    if abs(n[2]) > 1e-12:
        raise ValueError(f"the plane normal {n.tolist()} is not horizontal")
    z = np.array([0.0, 0.0, 1.0])
    h = np.cross(n, z)
    T = np.zeros((6, 3))
    T[:3, 0] = h
    T[:3, 1] = z
    T[3:, 2] = n
    return T


@njit(cache=True)
def _reduce_body(K, r, T, Kr, rr):
    """Kr (6,6) = Tb^T K Tb and rr (6,) = Tb^T r for one body, Tb = diag(T, T)."""
    KT = np.zeros((12, 6))
    for i in range(12):
        for bj in range(2):
            for j in range(6):
                kij = K[i, 6 * bj + j]
                if kij != 0.0:
                    for c in range(3):
                        KT[i, 3 * bj + c] += kij * T[j, c]
    for a in range(6):
        rr[a] = 0.0
        for b in range(6):
            Kr[a, b] = 0.0
    for bi in range(2):
        for i in range(6):
            for c in range(3):
                t = T[i, c]
                if t != 0.0:
                    a = 3 * bi + c
                    rr[a] += t * r[6 * bi + i]
                    for b in range(6):
                        Kr[a, b] += t * KT[6 * bi + i, b]


@njit(cache=True)
def _reduce_node(S, s, T, Sr, sr):
    """Sr (3,3) = T^T S T and sr (3,) = T^T s for one node."""
    for a in range(3):
        sr[a] = 0.0
        for i in range(6):
            sr[a] += T[i, a] * s[i]
        for b in range(3):
            acc = 0.0
            for i in range(6):
                if T[i, a] != 0.0:
                    for j in range(6):
                        acc += T[i, a] * S[i, j] * T[j, b]
            Sr[a, b] = acc


@njit(cache=True)
def reduce_system(Kb, rb, Sn, sn, T):
    """The reduced body and node arrays (N,6,6), (N,6), (N+1,3,3), (N+1,3)."""
    nb = Kb.shape[0]
    Kr = np.empty((nb, 6, 6))
    rr = np.empty((nb, 6))
    Sr = np.empty((nb + 1, 3, 3))
    sr = np.empty((nb + 1, 3))
    for k in range(nb):
        _reduce_body(Kb[k], rb[k], T, Kr[k], rr[k])
    for k in range(nb + 1):
        _reduce_node(Sn[k], sn[k], T, Sr[k], sr[k])
    return Kr, rr, Sr, sr


@njit(cache=True)
def _solve3(W, rhs):
    """Solve W X = rhs in place (W (3,3) destroyed, rhs (3,m) becomes X) by Gaussian
    elimination with partial pivoting. Returns False if W is singular."""
    m = rhs.shape[1]
    for c in range(3):
        p = c
        big = abs(W[c, c])
        for i in range(c + 1, 3):
            if abs(W[i, c]) > big:
                big = abs(W[i, c])
                p = i
        if not big > 0.0:
            return False
        if p != c:
            for j in range(3):
                tmp = W[c, j]
                W[c, j] = W[p, j]
                W[p, j] = tmp
            for j in range(m):
                tmp = rhs[c, j]
                rhs[c, j] = rhs[p, j]
                rhs[p, j] = tmp
        inv = 1.0 / W[c, c]
        for i in range(c + 1, 3):
            f = W[i, c] * inv
            if f != 0.0:
                for j in range(c + 1, 3):
                    W[i, j] -= f * W[c, j]
                for j in range(m):
                    rhs[i, j] -= f * rhs[c, j]
    for c in range(2, -1, -1):
        inv = 1.0 / W[c, c]
        for j in range(m):
            acc = rhs[c, j]
            for i in range(c + 1, 3):
                acc -= W[c, i] * rhs[i, j]
            rhs[c, j] = acc * inv
    return True


@njit(cache=True)
def planar_riccati_kernel(Kb, rb, Sn, sn, T, E0, fix0, val0, EN, fixN, valN):
    """Riccati sweep of the reduced system (3 unknowns per node), with the reduction of
    each body and node done on the fly, then back substitution and the lift x = T y.
    E0/EN (3,3), fix (3,), val (3,) are the reduced end conditions. Returns
    (x (N+1,6) global, index of the body whose 3x3 solve was singular or -1)."""
    nb = Kb.shape[0]
    Ms = np.empty((nb, 3, 3))
    ms = np.empty((nb, 3))
    Kr = np.empty((6, 6))
    rr = np.empty(6)
    Sr = np.empty((3, 3))
    sr = np.empty(3)
    W = np.empty((3, 3))
    rhs = np.empty((3, 4))
    Sig = np.empty((3, 3))
    e = np.empty(3)
    x = np.zeros((nb + 1, 6))
    _reduce_node(Sn[0], sn[0], T, Sr, sr)
    Hx, hx, HF, hF = top_parametrisation(E0, fix0, val0, Sr, sr)
    for k in range(nb):
        _reduce_body(Kb[k], rb[k], T, Kr, rr)
        # W = HF - A Hx, rhs = [B | A hx - hF - r_a]  (Hx = I, hx = 0, HF = Sig, hF = e
        # below the top node)
        for i in range(3):
            for j in range(3):
                if k == 0:
                    acc = HF[i, j]
                    for l in range(3):
                        acc -= Kr[i, l] * Hx[l, j]
                else:
                    acc = Sig[i, j] - Kr[i, j]
                W[i, j] = acc
                rhs[i, j] = Kr[i, 3 + j]
            if k == 0:
                acc = -hF[i] - rr[i]
                for l in range(3):
                    acc += Kr[i, l] * hx[l]
            else:
                acc = -e[i] - rr[i]
            rhs[i, 3] = acc
        if not _solve3(W, rhs):
            return x, k
        if k == 0:
            for i in range(3):
                for j in range(3):
                    acc = 0.0
                    for l in range(3):
                        acc += Hx[i, l] * rhs[l, j]
                    Ms[k, i, j] = acc
                acc = hx[i]
                for l in range(3):
                    acc += Hx[i, l] * rhs[l, 3]
                ms[k, i] = acc
        else:
            for i in range(3):
                for j in range(3):
                    Ms[k, i, j] = rhs[i, j]
                ms[k, i] = rhs[i, 3]
        # Sig = -(C M + D + S_k+1),  e = s_k+1 + r_b - C m
        _reduce_node(Sn[k + 1], sn[k + 1], T, Sr, sr)
        for i in range(3):
            for j in range(3):
                acc = Kr[3 + i, 3 + j] + Sr[i, j]
                for l in range(3):
                    acc += Kr[3 + i, l] * Ms[k, l, j]
                Sig[i, j] = -acc
            acc = sr[i] + rr[3 + i]
            for l in range(3):
                acc -= Kr[3 + i, l] * ms[k, l]
            e[i] = acc
    y = end_solve(EN, fixN, valN, Sig, e)
    y_next = np.empty(3)
    for k in range(nb, -1, -1):
        if k < nb:
            y_next[:] = y
            for i in range(3):
                acc = ms[k, i]
                for l in range(3):
                    acc += Ms[k, i, l] * y_next[l]
                y[i] = acc
        for i in range(6):
            x[k, i] = T[i, 0] * y[0] + T[i, 1] * y[1] + T[i, 2] * y[2]
    return x, -1


@njit(cache=True)
def _reduce_end_kernel(E, fix, val, T, tol):
    """Numba body of :func:`reduce_end`; returns (E_r, fix_r, val_r, status, size):
    status 0 = ok, 1 = the prescribed directions mix in- and out-of-plane motion, 2 = the
    prescribed motion leaves the plane (by ``size``), 3 = the prescribed translations do
    not split the plane."""
    Er = np.eye(3)
    fr = np.zeros(3, np.bool_)
    vr = np.zeros(3)
    P = np.zeros((6, 6))  # projector onto the prescribed directions
    v = np.zeros(6)  # prescribed motion, global
    for c in range(6):
        if fix[c]:
            for i in range(6):
                v[i] += E[i, c] * val[c]
                for j in range(6):
                    P[i, j] += E[i, c] * E[j, c]
    PT = P @ T
    Pr = T.T @ PT
    if np.max(np.abs(PT - T @ Pr)) > tol:
        return Er, fr, vr, 1, 0.0
    vt = T.T @ v
    leak = np.max(np.abs(v - T @ vt))
    if leak > tol * (1.0 + np.max(np.abs(v))):
        return Er, fr, vr, 2, leak
    tr = Pr[0, 0] + Pr[1, 1]
    if tr > 1.5:
        fr[0] = True
        fr[1] = True
    elif tr > 0.5:  # one prescribed in-plane translation direction: the eigenvector of 1
        c = 0 if Pr[0, 0] >= Pr[1, 1] else 1
        norm = np.sqrt(Pr[0, c] ** 2 + Pr[1, c] ** 2)
        u0 = Pr[0, c] / norm
        u1 = Pr[1, c] / norm
        if max(abs(Pr[0, 0] - u0 * u0), abs(Pr[0, 1] - u0 * u1),
               abs(Pr[1, 1] - u1 * u1)) > tol:
            return Er, fr, vr, 3, 0.0
        Er[0, 0], Er[1, 0] = u0, u1
        Er[0, 1], Er[1, 1] = -u1, u0
        fr[0] = True
    fr[2] = Pr[2, 2] > 0.5
    vr = Er.T @ vt
    return Er, fr, vr, 0, 0.0


def reduce_end(E: np.ndarray, fix: np.ndarray, val: np.ndarray, T: np.ndarray,
               tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reduced end condition (E_r (3,3), fix_r (3,) bool, val_r (3,)) of a full one (E (6,6)
    orthonormal columns = local directions, global frame; fix (6,) prescribed; val (6,)
    prescribed values [m, rad]). Raises :class:`NotPlanarError` when the prescribed
    subspace does not split the plane or the prescribed motion leaves it (by more than
    ``tol``, relative to 1 + its size)."""
    Er, fr, vr, status, size = _reduce_end_kernel(
        np.ascontiguousarray(E, dtype=np.float64), np.ascontiguousarray(fix, dtype=np.bool_),
        np.ascontiguousarray(val, dtype=np.float64), T, tol)
    if status == 1:
        raise NotPlanarError("an end's prescribed directions mix in-plane and out-of-plane "
                             "motion")
    if status == 2:
        raise NotPlanarError(f"an end's prescribed motion leaves the plane (out-of-plane "
                             f"part {size:.3g})")
    if status == 3:
        raise NotPlanarError("an end's prescribed translations do not split the plane")
    return Er, fr, vr


# out-of-plane share of the right-hand side above which the system is not planar: far
# above rounding (a planar line leaves ~1e-16), far below any real out-of-plane load
OUT_OF_PLANE_TOLERANCE = 1e-8


@njit(cache=True)
def _out_of_plane_share(rb, sn, T):
    """max |out-of-plane part| / max |in-plane part| of the body and node right-hand sides
    (components per node: the residual minus its projection T T^T on the plane)."""
    out = 0.0
    inp = 0.0
    v = np.empty(6)
    for k in range(rb.shape[0] + sn.shape[0]):
        for half in range(2 if k < rb.shape[0] else 1):
            for i in range(6):
                v[i] = rb[k, 6 * half + i] if k < rb.shape[0] else sn[k - rb.shape[0], i]
            for i in range(6):
                p = 0.0
                for c in range(3):
                    t = T[0, c] * v[0] + T[1, c] * v[1] + T[2, c] * v[2] + T[3, c] * v[3] \
                        + T[4, c] * v[4] + T[5, c] * v[5]
                    p += T[i, c] * t
                inp = max(inp, abs(p))
                out = max(out, abs(v[i] - p))
    return out / inp if inp > 0.0 else (0.0 if out == 0.0 else np.inf)


class PlanarTMM(LinearSolver):
    """Riccati TMM on the planar reduction (3 unknowns per node) of a planar ChainSystem;
    ``normal`` (3,) is the unit normal of the vertical plane, global frame."""

    name = "riccati-planar"

    def __init__(self, normal: np.ndarray):
        self.normal = np.asarray(normal, float) / np.linalg.norm(normal)
        self.T = plane_basis(self.normal)

    def reduced_ends(self, system: ChainSystem):
        """((E0r, fix0r, val0r), (ENr, fixNr, valNr)) of ``system``."""
        return (reduce_end(system.E0, system.fix0, system.val0, self.T),
                reduce_end(system.EN, system.fixN, system.valN, self.T))

    def solve(self, system: ChainSystem) -> ChainSolution:
        s = system
        # a right-hand side with an out-of-plane part (the state left the plane) has no
        # planar answer: ignoring that part would stall Newton instead of saying why
        if _out_of_plane_share(s.rb, s.sn, self.T) > OUT_OF_PLANE_TOLERANCE:
            raise NotPlanarError("the out-of-balance forces have an out-of-plane part (the "
                                 "line left the plane)")
        (E0, f0, v0), (EN, fN, vN) = self.reduced_ends(s)
        x, bad = planar_riccati_kernel(s.Kb, s.rb, s.Sn, s.sn, self.T, E0, f0, v0,
                                       EN, fN, vN)
        if bad >= 0:
            raise np.linalg.LinAlgError(f"singular 3x3 matrix in the planar Riccati sweep at "
                                        f"body {bad}")
        return finish(system, x)
