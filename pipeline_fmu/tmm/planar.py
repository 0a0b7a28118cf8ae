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

The reduced system is solved by the same Riccati sweep as the full one
(:func:`pipeline_fmu.tmm.riccati.riccati_factor` / ``riccati_solve`` with n = 3); the
compiled time step reduces each body and node as it assembles them
(:mod:`pipeline_fmu.assembly`). Callers of :class:`PlanarTMM` see a normal
:class:`ChainSolution` of the full system (``backward_error``, ``F``, reactions).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .base import ChainSystem, LinearSolver
from .riccati import riccati_kernel
from .solution import ChainSolution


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
def reduce_body(K, r, T, Kr, rr):
    """Kr (6,6) = Tb^T K Tb and rr (6,) = Tb^T r for one body, Tb = diag(T, T); the zeros
    of T (each column has at most two non-zero rows) are skipped; allocation-free."""
    for bi in range(2):
        for a in range(3):
            acc = 0.0
            for i in range(6):
                acc += T[i, a] * r[6 * bi + i]
            rr[3 * bi + a] = acc
            for bj in range(2):
                for c in range(3):
                    acc = 0.0
                    for i in range(6):
                        ta = T[i, a]
                        if ta != 0.0:
                            row = 6 * bi + i
                            for j in range(6):
                                tc = T[j, c]
                                if tc != 0.0:
                                    acc += ta * K[row, 6 * bj + j] * tc
                    Kr[3 * bi + a, 3 * bj + c] = acc


@njit(cache=True)
def reduce_node(S, s, T, Sr, sr):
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
        reduce_body(Kb[k], rb[k], T, Kr[k], rr[k])
    for k in range(nb + 1):
        reduce_node(Sn[k], sn[k], T, Sr[k], sr[k])
    return Kr, rr, Sr, sr


@njit(cache=True)
def lift_to(y, T, x):
    """x (N+1,6) = T y_k per node (the in-plane solution y (N+1, >=3) in global
    components)."""
    for k in range(x.shape[0]):
        y0, y1, y2 = y[k, 0], y[k, 1], y[k, 2]
        for i in range(6):
            x[k, i] = T[i, 0] * y0 + T[i, 1] * y1 + T[i, 2] * y2


def lift(y: np.ndarray, T: np.ndarray) -> np.ndarray:
    """x (N+1,6) = T y_k per node, as a new array."""
    x = np.empty((y.shape[0], 6))
    lift_to(np.ascontiguousarray(y, dtype=np.float64), np.ascontiguousarray(T, dtype=np.float64),
            x)
    return x


class PlanarScratch(NamedTuple):
    """Work arrays of :func:`reduce_end_to`."""

    P: np.ndarray  # (6,6)
    PT: np.ndarray  # (6,3)
    Pr: np.ndarray  # (3,3)
    v: np.ndarray  # (6,)
    vt: np.ndarray  # (3,)


def planar_scratch() -> PlanarScratch:
    return PlanarScratch(np.zeros((6, 6)), np.zeros((6, 3)), np.zeros((3, 3)), np.zeros(6),
                         np.zeros(3))


@njit(cache=True)
def reduce_end_to(E, fix, val, T, tol, Er, fr, vr, s) -> tuple[int, float]:
    """The reduced end condition of :func:`reduce_end` written into Er (3,3), fr (3,) bool
    and vr (3,), allocation-free (``s``: :class:`PlanarScratch`). Returns (status, size):
    status 0 = ok, 1 = the prescribed directions mix in- and out-of-plane motion, 2 = the
    prescribed motion leaves the plane (by ``size``), 3 = the prescribed translations do
    not split the plane."""
    P, PT, Pr, v, vt = s.P, s.PT, s.Pr, s.v, s.vt
    for i in range(3):
        fr[i] = False
        vr[i] = 0.0
        for j in range(3):
            Er[i, j] = 1.0 if i == j else 0.0
    for i in range(6):
        v[i] = 0.0
        for j in range(6):
            P[i, j] = 0.0
    for c in range(6):  # projector onto the prescribed directions, prescribed motion
        if fix[c]:
            for i in range(6):
                v[i] += E[i, c] * val[c]
                for j in range(6):
                    P[i, j] += E[i, c] * E[j, c]
    for i in range(6):
        for c in range(3):
            acc = 0.0
            for j in range(6):
                acc += P[i, j] * T[j, c]
            PT[i, c] = acc
    for a in range(3):
        for c in range(3):
            acc = 0.0
            for i in range(6):
                acc += T[i, a] * PT[i, c]
            Pr[a, c] = acc
    mix = 0.0
    for i in range(6):
        for c in range(3):
            acc = PT[i, c]
            for a in range(3):
                acc -= T[i, a] * Pr[a, c]
            mix = max(mix, abs(acc))
    if mix > tol:
        return 1, 0.0
    vmax = 0.0
    for a in range(3):
        acc = 0.0
        for i in range(6):
            acc += T[i, a] * v[i]
        vt[a] = acc
    leak = 0.0
    for i in range(6):
        vmax = max(vmax, abs(v[i]))
        leak = max(leak, abs(v[i] - (T[i, 0] * vt[0] + T[i, 1] * vt[1] + T[i, 2] * vt[2])))
    if leak > tol * (1.0 + vmax):
        return 2, leak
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
            return 3, 0.0
        Er[0, 0], Er[1, 0] = u0, u1
        Er[0, 1], Er[1, 1] = -u1, u0
        fr[0] = True
    fr[2] = Pr[2, 2] > 0.5
    for a in range(3):
        vr[a] = Er[0, a] * vt[0] + Er[1, a] * vt[1] + Er[2, a] * vt[2]
    return 0, 0.0


def reduce_end(E: np.ndarray, fix: np.ndarray, val: np.ndarray, T: np.ndarray,
               tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reduced end condition (E_r (3,3), fix_r (3,) bool, val_r (3,)) of a full one (E (6,6)
    orthonormal columns = local directions, global frame; fix (6,) prescribed; val (6,)
    prescribed values [m, rad]). Raises :class:`NotPlanarError` when the prescribed
    subspace does not split the plane or the prescribed motion leaves it (by more than
    ``tol``, relative to 1 + its size)."""
    Er, fr, vr = np.eye(3), np.zeros(3, np.bool_), np.zeros(3)
    status, size = reduce_end_to(
        np.ascontiguousarray(E, dtype=np.float64), np.ascontiguousarray(fix, dtype=np.bool_),
        np.ascontiguousarray(val, dtype=np.float64), np.ascontiguousarray(T, dtype=np.float64),
        float(tol), Er, fr, vr, planar_scratch())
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
def out_of_plane_share(rb, sn, T):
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
        if out_of_plane_share(s.rb, s.sn, self.T) > OUT_OF_PLANE_TOLERANCE:
            raise NotPlanarError("the out-of-balance forces have an out-of-plane part (the "
                                 "line left the plane)")
        (E0, f0, v0), (EN, fN, vN) = self.reduced_ends(s)
        Kr, rr, Sr, sr = reduce_system(s.Kb, s.rb, s.Sn, s.sn, self.T)
        y = riccati_kernel(Kr, rr, Sr, sr, E0, f0, v0, EN, fN, vN)
        return ChainSolution(system, lift(y, self.T))
