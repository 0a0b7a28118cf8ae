"""Linear solvers for one linearised chain step, behind one front door.

    from pipeline_fmu.tmm import solve_chain
    sol = solve_chain(system, method="riccati")   # or "classic", "banded", "sparse"

A planar system (one vertical plane of normal n) can also be solved with 3 unknowns per
node: ``PlanarTMM(n).solve(system)`` (tmm/planar.py; chosen by pipeline_fmu.plane).
"""
from __future__ import annotations

from .banded import BandedLU, SparseLU
from .base import ChainSystem, LinearSolver, LossOfAccuracyError
from .classic import ClassicTMM
from .planar import NotPlanarError, PlanarTMM
from .riccati_solver import RiccatiTMM
from .solution import ChainSolution

SOLVERS: dict[str, type[LinearSolver]] = {
    "riccati": RiccatiTMM,
    "classic": ClassicTMM,
    "banded": BandedLU,
    "sparse": SparseLU,
}


def get_solver(method: str | LinearSolver = "riccati") -> LinearSolver:
    if isinstance(method, LinearSolver):
        return method
    try:
        return SOLVERS[method]()
    except KeyError:
        raise ValueError(f"unknown linear solver {method!r}; choose one of {sorted(SOLVERS)}") from None


def solve_chain(system: ChainSystem, method: str | LinearSolver = "riccati") -> ChainSolution:
    return get_solver(method).solve(system)


__all__ = ["ChainSystem", "ChainSolution", "LinearSolver", "LossOfAccuracyError",
           "RiccatiTMM", "ClassicTMM", "BandedLU", "SparseLU", "PlanarTMM", "NotPlanarError",
           "SOLVERS", "get_solver",
           "solve_chain"]
