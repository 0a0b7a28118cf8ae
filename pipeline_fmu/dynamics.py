"""Equations of motion of the chain in absolute interface coordinates:

    M(q) qdd + Q_v(q, qd) + C_s qd + g(q) = Q_ext(q, qd, t)

per body (12 coordinates) and per node (6), evaluated at one state, with the partial
derivatives an implicit integrator needs (stiffness K = d/dq, damping C = d/dqd, mass M).
Loads: Morison drag on the velocity relative to current plus waves, Froude-Krylov and
added-mass inertia in waves, seabed spring-damper (distributed over the bodies) with
regularised Coulomb friction (per node), dead point loads, the tensioner force and
flexjoint springs. Structural damping is Rayleigh: a M qd + b B^T K_e B qd (the stiffness
part acts on the elastic rates only, so it never damps a rigid motion of the line).

The equations are assembled by :func:`pipeline_fmu.assembly.assemble` (one compiled pass,
shared with the statics); :class:`DynamicModel` holds the arrays it needs and
:meth:`DynamicModel.terms` is the allocating front door that returns K, C and M
separately (for natural modes, the explicit integrator and tests; the time step assembles
c_K K + c_C C + c_M M straight into its workspace).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .assembly import (P_CURRENT_SCALE, Targets, added_mass, assemble, coefficient_array,
                       end_arrays, line_arrays, mode_array, rotary_inertia, targets, workspace)
from .body import chain_energy
from .inertia import chain_inertia, nodal_rotary_inertia
from .line import LineModel
from .state import Configuration, MotionState

__all__ = ["DynamicOptions", "DynamicTerms", "DynamicModel", "MotionState", "energy",
           "added_mass", "rotary_inertia"]

_NO_PLANE = np.zeros((6, 3))


@dataclass(frozen=True)
class DynamicOptions:
    quadratic_velocity_terms: bool = True
    rayleigh_mass: float = 0.0  # a [1/s]
    rayleigh_stiffness: float = 0.0  # b [s]
    slip_velocity: float = 0.01  # m/s, friction regularisation
    drag: bool = True


@dataclass
class DynamicTerms:
    Fb: np.ndarray  # (N,12) body residual: inertia + internal + damping - loads
    Kb: np.ndarray  # (N,12,12) d/dq
    Cb: np.ndarray  # (N,12,12) d/dqd
    Mb: np.ndarray  # (N,12,12) d/dqdd
    Fn: np.ndarray  # (N+1,6)
    Kn: np.ndarray
    Cn: np.ndarray
    Mn: np.ndarray
    g: np.ndarray  # (N,12) internal forces (for section results)

    def residual(self) -> np.ndarray:
        res = self.Fn.copy()
        res[:-1] += self.Fb[:, :6]
        res[1:] += self.Fb[:, 6:]
        return res

    def effective(self, cK: float, cC: float, cM: float) -> tuple[np.ndarray, np.ndarray]:
        """Body and node iteration matrices cK K + cC C + cM M."""
        return (np.ascontiguousarray(cK * self.Kb + cC * self.Cb + cM * self.Mb),
                np.ascontiguousarray(cK * self.Kn + cC * self.Cn + cM * self.Mn))


class DynamicModel:
    """The line model plus what dynamics needs beyond statics (masses, waves), as the
    arrays of the compiled assembly (``arrays``: LineArrays, ``ends``: EndArrays)."""

    def __init__(self, model: LineModel, options: DynamicOptions, waves=None):
        self.model = model
        self.options = options
        self.waves = waves
        self.arrays = line_arrays(model, options.quadratic_velocity_terms, options.drag,
                                  options.rayleigh_mass, options.rayleigh_stiffness,
                                  options.slip_velocity, waves)
        self.ends = end_arrays(model)
        self.added_mass = self.arrays.added_mass
        self.J_loc = self.arrays.J_loc
        self.M0 = self.arrays.M0
        self.LgT = self.arrays.LgT
        self.seabed = model.scene.environment.seabed
        self._ws = None

    @property
    def current_scale(self) -> float:
        """Multiplies the scene's current (a tunable FMU parameter)."""
        return float(self.arrays.par[P_CURRENT_SCALE])

    @current_scale.setter
    def current_scale(self, value: float) -> None:
        self.arrays.par[P_CURRENT_SCALE] = float(value)

    def water_kinematics(self, cfg: Configuration, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Wave particle velocity and acceleration (N,3) at the body chord midpoints."""
        nb = self.model.n_bodies
        if self.waves is None:
            return np.zeros((nb, 3)), np.zeros((nb, 3))
        mid = 0.5 * (cfg.r[:-1] + cfg.r[1:])
        u, a = self.waves.kinematics(mid, t)
        return np.ascontiguousarray(u), np.ascontiguousarray(a)

    def targets(self, tension: float | None = None) -> Targets:
        """Targets with no prescribed motion and the tensioner force ``tension`` [N] (None:
        the scene's) at a tensioner end."""
        tg = targets(self.ends)
        if tension is not None:
            tg.tension[:] = tension
        return tg

    def terms(self, cfg: Configuration, vel: np.ndarray, acc: np.ndarray, t: float,
              tension: float | None = None, top_R_rel: np.ndarray | None = None,
              tg: Targets | None = None) -> DynamicTerms:
        """Residual and its derivatives at one state, as new arrays. ``tension`` overrides
        the scene's tensioner force [N] (the time series input); ``top_R_rel`` (3x3) is
        the vessel's attitude relative to its start, which turns a top flexjoint's
        housing (None = not turned); ``tg`` (Targets) gives the flexjoint's relaxed
        orientation and the tension instead of both."""
        if self._ws is None:
            self._ws = workspace(self.model.n_bodies)
        ws = self._ws
        if tg is None:
            tg = self.targets(tension)
            if top_R_rel is not None:
                tg.spring_R[0] = np.asarray(top_R_rel) @ self.ends.orientation[0]
        c = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
        r, R, vel, acc = c(cfg.r), c(cfg.R), c(vel), c(acc)
        out = []
        mode = mode_array(tangent=True)
        for cK, cC, cM in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)):
            assemble(self.arrays, self.ends, tg, r, R, vel, acc, float(t), mode,
                     coefficient_array(cK, cC, cM), self.arrays.w_sub, _NO_PLANE, ws)
            out.append((ws.Kb.copy(), ws.Sn.copy()))
        return DynamicTerms(Fb=ws.Fb.copy(), Kb=out[0][0], Cb=out[1][0], Mb=out[2][0],
                            Fn=ws.Fn.copy(), Kn=out[0][1], Cn=out[1][1], Mn=out[2][1],
                            g=ws.g.copy())


