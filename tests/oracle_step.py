"""The time step and the static Newton as they were before they were compiled (commit
1e8e051), kept as the oracle of the compiled ones (issue 11).

Both loops are the pre-change Python, line for line: the generalized-alpha Newton with its
backtracking (pipeline_fmu/integrators/generalized_alpha.py at 1e8e051) and the static
Newton with its energy-slope line search (pipeline_fmu/statics.py at 1e8e051). They
evaluate the equations through the package's public, allocating entry points
(``DynamicModel.terms``, ``chain.static_terms``; each checked against the sum of its
kernels in test_dynamics / test_tmm) and solve every linear system with a
``ChainSystem`` through ``RiccatiTMM`` / ``PlanarTMM``, so they share no code with the
compiled loops (workspace, compiled assembly into the iteration matrix, compiled Riccati
factorisation, compiled Newton) that they check.
"""
from __future__ import annotations

import numpy as np

from pipeline_fmu.chain import (Configuration, force_scale, free_residual, line_outputs,
                                newton_system, residual_norm, static_terms,
                                touchdown_arc_length)
from pipeline_fmu.dynamics import MotionState
from pipeline_fmu.integrators import StepFailure
from pipeline_fmu.rotations import expm, log, log_all, rotate_all
from pipeline_fmu.tmm import ChainSystem, LossOfAccuracyError


# --------------------------------------------------------------------------------------
# generalized-alpha (pre-change integrators/generalized_alpha.py)
# --------------------------------------------------------------------------------------

def _end_steps(end, target, r, R):
    if target is None:
        return np.zeros(6)
    steps = end.increments(r, R, target.position, target.R, target.R_rel)
    if end.type == "pinned" and target.R is not None:  # main's pinned-twist fix (b555715)
        steps[3] = (R.T @ log(np.ascontiguousarray(target.R @ R.T)))[0]
    return steps


def _end_basis(end, target, R):
    return end.basis_at(R) if target is None else target.basis(end, R)


def _prescribed_rates(end, target, R, v_prev, h, v, qdd, a):
    if target is None:
        return
    E = _end_basis(end, target, R)
    fix = end.prescribed
    vt = np.concatenate([target.velocity, target.angular_velocity])
    loc_v = E.T @ v
    loc_q = E.T @ qdd
    loc_t = E.T @ vt
    loc_p = E.T @ v_prev
    loc_v[fix] = loc_t[fix]
    loc_q[fix] = (loc_t[fix] - loc_p[fix]) / h
    v[:] = E @ loc_v
    qdd[:] = E @ loc_q
    loc_a = E.T @ a
    loc_a[fix] = loc_q[fix]
    a[:] = E @ loc_a


