"""Helpers shared by the chain solvers: the assembled residual, the backward error and the
support reactions, all O(N) over the block-tridiagonal structure."""
from __future__ import annotations

import numpy as np
from numba import njit

from .base import ChainSystem


@njit(cache=True)
def node_equations(Kb, rb, Sn, sn, x):
    """Equilibrium rows per node in global components, (N+1,6): sum of the body and node
    terms acting on x minus their right-hand sides. Also the row-wise absolute sum of the
    matrix (for the norm of K) and of the right-hand side."""
    nb = Kb.shape[0]
    res = np.zeros((nb + 1, 6))
    rown = np.zeros((nb + 1, 6))
    rhs = np.zeros((nb + 1, 6))
    for k in range(nb + 1):
        for i in range(6):
            acc = -sn[k, i]
            row = 0.0
            for j in range(6):
                acc += Sn[k, i, j] * x[k, j]
                row += abs(Sn[k, i, j])
            res[k, i] = acc
            rown[k, i] = row
            rhs[k, i] = abs(sn[k, i])
    for k in range(nb):
        for i in range(12):
            acc = -rb[k, i]
            row = 0.0
            for j in range(6):
                acc += Kb[k, i, j] * x[k, j] + Kb[k, i, 6 + j] * x[k + 1, j]
                row += abs(Kb[k, i, j]) + abs(Kb[k, i, 6 + j])
            node = k if i < 6 else k + 1
            res[node, i % 6] += acc
            rown[node, i % 6] += row
            rhs[node, i % 6] += abs(rb[k, i])
    return res, rown, rhs


@njit(cache=True)
def backward_error_kernel(Kb, rb, Sn, sn, E0, fix0, val0, EN, fixN, valN, x) -> float:
    """:func:`backward_error` on arrays."""
    for k in range(x.shape[0]):
        for i in range(x.shape[1]):
            if not np.isfinite(x[k, i]):
                return np.inf
    res, rown, rhs = node_equations(Kb, rb, Sn, sn, x)
    loc = np.empty(6)
    for e in range(2):
        k = 0 if e == 0 else x.shape[0] - 1
        E = E0 if e == 0 else EN
        fix = fix0 if e == 0 else fixN
        val = val0 if e == 0 else valN
        # a prescribed row E^T x = value is weighed like the stiffness rows of its node, so
        # that an end that misses its prescribed motion counts as much as an unbalanced
        # force
        s = np.max(rown[k])
        for c in range(6):
            acc = 0.0
            for i in range(6):
                acc += E[i, c] * res[k, i]
            if fix[c]:
                ex = -val[c]
                for i in range(6):
                    ex += E[i, c] * x[k, i]
                acc = s * ex
            loc[c] = acc
        for c in range(6):
            res[k, c] = loc[c]
            if fix[c]:
                rown[k, c] = s
                rhs[k, c] = s * abs(val[c])
    num = np.max(np.abs(res))
    den = np.max(rown) * np.max(np.abs(x)) + np.max(rhs)
    return num / den if den > 0 else num


def backward_error(system: ChainSystem, x: np.ndarray) -> float:
    """Normwise relative residual |K x - b|_inf / (|K|_inf |x|_inf + |b|_inf) of the full
    equations with the boundary rows (free local components must balance, prescribed
    components must equal their values)."""
    c = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
    s = system
    return float(backward_error_kernel(c(s.Kb), c(s.rb), c(s.Sn), c(s.sn), c(s.E0),
                                       np.ascontiguousarray(s.fix0, dtype=np.bool_), c(s.val0),
                                       c(s.EN), np.ascontiguousarray(s.fixN, dtype=np.bool_),
                                       c(s.valN), c(x)))


def reactions(system: ChainSystem, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Support reactions at node 0 and node N (global): the force and moment the support
    applies to the line, i.e. what balances the end node's equations."""
    res, _, _ = node_equations(system.Kb, system.rb, system.Sn, system.sn, x)
    return res[0].copy(), res[-1].copy()
