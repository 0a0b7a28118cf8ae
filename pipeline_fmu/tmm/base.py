"""The linear problem every solver here answers, and the small base class they share (the
answer, :class:`~pipeline_fmu.tmm.solution.ChainSolution`, is in solution.py).

A :class:`ChainSystem` is one linearised step of the chain (a Newton iteration in statics,
or an implicit time step): per body k (nodes k, k+1) a 12x12 matrix and a 12-vector,

    K_k [x_k; x_k+1] = r_k        (K_k = [[A, B], [C, D]], r_k = [r_a; r_b]),

per node a 6x6 matrix S_k and 6-vector s_k (seabed, springs, point loads), and at each end a
boundary condition: an orthonormal 6x6 basis E whose columns are the end's local directions,
a mask of which local components are prescribed (motion) and their values. The remaining
components are force-controlled (their external force is already in s). The unknowns x_k
(6 per node: translation, spatial rotation) and the interface forces
F_k = A x_k + B x_k+1 - r_a (the force body k needs at its node k) form the transfer-matrix
state z_k = [x_k; F_k] of the paper (eq. 27-30).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .solution import ChainSolution


class LossOfAccuracyError(RuntimeError):
    """A solver detected that its answer is not to be trusted (e.g. the classic transfer
    matrix product lost its digits). Carries the measured backward error."""

    def __init__(self, solver: str, backward_error: float, threshold: float, detail: str = ""):
        self.solver = solver
        self.backward_error = backward_error
        self.threshold = threshold
        super().__init__(
            f"{solver} transfer matrix solve lost accuracy: backward error {backward_error:.3g} "
            f"> {threshold:.1g}{'; ' + detail if detail else ''}. Use the 'riccati' solver."
        )


@dataclass
class ChainSystem:
    Kb: np.ndarray  # (N,12,12)
    rb: np.ndarray  # (N,12)
    Sn: np.ndarray  # (N+1,6,6)
    sn: np.ndarray  # (N+1,6)
    E0: np.ndarray  # (6,6) local basis at node 0 (columns)
    fix0: np.ndarray  # (6,) bool: prescribed local components at node 0
    val0: np.ndarray  # (6,) prescribed values (local)
    EN: np.ndarray
    fixN: np.ndarray
    valN: np.ndarray

    @property
    def n_bodies(self) -> int:
        return self.Kb.shape[0]


class LinearSolver:
    """Base class: one method per file (riccati.py, classic.py, banded.py)."""

    name: str = "base"

    def solve(self, system: ChainSystem) -> ChainSolution:  # pragma: no cover - interface
        raise NotImplementedError
