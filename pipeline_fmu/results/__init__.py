"""Result containers (plain arrays) and atomic writers."""
from __future__ import annotations

import json
import os
import secrets
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass
class StaticResult:
    """Static equilibrium of a line. Arrays run from node 0 (top) to node N (bottom).

    Units SI, global frame (z up). ``interface_force`` (N+1,6) holds, per node, the force
    [N] and moment [N.m] that the line below the node exerts on the line above it (for node
    0, on the top support's side: minus the top reaction; for node N, the bottom reaction).
    """

    scene_name: str
    arc_length: np.ndarray  # (N+1,) unstretched arc length [m]
    positions: np.ndarray  # (N+1,3) [m]
    orientations: np.ndarray  # (N+1,3,3)
    tension: np.ndarray  # (N+1,) effective tension [N]
    bending_moment: np.ndarray  # (N+1,) [N.m]
    curvature: np.ndarray  # (N+1,) [1/m]
    body_tension: np.ndarray  # (N,) effective tension per body [N]
    interface_force: np.ndarray  # (N+1,6)
    reaction_top: np.ndarray  # (6,) force and moment of the top support on the line
    reaction_bottom: np.ndarray  # (6,)
    converged: bool
    iterations_per_increment: list[int]
    residual_history: list[list[float]]  # per increment, relative residual per iteration
    solve_time: float  # s
    start: str
    solver: str
    touchdown_arc_length: float | None  # m from the top, None if no seabed contact
    increment_positions: list[np.ndarray] = field(default_factory=list)
    cutbacks: int = 0  # load-increment halvings Newton needed
    note: str = ""
    # the water surface (calm water, z = 0; pipeline_fmu.waterline): the first crossing
    # going down from the top, None if the line does not cross (then position, tension and
    # bending there are None too), and the wetted (unstretched) length [m]
    waterline_arc_length: float | None = None  # m from the top
    waterline_position: np.ndarray | None = None  # (3,) m
    waterline_tension: float | None = None  # N, effective
    waterline_bending_moment: float | None = None  # N.m
    wetted_length: float | None = None  # m

    @property
    def iterations(self) -> int:
        return int(sum(self.iterations_per_increment))

    @property
    def top_tension(self) -> float:
        return float(self.tension[0])

    @property
    def top_angle(self) -> float:
        """Angle of the line at the top from the vertical [rad]."""
        t = self.orientations[0][:, 0]
        return float(np.arccos(min(1.0, abs(t[2]))))

    @property
    def max_bending_moment(self) -> float:
        return float(np.max(self.bending_moment))

    def summary(self) -> dict[str, float | int | bool | None]:
        return {
            "top_tension": self.top_tension,
            "top_angle_deg": float(np.degrees(self.top_angle)),
            "touchdown_arc_length": self.touchdown_arc_length,
            "max_bending_moment": self.max_bending_moment,
            "iterations": self.iterations,
            "solve_time": self.solve_time,
            "converged": self.converged,
        }

    def to_json(self) -> dict:
        nodes = [
            {"arc_length": float(s), "x": float(p[0]), "y": float(p[1]), "z": float(p[2]),
             "tension": float(t), "bending_moment": float(m), "curvature": float(c)}
            for s, p, t, m, c in zip(self.arc_length, self.positions, self.tension,
                                     self.bending_moment, self.curvature)
        ]
        return {
            "scene": self.scene_name,
            "units": {"arc_length": "m", "x": "m", "y": "m", "z": "m", "tension": "N",
                      "bending_moment": "N.m", "curvature": "1/m"},
            "nodes": nodes,
            "iterations": self.iterations,
            "iterations_per_increment": list(self.iterations_per_increment),
            "cutbacks": self.cutbacks,
            "converged": bool(self.converged),
            "top_tension": self.top_tension,
            "top_angle_deg": float(np.degrees(self.top_angle)),
            "touchdown_arc_length": self.touchdown_arc_length,
            "max_bending_moment": self.max_bending_moment,
            "solve_time": self.solve_time,
            "start": self.start,
            "solver": self.solver,
        }


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write to a new temporary file in the same folder, flush it and move it over ``path``
    with ``os.replace``: a reader never sees a half-written file, and a failure leaves the
    old file intact. A new file gets the usual ``0o666 & ~umask`` permissions, a replaced
    file keeps its own."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    folder.mkdir(parents=True, exist_ok=True)
    try:
        mode: int | None = os.stat(path).st_mode & 0o777
    except FileNotFoundError:
        mode = None
    tmp = folder / f".{path.name}.{secrets.token_hex(8)}.tmp"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # umask applies
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        if mode is not None:
            os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def write_json(path: str | Path, obj: dict) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2) + "\n")
