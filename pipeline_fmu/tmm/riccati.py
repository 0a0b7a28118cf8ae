"""Riccati transfer matrix method (Horner & Pilkey; Rui et al. 2020).

Instead of multiplying transfer matrices from end to end (which amplifies the growing
solution exp(L/lambda) of a tensioned beam until the boundary solve loses every digit), it
carries the relation  F_k = Sigma_k x_k + e_k  between the interface force and the motion
of node k from the top end down, applies the bottom boundary condition, and recovers every
state by back substitution  x_k = M_k x_k+1 + m_k.  Sigma_k is minus the condensed stiffness of
the line above node k, so every small solve is well conditioned. O(N), and equivalent to a
block LU factorisation of the block-tridiagonal system.

The sweep is split in two, so that a Newton iteration can reuse a factorisation with a new
right-hand side (modified Newton, :mod:`pipeline_fmu.integrators.generalized_alpha`):

- :func:`riccati_factor` depends on the matrices and on which end components are
  prescribed: it LU-factors every W_k (the condensed stiffness above node k minus the
  body's own block), stores M_k and factors the bottom boundary matrix;
- :func:`riccati_solve` carries a right-hand side (and the prescribed end values) through
  the stored factors: forward for m_k and e_k, then back substitution.

Both are written in scalar loops over n x n blocks (n = 6 unknowns per node, or 3 for the
planar reduction, :mod:`pipeline_fmu.tmm.planar`) with LU and partial pivoting written out:
at this size LAPACK's call overhead and the allocation of its result cost more than the
arithmetic. A factorisation lives in a :class:`RiccatiFactor` allocated once per line.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit



class RiccatiFactor(NamedTuple):
    """A stored Riccati factorisation of a line of ``N`` bodies (arrays sized for n = 6;
    the planar reduction uses their leading 3 x 3 part)."""

    LU: np.ndarray  # (N,6,6) LU factors of W_k
    piv: np.ndarray  # (N,6) int64 row pivots
    Ms: np.ndarray  # (N,6,6) M_k
    ms: np.ndarray  # (N,6) m_k of the last solve
    Hx: np.ndarray  # (6,6) top parametrisation x_0 = Hx u + hx
    HF: np.ndarray  # (6,6) F_0 = HF u + hF
    Sig: np.ndarray  # (6,6) Sigma at the bottom node
    G: np.ndarray  # (6,6) LU factors of the bottom boundary matrix
    pg: np.ndarray  # (6,) int64 its pivots
    v1: np.ndarray  # (6,) scratch vectors
    v2: np.ndarray
    v3: np.ndarray
    W: np.ndarray  # (6,6) scratch matrix


def riccati_workspace(n_bodies: int) -> RiccatiFactor:
    nb = max(int(n_bodies), 1)
    return RiccatiFactor(np.zeros((nb, 6, 6)), np.zeros((nb, 6), np.int64),
                         np.zeros((nb, 6, 6)), np.zeros((nb, 6)), np.zeros((6, 6)),
                         np.zeros((6, 6)), np.zeros((6, 6)), np.zeros((6, 6)),
                         np.zeros(6, np.int64), np.zeros(6), np.zeros(6), np.zeros(6),
                         np.zeros((6, 6)))


@njit(cache=True)
def lu_factor(A, n, piv) -> bool:
    """LU with partial pivoting of the leading n x n block of A, in place (unit lower L
    below the diagonal, U on and above); ``piv`` (n,) the row swapped with row c at
    column c. False if a pivot is zero (singular)."""
    for c in range(n):
        p = c
        big = abs(A[c, c])
        for i in range(c + 1, n):
            if abs(A[i, c]) > big:
                big = abs(A[i, c])
                p = i
        piv[c] = p
        if not big > 0.0:
            return False
        if p != c:
            for j in range(n):
                tmp = A[c, j]
                A[c, j] = A[p, j]
                A[p, j] = tmp
        inv = 1.0 / A[c, c]
        for i in range(c + 1, n):
            f = A[i, c] * inv
            A[i, c] = f
            if f != 0.0:
                for j in range(c + 1, n):
                    A[i, j] -= f * A[c, j]
    return True


@njit(cache=True)
def lu_solve(LU, n, piv, b) -> None:
    """Solve with the factors of :func:`lu_factor`, in place on the vector b (n,)."""
    for c in range(n):
        p = piv[c]
        if p != c:
            tmp = b[c]
            b[c] = b[p]
            b[p] = tmp
    for i in range(1, n):
        acc = b[i]
        for j in range(i):
            acc -= LU[i, j] * b[j]
        b[i] = acc
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= LU[i, j] * b[j]
        b[i] = acc / LU[i, i]


@njit(cache=True)
def riccati_factor(Kb, Sn, n, E0, fix0, EN, fixN, f) -> int:
    """Factor the block-tridiagonal system of bodies Kb (N, >=2n, >=2n; blocks
    A = [:n,:n], B = [:n,n:2n], C = [n:2n,:n], D = [n:2n,n:2n]) and nodes Sn (N+1, >=n,
    >=n) with the end bases E0, EN (n,n; columns = local directions) and the prescribed
    masks fix0, fixN (n,) into ``f`` (:class:`RiccatiFactor`). Returns -1, or the body
    index whose W_k is singular (N for the bottom boundary matrix)."""
    nb = Kb.shape[0]
    Hx = f.Hx
    HF = f.HF
    Sig = f.Sig
    W = f.W
    v = f.v1
    # top: x_0 = E0 (Pf u + Pp val0), F_0 = E0 Pp u - S0 x_0 + s0
    for i in range(n):
        for j in range(n):
            Hx[i, j] = 0.0 if fix0[j] else E0[i, j]
    for i in range(n):
        for j in range(n):
            acc = E0[i, j] if fix0[j] else 0.0
            for l in range(n):
                acc -= Sn[0, i, l] * Hx[l, j]
            HF[i, j] = acc
    for k in range(nb):
        LU = f.LU[k]
        Mk = f.Ms[k]
        # W = HF - A Hx (top body) or Sigma - A
        for i in range(n):
            for j in range(n):
                if k == 0:
                    acc = HF[i, j]
                    for l in range(n):
                        acc -= Kb[0, i, l] * Hx[l, j]
                else:
                    acc = Sig[i, j] - Kb[k, i, j]
                LU[i, j] = acc
        if not lu_factor(LU, n, f.piv[k]):
            return k
        # M = W^-1 B (times Hx for the top body)
        for j in range(n):
            for i in range(n):
                v[i] = Kb[k, i, n + j]
            lu_solve(LU, n, f.piv[k], v)
            for i in range(n):
                W[i, j] = v[i]
        for i in range(n):
            for j in range(n):
                if k == 0:
                    acc = 0.0
                    for l in range(n):
                        acc += Hx[i, l] * W[l, j]
                    Mk[i, j] = acc
                else:
                    Mk[i, j] = W[i, j]
        # Sigma_k+1 = -(C M + D + S_k+1)
        for i in range(n):
            for j in range(n):
                acc = Kb[k, n + i, n + j] + Sn[k + 1, i, j]
                for l in range(n):
                    acc += Kb[k, n + i, l] * Mk[l, j]
                Sig[i, j] = -acc
    # bottom: Sigma x_N + e + reaction = 0, reaction only in prescribed local components:
    # rows c of  [E^T Sigma E] y = -E^T e  (free) or  y_c = val_c  (prescribed), x_N = E y
    G = f.G
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for l in range(n):
                acc += Sig[i, l] * EN[l, j]
            W[i, j] = acc
    for c in range(n):
        for j in range(n):
            if fixN[c]:
                G[c, j] = 1.0 if c == j else 0.0
            else:
                acc = 0.0
                for l in range(n):
                    acc += EN[l, c] * W[l, j]
                G[c, j] = acc
    if not lu_factor(G, n, f.pg):
        return nb
    return -1


@njit(cache=True)
def riccati_solve(Kb, Sn, rb, sn, n, E0, fix0, val0, EN, fixN, valN, f, x) -> None:
    """Solve the system factored by :func:`riccati_factor` (the same Kb, Sn, ends) for the
    body right-hand sides rb (N, >=2n), node right-hand sides sn (N+1, >=n) and prescribed
    end values val0, valN (n,; local components); x (N+1, >=n) receives the solution."""
    nb = Kb.shape[0]
    Hx = f.Hx
    e = f.v2
    hx = f.v3
    v = f.v1
    # top: hx = E0 Pp val0, hF = s0 - S0 hx
    for i in range(n):
        acc = 0.0
        for c in range(n):
            if fix0[c]:
                acc += E0[i, c] * val0[c]
        hx[i] = acc
    for k in range(nb):
        mk = f.ms[k]
        # rhs = A hx - hF - r_a (top body) or -e - r_a
        for i in range(n):
            if k == 0:
                acc = -sn[0, i] - rb[0, i]
                for l in range(n):
                    acc += Sn[0, i, l] * hx[l] + Kb[0, i, l] * hx[l]
            else:
                acc = -e[i] - rb[k, i]
            v[i] = acc
        lu_solve(f.LU[k], n, f.piv[k], v)
        if k == 0:
            for i in range(n):
                acc = hx[i]
                for l in range(n):
                    acc += Hx[i, l] * v[l]
                mk[i] = acc
        else:
            for i in range(n):
                mk[i] = v[i]
        # e_k+1 = s_k+1 + r_b - C m
        for i in range(n):
            acc = sn[k + 1, i] + rb[k, n + i]
            for l in range(n):
                acc -= Kb[k, n + i, l] * mk[l]
            e[i] = acc
    for c in range(n):
        if fixN[c]:
            v[c] = valN[c]
        else:
            acc = 0.0
            for l in range(n):
                acc += EN[l, c] * e[l]
            v[c] = -acc
    lu_solve(f.G, n, f.pg, v)
    for i in range(n):
        acc = 0.0
        for l in range(n):
            acc += EN[i, l] * v[l]
        x[nb, i] = acc
    for k in range(nb - 1, -1, -1):
        for i in range(n):
            acc = f.ms[k, i]
            for l in range(n):
                acc += f.Ms[k, i, l] * x[k + 1, l]
            x[k, i] = acc


@njit(cache=True)
def top_parametrisation(E0, fix0, val0, S0, s0):
    """Node-0 state as affine in n unknowns u (free motion components and the reactions of
    the prescribed ones): x_0 = Hx u + hx, F_0 = HF u + hF (n = E0.shape[0]; used by the
    classic transfer matrix method)."""
    n = E0.shape[0]
    Pp = np.diag(fix0.astype(np.float64))
    Pf = np.eye(n) - Pp
    Hx = E0 @ Pf
    hx = E0 @ (Pp @ val0)
    HF = E0 @ Pp - S0 @ Hx
    hF = s0 - S0 @ hx
    return Hx, hx, HF, hF


def riccati_kernel(Kb, rb, Sn, sn, E0, fix0, val0, EN, fixN, valN):
    """Factor and solve in one call; n = Sn.shape[1] unknowns per node (6, or 3 for the
    planar reduction), Kb (N,2n,2n), rb (N,2n). Returns x (N+1,n); raises
    ``numpy.linalg.LinAlgError`` on a singular block."""
    c = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
    Kb, rb, Sn, sn, E0, val0, EN, valN = map(c, (Kb, rb, Sn, sn, E0, val0, EN, valN))
    fix0 = np.ascontiguousarray(fix0, dtype=np.bool_)
    fixN = np.ascontiguousarray(fixN, dtype=np.bool_)
    n = Sn.shape[1]
    f = riccati_workspace(Kb.shape[0])
    bad = riccati_factor(Kb, Sn, n, E0, fix0, EN, fixN, f)
    if bad >= 0:
        where = "the bottom boundary matrix" if bad == Kb.shape[0] else f"body {bad}"
        raise np.linalg.LinAlgError(f"singular matrix in the Riccati sweep at {where}")
    x = np.empty((Kb.shape[0] + 1, n))
    riccati_solve(Kb, Sn, rb, sn, n, E0, fix0, val0, EN, fixN, valN, f, x)
    return x


@njit(cache=True)
def interface_forces(Kb, rb, x):
    """F_k = A x_k + B x_k+1 - r_a: the force body k needs at node k (k < N)."""
    nb = Kb.shape[0]
    F = np.zeros((nb + 1, 6))
    for k in range(nb):
        for i in range(6):
            acc = -rb[k, i]
            for j in range(6):
                acc += Kb[k, i, j] * x[k, j] + Kb[k, i, 6 + j] * x[k + 1, j]
            F[k, i] = acc
    return F
