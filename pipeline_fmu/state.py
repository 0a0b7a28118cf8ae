"""The state of the line: a configuration (node positions and orientations) and, in
dynamics, the node velocities and accelerations. Plain arrays, global frame, SI.

Body k joins nodes k and k+1; node 0 is the top end. Orientations R map node-frame
components to global ones; rotation increments are spatial: R <- exp(dpi~) R.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .rotations import rotate_all


@dataclass
class Configuration:
    """Node positions r (N+1,3) [m, global] and orientations R (N+1,3,3)."""

    r: np.ndarray
    R: np.ndarray

    def copy(self) -> "Configuration":
        return Configuration(self.r.copy(), self.R.copy())

    def moved(self, dx: np.ndarray, alpha: float = 1.0) -> "Configuration":
        """Apply a step dx (N+1,6) = [dr, dpi] scaled by alpha: r + dr, exp(dpi~) R."""
        return Configuration(self.r + alpha * dx[:, :3],
                             rotate_all(self.R, np.ascontiguousarray(dx[:, 3:]), float(alpha)))


@dataclass
class MotionState:
    """Dynamic state: configuration, velocities [v, w] (N+1,6) and accelerations (N+1,6),
    global frame, angular quantities spatial; ``ga_acc`` the generalized-alpha
    pseudo-acceleration (N+1,6) once a generalized-alpha step has been made."""

    cfg: Configuration
    vel: np.ndarray
    acc: np.ndarray
    t: float = 0.0
    ga_acc: np.ndarray | None = None

    def copy(self) -> "MotionState":
        return MotionState(self.cfg.copy(), self.vel.copy(), self.acc.copy(), self.t,
                           None if self.ga_acc is None else self.ga_acc.copy())