def energy(dyn: DynamicModel, state: MotionState) -> dict[str, float]:
    """Mechanical energy of the line [J]: kinetic (consistent mass incl. added mass, and the
    nodal rotary inertia), elastic (body strain energy) and potential of the submerged
    weight (w L z at each body's chord midpoint; exact for straight bodies)."""
    m = dyn.model
    cfg, vel = state.cfg, state.vel
    M, _ = chain_inertia(cfg.r, cfg.R, np.ascontiguousarray(vel[:, :3]),
                         np.ascontiguousarray(vel[:, 3:]), m.L, m.mass, dyn.added_mass, False)
    qd = np.concatenate([vel[:-1], vel[1:]], axis=1)
    kin = 0.5 * float(np.einsum("ki,kij,kj->", qd, M, qd))
    J, _ = nodal_rotary_inertia(cfg.R, np.ascontiguousarray(vel[:, 3:]), dyn.J_loc, False)
    kin += 0.5 * float(np.einsum("ki,kij,kj->", vel[:, 3:], J, vel[:, 3:]))
    elastic = float(chain_energy(cfg.r, cfg.R, m.props))
    zmid = 0.5 * (cfg.r[:-1, 2] + cfg.r[1:, 2])
    potential = float(np.sum(m.w_sub * m.L * zmid))
    return {"kinetic": kin, "elastic": elastic, "potential": potential,
            "total": kin + elastic + potential}
