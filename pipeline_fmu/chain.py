"""The chain in absolute interface coordinates: 6 per node, shared by neighbouring bodies, so
the joints hold by construction and there are no Lagrange multipliers. This module turns a
configuration (r, R) of the line into the linearised equilibrium step (a
:class:`~pipeline_fmu.tmm.ChainSystem`) that any of the linear solvers answers, and an
evaluated state into the line's results (tensions, bending moments, interface forces,
reactions: :func:`line_outputs`; the touchdown point: :func:`touchdown_arc_length`), both
compiled so that a time step can record them at every step.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .assembly import (END_FREE, END_TENSIONER, assemble, coefficient_array, end_arrays,
                       line_arrays, mode_array, targets)
from .assembly import workspace as assembly_workspace
from .line import LineModel
from .state import Configuration
from .tmm import ChainSystem

__all__ = ["Configuration", "StaticTerms", "StaticEquations", "static_terms", "newton_system", "free_residual",
           "force_scale", "residual_norm", "touchdown_arc_length", "LineOutputs",
           "line_outputs", "line_outputs_to", "touchdown_kernel"]

_NO_PLANE = np.zeros((6, 3))


@dataclass
class StaticTerms:
    """Everything evaluated at one configuration: internal forces, loads, tangents."""

    g: np.ndarray  # (N,12) internal forces per body
    Kb: np.ndarray  # (N,12,12) internal + load tangent
    Qb: np.ndarray  # (N,12) distributed loads (weight, current, seabed reaction)
    Sn: np.ndarray  # (N+1,6,6) node stiffness (flexjoint)
    Qn: np.ndarray  # (N+1,6) node loads (point loads, tensioner, flexjoint)

    def residual(self) -> np.ndarray:
        """Out-of-balance force per node (N+1,6): internal minus external."""
        res = -self.Qn.copy()
        d = self.g - self.Qb
        res[:-1] += d[:, :6]
        res[1:] += d[:, 6:]
        return res


class StaticEquations:
    """The static equations of one line, evaluated by the compiled assembly
    (:func:`pipeline_fmu.assembly.assemble` with ``static=True``) into a workspace that is
    allocated once; :meth:`evaluate` returns :class:`StaticTerms` that view it (valid until
    the next evaluation)."""

    def __init__(self, model: LineModel):
        self.model = model
        self.arrays = line_arrays(model, inertia=False)
        self.ends = end_arrays(model)
        self.targets = targets(self.ends)
        self.ws = assembly_workspace(model.n_bodies)
        self._vel = np.zeros((1, 6))
        self._mode = mode_array(tangent=True, static=True)

    def evaluate(self, cfg: Configuration, scale: float = 1.0, w_sub: np.ndarray | None = None,
                 tension_scale: float | None = None) -> StaticTerms:
        ws = self.ws
        w = self.model.w_sub if w_sub is None else w_sub
        c = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
        coef = coefficient_array(1.0, 0.0, 0.0, float(scale),
                                 float(scale if tension_scale is None else tension_scale))
        assemble(self.arrays, self.ends, self.targets, c(cfg.r), c(cfg.R), self._vel, self._vel,
                 0.0, self._mode, coef, c(w), _NO_PLANE, ws)
        return StaticTerms(g=ws.g.copy(), Kb=ws.Kb, Qb=ws.g - ws.Fb, Sn=ws.Sn, Qn=-ws.Fn)


def static_terms(model: LineModel, cfg: Configuration, scale: float = 1.0,
                 w_sub: np.ndarray | None = None,
                 tension_scale: float | None = None) -> StaticTerms:
    """Evaluate internal forces, loads and tangents; ``scale`` multiplies the applied loads
    (weight, current, point loads, and the tensioner unless ``tension_scale`` is given) but
    not the seabed reaction or springs. ``w_sub`` (N,) replaces the submerged weight per
    length (before scaling). As new arrays (:class:`StaticEquations` evaluates into a
    reused workspace)."""
    t = StaticEquations(model).evaluate(cfg, scale, w_sub, tension_scale)
    return StaticTerms(g=t.g.copy(), Kb=t.Kb.copy(), Qb=t.Qb, Sn=t.Sn.copy(), Qn=t.Qn)


def newton_system(model: LineModel, terms: StaticTerms, top_step: np.ndarray,
                  bottom_step: np.ndarray, cfg: Configuration) -> ChainSystem:
    """The Newton step K_t dx = Q - g with the prescribed end steps (local components)."""
    return ChainSystem(
        Kb=terms.Kb, rb=np.ascontiguousarray(terms.Qb - terms.g), Sn=terms.Sn,
        sn=np.ascontiguousarray(terms.Qn),
        E0=model.top.basis_at(cfg.R[0]), fix0=model.top.prescribed, val0=top_step,
        EN=model.bottom.basis_at(cfg.R[-1]), fixN=model.bottom.prescribed, valN=bottom_step,
    )


def free_residual(model: LineModel, res: np.ndarray, R: np.ndarray,
                  R_rel: np.ndarray | None = None) -> np.ndarray:
    """The residual with the prescribed end components (the support reactions) removed,
    in the ends' local bases (at the end node orientations R[0], R[-1])."""
    out = res.copy()
    for k, end in ((0, model.top), (-1, model.bottom)):
        loc = end.basis_at(R[k], R_rel if k == 0 else None).T @ out[k]
        loc[end.prescribed] = 0.0
        out[k] = loc
    return out