class OracleGeneralizedAlpha:
    """The pre-change generalized-alpha step (Python Newton loop)."""

    def __init__(self, dyn, solver, rho_inf=0.8, max_iterations=20, tolerance=1e-8,
                 max_halvings=4):
        self.dyn = dyn
        self.solver = solver
        am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
        af = rho_inf / (rho_inf + 1.0)
        gamma = 0.5 + af - am
        self.am, self.af, self.gamma, self.beta = am, af, gamma, 0.25 * (gamma + 0.5) ** 2
        self.max_iterations = max_iterations
        self.tolerance = tolerance
        self.max_halvings = max_halvings
        self.F_ref, self.h_ref = force_scale(dyn.model)

    def _free_norm(self, res, top, bottom, R):
        m = self.dyn.model
        out = res.copy()
        for k, end, tgt in ((0, m.top, top), (-1, m.bottom, bottom)):
            loc = _end_basis(end, tgt, R[k]).T @ out[k]
            loc[end.prescribed] = 0.0
            out[k] = loc
        return float(max(np.max(np.abs(out[:, :3])),
                         np.max(np.abs(out[:, 3:])) / self.h_ref) / self.F_ref)

    def _single(self, st, h, top, bottom):
        m = self.dyn.model
        am, af, gamma, beta = self.am, self.af, self.gamma, self.beta
        vn, qn, an = st.vel, st.acc, st.ga_acc
        t1 = st.t + h
        r0, R0 = st.cfg.r, st.cfg.R
        tension = top.tension if top is not None else None
        R_rel = top.R_rel if top is not None else None

        def evaluate(r, R):
            dx = np.empty_like(vn)
            dx[:, :3] = r - r0
            dx[:, 3:] = log_all(R, R0)
            a1 = (dx - h * vn - h * h * (0.5 - beta) * an) / (h * h * beta)
            q1 = ((1.0 - am) * a1 + am * an - af * qn) / (1.0 - af)
            v1 = vn + h * ((1.0 - gamma) * an + gamma * a1)
            _prescribed_rates(m.top, top, R[0], vn[0], h, v1[0], q1[0], a1[0])
            cfg = Configuration(r, R)
            terms = self.dyn.terms(cfg, v1, q1, t1, tension, R_rel)
            norm = self._free_norm(terms.residual(), top, bottom, R)
            return cfg, v1, q1, a1, terms, norm

        a_pred = (af * qn - am * an + (1.0 - af) * qn) / (1.0 - am)
        dx0 = h * vn + h * h * ((0.5 - beta) * an + beta * a_pred)
        cfg, v1, q1, a1, terms, norm = evaluate(r0 + dx0[:, :3],
                                                rotate_all(R0, np.ascontiguousarray(dx0[:, 3:])))
        cK, cC = 1.0, gamma / (h * beta)
        cM = (1.0 - am) / ((1.0 - af) * h * h * beta)
        for it in range(1, self.max_iterations + 1):
            r, R = cfg.r, cfg.R
            top_step = _end_steps(m.top, top, r[0], R[0])
            bot_step = _end_steps(m.bottom, bottom, r[-1], R[-1])
            if not np.isfinite(norm):
                return None, it
            bc_ok = (np.max(np.abs(top_step[m.top.prescribed]), initial=0.0) < 1e-12 * m.length
                     and np.max(np.abs(bot_step[m.bottom.prescribed]), initial=0.0)
                     < 1e-12 * m.length)
            if norm <= self.tolerance and bc_ok and it > 1:
                self._last_terms = terms
                return MotionState(cfg.copy(), v1, q1, t1, a1), it - 1
            Kb = np.ascontiguousarray(cK * terms.Kb + cC * terms.Cb + cM * terms.Mb)
            Kn = np.ascontiguousarray(cK * terms.Kn + cC * terms.Cn + cM * terms.Mn)
            system = ChainSystem(
                Kb=Kb, rb=np.ascontiguousarray(-terms.Fb), Sn=Kn,
                sn=np.ascontiguousarray(-terms.Fn),
                E0=_end_basis(m.top, top, R[0]), fix0=m.top.prescribed, val0=top_step,
                EN=_end_basis(m.bottom, bottom, R[-1]), fixN=m.bottom.prescribed,
                valN=bot_step)
            try:
                d = self.solver.solve(system).x
            except LossOfAccuracyError as exc:
                raise StepFailure(f"generalized-alpha at t = {st.t:.6g} s: {exc}") from exc
            except np.linalg.LinAlgError:
                return None, it
            if not np.all(np.isfinite(d)):
                return None, it
            d_pos = np.ascontiguousarray(d[:, :3])
            d_rot = np.ascontiguousarray(d[:, 3:])
            alpha = 1.0
            for _ in range(4):
                trial = evaluate(r + alpha * d_pos, rotate_all(R, d_rot, alpha))
                if np.isfinite(trial[-1]) and (trial[-1] < norm or trial[-1] <= self.tolerance):
                    break
                alpha *= 0.5
            cfg, v1, q1, a1, terms, norm = trial
            step = max(np.max(np.abs(d_pos)), self.h_ref * np.max(np.abs(d_rot)))
            if alpha == 1.0 and step <= 1e-10 * self.h_ref and np.isfinite(norm):
                self._last_terms = terms
                return MotionState(cfg.copy(), v1, q1, t1, a1), it
        return None, self.max_iterations

    def step(self, state, dt, top, bottom):
        if state.ga_acc is None:
            state.ga_acc = state.acc.copy()
        total = 0
        for level in range(self.max_halvings + 1):
            n_sub = 2**level
            h = dt / n_sub
            st = state
            ok = True
            for i in range(n_sub):
                tgt_top = _interpolate_target(state, top, (i + 1) / n_sub, 0)
                tgt_bot = _interpolate_target(state, bottom, (i + 1) / n_sub, -1)
                new, its = self._single(st, h, tgt_top, tgt_bot)
                total += its
                if new is None:
                    ok = False
                    break
                st = new
            if ok:
                return st, total, self._last_terms
        raise StepFailure(f"oracle: Newton did not converge at t = {state.t:.6g} s")


