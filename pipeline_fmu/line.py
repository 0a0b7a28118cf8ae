"""The discretised line: a scene turned into contiguous per-body and per-node arrays.

This is the model layer between the scene (what the user wrote) and the solvers: it holds
no state of motion, only properties. Body k joins nodes k and k+1; node 0 is the top.
Body lengths may differ (``[discretisation] grading = "curvature"``, see
:mod:`pipeline_fmu.grading`); every solver works per body, so nothing else changes.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .ends import EndCondition, end_condition
from .grading import grade
from .plane import plane_normal
from .scene import Scene


@dataclass(frozen=True)
class LineModel:
    scene: Scene
    s: np.ndarray  # (N+1,) unstretched arc length of the nodes from the top [m]
    props: np.ndarray  # (N,5) [L, EA, EIy, EIz, GJ] per body
    mass: np.ndarray  # (N,) mass per length [kg/m]
    w_sub: np.ndarray  # (N,) submerged weight per length [N/m]
    diameter: np.ndarray  # (N,) hydrodynamic outer diameter [m]
    cdn: np.ndarray
    cdt: np.ndarray
    ca: np.ndarray
    section: np.ndarray  # (N,) section index of each body
    node_diameter: np.ndarray  # (N+1,) length-weighted mean diameter of the adjacent bodies [m]
    node_length: np.ndarray  # (N+1,) tributary length [m]
    point_loads: np.ndarray  # (N+1,6) dead point loads [N, N.m, global]
    top: EndCondition
    bottom: EndCondition
    e2_hint: np.ndarray  # (3,) reference for the second axis of node frames
    grading_note: str = ""  # why a curvature grading fell back to uniform bodies ("" if not)

    @property
    def n_bodies(self) -> int:
        return self.props.shape[0]

    @property
    def L(self) -> np.ndarray:
        return self.props[:, 0]

    @property
    def EI(self) -> np.ndarray:
        return self.props[:, 2]

    @property
    def length(self) -> float:
        return float(self.s[-1])

    @property
    def rho(self) -> float:
        env = self.scene.environment
        return env.water_density if env.medium == "water" else 0.0

    @property
    def seabed_z(self) -> float:
        env = self.scene.environment
        return -env.water_depth if env.seabed is not None else -np.inf

    @property
    def current_profile(self) -> tuple[np.ndarray, np.ndarray]:
        env = self.scene.environment
        if env.medium != "water" or not env.current_depths:
            return np.zeros(0), np.zeros((0, 3))
        return (np.asarray(env.current_depths, float),
                np.ascontiguousarray(np.asarray(env.current_velocities, float)))


def build_line(scene: Scene, bodies: int | None = None) -> LineModel:
    """Discretise ``scene`` into bodies.

    ``bodies`` overrides the scene's body count (it replaces ``bodies`` or
    ``max_body_length`` and keeps the grading: a curvature-graded scene stays graded).
    Body lengths come from :func:`pipeline_fmu.grading.grade`: equal per section, or graded
    by the static curvature. Point loads keep their node index semantics (node i, negative
    from the bottom), so grading moves where an index falls along the line: a load meant
    for a place should be given at the node whose ``s`` is there.
    """
    if bodies is not None:
        if int(bodies) < 1:
            raise ValueError(f"bodies must be >= 1, got {bodies}")
        scene = dataclasses.replace(scene, discretisation=dataclasses.replace(
            scene.discretisation, bodies=int(bodies), max_body_length=None))
    grading = grade(scene)
    L, props, mass, wsub, D, cdn, cdt, ca, sec = ([] for _ in range(9))
    env = scene.environment
    for i, (section, lengths) in enumerate(zip(scene.sections, grading.lengths)):
        for h in lengths:
            h = float(h)
            L.append(h)
            props.append((h, section.EA, section.EI, section.EI, section.GJ))
            mass.append(section.mass_per_length)
            wsub.append(section.submerged_weight(env))
            D.append(section.outer_diameter)
            cdn.append(section.drag_normal)
            cdt.append(section.drag_tangential)
            ca.append(section.added_mass_normal)
            sec.append(i)
    L = np.asarray(L)
    D = np.asarray(D)
    s = np.concatenate([[0.0], np.cumsum(L)])
    # tributary length and diameter of a node: half of each adjacent body, so that a
    # per-length load k D p on the node integrates the two half bodies it stands for
    node_len = np.zeros(len(L) + 1)
    node_len[:-1] += 0.5 * L
    node_len[1:] += 0.5 * L
    node_DL = np.zeros(len(L) + 1)
    node_DL[:-1] += 0.5 * D * L
    node_DL[1:] += 0.5 * D * L
    node_D = node_DL / node_len
    pl = np.zeros((len(L) + 1, 6))
    for load in scene.point_loads:
        pl[load.node, :3] += load.force
        pl[load.node, 3:] += load.moment
    hint = plane_normal(scene)
    arr = lambda a: np.ascontiguousarray(np.asarray(a, float))  # noqa: E731
    return LineModel(
        scene=scene, s=s, props=arr(props), mass=arr(mass), w_sub=arr(wsub), diameter=arr(D),
        cdn=arr(cdn), cdt=arr(cdt), ca=arr(ca), section=np.asarray(sec),
        node_diameter=node_D, node_length=node_len, point_loads=pl,
        top=end_condition(scene.top, True, hint), bottom=end_condition(scene.bottom, False, hint),
        e2_hint=hint, grading_note=grading.note,
    )
