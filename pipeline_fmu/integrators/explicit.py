"""Explicit integration: accelerations from the acceleration-level transfer matrix method
(the paper's eq. 27-30: M qdd = Q - g - Q_v with the end accelerations prescribed, solved
by the classic or the Riccati TMM), advanced by the classical 4-stage Runge-Kutta scheme
(rotations through the exponential map of the stage increments).

It is only conditionally stable: dt must stay below the stability limit of the stiffest
body, set by the axial (and torsional) waves, c = sqrt(EA/m) ~ 5 km/s in steel. The
estimate is 2.8 / omega_max (RK4 reaches |h omega| = 2.83 on the imaginary axis) with
omega_max the largest natural frequency of any single free body (an upper bound of the
chain's). A step whose state turns non-finite or absurd stops with
:class:`ExplicitInstability`; no NaN reaches the results.
"""
from __future__ import annotations

import numpy as np

from ..dynamics import DynamicModel
from ..state import Configuration, MotionState
from ..rotations import rotate_all
from ..tmm import ChainSystem, LinearSolver
from .base import EndTarget, Integrator, StepFailure, StepInfo, end_basis

RK4_IMAGINARY_LIMIT = 2.8


class ExplicitInstability(StepFailure):
    pass


RK4_REAL_LIMIT = 2.78  # RK4 reaches |h lambda| = 2.785 on the negative real axis


def stability_estimate(dyn: DynamicModel) -> float:
    """Largest stable step [s] of RK4 on the chain: 2.8 / the highest single-body frequency
    (axial and torsional waves), and, where there is a seabed, 2.78 / max(c/m, sqrt(k/m))
    of the seabed's spring-damper on the pipe's mass per length: overdamped, its fast pole
    is c/m on the real axis (MoorDyn's cBot = 3e5 Pa.s/m on the riser: 436 1/s, 6.4 ms;
    measured limit ~9 ms at 25 bodies), else the spring's frequency."""
    m = dyn.model
    omega = 0.0
    seen: dict[tuple, float] = {}
    for k in range(m.n_bodies):
        key = (round(m.L[k], 12), m.props[k, 1], m.props[k, 2], m.mass[k], m.diameter[k])
        if key not in seen:
            seen[key] = _body_omega_max(dyn, k)
        omega = max(omega, seen[key])
    h = RK4_IMAGINARY_LIMIT / omega
    sb = dyn.seabed
    if sb is not None:
        m_eff = m.mass + dyn.added_mass
        rate = np.maximum(sb.damping * m.diameter / m_eff,
                          np.sqrt(sb.stiffness * m.diameter / m_eff))
        h = min(h, RK4_REAL_LIMIT / float(np.max(rate)))
    return h


def _body_omega_max(dyn: DynamicModel, k: int) -> float:
    from ..body import body_state
    from ..inertia import body_inertia

    m = dyn.model
    L = m.L[k]
    ri, rj = np.zeros(3), np.array([L, 0.0, 0.0])
    I3 = np.eye(3)
    z = np.zeros(3)
    p = m.props[k]
    _, K, _ = body_state(ri, I3, rj, I3, p[0], p[1], p[2], p[3], p[4])
    M, _ = body_inertia(ri, I3, rj, I3, z, z, z, z, L, m.mass[k], dyn.added_mass[k], False)
    Jl = dyn.J_loc
    for node in range(2):
        M[6 * node + 3:6 * node + 6, 6 * node + 3:6 * node + 6] += np.diag(
            np.maximum(Jl[k + node] * 0.5, 1e-30))
    import scipy.linalg  # here, not with the package (start-up time of the command line)

    lam = scipy.linalg.eigh(0.5 * (K + K.T), M, eigvals_only=True)
    return float(np.sqrt(max(lam.max(), 0.0)))


