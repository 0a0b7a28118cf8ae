"""Static equilibrium by Newton-Raphson with load increments and a line search (seed paper
eq. 31): K_t dx = Q_ext(lam) - Q_int, each linear step solved by a transfer matrix method
(Riccati by default), started from the catenary or from a straight line.

Convergence needs both: the relative out-of-balance force |r| / F_ref <= force_tolerance
(moments are divided by the mean body length so both are forces), and the step
max|dr| <= displacement_tolerance * line length (rotations times the mean body length).
F_ref is the larger of the total weight, the point loads, the tensioner force and 1 N.
Seabed friction is not applied in statics (only the normal spring): friction is
path-dependent and a static solution with it is not unique.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .chain import (Configuration, StaticEquations, StaticTerms, force_scale, free_residual,
                    line_outputs, newton_system, residual_norm, touchdown_arc_length)
from .line import LineModel, build_line
from .plane import planar_solver
from .results import StaticResult
from .scene import Scene
from .start import Start, start_configuration
from .tmm import LinearSolver
from .waterline import line_waterline
from .warmup import ensure_compiled


class StaticsConvergenceError(RuntimeError):
    """Newton did not converge. ``history`` holds the relative residual per iteration for
    every increment tried; ``increment`` and ``load_factor`` say where it stopped."""

    def __init__(self, message: str, history: list[list[float]], increment: int,
                 load_factor: float):
        self.history = history
        self.increment = increment
        self.load_factor = load_factor
        last = history[-1] if history else []
        tail = ", ".join(f"{v:.2e}" for v in last[-6:])
        super().__init__(f"{message} (increment {increment}, load factor {load_factor:.3g}; "
                         f"last residuals: {tail})")


@dataclass
class NewtonSettings:
    increments: int = 1
    force_tolerance: float = 1e-6
    displacement_tolerance: float = 1e-8
    max_iterations: int = 50
    line_search_steps: int = 10
    max_rotation: float = 1.0  # rad per node per iteration
    max_translation: float = 20.0  # mean body lengths per node per iteration
    max_cutbacks: int = 0  # halvings of a failed load increment (0 = plain increments)


def _end_steps(model: LineModel, cfg: Configuration, targets) -> tuple[np.ndarray, np.ndarray]:
    (pt, Rt), (pb, Rb) = targets
    return (model.top.increments(cfg.r[0], cfg.R[0], pt, Rt),
            model.bottom.increments(cfg.r[-1], cfg.R[-1], pb, Rb))


@dataclass
class _Attempt:
    cfg: Configuration
    terms: StaticTerms
    iterations: int
    history: list[float]
    converged: bool
    reason: str = ""


def _slope(model: LineModel, dx: np.ndarray, res: np.ndarray, R: np.ndarray) -> float:
    """Energy slope dx . r over the free components (prescribed end components and their
    reactions do no virtual work)."""
    return float(np.sum(free_residual(model, res, R) * free_residual(model, dx, R)))


def _line_search(eq, cfg, terms, dx, load, alpha, settings, F_ref, h):
    """Returns (cfg, terms, residual norm, alpha) after the step along dx (the terms of the
    returned configuration are the last ones ``eq`` evaluated)."""
    model = eq.model
    s0 = _slope(model, dx, terms.residual(), cfg.R)

    def at(a):
        c = cfg.moved(dx, a)
        t = eq.evaluate(c, *load)
        r = t.residual()
        return c, t, residual_norm(model, r, F_ref, h, c.R), _slope(model, dx, r, cfg.R)

    c1, t1, n1, s1 = at(alpha)
    if not (s0 < 0.0) or (np.isfinite(s1) and abs(s1) <= 0.8 * abs(s0)) or s1 < 0.0:
        return c1, t1, n1, alpha
    # the energy rises again before alpha: regula falsi (Illinois) for s(a) = 0 in (0, alpha)
    a_lo, s_lo, a_hi, s_hi = 0.0, s0, alpha, s1
    best = (c1, t1, n1, alpha)
    for _ in range(settings.line_search_steps):
        if not np.isfinite(s_hi):  # the step went too far to evaluate: shorten it
            a_hi *= 0.5
            c, t, n, s_hi = at(a_hi)
            best = (c, t, n, a_hi)
            continue
        a = a_hi - s_hi * (a_hi - a_lo) / (s_hi - s_lo)
        a = min(max(a, a_lo + 0.05 * (a_hi - a_lo)), a_hi - 0.05 * (a_hi - a_lo))
        c, t, n, sa = at(a)
        best = (c, t, n, a)
        if abs(sa) <= 0.5 * abs(s0):
            break
        if sa > 0.0:
            a_hi, s_hi = a, sa
            s_lo *= 0.5
        else:
            a_lo, s_lo = a, sa
            s_hi *= 0.5
    return best


def newton_at(model: LineModel, cfg: Configuration, load: tuple[float, np.ndarray], targets,
              settings: NewtonSettings, solver: LinearSolver,
              eq: StaticEquations | None = None) -> _Attempt:
    """Newton iterations at one point of the load path (scale, weight per length), from
    ``cfg`` towards the end ``targets``; ``eq`` evaluates the equations (a new
    :class:`StaticEquations` if None). The returned terms view its workspace."""
    eq = StaticEquations(model) if eq is None else eq
    F_ref, h = force_scale(model)
    terms = eq.evaluate(cfg, *load)
    res_norm = residual_norm(model, terms.residual(), F_ref, h, cfg.R)
    hist: list[float] = []
    for it in range(1, settings.max_iterations + 1):
        top_step, bot_step = _end_steps(model, cfg, targets)
        dx = solver.solve(newton_system(model, terms, top_step, bot_step, cfg)).x
        hist.append(res_norm)
        step = max(np.max(np.abs(dx[:, :3])), h * np.max(np.abs(dx[:, 3:])))
        if not np.isfinite(step):
            return _Attempt(cfg, terms, it, hist, False, "the linear solve returned non-finite values")
        # Step limiter (no node turns by more than max_rotation in one iteration, none
        # moves by more than max_translation body lengths), then a line search on the
        # energy slope  s(alpha) = dx . r(x + alpha dx)  (Crisfield): a slender pipe has
        # EA h^2 / EI ~ 1e3..1e6, so a good Newton step first *raises* the out-of-balance
        # norm through second-order axial strain, and a residual-norm line search would
        # stall; the energy along the step still falls and is the right merit function.
        alpha = min(1.0, settings.max_rotation / max(np.max(np.abs(dx[:, 3:])), 1e-300),
                    settings.max_translation * h / max(np.max(np.abs(dx[:, :3])), 1e-300))
        cfg, terms, res_norm, alpha = _line_search(eq, cfg, terms, dx, load, alpha,
                                                   settings, F_ref, h)
        if not np.isfinite(res_norm):
            return _Attempt(cfg, terms, it, hist, False, "the residual became non-finite")
        ends_ok = (np.allclose(top_step[model.top.prescribed], 0.0, atol=1e-12 * model.length)
                   and np.allclose(bot_step[model.bottom.prescribed], 0.0,
                                   atol=1e-12 * model.length))
        if (res_norm <= settings.force_tolerance
                and alpha * step <= settings.displacement_tolerance * model.length and ends_ok):
            hist.append(res_norm)
            return _Attempt(cfg, terms, it, hist, True)
    return _Attempt(cfg, terms, settings.max_iterations, hist, False,
                    f"Newton did not converge in {settings.max_iterations} iterations")


def newton(model: LineModel, start: Start, settings: NewtonSettings,
           solver: LinearSolver, record: bool = False):
    """Incremental Newton solve: equal load increments lam_i = i / increments; an increment
    that fails is retried in halves, at most ``max_cutbacks`` times deep. Returns (cfg, terms,
    iterations per increment, residual history per increment, cutbacks, increment
    positions)."""
    cfg = start.cfg.copy()
    iters: list[int] = []
    history: list[list[float]] = []
    snapshots: list[np.ndarray] = []
    cutbacks = 0
    n_inc = settings.increments
    eq = StaticEquations(model)
    terms: StaticTerms | None = None
    for inc in range(1, n_inc + 1):
        lam_prev, lam_goal = (inc - 1) / n_inc, inc / n_inc
        hist: list[float] = []
        history.append(hist)
        its = 0
        lam, dlam, depth = lam_prev, lam_goal - lam_prev, 0
        while lam < lam_goal - 1e-14:
            lam_try = min(lam + dlam, lam_goal)
            att = newton_at(model, cfg, start.load_path(model, lam_try), start.targets(lam_try),
                            settings, solver, eq)
            its += att.iterations
            hist.extend(att.history)
            if att.converged:
                cfg, terms, lam = att.cfg, att.terms, lam_try
                continue
            if depth >= settings.max_cutbacks:
                iters.append(its)
                raise StaticsConvergenceError(
                    att.reason + (f" after {depth} cut-backs" if depth else ""),
                    history, inc, lam_try)
            depth += 1
            cutbacks += 1
            dlam *= 0.5
        iters.append(its)
        if record:
            snapshots.append(cfg.r.copy())
    problem = inadmissible(model, cfg)
    if problem:
        raise StaticsConvergenceError(
            f"Newton converged to an inadmissible configuration ({problem}); try the "
            "catenary start, more bodies or more load increments", history, n_inc, 1.0)
    return cfg, terms, iters, history, cutbacks, snapshots


MAX_STRAIN = 0.05  # |axial strain| beyond which an equilibrium is not a pipe any more


def inadmissible(model: LineModel, cfg: Configuration) -> str:
    """Why a converged configuration is not physical, or "" if it is: a body folded back
    on itself (its chord against its own axis) or an axial strain beyond MAX_STRAIN (steel
    yields near 0.2 %; the seed paper's extreme example reaches 2.4 %). Newton on a
    non-convex energy can land in such states, e.g. from a straight start on a coarse mesh."""
    d = cfg.r[1:] - cfg.r[:-1]
    axis = cfg.R[:-1, :, 0]
    along = np.einsum("ij,ij->i", d, axis)
    if np.any(along <= 0.0):
        k = int(np.flatnonzero(along <= 0.0)[0])
        return f"body {k} is folded back against its own axis"
    strain = np.linalg.norm(d, axis=1) / model.L - 1.0
    k = int(np.argmax(np.abs(strain)))
    if abs(strain[k]) > MAX_STRAIN:
        return f"body {k} has an axial strain of {strain[k]:+.1%}"
    return ""


def equilibrium_result(model: LineModel, cfg: Configuration, terms: StaticTerms,
                       start: Start, solver: str, iters, history, snapshots,
                       elapsed: float) -> StaticResult:
    out = line_outputs(model, cfg, terms.g - terms.Qb, terms.residual())
    wl = line_waterline(model, cfg.r, 0.0, out.tension, out.bending_moment)
    crosses = wl[0] >= 0.0 and model.scene.environment.medium == "water"
    return StaticResult(
        scene_name=model.scene.name, arc_length=model.s.copy(), positions=cfg.r.copy(),
        orientations=cfg.R.copy(), tension=out.tension, bending_moment=out.bending_moment,
        curvature=out.curvature, body_tension=out.body_tension,
        interface_force=out.interface_force, reaction_top=out.reaction_top,
        reaction_bottom=out.reaction_bottom, converged=True,
        iterations_per_increment=iters, residual_history=history, solve_time=elapsed,
        start=start.kind, solver=solver, touchdown_arc_length=touchdown_arc_length(model, cfg.r, cfg.R),
        increment_positions=snapshots, note=start.note,
        waterline_arc_length=float(wl[0]) if crosses else None,
        waterline_position=wl[1:4].copy() if crosses else None,
        waterline_tension=float(wl[5]) if crosses else None,
        waterline_bending_moment=float(wl[6]) if crosses else None,
        wetted_length=float(wl[4]) if model.scene.environment.medium == "water" else None,
    )


def solve_statics(scene: Scene, bodies: int | None = None, init: str | None = None,
                  increments: int | None = None, solver: str | LinearSolver = "riccati",
                  record_increments: bool = False, cutbacks: int | None = None,
                  planar: str | None = None) -> StaticResult:
    """Static equilibrium of ``scene``.

    ``bodies`` overrides the discretisation, ``init`` the start ('catenary' or 'straight'),
    ``increments`` the number of equal load increments and ``cutbacks`` how many times a
    failing increment may be halved (scene defaults otherwise); ``solver`` picks the linear
    solver ('riccati', 'classic', 'banded', 'sparse'); ``planar`` ('auto', 'on', 'off';
    None = the scene's ``discretisation.planar``) whether a planar scene is solved with 3
    unknowns per node (:mod:`pipeline_fmu.plane`; the result's ``planar`` says which).
    Raises :class:`StaticsConvergenceError` with the residual history when Newton fails.
    """
    ensure_compiled()  # numba's first-use compilation is not solve time
    t0 = time.perf_counter()
    model = build_line(scene, bodies)
    st = scene.statics
    settings = NewtonSettings(
        increments=int(increments if increments is not None else st.increments),
        force_tolerance=st.force_tolerance, displacement_tolerance=st.displacement_tolerance,
        max_iterations=st.max_iterations,
        max_cutbacks=int(cutbacks if cutbacks is not None else st.cutbacks))
    if settings.increments < 1:
        raise ValueError(f"increments must be >= 1, got {settings.increments}")
    lin, normal = planar_solver(scene, solver, planar)
    start = start_configuration(model, init or st.start)
    cfg, terms, iters, history, cuts, snaps = newton(model, start, settings, lin,
                                                     record_increments)
    res = equilibrium_result(model, cfg, terms, start, lin.name, iters, history, snaps,
                             time.perf_counter() - t0)
    res.cutbacks = cuts
    res.planar = normal is not None  # 3 unknowns per node (pipeline_fmu.plane)
    return res