def force_scale(model: LineModel) -> tuple[float, float]:
    """(F_ref, h): the force scale of the residual norm (largest of total weight, point
    loads, tensioner force, 1 N) and the mean body length that turns moments into forces."""
    weight = float(np.sum(np.abs(model.w_sub) * model.L))
    point = float(np.max(np.linalg.norm(model.point_loads[:, :3], axis=1), initial=0.0))
    tens = max(model.top.tension, model.bottom.tension)
    return max(weight, point, tens, 1.0), float(np.mean(model.L))


def residual_norm(model: LineModel, res: np.ndarray, F_ref: float, h: float, R: np.ndarray,
                  R_rel: np.ndarray | None = None) -> float:
    """max |free residual| / F_ref, moments divided by h."""
    r = free_residual(model, res, R, R_rel)
    return float(max(np.max(np.abs(r[:, :3])), np.max(np.abs(r[:, 3:])) / h) / F_ref)


def touchdown_arc_length(model: LineModel, r: np.ndarray, R: np.ndarray | None = None
                         ) -> float | None:
    """Arc length [m from the top] where the line first reaches the seabed plane: between
    the last node above it and the first node below it, the root of the cubic Hermite
    height profile built from the two nodes' heights and slopes (the node frames' tangents;
    a linear interpolation without R, for peers whose nodes carry no frames). None without
    seabed contact. The one touchdown calculation of statics, ``simulate`` and the FMU
    (:func:`touchdown_kernel`)."""
    zb = model.seabed_z
    if not np.isfinite(zb):
        return None
    r = np.ascontiguousarray(r, dtype=np.float64)
    Rk = _NO_FRAMES if R is None else np.ascontiguousarray(R, dtype=np.float64)
    td = touchdown_kernel(r, Rk, model.s, float(zb), R is not None)
    return None if td < 0.0 else float(td)


_NO_FRAMES = np.zeros((1, 3, 3))


@njit(cache=True)
def touchdown_kernel(r, R, s, zb, use_R) -> float:
    """:func:`touchdown_arc_length` on arrays: r (N+1,3), R (N+1,3,3) (used if ``use_R``),
    s (N+1,) arc lengths, zb the seabed height; -1 without contact."""
    n = r.shape[0]
    c = -1
    for i in range(n):
        if r[i, 2] < zb:
            c = i
            break
    if c < 0:
        return -1.0
    if c == 0:
        return s[0]
    h0 = r[c - 1, 2] - zb
    h1 = r[c, 2] - zb
    ds = s[c] - s[c - 1]
    if not use_R:
        return s[c - 1] + ds * h0 / (h0 - h1)
    d0 = r[c, 0] - r[c - 1, 0]
    d1 = r[c, 1] - r[c - 1, 1]
    d2 = r[c, 2] - r[c - 1, 2]
    chord = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    m0 = R[c - 1, 2, 0] * chord  # dz per unit of the local parameter
    m1 = R[c, 2, 0] * chord
    return s[c - 1] + ds * _hermite_root(h0, m0, h1, m1)