def _interpolate_target(state, target, frac, k):
    if target is None or frac >= 1.0:
        return target
    r0 = state.cfg.r[k]
    R0 = state.cfg.R[k]
    pos = r0 + frac * (target.position - r0)
    R = None
    if target.R is not None:
        R = expm(frac * log(target.R @ R0.T)) @ R0
    return type(target)(pos, R, target.velocity, target.angular_velocity, target.R_rel,
                        target.tension)


def oracle_simulate(sim, motion, duration):
    """Step ``sim`` (a freshly made pipeline_fmu Simulation at rest at its statics) with the
    oracle for ``duration`` s of ``motion`` at ``sim.dt``; returns dict of per-step arrays
    (time, position, velocity, tension, bending_moment, top_force, touchdown,
    newton_iterations). Uses only the Simulation's set-up (model, equations, solver,
    targets), not its step."""
    dyn_set = sim.scene.dynamics
    ga = OracleGeneralizedAlpha(sim.dyn, sim.solver, rho_inf=dyn_set.rho_inf,
                                max_iterations=dyn_set.max_newton_iterations,
                                tolerance=dyn_set.newton_tolerance,
                                max_halvings=dyn_set.max_halvings)
    model = sim.model
    t0 = float(motion.time[0])
    n = int(np.ceil(duration / sim.dt - 1e-9))
    times = t0 + sim.dt * np.arange(n + 1)
    state = sim.state.copy()
    state.t = t0
    bottom = sim.bottom_target()
    out = {k: [] for k in ("time", "position", "velocity", "tension", "bending_moment",
                           "top_force", "touchdown", "newton_iterations")}

    def record(st, terms, its, tension, axis, R_rel):
        force = None
        if model.top.type == "tensioner" and tension is not None:
            force = -tension * axis
        if terms is None:
            terms = sim.dyn.terms(st.cfg, st.vel, st.acc, st.t, tension, R_rel)
        lo = line_outputs(model, st.cfg, terms.Fb, terms.residual(), force, R_rel)
        out["time"].append(st.t)
        out["position"].append(st.cfg.r.copy())
        out["velocity"].append(st.vel[:, :3].copy())
        out["tension"].append(lo.tension)
        out["bending_moment"].append(lo.bending_moment)
        out["top_force"].append(-lo.reaction_top)
        td = touchdown_arc_length(model, st.cfg.r, st.cfg.R)
        out["touchdown"].append(-1.0 if td is None else td)
        out["newton_iterations"].append(its)

    record(state, None, 0, None, model.top.axis, None)
    for i in range(n):
        top = sim.top_target(motion.at(times[i + 1]))
        state, its, terms = ga.step(state, times[i + 1] - times[i], top, bottom)
        state.t = times[i + 1]
        axis = top.basis(model.top, state.cfg.R[0])[:3, 0]
        record(state, terms, its, top.tension, axis, top.R_rel)
    return {k: np.asarray(v) for k, v in out.items()}


# --------------------------------------------------------------------------------------
# statics (pre-change statics.py: newton_at and its line search)
# --------------------------------------------------------------------------------------

def _slope(model, dx, res, R):
    return float(np.sum(free_residual(model, res, R) * free_residual(model, dx, R)))


