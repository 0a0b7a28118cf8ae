"""Riccati transfer matrix method (Horner & Pilkey; Rui et al. 2020).

Instead of multiplying transfer matrices from end to end (which amplifies the growing
solution exp(L/lambda) of a tensioned beam until the boundary solve loses every digit), it
carries the relation  F_k = Sigma_k x_k + e_k  between the interface force and the motion
of node k from the top end down, applies the bottom boundary condition, and recovers every
state by back substitution  x_k = M_k x_k+1 + m_k.  Sigma_k is minus the condensed stiffness of
the line above node k, so every 6x6 solve is well conditioned. O(N), and equivalent to a
block LU factorisation of the block-tridiagonal system.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .base import ChainSolution, ChainSystem, LinearSolver


@njit(cache=True)
def top_parametrisation(E0, fix0, val0, S0, s0):
    """Node-0 state as affine in 6 unknowns u (free motion components and the reactions of
    the prescribed ones): x_0 = Hx u + hx, F_0 = HF u + hF. Size-generic: n = 6 degrees of
    freedom per node, or 3 for the planar reduction (tmm/planar.py)."""
    n = E0.shape[0]
    Pp = np.diag(fix0.astype(np.float64))
    Pf = np.eye(n) - Pp
    Hx = E0 @ Pf
    hx = E0 @ (Pp @ val0)
    HF = E0 @ Pp - S0 @ Hx
    hF = s0 - S0 @ hx
    return Hx, hx, HF, hF


@njit(cache=True)
def end_solve(EN, fixN, valN, Sig, e):
    """Bottom condition  Sigma x_N + e + reaction = 0, reaction only in prescribed local
    components; returns x_N (global)."""
    n = EN.shape[0]
    G = EN.T @ Sig @ EN
    h = EN.T @ e
    A = np.zeros((n, n))
    b = np.zeros(n)
    for c in range(n):
        if fixN[c]:
            A[c, c] = 1.0
            b[c] = valN[c]
        else:
            A[c] = G[c]
            b[c] = -h[c]
    return EN @ np.linalg.solve(A, b)


@njit(cache=True)
def riccati_kernel(Kb, rb, Sn, sn, E0, fix0, val0, EN, fixN, valN):
    """Riccati sweep and back substitution; n = Sn.shape[1] unknowns per node (6, or 3 for
    the planar reduction), Kb (N,2n,2n), rb (N,2n). Returns x (N+1,n)."""
    nb = Kb.shape[0]
    n = Sn.shape[1]
    Ms = np.empty((nb, n, n))
    ms = np.empty((nb, n))
    Hx, hx, HF, hF = top_parametrisation(E0, fix0, val0, Sn[0], sn[0])
    Sig = np.zeros((n, n))
    e = np.zeros(n)
    for k in range(nb):
        A = Kb[k, :n, :n]
        B = Kb[k, :n, n:]
        C = Kb[k, n:, :n]
        D = Kb[k, n:, n:]
        if k > 0:
            Hx = np.eye(n)
            hx = np.zeros(n)
            HF = Sig
            hF = e
        W = HF - A @ Hx
        rhs = np.empty((n, n + 1))
        rhs[:, :n] = B
        rhs[:, n] = A @ hx - hF - rb[k, :n]
        sol = np.linalg.solve(W, rhs)
        Mk = Hx @ sol[:, :n]
        mk = Hx @ sol[:, n] + hx
        Ms[k] = Mk
        ms[k] = mk
        Sig = -(C @ Mk + D + Sn[k + 1])
        e = sn[k + 1] + rb[k, n:] - C @ mk
    x = np.empty((nb + 1, n))
    x[nb] = end_solve(EN, fixN, valN, Sig, e)
    for k in range(nb - 1, -1, -1):
        x[k] = Ms[k] @ x[k + 1] + ms[k]
    return x


@njit(cache=True)
def interface_forces(Kb, rb, x):
    """F_k = A x_k + B x_k+1 - r_a: the force body k needs at node k (k < N)."""
    nb = Kb.shape[0]
    F = np.zeros((nb + 1, 6))
    for k in range(nb):
        F[k] = Kb[k, :6, :6] @ x[k] + Kb[k, :6, 6:] @ x[k + 1] - rb[k, :6]
    return F


def finish(system: ChainSystem, x: np.ndarray) -> ChainSolution:
    return ChainSolution(system, x)


class RiccatiTMM(LinearSolver):
    name = "riccati"

    def solve(self, system: ChainSystem) -> ChainSolution:
        s = system
        x = riccati_kernel(s.Kb, s.rb, s.Sn, s.sn, s.E0, s.fix0, s.val0, s.EN, s.fixN, s.valN)
        return finish(system, x)
