"""The planar reduction's decisions: is a scene (and a top motion) confined to one vertical
plane, and should a solve use 3 degrees of freedom per node instead of 6?

A scene is planar when everything that loads or moves the line lies in the vertical plane
through its two ends (normal ``n``, :func:`plane_normal`, which the node
frames already take as their second axis): both ends' axes, the tensioner axis, the
point loads (forces in the plane, moments along ``n``), the current velocities, the wave
direction (or no waves). Gravity (-z) and the horizontal seabed are in every vertical plane.
Then the out-of-plane translation and the two in-plane rotations (twist and out-of-plane
bending) stay zero, by symmetry, and :class:`pipeline_fmu.tmm.planar.PlanarTMM` solves only
the in-plane translation along ``h = n x z``, the vertical translation and the rotation
about ``n``.

The switch is ``[discretisation] planar``: "auto" (planar when the scene is, and for a
simulation when the motion is), "on" (required: a non-planar scene is a SceneError naming
``discretisation.planar``, a non-planar motion a ValueError / StepFailure) or "off".
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .errors import SceneError

if TYPE_CHECKING:
    from .scene import Scene

#: Relative tolerance of the planarity checks (unit vectors, velocities, loads, poses).
PLANE_TOLERANCE = 1e-9
PLANAR_SOLVER_BASES = ("riccati",)  # linear solvers the planar reduction replaces


def plane_normal(scene: Scene) -> np.ndarray:
    """Normal of the vertical plane through the two ends (y when they are vertically
    aligned); node frames take it as their second axis so that planar scenes stay planar."""
    chord = np.asarray(scene.bottom.position, float) - np.asarray(scene.top.position, float)
    h = np.array([chord[0], chord[1], 0.0])
    if np.linalg.norm(h) < 1e-9:
        for end in (scene.top, scene.bottom):
            if end.axis is not None and np.hypot(end.axis[0], end.axis[1]) > 1e-9:
                h = np.array([end.axis[0], end.axis[1], 0.0])
                break
        else:
            return np.array([0.0, 1.0, 0.0])
    n = np.cross(np.array([0.0, 0.0, 1.0]), h)
    return n / np.linalg.norm(n)


def _off_plane(v, n: np.ndarray) -> float:
    """|v . n| relative to |v| (0 for a zero vector)."""
    v = np.asarray(v, float)
    size = float(np.linalg.norm(v))
    return abs(float(v @ n)) / size if size > 0.0 else 0.0


def _off_normal(v, n: np.ndarray) -> float:
    """|v - (v . n) n| relative to |v|: how far a moment / angular velocity is from n."""
    v = np.asarray(v, float)
    size = float(np.linalg.norm(v))
    return float(np.linalg.norm(v - (v @ n) * n)) / size if size > 0.0 else 0.0


def scene_plane_reason(scene: Scene, tol: float = PLANE_TOLERANCE
                       ) -> tuple[np.ndarray | None, str]:
    """(normal (3,), "") if ``scene`` is planar, else (None, why not)."""
    n = plane_normal(scene)
    for which, end in (("top", scene.top), ("bottom", scene.bottom)):
        if end.axis is not None and _off_plane(end.axis, n) > tol:
            return None, (f"{which}.axis {list(end.axis)} leaves the vertical plane through "
                          f"the ends (normal {np.round(n, 12).tolist()})")
    for i, load in enumerate(scene.point_loads):
        if _off_plane(load.force, n) > tol:
            return None, f"point_loads[{i}].force {list(load.force)} is out of the plane"
        if _off_normal(load.moment, n) > tol:
            return None, (f"point_loads[{i}].moment {list(load.moment)} is not about the "
                          f"plane normal {np.round(n, 12).tolist()}")
    env = scene.environment
    if env.medium == "water":
        for i, v in enumerate(env.current_velocities):
            if _off_plane(v, n) > tol:
                return None, f"environment.current[{i}].velocity {list(v)} is out of the plane"
        w = scene.waves
        if w is not None and w.height > 0.0:
            d = np.array([np.cos(w.direction), np.sin(w.direction), 0.0])
            if abs(float(d @ n)) > tol:
                return None, (f"waves.direction {np.degrees(w.direction):.6g} deg is not in "
                              "the plane")
    return n, ""


def scene_plane(scene: Scene, tol: float = PLANE_TOLERANCE) -> np.ndarray | None:
    """Unit normal (3,) of the vertical plane ``scene`` lies in, or None if it is not
    planar (see the module docstring for what is checked)."""
    return scene_plane_reason(scene, tol)[0]


def pose_off_plane(normal: np.ndarray, origin: np.ndarray, position, velocity,
                   angular_velocity, R_rel, length: float = 1.0,
                   tol: float = PLANE_TOLERANCE) -> str:
    """Why one top-end pose leaves the plane (normal ``n`` through ``origin`` [m, global]),
    or "" if it does not: position off the plane by more than tol * max(1, length) [m],
    velocity [m/s] or angular velocity [rad/s] out of the plane / off the normal by more
    than tol relative, or an attitude change ``R_rel`` (3x3) that turns ``n``."""
    n = np.asarray(normal, float)
    off = abs(float((np.asarray(position, float) - origin) @ n))
    if off > tol * max(1.0, length):
        return f"the top position is {off:.3g} m out of the plane"
    if _off_plane(velocity, n) > tol:
        return f"the top velocity {np.round(velocity, 9).tolist()} is out of the plane"
    if _off_normal(angular_velocity, n) > tol:
        return (f"the top angular velocity {np.round(angular_velocity, 9).tolist()} is not "
                "about the plane normal")
    if R_rel is not None and float(np.linalg.norm(np.asarray(R_rel) @ n - n)) > tol:
        return "the top attitude turns out of the plane (roll/yaw about in-plane axes)"
    return ""


def motion_off_plane(motion, normal: np.ndarray, tol: float = PLANE_TOLERANCE,
                     origin: np.ndarray | None = None, length: float = 1.0) -> str:
    """Why a :class:`~pipeline_fmu.motion.TopMotion` table leaves the plane (first bad
    row), or "". ``origin`` is a point of the plane (default: the first position); the
    attitude is taken relative to the first row, as the simulation does."""
    from .motion import attitude_matrices

    n = np.asarray(normal, float)
    o = np.asarray(motion.position[0] if origin is None else origin, float)
    Rs = attitude_matrices(np.asarray(motion.attitude, float))
    R0T = Rs[0].T
    for i in range(motion.time.size):
        why = pose_off_plane(n, o, motion.position[i], motion.velocity[i],
                             motion.angular_velocity[i], Rs[i] @ R0T, length, tol)
        if why:
            return f"row {i} (t = {float(motion.time[i]):.6g} s): {why}"
    return ""


def motion_is_planar(motion, normal: np.ndarray, tol: float = PLANE_TOLERANCE,
                     origin: np.ndarray | None = None, length: float = 1.0) -> bool:
    """True if every row of ``motion`` keeps the top end in the plane (normal ``normal``):
    positions in the plane, velocities in it, angular velocities and attitude changes
    only about the normal (see :func:`motion_off_plane`)."""
    return not motion_off_plane(motion, normal, tol, origin, length)


def planar_normal(scene: Scene, mode: str | None = None, motion=None,
                  solver: object = "riccati") -> np.ndarray | None:
    """The decision statics and simulation use: the plane normal (3,) when the solve is
    to be planar, None for 3-D.

    ``mode`` ("auto" | "on" | "off"; None = the scene's ``discretisation.planar``);
    ``motion`` (a TopMotion, optional) must be planar too; ``solver``: the planar
    reduction replaces the 'riccati' solver only, so "auto" stays 3-D for any other
    choice and "on" with another solver is a ValueError. Under "on" a non-planar scene
    raises :class:`~pipeline_fmu.scene.SceneError` (key ``discretisation.planar``) and a
    non-planar motion a ValueError."""
    mode = scene.discretisation.planar if mode is None else mode
    if mode not in ("auto", "on", "off"):
        raise ValueError(f"planar must be 'auto', 'on' or 'off', got {mode!r}")
    if mode == "off":
        return None
    if not (isinstance(solver, str) and solver in PLANAR_SOLVER_BASES):
        if mode == "on":
            raise ValueError(f"planar = 'on' needs the riccati solver, got {solver!r}")
        return None
    n, why = scene_plane_reason(scene)
    if n is None:
        if mode == "on":
            raise SceneError(scene.path, "discretisation.planar", "on",
                             f"the scene is not planar: {why}")
        return None
    if motion is not None:
        why = motion_off_plane(motion, n, origin=np.asarray(scene.top.position, float),
                               length=scene.length)
        if why:
            if mode == "on":
                raise ValueError(f"planar = 'on' but the top motion "
                                 f"{getattr(motion, 'source', '') or '<motion>'} leaves the "
                                 f"plane at {why}")
            return None
    return n


def planar_solver(scene: Scene, solver: object = "riccati", mode: str | None = None,
                  motion=None):
    """(LinearSolver, normal or None): the thin wrapper around the solver choice — the
    planar Riccati solver when :func:`planar_normal` says so, else ``get_solver(solver)``."""
    from .tmm import get_solver
    from .tmm.planar import PlanarTMM

    n = planar_normal(scene, mode, motion, solver)
    return (get_solver(solver) if n is None else PlanarTMM(n)), n
