"""Transient simulation: the one stepping object (:class:`Simulation`) and the front door
(:func:`simulate`).

A simulation is a pure function of (scene, motion, settings): it starts from the static
equilibrium of the scene and its results are plain arrays (:class:`SimulationResult`).

Top-end motion: the vessel drives the top node. ``top.x/y/z`` are the absolute global
position of the hang-off point; the attitude (roll, pitch, yaw; intrinsic z-y-x) turns the
top end's orientation (clamped, tensioner), a tensioner's axis and a flexjoint's housing
(the rest orientation of its spring) relative to their static values:
R(t) = R_rel(t) R_static with R_rel(t) = R_vessel(t) R_vessel(0)^T. The force and moment
on the vessel (``top_force``) include a flexjoint's spring moment.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .chain import line_outputs, touchdown_arc_length
from .dynamics import DynamicModel, DynamicOptions
from .integrators import EndTarget, GeneralizedAlpha, StepFailure, StepInfo, make_integrator
from .integrators.advance import NO_TOUCHDOWN, advance_kernel
from .line import build_line
from .limits import run_size_problem
from .motion import MotionError, TopMotion, TopState
from .plane import planar_solver, pose_off_plane
from .results import StaticResult, atomic_write_bytes, atomic_write_text
from .scene import Scene, node_count
from .state import Configuration, MotionState
from .statics import solve_statics
from .tmm import get_solver
from .tmm.planar import NotPlanarError
from .warmup import ensure_compiled
from .waterline import NO_WATERLINE, waterline_outputs_to, waterline_scratch, waterline_series_to




class Simulation:
    """Steps the line in time. ``step(t, dt, top, tensioner_force)`` advances from t to
    t + dt with the top end arriving at the pose/velocity ``top`` (a TopState at t + dt).

    Accessors (global frame, SI): ``time``, ``positions`` (N+1,3), ``velocities``,
    ``accelerations``, ``angular_velocities``, ``outputs()`` (tension, bending moment,
    interface forces), ``top_force`` (6,: force and moment of the pipe on the vessel),
    ``stroke`` (tensioner slide along its axis, m, positive out of the tensioner),
    ``get_state()`` / ``set_state()`` (a flat dict of arrays and floats, for FMU
    state handling).
    """

    def __init__(self, scene: Scene, bodies: int | None = None, integrator: str | None = None,
                 dt: float | None = None, rho_inf: float | None = None,
                 solver: str = "riccati", quadratic_velocity_terms: bool | None = None,
                 statics: StaticResult | None = None, vessel_attitude=(0.0, 0.0, 0.0),
                 planar: str | None = None, motion: TopMotion | None = None,
                 newton: str = "modified"):
        ensure_compiled()  # numba's first-use compilation is not step time
        dyn_set = scene.dynamics
        self.scene = scene
        self.model = build_line(scene, bodies)
        # planar reduction (pipeline_fmu.plane): 3 unknowns per node when the scene (and
        # ``motion``, if given) is planar; ``planar`` overrides discretisation.planar
        self.planar_mode = scene.discretisation.planar if planar is None else planar
        self._solver_name = solver
        self.solver, self.plane_normal = planar_solver(scene, solver, self.planar_mode, motion)
        self.planar = self.plane_normal is not None
        self._planar_solver = self.solver if self.planar else None
        self.statics = statics if statics is not None else solve_statics(
            scene, bodies=bodies, planar=self.planar_mode)
        if self.statics.positions.shape[0] != self.model.n_bodies + 1:
            raise ValueError("the static result does not match the discretisation")
        options = DynamicOptions(
            quadratic_velocity_terms=(dyn_set.quadratic_velocity_terms
                                      if quadratic_velocity_terms is None
                                      else bool(quadratic_velocity_terms)),
            rayleigh_mass=dyn_set.rayleigh_mass, rayleigh_stiffness=dyn_set.rayleigh_stiffness)
        waves = scene.wave_field() if scene.waves is not None else None
        self.dyn = DynamicModel(self.model, options, waves)
        self.integrator_name = integrator or dyn_set.integrator
        settings = {}
        if self.integrator_name == "generalized-alpha":
            settings = dict(rho_inf=dyn_set.rho_inf if rho_inf is None else rho_inf,
                            max_iterations=dyn_set.max_newton_iterations,
                            tolerance=dyn_set.newton_tolerance,
                            max_halvings=dyn_set.max_halvings, newton=newton)
        self.integrator = make_integrator(self.integrator_name, self.dyn, self.solver,
                                          **settings)
        self.dt = float(dt if dt is not None else dyn_set.time_step)
        n = self.model.n_bodies + 1
        cfg = Configuration(self.statics.positions.copy(), self.statics.orientations.copy())
        self.state = MotionState(cfg, np.zeros((n, 6)), np.zeros((n, 6)), 0.0)
        self._top_R0 = cfg.R[0].copy()
        self._top_r0 = cfg.r[0].copy()
        from .rotations import euler_zyx
        self._vessel_R0 = euler_zyx(*vessel_attitude)
        self._bottom = self._fixed_target(-1)
        self._outputs = None
        self._terms = None
        # the residual of the current state as the last step left it (body end forces Fb
        # and the node residual; valid when _evaluated)
        self._Fb = np.zeros((self.model.n_bodies, 12))
        self._res = np.zeros((n, 6))
        self._evaluated = False
        # scratch of the compiled loop (advance)
        self._iface = np.zeros((n, 6))
        self._body_t = np.zeros(self.model.n_bodies)
        self._reac = np.zeros((2, 6))
        self._moment = np.zeros((2, 3))
        self._scene_force = np.stack([self.model.top.tensioner_force(),
                                      self.model.bottom.tensioner_force()])
        self._EI = np.ascontiguousarray(self.model.EI)
        self.last_info = StepInfo()
        self._wl = None  # waterline scratch (allocated on first use)
        self._s_nodes = np.ascontiguousarray(self.model.s, dtype=np.float64)
        self._L = np.ascontiguousarray(self.model.L, dtype=np.float64)

    # -- boundary targets -------------------------------------------------------------
    def _fixed_target(self, k: int) -> EndTarget | None:
        end = self.model.bottom if k == -1 else self.model.top
        if not end.prescribed.any():
            return None
        cfg = self.state.cfg
        return EndTarget(cfg.r[k].copy(), cfg.R[k].copy(), np.zeros(3), np.zeros(3),
                         np.eye(3), None)

    def bottom_target(self) -> EndTarget | None:
        """The bottom end's target: held where the statics left it (None when nothing of
        it is prescribed)."""
        return self._bottom

    def top_target(self, top: TopState, tensioner_force: float | None = None) -> EndTarget:
        end = self.model.top
        R_rel = top.R @ self._vessel_R0.T
        tension = tensioner_force if tensioner_force is not None else top.tensioner_force
        if end.type == "tensioner" and tension is None:
            tension = end.tension
        return EndTarget(np.asarray(top.position, float), R_rel @ self._top_R0,
                         np.asarray(top.velocity, float),
                         np.asarray(top.angular_velocity, float), R_rel, tension)

    def check_start(self, top: TopState, tol: float = 1e-6) -> None:
        """The motion must start where the static top end is (for a tensioner: on its
        axis; the slide along the axis is the stroke)."""
        delta = np.asarray(top.position, float) - self._top_r0
        if self.model.top.type == "tensioner":
            axis = self.model.top.axis
            delta = delta - (delta @ axis) * axis
        off = np.linalg.norm(delta)
        if off > tol * max(1.0, self.model.length):
            raise ValueError(
                f"the top motion starts at {np.round(top.position, 6).tolist()} but the "
                f"scene's top end is at {np.round(self._top_r0, 6).tolist()} "
                f"({off:.3g} m apart); top.x/y/z are absolute positions")

    # -- stepping -----------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.state.t

    def step(self, t: float, dt: float, top: TopState,
             tensioner_force: float | None = None) -> StepInfo:
        """Advance from t (must be the current time) to t + dt; raises StepFailure and
        leaves the state unchanged if the step cannot be made."""
        if abs(t - self.state.t) > 1e-9 * max(1.0, abs(t)):
            raise ValueError(f"step starts at t = {t} but the simulation is at {self.state.t}")
        if not dt > 0.0:
            raise ValueError(f"dt must be > 0, got {dt}")
        target = self.top_target(top, tensioner_force)
        if not (np.all(np.isfinite(target.position)) and np.all(np.isfinite(target.velocity))
                and np.all(np.isfinite(target.R)) and np.all(np.isfinite(target.angular_velocity))
                and (target.tension is None or np.isfinite(target.tension))):
            raise StepFailure("non-finite top-end motion or tensioner force")
        zb = self.model.seabed_z
        if np.isfinite(zb) and target.position[2] < zb:
            raise StepFailure(
                f"the top end would be below the seabed at t = {t + dt:.6g} s: top z = "
                f"{float(target.position[2]):.6g} m, seabed at z = {zb:.6g} m (water depth "
                f"{-zb:.6g} m); the top end must stay at or above it")
        if self.planar:
            self._check_planar(target)
        try:
            new, info = self.integrator.step(self.state, dt, target, self._bottom)
        except NotPlanarError as exc:
            # the state itself left the plane (an initial out-of-plane velocity, say):
            # the reduced solve refuses it; the step had not changed the state
            if self.planar_mode == "on":
                raise StepFailure(f"planar = 'on' but the line leaves the plane at t = "
                                  f"{self.state.t:.6g} s: {exc}") from exc
            self._leave_plane()
            new, info = self.integrator.step(self.state, dt, target, self._bottom)
        new.t = t + dt
        self.state = new
        self._outputs = None
        self._terms = info.terms  # the equations at the new state, if the integrator kept them
        integ = self.integrator
        self._evaluated = isinstance(integ, GeneralizedAlpha)
        if self._evaluated:  # the step's last evaluation is the new state
            np.copyto(self._Fb, integ.ws.Fb)
            np.copyto(self._res, integ.ws.res)
        self._tension_now = target.tension
        self._R_rel_now = target.R_rel
        self._axis_now = target.basis(self.model.top, new.cfg.R[0])[:3, 0]
        self._top_now = target.position
        self.last_info = info
        return info

    def _check_planar(self, target: EndTarget) -> None:
        """A top target off the plane: StepFailure when planar = 'on'; under 'auto' the
        simulation continues in 3-D from here (its state is planar, so exactly
        representable)."""
        why = pose_off_plane(self.plane_normal, self._top_r0, target.position,
                             target.velocity, target.angular_velocity, target.R_rel,
                             self.model.length)
        if not why:
            return
        if self.planar_mode == "on":
            raise StepFailure(f"planar = 'on' but the top end leaves the plane at t = "
                              f"{self.state.t:.6g} s: {why}")
        self._leave_plane()

    def _leave_plane(self) -> None:
        """Go on in 3-D (planar = 'auto'): the full solver from here on."""
        self.solver = get_solver(self._solver_name)
        self.integrator.solver = self.solver
        self.planar = False

    def advance(self, times: np.ndarray, samples, tensions: np.ndarray, i0: int,
                rec: "_Recorder") -> int:
        """Steps i0, i0+1, ... from times[i] to times[i+1] in one compiled loop (the
        generalized-alpha integrator only), the top end arriving at samples[i] (a
        :class:`~pipeline_fmu.motion.TopSamples` at times[1:]) with the tensioner force
        tensions[i] [N] (NaN: the scene's), each step's results recorded in ``rec`` at
        row i + 1. Stops at the first step that needs more than one plain step (no
        convergence, a line leaving the plane, a failed solve; the state is then at its
        start) and returns its index (len(times) - 1 when all are done); that step is for
        :meth:`step`, which halves it, falls back to 3-D or says why it fails. The same
        compiled Newton as :meth:`step`, so the results are the same. The motion must be
        the one the Simulation was made with (its planarity was checked then; ``step``
        checks every pose)."""
        integ = self.integrator
        n_steps = times.shape[0] - 1
        if i0 >= n_steps:
            return n_steps
        if abs(times[i0] - self.state.t) > 1e-9 * max(1.0, abs(times[i0])):
            raise ValueError(f"advance starts at t = {times[i0]} but the simulation is at "
                             f"{self.state.t}")
        st = self.state
        if st.ga_acc is None:
            st.ga_acc = st.acc.copy()
        integ.set_targets(None, self._bottom)  # the bottom's target; the top's per step
        m = self.model
        out = integ._bufs[0]
        i = advance_kernel(
            self.dyn.arrays, self.dyn.ends, integ.tg, integ.settings(), integ._T, integ.ws,
            integ.nw, st.cfg.r, st.cfg.R, st.vel, st.acc, st.ga_acc, out[0], out[1], out[2],
            out[3], out[4], times, samples.position, samples.R, samples.velocity,
            samples.angular_velocity, tensions, self._vessel_R0, self._top_R0, i0,
            self._EI, m.s, float(m.seabed_z), self._scene_force, self._iface, self._body_t,
            self._reac, self._moment, rec.position, rec.velocity, rec.acceleration, rec.force, rec.moment,
            rec.tension, rec.bending, rec.top, rec.stroke, rec.td, rec.its)
        if i > i0:  # the state of row i, as step() would have left it
            st.t = float(times[i])
            self._outputs = None
            self._terms = None
            self._evaluated = True
            np.copyto(self._Fb, integ.ws.Fb)
            np.copyto(self._res, integ.ws.res)
            k = i - 1
            R_rel = samples.R[k] @ self._vessel_R0.T
            self._R_rel_now = R_rel
            self._tension_now = (float(tensions[k]) if np.isfinite(tensions[k]) else
                                 (m.top.tension if m.top.type == "tensioner" else None))
            self._axis_now = m.top.basis_at(st.cfg.R[0], R_rel)[:3, 0]
            self._top_now = np.asarray(samples.position[k], float).copy()
            self.last_info = StepInfo(newton_iterations=int(rec.its[i]), substeps=1)
        return i

    # -- accessors -----------------------------------------------------------------------
    @property
    def positions(self) -> np.ndarray:
        return self.state.cfg.r

    @property
    def velocities(self) -> np.ndarray:
        return self.state.vel[:, :3]

    @property
    def angular_velocities(self) -> np.ndarray:
        return self.state.vel[:, 3:]

    @property
    def accelerations(self) -> np.ndarray:
        return self.state.acc[:, :3]

    def outputs(self):
        """:class:`~pipeline_fmu.chain.LineOutputs` of the current state (cached)."""
        if self._outputs is None:
            st = self.state
            tension = getattr(self, "_tension_now", None)
            R_rel = getattr(self, "_R_rel_now", None)
            if self._evaluated:
                Fb, res = self._Fb, self._res
            else:
                terms = self._terms
                if terms is None:
                    terms = self.dyn.terms(st.cfg, st.vel, st.acc, st.t, tension, R_rel)
                Fb, res = terms.Fb, terms.residual()
            force = None
            if self.model.top.type == "tensioner" and tension is not None:
                force = -tension * getattr(self, "_axis_now", self.model.top.axis)
            self._outputs = line_outputs(self.model, st.cfg, Fb, res, force, R_rel)
        return self._outputs

    @property
    def touchdown(self) -> float | None:
        """Arc length [m from the top] of the touchdown point of the current state (the
        Hermite root between the nodes around it, :func:`chain.touchdown_arc_length`);
        None without seabed contact."""
        return touchdown_arc_length(self.model, self.state.cfg.r, self.state.cfg.R)

    def waterline(self) -> np.ndarray:
        """The waterline of the current state against the instantaneous surface (the
        scene's waves at the state's time, calm water z = 0 without), (7,): [arc length [m
        from the top] of the first crossing going down the line (NO_WATERLINE = -1 if it
        does not cross), its x, y, z [m], the wetted length [m], the effective tension [N]
        and bending moment [N.m] there (0 without a crossing)]
        (:func:`pipeline_fmu.waterline.waterline_outputs_to`)."""
        out = self.outputs()
        la = self.dyn.arrays
        res = np.zeros(7)
        if self._wl is None:
            self._wl = waterline_scratch(self.model.n_bodies)
        c = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
        waterline_outputs_to(c(self.state.cfg.r), self._s_nodes, self._L, la.half_band,
                             la.w_dry, la.w_sub, float(self.state.t), la.wave_amp, la.wave_omega, la.wave_k,
                             la.wave_cos, la.wave_sin, la.wave_phase, c(out.tension),
                             c(out.bending_moment), self._wl, res)
        if self.scene.environment.medium != "water":
            res[:] = 0.0
            res[0] = NO_WATERLINE
        return res

    @property
    def top_force(self) -> np.ndarray:
        """Force [N] and moment [N.m] the pipe exerts on the vessel (global)."""
        return -self.outputs().reaction_top

    @property
    def stroke(self) -> float:
        """Tensioner slide along its axis relative to the vessel point [m] (0 otherwise),
        positive when the pipe is paid out (moves into the line along the axis)."""
        if self.model.top.type != "tensioner":
            return 0.0
        ref = getattr(self, "_top_now", self._top_r0)
        axis = getattr(self, "_axis_now", self.model.top.basis[:3, 0])
        return float((self.state.cfg.r[0] - ref) @ axis)

    def get_state(self) -> dict[str, np.ndarray | float]:
        """Everything the next steps depend on, as a flat dict of named numpy arrays (new
        copies) and floats: no objects, so that it can be stored as plain data (the FMU
        serialises it with :mod:`pipeline_fmu.fmu.state`). ``set_state`` of the result
        makes the simulation continue bit for bit as it would have from here.

        Keys: ``t`` [s]; ``r`` (N+1,3) [m] and ``R`` (N+1,3,3) the configuration; ``vel``,
        ``acc`` (N+1,6) [v, w] and their rates; ``ga_acc`` (N+1,6) the generalized-alpha
        pseudo-acceleration and ``has_ga_acc`` (1.0 when it is set); ``tension`` [N] the
        tensioner force of the last step (NaN: none yet); ``vessel_R0`` (3,3) the
        reference attitude; ``axis`` (3,) the tensioner axis, ``top`` (3,) the vessel
        point and ``R_rel`` (3,3) the vessel's rotation from its reference attitude (a
        flexjoint's housing) at the last step (NaN before the first step); ``planar``
        (1.0 while the planar solver is in use)."""
        st = self.state
        n = st.vel.shape[0]
        tension = getattr(self, "_tension_now", None)
        R_rel = getattr(self, "_R_rel_now", None)
        unset = np.full(3, np.nan)
        return {
            "t": float(st.t),
            "r": np.array(st.cfg.r, dtype=float),
            "R": np.array(st.cfg.R, dtype=float),
            "vel": np.array(st.vel, dtype=float),
            "acc": np.array(st.acc, dtype=float),
            "ga_acc": (np.zeros((n, 6)) if st.ga_acc is None
                       else np.array(st.ga_acc, dtype=float)),
            "has_ga_acc": 0.0 if st.ga_acc is None else 1.0,
            "tension": float("nan") if tension is None else float(tension),
            "vessel_R0": np.array(self._vessel_R0, dtype=float),
            "axis": np.array(getattr(self, "_axis_now", unset), dtype=float),
            "top": np.array(getattr(self, "_top_now", unset), dtype=float),
            "R_rel": np.full((3, 3), np.nan) if R_rel is None else np.array(R_rel,
                                                                             dtype=float),
            "planar": 1.0 if self.planar else 0.0,
        }

    def set_state(self, saved: dict[str, np.ndarray | float]) -> None:
        """Restore a :meth:`get_state` dict (copied in). Raises ValueError, changing
        nothing, when its keys, shapes or values do not fit this simulation."""
        ref = self.get_state()
        if set(saved) != set(ref):
            missing = sorted(set(ref) - set(saved))
            extra = sorted(set(saved) - set(ref))
            raise ValueError(f"not a state of this simulation: missing {missing}, "
                             f"unexpected {extra}")
        values = {}
        for key, like in ref.items():
            value = saved[key]
            if isinstance(like, np.ndarray):
                value = np.array(value, dtype=float)
                if value.shape != like.shape:
                    raise ValueError(f"state entry {key!r} has shape {value.shape}, this "
                                     f"simulation needs {like.shape}")
            else:
                value = float(np.asarray(value, dtype=float).reshape(()))
            values[key] = value
        if values["planar"] == 1.0 and self._planar_solver is None:
            raise ValueError("the state was saved on the planar solver, which this "
                             "simulation does not use")
        cfg = Configuration(values["r"], values["R"])
        ga = values["ga_acc"] if values["has_ga_acc"] == 1.0 else None
        self.state = MotionState(cfg, values["vel"], values["acc"], values["t"], ga)
        self._vessel_R0 = values["vessel_R0"]
        self._terms = None
        self._evaluated = False
        self._tension_now = None if np.isnan(values["tension"]) else values["tension"]
        for name, key in (("_axis_now", "axis"), ("_top_now", "top"),
                          ("_R_rel_now", "R_rel")):
            if np.isnan(values[key]).any():
                self.__dict__.pop(name, None)  # before the first step: the defaults
            else:
                setattr(self, name, values[key])
        self._outputs = None
        if values["planar"] == 1.0 and not self.planar:
            self.solver = self._planar_solver
            self.integrator.solver = self.solver
            self.planar = True
        elif values["planar"] == 0.0 and self.planar:
            self._leave_plane()


@dataclass
class SimulationResult:
    """Time series, arrays of (time, node[, component]); global frame, SI units."""

    scene_name: str
    integrator: str
    dt: float
    arc_length: np.ndarray  # (N+1,)
    time: np.ndarray  # (n,)
    position: np.ndarray  # (n,N+1,3)
    velocity: np.ndarray
    acceleration: np.ndarray
    interface_force: np.ndarray  # (n,N+1,3)
    interface_moment: np.ndarray  # (n,N+1,3)
    tension: np.ndarray  # (n,N+1)
    bending_moment: np.ndarray  # (n,N+1)
    top_force: np.ndarray  # (n,6) pipe on vessel
    stroke: np.ndarray  # (n,)
    touchdown: np.ndarray  # (n,) arc length [m], NO_TOUCHDOWN (-1) without contact
    newton_iterations: np.ndarray  # (n,) per step (0 at t0)
    wall_time: float
    extra: dict = field(default_factory=dict)
    # the waterline against the instantaneous surface (Simulation.waterline): arc length
    # [m from the top] of the first crossing, NO_WATERLINE (-1) when the line does not
    # cross (position, tension and bending then 0), the wetted length [m]
    waterline_arc_length: np.ndarray | None = None  # (n,)
    waterline_position: np.ndarray | None = None  # (n,3)
    wetted_length: np.ndarray | None = None  # (n,)
    waterline_tension: np.ndarray | None = None  # (n,) N
    waterline_bending_moment: np.ndarray | None = None  # (n,) N.m

    @property
    def top_tension(self) -> np.ndarray:
        return self.tension[:, 0]

    @property
    def steps(self) -> int:
        return len(self.time) - 1

    def summary(self, t_from: float = 0.0) -> dict:
        sel = self.time >= t_from
        td = self.touchdown[sel]
        td = td[td >= 0.0]
        sim_time = float(self.time[-1] - self.time[0])
        return {
            "top_tension_max": float(np.max(self.top_tension[sel])),
            "top_tension_min": float(np.min(self.top_tension[sel])),
            "bending_moment_max": float(np.max(self.bending_moment[sel])),
            "touchdown_excursion": float(td.max() - td.min()) if td.size else None,
            "wall_time": self.wall_time,
            "real_time_factor": sim_time / self.wall_time if self.wall_time > 0 else None,
            "steps": self.steps,
            "newton_iterations": int(np.sum(self.newton_iterations)),
            "stroke_min": float(np.min(self.stroke[sel])),
            "stroke_max": float(np.max(self.stroke[sel])),
        }

    def save(self, path: str | Path) -> None:
        """.npz (every array) or .csv (time, top forces, and per node x, y, z, tension,
        bending moment); written atomically."""
        path = Path(path)
        if path.suffix == ".npz":
            import io
            buf = io.BytesIO()
            np.savez_compressed(buf, **{k: v for k, v in self.__dict__.items()
                                        if isinstance(v, np.ndarray)},
                                scene_name=self.scene_name, integrator=self.integrator,
                                dt=self.dt, wall_time=self.wall_time)
            atomic_write_bytes(path, buf.getvalue())
            return
        if path.suffix != ".csv":
            raise ValueError(f"results file must end in .csv or .npz, got {path.name}")
        n_nodes = self.position.shape[1]
        cols = ["time", "top.fx", "top.fy", "top.fz", "top.mx", "top.my", "top.mz",
                "top.stroke", "touchdown.arc_length"]
        data = [self.time[:, None], self.top_force, self.stroke[:, None],
                self.touchdown[:, None]]
        for i in range(n_nodes):
            cols += [f"node[{i}].{c}" for c in ("x", "y", "z", "tension", "bending_moment")]
            data += [self.position[:, i, :], self.tension[:, i:i + 1],
                     self.bending_moment[:, i:i + 1]]
        table = np.hstack(data)
        lines = [",".join(cols)] + [",".join(f"{v:.10g}" for v in row) for row in table]
        atomic_write_text(path, "\n".join(lines) + "\n")


def simulate(scene: Scene, motion: TopMotion, duration: float, dt: float | None = None,
             bodies: int | None = None, integrator: str | None = None,
             rho_inf: float | None = None, solver: str = "riccati",
             quadratic_velocity_terms: bool | None = None, progress: bool = False,
             statics: StaticResult | None = None,
             tensioner_force=None, newton: str = "modified") -> SimulationResult:
    """Run ``scene`` from its static equilibrium under ``motion`` for ``duration`` s.

    ``tensioner_force``: None (the motion's column, else the scene's tension), a number, or
    a callable t -> N. Raises StepFailure if a step fails (no partial results are lost:
    the exception carries ``partial`` with the series up to the failure).
    """
    # the motion against the run first (cheap), then the statics and the start pose
    t0 = float(motion.time[0])
    h = float(dt if dt is not None else scene.dynamics.time_step)
    n_steps = int(np.ceil(duration / h - 1e-9))
    nodes = bodies + 1 if bodies is not None else node_count(scene)
    problem = run_size_problem(n_steps, nodes)
    if problem:
        raise ValueError(f"a duration of {duration!r} s at dt = {h!r} s: {problem}")
    times = t0 + h * np.arange(n_steps + 1)
    times[-1] = min(times[-1], t0 + duration)
    motion.check_covers(float(times[-1]))
    env = scene.environment
    if env.medium == "water" and np.isfinite(env.water_depth):
        motion.check_above(-env.water_depth, times[1:], "the seabed")
    sim = Simulation(scene, bodies=bodies, integrator=integrator, dt=dt, rho_inf=rho_inf,
                     solver=solver, quadratic_velocity_terms=quadratic_velocity_terms,
                     statics=statics,
                     vessel_attitude=tuple(motion.attitude[0]), motion=motion, newton=newton)
    sim.state.t = t0
    try:
        sim.check_start(motion.at(t0))
    except ValueError as exc:
        raise MotionError(motion.source or None, motion.row(0), "top.x", str(exc)) from None
    rec = _Recorder(sim, n_steps + 1)
    rec.record(0, 0)
    bar = None
    if progress:
        from .progress import progress_bar
        bar = progress_bar(n_steps, f"{scene.name} {sim.integrator_name}")
    wall0 = time.perf_counter()
    # the motion at every step end, sampled at once (TopMotion.at per step is ~40 small
    # numpy operations, as much as a Newton iteration of a 30-body line)
    smp = motion.sample(np.minimum(times[1:], motion.time[-1]))
    forces = [tensioner_force(t1) if callable(tensioner_force) else tensioner_force
              for t1 in times[1:]] if tensioner_force is not None else None
    tensions = np.full(n_steps, np.nan)
    if forces is not None:
        tensions[:] = [np.nan if f is None else float(f) for f in forces]
    elif smp.tensioner_force is not None:
        tensions[:] = smp.tensioner_force
    compiled = isinstance(sim.integrator, GeneralizedAlpha)
    if compiled and not (np.all(np.isfinite(smp.position)) and np.all(np.isfinite(smp.R))
                         and np.all(np.isfinite(smp.velocity))
                         and np.all(np.isfinite(smp.angular_velocity))
                         and not np.any(np.isinf(tensions))):
        compiled = False  # step() says which step has the non-finite motion
    chunk = max(1, n_steps // 100) if bar is not None else n_steps
    i = 0
    try:
        while i < n_steps:
            if compiled:
                stop = min(n_steps, i + chunk)
                done = sim.advance(times[:stop + 1], smp, tensions, i, rec)
                if bar is not None:
                    bar.update(done - i)
                i = done
                if i == stop:
                    continue
            # one step by Simulation.step (halving, planar fallback, messages)
            t, t1 = times[i], times[i + 1]
            tgt = TopState(position=smp.position[i], R=smp.R[i], velocity=smp.velocity[i],
                           angular_velocity=smp.angular_velocity[i],
                           tensioner_force=None if smp.tensioner_force is None
                           else float(smp.tensioner_force[i]))
            force = None if forces is None else forces[i]
            info = sim.step(t, t1 - t, tgt, force)
            rec.record(i + 1, info.newton_iterations)
            i += 1
            if bar is not None:
                bar.update(1)
    except StepFailure as exc:
        exc.partial = rec.result(i + 1, time.perf_counter() - wall0, times)
        raise
    finally:
        if bar is not None:
            bar.close()
    return rec.result(n_steps + 1, time.perf_counter() - wall0, times)


class _Recorder:
    def __init__(self, sim: Simulation, n: int):
        self.sim = sim
        nn = sim.model.n_bodies + 1
        full = lambda *shape: np.full(shape, np.nan)  # noqa: E731
        self.position, self.velocity, self.acceleration = (full(n, nn, 3) for _ in range(3))
        self.force, self.moment = full(n, nn, 3), full(n, nn, 3)
        self.tension, self.bending = full(n, nn), full(n, nn)
        self.top = np.full((n, 6), np.nan)
        self.stroke = np.full(n, np.nan)
        self.td = np.full(n, np.nan)
        self.its = np.zeros(n, dtype=np.int64)

    def record(self, i: int, iterations: int) -> None:
        sim = self.sim
        out = sim.outputs()
        self.position[i] = sim.positions
        self.velocity[i] = sim.velocities
        self.acceleration[i] = sim.accelerations
        self.force[i] = out.interface_force[:, :3]
        self.moment[i] = out.interface_force[:, 3:]
        self.tension[i] = out.tension
        self.bending[i] = out.bending_moment
        self.top[i] = -out.reaction_top
        self.stroke[i] = sim.stroke
        td = sim.touchdown
        self.td[i] = NO_TOUCHDOWN if td is None else td
        self.its[i] = iterations

    def result(self, n: int, wall: float, times: np.ndarray) -> SimulationResult:
        sim = self.sim
        la = sim.dyn.arrays
        wl = np.full((n, 7), np.nan)
        waterline_series_to(self.position[:n], np.ascontiguousarray(times[:n]), sim._s_nodes,
                            sim._L, la.half_band, la.w_dry, la.w_sub, la.wave_amp,
                            la.wave_omega, la.wave_k, la.wave_cos, la.wave_sin,
                            la.wave_phase, self.tension[:n],
                            self.bending[:n], waterline_scratch(sim.model.n_bodies), wl)
        if sim.scene.environment.medium != "water":
            wl[:] = 0.0
            wl[:, 0] = NO_WATERLINE
        return SimulationResult(
            scene_name=sim.scene.name, integrator=sim.integrator_name, dt=sim.dt,
            arc_length=sim.model.s.copy(), time=times[:n].copy(),
            position=self.position[:n], velocity=self.velocity[:n],
            acceleration=self.acceleration[:n], interface_force=self.force[:n],
            interface_moment=self.moment[:n], tension=self.tension[:n],
            bending_moment=self.bending[:n], top_force=self.top[:n],
            stroke=self.stroke[:n], touchdown=self.td[:n], newton_iterations=self.its[:n],
            wall_time=wall, extra={"planar": sim.planar}, waterline_arc_length=wl[:, 0],
            waterline_position=wl[:, 1:4], wetted_length=wl[:, 4], waterline_tension=wl[:, 5],
            waterline_bending_moment=wl[:, 6])
