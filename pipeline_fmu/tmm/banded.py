"""Reference solvers: the assembled block-tridiagonal system handed to LAPACK's banded
solver (scipy.linalg.solve_banded), or to SuperLU (scipy.sparse.linalg.spsolve)."""
from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from .base import ChainSystem, LinearSolver
from .solution import ChainSolution

BW = 11  # half-bandwidth of a block-tridiagonal matrix with 6x6 blocks


def assemble_dense_blocks(s: ChainSystem):
    """Diagonal (N+1,6,6), lower (N,6,6: row k+1, col k), upper (N,6,6: row k, col k+1)
    blocks and rhs (N+1,6), with the end rows in the local basis and prescribed rows
    replaced by  E^T x = value."""
    nb = s.n_bodies
    Dg = s.Sn.copy()
    Dg[:-1] += s.Kb[:, :6, :6]
    Dg[1:] += s.Kb[:, 6:, 6:]
    Up = s.Kb[:, :6, 6:].copy()
    Lo = s.Kb[:, 6:, :6].copy()
    b = s.sn.copy()
    b[:-1] += s.rb[:, :6]
    b[1:] += s.rb[:, 6:]
    for k, E, fix, val in ((0, s.E0, s.fix0, s.val0), (nb, s.EN, s.fixN, s.valN)):
        Dg[k] = E.T @ Dg[k]
        b[k] = E.T @ b[k]
        if k == 0:
            Up[0] = E.T @ Up[0]
        else:
            Lo[-1] = E.T @ Lo[-1]
        # prescribed rows scaled like the node's stiffness rows (pivoting on a matrix with
        # unit rows next to rows of ~EA/h would cost digits)
        s = max(float(np.max(np.abs(Dg[k]))), 1e-300)
        for c in np.flatnonzero(fix):
            Dg[k][c] = s * E[:, c]
            b[k][c] = s * val[c]
            if k == 0:
                Up[0][c] = 0.0
            else:
                Lo[-1][c] = 0.0
    return Dg, Lo, Up, b


def _block_indices(n: int):
    """Row and column indices of the diagonal, upper and lower 6x6 blocks, (blocks, 6, 6)."""
    i6, j6 = np.meshgrid(np.arange(6), np.arange(6), indexing="ij")
    k = np.arange(n)[:, None, None]
    ku = np.arange(n - 1)[:, None, None]
    diag = (6 * k + i6, 6 * k + j6)
    up = (6 * ku + i6, 6 * (ku + 1) + j6)
    lo = (6 * (ku + 1) + i6, 6 * ku + j6)
    return diag, up, lo


def to_sparse(Dg, Lo, Up) -> scipy.sparse.csc_matrix:
    n = Dg.shape[0]
    (dr, dc), (ur, uc), (lr, lc) = _block_indices(n)
    rows = np.concatenate([dr.ravel(), ur.ravel(), lr.ravel()])
    cols = np.concatenate([dc.ravel(), uc.ravel(), lc.ravel()])
    vals = np.concatenate([Dg.ravel(), Up.ravel(), Lo.ravel()])
    return scipy.sparse.coo_matrix((vals, (rows, cols)), shape=(6 * n, 6 * n)).tocsc()


def to_banded(Dg, Lo, Up) -> np.ndarray:
    """LAPACK band storage: ab[BW + i - j, j] = A[i, j]."""
    n = Dg.shape[0]
    ab = np.zeros((2 * BW + 1, 6 * n))
    for (r, c), vals in zip(_block_indices(n), (Dg, Up, Lo)):
        ab[BW + r - c, c] = vals
    return ab


class BandedLU(LinearSolver):
    name = "banded"

    def solve(self, system: ChainSystem) -> ChainSolution:
        Dg, Lo, Up, b = assemble_dense_blocks(system)
        x = scipy.linalg.solve_banded((BW, BW), to_banded(Dg, Lo, Up), b.ravel(),
                                      check_finite=False)
        return ChainSolution(system, x.reshape(-1, 6))


class SparseLU(LinearSolver):
    name = "sparse"

    def solve(self, system: ChainSystem) -> ChainSolution:
        Dg, Lo, Up, b = assemble_dense_blocks(system)
        x = scipy.sparse.linalg.spsolve(to_sparse(Dg, Lo, Up), b.ravel())
        return ChainSolution(system, np.asarray(x).reshape(-1, 6))
