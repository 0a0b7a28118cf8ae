"""The interface every time integrator implements, and what a step reports.

An integrator advances a :class:`~pipeline_fmu.dynamics.MotionState` by one step of size
dt towards a prescribed top-end pose (:class:`EndTarget`), solving each linear system with
a transfer matrix method. It never writes results; the :class:`~pipeline_fmu.simulation.Simulation`
is the single place where a step happens.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..dynamics import DynamicModel
from ..state import MotionState
from ..tmm import LinearSolver


class StepFailure(RuntimeError):
    """A time step could not be completed (Newton failed after the allowed halvings, or an
    explicit integration blew up). The state is left at the start of the step."""


@dataclass(frozen=True)
class EndTarget:
    """Prescribed pose and velocity of an end at the end of the step (global frame)."""

    position: np.ndarray  # (3,)
    R: np.ndarray | None  # (3,3), None when the end's rotation is free
    velocity: np.ndarray  # (3,)
    angular_velocity: np.ndarray  # (3,)
    R_rel: np.ndarray  # (3,3) vessel attitude relative to the start (turns a tensioner)
    tension: float | None = None  # tensioner force [N]

    def basis(self, end, R_node: np.ndarray) -> np.ndarray:
        return end.basis_at(R_node, self.R_rel)


def end_basis(end, target: EndTarget | None, R: np.ndarray) -> np.ndarray:
    """Local basis (6,6) of ``end`` at its node orientation R (turned with the vessel by
    the target's R_rel)."""
    return end.basis_at(R) if target is None else target.basis(end, R)


@dataclass
class StepInfo:
    newton_iterations: int = 0
    substeps: int = 1
    terms: object = None  # DynamicTerms evaluated at the final state (None if not kept)


class Integrator:
    name = "base"

    def __init__(self, dyn: DynamicModel, solver: LinearSolver, **settings):
        self.dyn = dyn
        self.solver = solver

    def step(self, state: MotionState, dt: float, top: EndTarget,
             bottom: EndTarget) -> tuple[MotionState, StepInfo]:  # pragma: no cover
        raise NotImplementedError
