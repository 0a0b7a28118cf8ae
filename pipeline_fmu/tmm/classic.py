"""Classic transfer matrix method (the paper's eq. 27-30).

Each body becomes a 12x12 transfer matrix T_k with z_k+1 = T_k z_k + t_k for the state
z = [x; F]; the product of all of them relates the bottom state to the top state, the 6
boundary conditions at each end fix the 6 unknowns at the top, and the states are then
propagated down again. It is kept on purpose: for a tensioned beam T_k has eigenvalues
exp(+-L_k/lambda), lambda = sqrt(EI/T), so the product grows like exp(L/lambda) and the
boundary solve loses its digits near L/lambda = 40-50. The solver measures the backward
error of its own answer and raises :class:`LossOfAccuracyError` past ``threshold``.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .base import ChainSystem, LinearSolver, LossOfAccuracyError
from .riccati import lu_factor, lu_solve, top_parametrisation
from .solution import ChainSolution


@njit(cache=True)
def body_transfer(K, r, S_next, s_next, T, t, LU, piv, v) -> bool:
    """Transfer matrix T (12x12) and vector t (12) of one body followed by the node below
    it, written into T and t: x' = B^-1 (F + r_a - A x), F' = -(C x + D x' - r_b) - S' x'
    + s'. LU (6,6), piv (6,) int, v (6,) scratch. False if B is singular."""
    for i in range(6):
        for j in range(6):
            LU[i, j] = K[i, 6 + j]
    if not lu_factor(LU, 6, piv):
        return False
    # T[:6, :6] = -B^-1 A, T[:6, 6:] = B^-1, t[:6] = B^-1 r_a
    for j in range(13):
        for i in range(6):
            if j < 6:
                v[i] = -K[i, j]
            elif j < 12:
                v[i] = 1.0 if i == j - 6 else 0.0
            else:
                v[i] = r[i]
        lu_solve(LU, 6, piv, v)
        for i in range(6):
            if j < 12:
                T[i, j] = v[i]
            else:
                t[i] = v[i]
    # DS = D + S'; T[6:, :6] = -C - DS T[:6, :6], T[6:, 6:] = -DS T[:6, 6:],
    # t[6:] = r_b + s' - DS t[:6]
    for i in range(6):
        for j in range(12):
            acc = -K[6 + i, j] if j < 6 else 0.0
            for l in range(6):
                acc -= (K[6 + i, 6 + l] + S_next[i, l]) * T[l, j]
            T[6 + i, j] = acc
        acc = r[6 + i] + s_next[i]
        for l in range(6):
            acc -= (K[6 + i, 6 + l] + S_next[i, l]) * t[l]
        t[6 + i] = acc
    return True


@njit(cache=True)
def classic_kernel(Kb, rb, Sn, sn, E0, fix0, val0, EN, fixN, valN, x) -> bool:
    """The chain product of eq. 30 applied to the top parametrisation, the bottom boundary
    solve, and the states propagated down again; x (N+1,6) receives the solution. False if
    a B block or the boundary matrix is singular (once the product has overflowed)."""
    nb = Kb.shape[0]
    Hx, hx, HF, hF = top_parametrisation(E0, fix0, val0, Sn[0], sn[0])
    Z = np.empty((12, 6))
    Z[:6] = Hx
    Z[6:] = HF
    z = np.empty(12)
    z[:6] = hx
    z[6:] = hF
    Ts = np.empty((nb, 12, 12))
    ts = np.empty((nb, 12))
    LU = np.empty((6, 6))
    piv = np.zeros(6, np.int64)
    v = np.empty(6)
    Zn = np.empty((12, 6))
    zn = np.empty(12)
    for k in range(nb):
        if not body_transfer(Kb[k], rb[k], Sn[k + 1], sn[k + 1], Ts[k], ts[k], LU, piv, v):
            return False
        T = Ts[k]
        for i in range(12):   # the chain product T_1^N of eq. 30, applied to the top basis
            for j in range(6):
                acc = 0.0
                for l in range(12):
                    acc += T[i, l] * Z[l, j]
                Zn[i, j] = acc
            acc = ts[k, i]
            for l in range(12):
                acc += T[i, l] * z[l]
            zn[i] = acc
        Z[:, :] = Zn
        z[:] = zn
    # bottom: prescribed local motion components, and zero net force in the free ones
    # (the reaction at N is -F_N in the transfer convention)
    G = np.zeros((6, 6))
    b = np.zeros(6)
    for c in range(6):
        if fixN[c]:
            acc = valN[c]
            for l in range(6):
                acc -= EN[l, c] * z[l]
                for j in range(6):
                    G[c, j] += EN[l, c] * Z[l, j]
        else:
            acc = 0.0
            for l in range(6):
                acc -= EN[l, c] * z[6 + l]
                for j in range(6):
                    G[c, j] += EN[l, c] * Z[6 + l, j]
        b[c] = acc
    if not lu_factor(G, 6, piv):
        return False
    lu_solve(G, 6, piv, b)
    zz = np.empty(12)
    for i in range(12):
        acc = 0.0
        for j in range(6):
            acc += (Hx[i, j] if i < 6 else HF[i - 6, j]) * b[j]
        zz[i] = acc + (hx[i] if i < 6 else hF[i - 6])
    x[0] = zz[:6]
    for k in range(nb):
        for i in range(12):
            acc = ts[k, i]
            for l in range(12):
                acc += Ts[k, i, l] * zz[l]
            zn[i] = acc
        zz[:] = zn
        x[k + 1] = zz[:6]
    return True


class ClassicTMM(LinearSolver):
    name = "classic"

    def __init__(self, threshold: float = 1e-9):
        self.threshold = threshold

    def solve(self, system: ChainSystem) -> ChainSolution:
        s = system
        c = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
        x = np.empty((s.n_bodies + 1, 6))
        with np.errstate(all="ignore"):
            ok = classic_kernel(c(s.Kb), c(s.rb), c(s.Sn), c(s.sn), c(s.E0),
                                np.ascontiguousarray(s.fix0, dtype=np.bool_), c(s.val0),
                                c(s.EN), np.ascontiguousarray(s.fixN, dtype=np.bool_),
                                c(s.valN), x)
        if not ok:  # singular boundary matrix once the product overflowed
            raise LossOfAccuracyError(self.name, np.inf, self.threshold,
                                      "singular matrix in the transfer matrix product")
        sol = ChainSolution(system, x)
        if not np.isfinite(sol.backward_error) or sol.backward_error > self.threshold:
            raise LossOfAccuracyError(self.name, sol.backward_error, self.threshold)
        return sol
