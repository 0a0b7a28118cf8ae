"""The Riccati transfer matrix method behind the solver interface (its kernels are in
riccati.py)."""
from __future__ import annotations

from .base import ChainSystem, LinearSolver
from .riccati import riccati_kernel
from .solution import ChainSolution


class RiccatiTMM(LinearSolver):
    name = "riccati"

    def solve(self, system: ChainSystem) -> ChainSolution:
        s = system
        x = riccati_kernel(s.Kb, s.rb, s.Sn, s.sn, s.E0, s.fix0, s.val0, s.EN, s.fixN, s.valN)
        return ChainSolution(system, x)