@njit(cache=True)
def _hermite_root(h0: float, m0: float, h1: float, m1: float) -> float:
    """A root u in [0, 1] of the cubic Hermite height with end values h0 > 0 >= h1 and end
    slopes m0, m1, by 50 bisections (~1e-15)."""
    lo, hi = 0.0, 1.0
    for _ in range(50):
        u = 0.5 * (lo + hi)
        h = ((2 * u**3 - 3 * u**2 + 1) * h0 + (u**3 - 2 * u**2 + u) * m0
             + (-2 * u**3 + 3 * u**2) * h1 + (u**3 - u**2) * m1)
        if h > 0.0:
            lo = u
        else:
            hi = u
    return 0.5 * (lo + hi)


@dataclass
class LineOutputs:
    """Per-node results of one evaluated state (statics or a time step), global frame.
    ``interface_force`` (N+1,6): force [N] and moment [N.m] that the line below node k
    exerts on the line above it (node 0: the line on the top support; node N: the bottom
    support on the line). Reactions are the support forces on the line (6,)."""

    tension: np.ndarray  # (N+1,) effective tension [N]
    bending_moment: np.ndarray  # (N+1,) [N.m]
    curvature: np.ndarray  # (N+1,) [1/m]
    body_tension: np.ndarray  # (N,) [N]
    interface_force: np.ndarray  # (N+1,6)
    reaction_top: np.ndarray  # (6,)
    reaction_bottom: np.ndarray  # (6,)


@njit(cache=True)
def line_outputs_to(r, Fb, res, EI, kind, scene_force, force, has_force, axis, end_moment,
                    tension, bend, body_tension, iface, reac) -> None:
    """The compiled :func:`line_outputs`, writing into tension (N+1,), bend (N+1,),
    body_tension (N,), iface (N+1,6) and reac (2,6) (top, bottom). ``kind`` (2,) the end
    type codes, ``scene_force`` (2,3) the scene's tensioner force on each end node [N],
    ``force`` (3,) the tensioner force in use (if ``has_force``), ``axis`` (2,3) the ends'
    axes, ``end_moment`` (2,3) a flexjoint's spring moment on its end node (0 elsewhere),
    which the support carries. Section results as :func:`pipeline_fmu.body.section_results`: the part below a
    section on the part above, bending = |moment minus its torsion part|."""
    nb = Fb.shape[0]
    n = nb + 1
    tj_prev = 0.0
    bj_prev = 0.0
    ti_first = 0.0
    tj_last = 0.0
    for k in range(nb):
        d0 = r[k + 1, 0] - r[k, 0]
        d1 = r[k + 1, 1] - r[k, 1]
        d2 = r[k + 1, 2] - r[k, 2]
        ell = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        t0, t1, t2 = d0 / ell, d1 / ell, d2 / ell
        # f_i = -Fb[:3], f_j = Fb[6:9], m_i = -Fb[3:6], m_j = Fb[9:12]
        ti = -(Fb[k, 0] * t0 + Fb[k, 1] * t1 + Fb[k, 2] * t2)
        tj = Fb[k, 6] * t0 + Fb[k, 7] * t1 + Fb[k, 8] * t2
        mi_t = -(Fb[k, 3] * t0 + Fb[k, 4] * t1 + Fb[k, 5] * t2)
        mj_t = Fb[k, 9] * t0 + Fb[k, 10] * t1 + Fb[k, 11] * t2
        bi0 = -Fb[k, 3] - mi_t * t0
        bi1 = -Fb[k, 4] - mi_t * t1
        bi2 = -Fb[k, 5] - mi_t * t2
        bj0 = Fb[k, 9] - mj_t * t0
        bj1 = Fb[k, 10] - mj_t * t1
        bj2 = Fb[k, 11] - mj_t * t2
        bi = np.sqrt(bi0 * bi0 + bi1 * bi1 + bi2 * bi2)
        bj = np.sqrt(bj0 * bj0 + bj1 * bj1 + bj2 * bj2)
        body_tension[k] = 0.5 * (ti + tj)
        if k == 0:
            ti_first = ti
            bend[0] = bi
        else:
            tension[k] = 0.5 * (tj_prev + ti)
            bend[k] = 0.5 * (bj_prev + bi)
            for i in range(6):
                iface[k, i] = 0.5 * (Fb[k - 1, 6 + i] - Fb[k, i])
        tj_prev = tj
        bj_prev = bj
        if k == nb - 1:
            tj_last = tj
            bend[n - 1] = bj
    for e in range(2):
        node = 0 if e == 0 else n - 1
        for i in range(6):
            reac[e, i] = res[node, i]
        if kind[e] == END_TENSIONER:
            for i in range(3):
                reac[e, i] += force[i] if has_force else scene_force[e, i]
        for i in range(3):
            reac[e, 3 + i] += end_moment[e, i]
    for e in range(2):
        node = 0 if e == 0 else n - 1
        if kind[e] == END_FREE:
            tension[node] = ti_first if e == 0 else tj_last
        elif kind[e] == END_TENSIONER:
            # its load cell reads the pull along its axis
            a0, a1, a2 = axis[e, 0], axis[e, 1], axis[e, 2]
            fn = np.sqrt(force[0] ** 2 + force[1] ** 2 + force[2] ** 2) if has_force else 0.0
            if fn > 0.0:
                a0, a1, a2 = -force[0] / fn, -force[1] / fn, -force[2] / fn
            along = reac[e, 0] * a0 + reac[e, 1] * a1 + reac[e, 2] * a2
            tension[node] = -along if e == 0 else along
        else:
            tension[node] = np.sqrt(reac[e, 0] ** 2 + reac[e, 1] ** 2 + reac[e, 2] ** 2)
    for i in range(6):
        iface[0, i] = -reac[0, i]
        iface[n - 1, i] = reac[1, i]