def _line_search(model, cfg, terms, dx, load, alpha, line_search_steps, F_ref, h):
    s0 = _slope(model, dx, terms.residual(), cfg.R)

    def at(a):
        c = cfg.moved(dx, a)
        t = static_terms(model, c, *load)
        r = t.residual()
        return c, t, residual_norm(model, r, F_ref, h, c.R), _slope(model, dx, r, cfg.R)

    c1, t1, n1, s1 = at(alpha)
    if not (s0 < 0.0) or (np.isfinite(s1) and abs(s1) <= 0.8 * abs(s0)) or s1 < 0.0:
        return c1, t1, n1, alpha
    a_lo, s_lo, a_hi, s_hi = 0.0, s0, alpha, s1
    best = (c1, t1, n1, alpha)
    for _ in range(line_search_steps):
        if not np.isfinite(s_hi):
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


def oracle_newton_at(model, cfg, load, targets, solver, force_tolerance=1e-6,
                     displacement_tolerance=1e-8, max_iterations=50, line_search_steps=10,
                     max_rotation=1.0, max_translation=20.0):
    """Pre-change ``statics.newton_at``: returns (cfg, terms, iterations, converged)."""
    F_ref, h = force_scale(model)
    terms = static_terms(model, cfg, *load)
    res_norm = residual_norm(model, terms.residual(), F_ref, h, cfg.R)
    (pt, Rt), (pb, Rb) = targets
    for it in range(1, max_iterations + 1):
        top_step = model.top.increments(cfg.r[0], cfg.R[0], pt, Rt)
        bot_step = model.bottom.increments(cfg.r[-1], cfg.R[-1], pb, Rb)
        dx = solver.solve(newton_system(model, terms, top_step, bot_step, cfg)).x
        step = max(np.max(np.abs(dx[:, :3])), h * np.max(np.abs(dx[:, 3:])))
        if not np.isfinite(step):
            return cfg, terms, it, False
        alpha = min(1.0, max_rotation / max(np.max(np.abs(dx[:, 3:])), 1e-300),
                    max_translation * h / max(np.max(np.abs(dx[:, :3])), 1e-300))
        cfg, terms, res_norm, alpha = _line_search(model, cfg, terms, dx, load, alpha,
                                                   line_search_steps, F_ref, h)
        if not np.isfinite(res_norm):
            return cfg, terms, it, False
        ends_ok = (np.allclose(top_step[model.top.prescribed], 0.0, atol=1e-12 * model.length)
                   and np.allclose(bot_step[model.bottom.prescribed], 0.0,
                                   atol=1e-12 * model.length))
        if (res_norm <= force_tolerance
                and alpha * step <= displacement_tolerance * model.length and ends_ok):
            return cfg, terms, it, True
    return cfg, terms, max_iterations, False


def oracle_newton(model, start, solver, increments=1, force_tolerance=1e-6,
                  displacement_tolerance=1e-8, max_iterations=50, max_cutbacks=0):
    """Pre-change ``statics.newton``: equal load increments, a failed increment retried in
    halves at most ``max_cutbacks`` deep. Returns (cfg, iterations per increment,
    cutbacks)."""
    cfg = start.cfg.copy()
    iters, cutbacks = [], 0
    for inc in range(1, increments + 1):
        lam_prev, lam_goal = (inc - 1) / increments, inc / increments
        its = 0
        lam, dlam, depth = lam_prev, lam_goal - lam_prev, 0
        while lam < lam_goal - 1e-14:
            lam_try = min(lam + dlam, lam_goal)
            c, _, n, ok = oracle_newton_at(model, cfg, start.load_path(model, lam_try),
                                           start.targets(lam_try), solver, force_tolerance,
                                           displacement_tolerance, max_iterations)
            its += n
            if ok:
                cfg, lam = c, lam_try
                continue
            if depth >= max_cutbacks:
                raise RuntimeError(f"oracle statics failed at load factor {lam_try}")
            depth += 1
            cutbacks += 1
            dlam *= 0.5
        iters.append(its)
    return cfg, iters, cutbacks