class ExplicitRK4(Integrator):
    name = "explicit"

    def __init__(self, dyn: DynamicModel, solver: LinearSolver, velocity_limit: float = 1e3):
        super().__init__(dyn, solver)
        self.velocity_limit = velocity_limit
        self.dt_estimate = stability_estimate(dyn)

    def accelerations(self, cfg: Configuration, vel: np.ndarray, t: float,
                      top: EndTarget | None, bottom: EndTarget | None,
                      top_acc: np.ndarray, tension: float | None) -> np.ndarray:
        m = self.dyn.model
        zero = np.zeros_like(vel)
        terms = self.dyn.terms(cfg, vel, zero, t, tension,
                               top.R_rel if top is not None else None)
        E0 = end_basis(m.top, top, cfg.R[0])
        system = ChainSystem(
            Kb=np.ascontiguousarray(terms.Mb), rb=np.ascontiguousarray(-terms.Fb),
            Sn=np.ascontiguousarray(terms.Mn), sn=np.ascontiguousarray(-terms.Fn),
            E0=E0, fix0=m.top.prescribed, val0=E0.T @ top_acc,
            EN=end_basis(m.bottom, bottom, cfg.R[-1]), fixN=m.bottom.prescribed,
            valN=np.zeros(6))
        return self.solver.solve(system).x

    def step(self, state: MotionState, dt: float, top: EndTarget,
             bottom: EndTarget) -> tuple[MotionState, StepInfo]:
        m = self.dyn.model
        t0 = state.t
        # the top moves with a constant acceleration from its current to its target velocity
        v_top0 = state.vel[0]
        v_top1 = np.concatenate([top.velocity, top.angular_velocity]) if top is not None \
            else v_top0
        a_top = (v_top1 - v_top0) / dt
        tension = top.tension if top is not None else None
        r0, R0, v0 = state.cfg.r, state.cfg.R, state.vel

        def stage_cfg(dx):
            return Configuration(r0 + dx[:, :3], rotate_all(R0, np.ascontiguousarray(dx[:, 3:])))

        with np.errstate(all="ignore"):
            k1v = v0
            k1a = self.accelerations(state.cfg, v0, t0, top, bottom, a_top, tension)
            c2 = stage_cfg(0.5 * dt * k1v)
            k2v = v0 + 0.5 * dt * k1a
            k2a = self.accelerations(c2, k2v, t0 + 0.5 * dt, top, bottom, a_top, tension)
            c3 = stage_cfg(0.5 * dt * k2v)
            k3v = v0 + 0.5 * dt * k2a
            k3a = self.accelerations(c3, k3v, t0 + 0.5 * dt, top, bottom, a_top, tension)
            c4 = stage_cfg(dt * k3v)
            k4v = v0 + dt * k3a
            k4a = self.accelerations(c4, k4v, t0 + dt, top, bottom, a_top, tension)
            dx = dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
            vel = v0 + dt / 6.0 * (k1a + 2 * k2a + 2 * k3a + k4a)
            cfg = stage_cfg(dx)
            acc = self.accelerations(cfg, vel, t0 + dt, top, bottom, a_top, tension)
        # hold the prescribed end components exactly (no drift of the driven end)
        for k, end, tgt in ((0, m.top, top), (-1, m.bottom, bottom)):
            if tgt is None:
                continue
            E = end_basis(end, tgt, cfg.R[k])
            fix = end.prescribed
            loc_v = E.T @ vel[k]
            loc_v[fix] = (E.T @ np.concatenate([tgt.velocity, tgt.angular_velocity]))[fix]
            vel[k] = E @ loc_v
            dpos = E[:3, :3].T @ (tgt.position - cfg.r[k])
            dpos[~fix[:3]] = 0.0
            cfg.r[k] = cfg.r[k] + E[:3, :3] @ dpos
            if tgt.R is not None and end.fixes_rotation:
                cfg.R[k] = tgt.R
        finite = np.all(np.isfinite(vel)) and np.all(np.isfinite(cfg.r)) \
            and np.all(np.isfinite(acc))
        if not finite or np.max(np.abs(vel[:, :3])) > self.velocity_limit:
            raise ExplicitInstability(
                f"explicit RK4 blew up at t = {t0 + dt:.6g} s: dt = {dt:.3g} s is beyond its "
                f"stability limit (estimate {self.dt_estimate:.3g} s, from the axial wave "
                f"speed of the shortest body); use dt <= {self.dt_estimate:.3g} s or the "
                "generalized-alpha integrator")
        return MotionState(cfg, vel, acc, t0 + dt), StepInfo(newton_iterations=0, substeps=1)