def line_outputs(model: LineModel, cfg: Configuration, Fb: np.ndarray, res: np.ndarray,
                 tensioner_force: np.ndarray | None = None,
                 top_R_rel: np.ndarray | None = None) -> LineOutputs:
    """Node results from the body end forces ``Fb`` (N,12: internal minus distributed loads,
    plus inertia in dynamics; see :func:`pipeline_fmu.body.section_results`) and the node
    residual ``res`` (N+1,6), which at the ends is the support force on the line.

    Inside the line a node's tension, bending moment and interface force are the mean of
    the two adjacent body ends (they differ only by a point load at the node). At a
    supported end the tension is the magnitude of the support force (what a load cell at
    the hang-off reads); at a tensioner it is the pull along its axis, the tensioner force
    (``tensioner_force``, N global, the force on the line; the scene's value when None),
    while the lateral reaction of the tower is in the support force. At a flexjoint the
    reaction moment is the joint's spring moment on the line (``top_R_rel``: the vessel's
    attitude relative to its start, which turns the top joint's housing; None = not
    turned), so the vessel carries it."""
    ends = end_arrays(model)
    nb = model.n_bodies
    n = nb + 1
    tension, bend, body_t = np.empty(n), np.empty(n), np.empty(nb)
    iface, reac = np.zeros((n, 6)), np.empty((2, 6))
    scene_force = np.stack([model.top.tensioner_force(), model.bottom.tensioner_force()])
    has = tensioner_force is not None
    force = np.zeros(3) if not has else np.asarray(tensioner_force, dtype=np.float64)
    c = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
    moment = np.zeros((2, 3))
    for e, k, end in ((0, 0, model.top), (1, n - 1, model.bottom)):
        moment[e] = end.spring(cfg.R[k], top_R_rel if e == 0 else None)[0]
    line_outputs_to(c(cfg.r), c(Fb), c(res), c(model.EI), ends.kind, scene_force, c(force),
                    has, ends.axis, moment, tension, bend, body_t, iface, reac)
    EI_node = np.append(model.EI, model.EI[-1])
    return LineOutputs(tension=tension, bending_moment=bend, curvature=bend / EI_node,
                       body_tension=body_t, interface_force=iface,
                       reaction_top=reac[0].copy(), reaction_bottom=reac[1].copy())
