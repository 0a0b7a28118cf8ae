"""The answer of a chain solver: the motion x of every node, with the interface forces, the
support reactions and the backward error computed when first asked for."""
from __future__ import annotations

import numpy as np

from .base import ChainSystem
from .common import backward_error, reactions
from .riccati import interface_forces


class ChainSolution:
    """The solution x (N+1,6) of a ChainSystem. The interface forces ``F`` (N+1,6: the force
    into body k at node k; F[N] = the reaction at node N), the support reactions and the
    ``backward_error`` (normwise relative residual of the assembled equations) are computed
    when first asked for, so a time step pays only for what it uses."""

    def __init__(self, system: ChainSystem, x: np.ndarray, backward_error: float | None = None):
        self.system = system
        self.x = x
        self._be = backward_error
        self._F = None
        self._reactions = None

    @property
    def backward_error(self) -> float:
        if self._be is None:
            self._be = backward_error(self.system, self.x)
        return self._be

    def _react(self):
        if self._reactions is None:
            self._reactions = reactions(self.system, self.x)
        return self._reactions

    @property
    def reaction_top(self) -> np.ndarray:
        return self._react()[0]

    @property
    def reaction_bottom(self) -> np.ndarray:
        return self._react()[1]

    @property
    def F(self) -> np.ndarray:
        if self._F is None:
            F = interface_forces(self.system.Kb, self.system.rb, self.x)
            F[-1] = self.reaction_bottom
            self._F = F
        return self._F
