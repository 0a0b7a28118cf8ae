"""Implicit generalized-alpha (Chung & Hulbert 1993) in the Lie-group form of Arnold &
Bruls (2007): the equations of motion hold at t_n+1, the configuration is updated by a
spatial increment (r + dr, exp(dtheta~) R), and the pseudo-acceleration a carries the
numerical damping:

    dx      = h v_n + h^2 (1/2 - beta) a_n + h^2 beta a_n+1
    v_n+1   = v_n + h (1 - gamma) a_n + h gamma a_n+1
    (1 - alpha_m) a_n+1 + alpha_m a_n = (1 - alpha_f) qdd_n+1 + alpha_f qdd_n

with alpha_m = (2 rho - 1)/(rho + 1), alpha_f = rho/(rho + 1), gamma = 1/2 + alpha_f - alpha_m,
beta = (gamma + 1/2)^2 / 4 (rho = rho_inf: 1 = no numerical damping, 0 = annihilates the
highest frequencies in one step). Second order, unconditionally stable for linear
problems. Each Newton iteration solves  (K + gamma' C + beta' M) ddx = -r  by the Riccati
TMM; a step whose Newton iteration fails is halved, at most ``max_halvings`` times.

One step's Newton runs in one compiled function (:func:`ga_newton`): prediction, the GA
kinematics of every trial configuration, the assembly of the residual and of
c_K K + c_C C + c_M M straight into the preallocated workspace
(:func:`pipeline_fmu.assembly.assemble`), the Riccati factorisation and solve (3-D, or the
planar reduction with 3 unknowns per node; or the classic TMM, kept to show that it loses
its digits), the update on SO(3), the backtracking and the convergence test. Python keeps
the step halving, the planar fallback and the error messages (:class:`GeneralizedAlpha`).

Newton variants (``newton``): "full" refreshes the iteration matrix at every iteration
(the Newton of the seed paper); "modified" factors it once per step and reuses the
factorisation while the out-of-balance force falls by at least a factor
``REFRESH_RATIO`` per iteration, refreshing it otherwise. Both stop on the same test, so
they converge to the same tolerance.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ..assembly import (C_C, C_K, C_M, M_PLANAR, M_TANGENT, Targets, assemble,
                        coefficient_array, end_basis_to, end_steps_to, mode_array, set_target,
                        targets, workspace)
from ..chain import force_scale
from ..dynamics import DynamicModel
from ..rotations import expm, log, log_relative_to, rotate_to
from ..state import Configuration, MotionState
from ..tmm import ClassicTMM, LinearSolver, LossOfAccuracyError, PlanarTMM, RiccatiTMM
from ..tmm.classic import classic_kernel
from ..tmm.common import backward_error_kernel
from ..tmm.planar import (OUT_OF_PLANE_TOLERANCE, PlanarScratch, lift_to, planar_scratch,
                          reduce_end_to)
from ..tmm.riccati import RiccatiFactor, riccati_factor, riccati_solve, riccati_workspace
from .base import EndTarget, Integrator, StepFailure, StepInfo

# ga_newton status codes
OK, NO_CONVERGENCE, NONFINITE_RESIDUAL, SINGULAR, NONFINITE_SOLVE, NOT_PLANAR = 0, 1, 2, 3, 4, 5
LOSS_OF_ACCURACY = 6
TOO_BENT = 7  # the converged state has a body bent by more than BEND_LIMIT
# linear solvers of the compiled step
SOLVER_RICCATI, SOLVER_PLANAR, SOLVER_CLASSIC = 0, 1, 2
# Newton variants
NEWTON_FULL, NEWTON_MODIFIED = 0, 1
NEWTON_VARIANTS = {"full": NEWTON_FULL, "modified": NEWTON_MODIFIED}
# modified Newton: refresh the iteration matrix when an iteration reduces the residual
# norm by less than this factor
REFRESH_RATIO = 0.25
CLASSIC_THRESHOLD = 1e-9  # backward error beyond which the classic TMM's answer is refused
# ga_newton info entries
I_ITERATIONS, I_NORM, I_BACKWARD_ERROR, I_FACTORISATIONS, I_EVALUATIONS = 0, 1, 2, 3, 4
I_BEND, I_BEND_BODY = 5, 6  # the largest rotation across a body [rad] and its body
# A body's interface modes follow a rotation of its end nodes relative to each other of
# up to about 1 rad. Beyond it a coarse model of a slack line goes wrong without a word:
# the 170 m jumper (models/jumper_170m.toml) at 10 bodies under a 10 m surge passes
# 1.05 rad across one body at t = 80.5 s, from 1.26 rad (83 s) that body's chord is
# stretched by 1.3 % at almost no tension (a spurious state Newton accepts), and at
# 89.6 s it folds (3.1 rad) and Newton fails; at 12 bodies the largest rotation is
# 0.70 rad, at 20 bodies 0.35 rad. A step whose state bends a body further is refused
# with the body, its rotation and the number of bodies to use.
BEND_LIMIT = 1.0
BEND_ADVICE = 0.5  # rad per body the advice aims at
N_INFO = 8
MAX_HISTORY = 64  # iterations whose residual norms are kept (nw.history)


def ga_coefficients(rho_inf: float) -> tuple[float, float, float, float]:
    if not 0.0 <= rho_inf <= 1.0:
        raise ValueError(f"rho_inf must lie in [0, 1], got {rho_inf}")
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    gamma = 0.5 + af - am
    beta = 0.25 * (gamma + 0.5) ** 2
    return am, af, gamma, beta


class NewtonSettings(NamedTuple):
    """Scalars of one generalized-alpha Newton (all float or int, one numba type)."""

    am: float
    af: float
    gamma: float
    beta: float
    tolerance: float  # relative out-of-balance force
    F_ref: float  # N, force scale of the residual norm (chain.force_scale)
    h_ref: float  # m, mean body length (moments / h_ref are forces)
    length: float  # m, line length (end-step test)
    max_iterations: int
    solver: int  # SOLVER_*
    newton: int  # NEWTON_*


class NewtonWorkspace(NamedTuple):
    """Everything :func:`ga_newton` writes besides the assembly workspace (allocated once
    per line)."""

    r_a: np.ndarray  # (N+1,3) iterate
    R_a: np.ndarray  # (N+1,3,3)
    v_a: np.ndarray  # (N+1,6)
    q_a: np.ndarray  # (N+1,6) accelerations qdd
    a_a: np.ndarray  # (N+1,6) pseudo-accelerations
    r_b: np.ndarray  # trial
    R_b: np.ndarray
    v_b: np.ndarray
    q_b: np.ndarray
    a_b: np.ndarray
    dx: np.ndarray  # (N+1,6) increment from the start of the step
    d: np.ndarray  # (N+1,6) Newton correction
    y: np.ndarray  # (N+1,6) solution of the (reduced) linear system
    rb: np.ndarray  # (N,12) body right-hand sides
    sn: np.ndarray  # (N+1,6) node right-hand sides
    E0: np.ndarray  # (6,6) end bases (factorisation)
    EN: np.ndarray
    E: np.ndarray  # (6,6) end basis scratch
    E0r: np.ndarray  # (3,3) reduced end bases
    ENr: np.ndarray
    Er: np.ndarray
    val0: np.ndarray  # (6,) prescribed end steps
    valN: np.ndarray
    fix0r: np.ndarray  # (3,) bool reduced masks
    fixNr: np.ndarray
    fr: np.ndarray
    val0r: np.ndarray  # (3,)
    valNr: np.ndarray
    vr: np.ndarray
    M3: np.ndarray  # (3,3) scratch
    E3: np.ndarray  # (3,3)
    v6: np.ndarray  # (6,) scratch
    w6: np.ndarray
    u6: np.ndarray
    p6: np.ndarray
    info: np.ndarray  # (N_INFO,)
    history: np.ndarray  # (MAX_HISTORY,) free norm before each iteration of the last call
    steps: np.ndarray  # (MAX_HISTORY,) line-search factor of each iteration (negative: the
    #                    iteration matrix was refreshed)
    fac: RiccatiFactor
    ps: PlanarScratch
    mode: np.ndarray  # (3,) int64 assemble's mode
    coef: np.ndarray  # (5,) assemble's coefficients
    index: np.ndarray  # (2,) int64 [0, 1]: end indices as variables (one specialisation)


def newton_workspace(n_bodies: int) -> NewtonWorkspace:
    nb, nn = int(n_bodies), int(n_bodies) + 1
    z = np.zeros
    eye = lambda: np.repeat(np.eye(3)[None], nn, axis=0)  # noqa: E731
    return NewtonWorkspace(
        z((nn, 3)), eye(), z((nn, 6)), z((nn, 6)), z((nn, 6)), z((nn, 3)), eye(), z((nn, 6)),
        z((nn, 6)), z((nn, 6)), z((nn, 6)), z((nn, 6)), z((nn, 6)), z((nb, 12)), z((nn, 6)),
        z((6, 6)), z((6, 6)), z((6, 6)), z((3, 3)), z((3, 3)), z((3, 3)), z(6), z(6),
        z(3, np.bool_), z(3, np.bool_), z(3, np.bool_), z(3), z(3), z(3), z((3, 3)),
        z((3, 3)), z(6), z(6), z(6), z(6), z(N_INFO), z(MAX_HISTORY), z(MAX_HISTORY),
        riccati_workspace(nb), planar_scratch(), mode_array(False), coefficient_array(),
        np.array([0, 1], np.int64))


# ----------------------------------------------------------------------------------------
# compiled pieces
# ----------------------------------------------------------------------------------------

@njit(cache=True)
def _kinematics(r0, R0, vn, qn, an, h, st, ends, tg, r, R, v, q, a, nw) -> None:
    """GA kinematics of the end-of-step configuration (r, R) from the start state (r0, R0,
    vn, qn, an): pseudo-acceleration a, acceleration q, velocity v; the prescribed
    components of the top end get the target's velocity and the acceleration
    (v_target - v_n) / h instead (see :func:`_prescribed_rates`)."""
    am, af, gamma, beta = st.am, st.af, st.gamma, st.beta
    dx = nw.dx
    c1 = h * h * beta
    for k in range(r.shape[0]):
        for i in range(3):
            dx[k, i] = r[k, i] - r0[k, i]
        log_relative_to(R[k], R0[k], nw.M3, dx[k, 3:])
        for i in range(6):
            ak = (dx[k, i] - h * vn[k, i] - h * h * (0.5 - beta) * an[k, i]) / c1
            a[k, i] = ak
            q[k, i] = ((1.0 - am) * ak + am * an[k, i] - af * qn[k, i]) / (1.0 - af)
            v[k, i] = vn[k, i] + h * ((1.0 - gamma) * an[k, i] + gamma * ak)
    if tg.active[0]:
        _prescribed_rates(ends, tg, R[0], vn[0], h, v[0], q[0], a[0], nw)


@njit(cache=True)
def _prescribed_rates(ends, tg, R_node, v_prev, h, v, qdd, a, nw) -> None:
    """Give the prescribed components of the top end node the target's velocity, and the
    acceleration (v_target - v_prev) / h, in place of what the generalized-alpha
    recurrence makes of their displacement. Driven along a piecewise-linear path (the
    co-simulation hold: the velocity jumps at every communication point) the recurrence
    answers each kink with a velocity oscillation that rho_inf = 0.8 damps only slowly,
    and the oscillating top node pumps axial waves into the pipe."""
    E = nw.E
    end_basis_to(ends, tg, nw.index[0], R_node, E)
    lv, lq, la_ = nw.v6, nw.w6, nw.u6
    for c in range(6):
        sv = 0.0
        sq = 0.0
        sa = 0.0
        for i in range(6):
            sv += E[i, c] * v[i]
            sq += E[i, c] * qdd[i]
            sa += E[i, c] * a[i]
        if ends.fix[0, c]:
            st = 0.0
            sp = 0.0
            for i in range(6):
                st += E[i, c] * tg.vel[0, i]
                sp += E[i, c] * v_prev[i]
            sv = st
            sq = (st - sp) / h
            sa = sq
        lv[c] = sv
        lq[c] = sq
        la_[c] = sa
    for i in range(6):
        av = 0.0
        aq = 0.0
        aa = 0.0
        for c in range(6):
            av += E[i, c] * lv[c]
            aq += E[i, c] * lq[c]
            aa += E[i, c] * la_[c]
        v[i] = av
        qdd[i] = aq
        a[i] = aa


@njit(cache=True)
def _free_norm(res, R, ends, tg, st, nw) -> float:
    """max |residual| / F_ref over the free components (moments / h_ref): the end nodes'
    residuals in their local bases with the prescribed components (the support reactions)
    left out."""
    n = res.shape[0]
    big_f = 0.0
    big_m = 0.0
    for k in range(1, n - 1):
        for i in range(3):
            big_f = max(big_f, abs(res[k, i]))
            big_m = max(big_m, abs(res[k, 3 + i]))
    E = nw.E
    for e in range(2):
        k = 0 if e == 0 else n - 1
        end_basis_to(ends, tg, e, R[k], E)
        for c in range(6):
            if ends.fix[e, c]:
                continue
            acc = 0.0
            for i in range(6):
                acc += E[i, c] * res[k, i]
            if c < 3:
                big_f = max(big_f, abs(acc))
            else:
                big_m = max(big_m, abs(acc))
    return max(big_f, big_m / st.h_ref) / st.F_ref


@njit(cache=True)
def _evaluate(la, ends, tg, r0, R0, vn, qn, an, h, t1, st, T, r, R, v, q, a, ws, nw) -> float:
    """Kinematics and residual at the trial configuration (r, R); returns the free norm
    (inf if not finite)."""
    _kinematics(r0, R0, vn, qn, an, h, st, ends, tg, r, R, v, q, a, nw)
    nw.mode[M_TANGENT] = 0
    nw.mode[M_PLANAR] = 0
    assemble(la, ends, tg, r, R, v, q, t1, nw.mode, nw.coef, la.w_sub, T, ws)
    nw.info[I_EVALUATIONS] += 1.0
    norm = _free_norm(ws.res, R, ends, tg, st, nw)
    return norm if np.isfinite(norm) else np.inf


@njit(cache=True)
def _assemble_tangent(la, ends, tg, r, R, v, q, t1, cK, cC, cM, st, T, ws, nw) -> None:
    """Assemble the residual and the iteration matrix at (r, R, v, q) into ws (the
    residual is the same, to the bit, as without the matrix)."""
    nw.mode[M_TANGENT] = 1
    nw.mode[M_PLANAR] = 1 if st.solver == SOLVER_PLANAR else 0
    nw.coef[C_K] = cK
    nw.coef[C_C] = cC
    nw.coef[C_M] = cM
    assemble(la, ends, tg, r, R, v, q, t1, nw.mode, nw.coef, la.w_sub, T, ws)
    nw.coef[C_K] = 1.0
    nw.coef[C_C] = 0.0
    nw.coef[C_M] = 0.0
    nw.info[I_EVALUATIONS] += 1.0


@njit(cache=True)
def _factor(la, ends, tg, r, R, v, q, t1, cK, cC, cM, st, T, ws, nw, assembled) -> int:
    """Assemble the iteration matrix at (r, R, v, q) (unless ``assembled``: ws holds it
    already, from :func:`_assemble_tangent` at this iterate) and factor it (with the end
    bases at this configuration, kept in nw.E0 / nw.EN for the solves that reuse it).
    Returns a status code."""
    planar = st.solver == SOLVER_PLANAR
    if not assembled:
        _assemble_tangent(la, ends, tg, r, R, v, q, t1, cK, cC, cM, st, T, ws, nw)
    nw.info[I_FACTORISATIONS] += 1.0
    n = r.shape[0]
    for e in range(2):
        end_basis_to(ends, tg, e, R[0 if e == 0 else n - 1], nw.E0 if e == 0 else nw.EN)
    if st.solver == SOLVER_CLASSIC:
        return OK
    if planar:
        # the reduced end bases (the prescribed values follow at each solve)
        zero = nw.p6
        for i in range(6):
            zero[i] = 0.0
        for e in range(2):
            status, _ = reduce_end_to(nw.E0 if e == 0 else nw.EN, ends.fix[e], zero, T, 1e-9,
                                      nw.E0r if e == 0 else nw.ENr,
                                      nw.fix0r if e == 0 else nw.fixNr,
                                      nw.val0r if e == 0 else nw.valNr, nw.ps)
            if status != 0:
                return NOT_PLANAR
        K, S, E0, f0, EN, fN, ndof = ws.Kr, ws.Sr, nw.E0r, nw.fix0r, nw.ENr, nw.fixNr, 3
    else:
        K, S, E0, f0, EN, fN, ndof = ws.Kb, ws.Sn, nw.E0, ends.fix[0], nw.EN, ends.fix[1], 6
    bad = riccati_factor(K, S, ndof, E0, f0, EN, fN, nw.fac)
    return OK if bad < 0 else SINGULAR


@njit(cache=True)
def _solve(ends, tg, r, R, st, T, ws, nw) -> int:
    """The Newton correction nw.d for the current residual (ws.Fb, ws.Fn) with the stored
    factorisation and the remaining prescribed end moves of (r, R). Returns a status."""
    n = r.shape[0]
    nb = n - 1
    for e in range(2):
        k = 0 if e == 0 else n - 1
        end_steps_to(ends, tg, e, r[k], R[k], nw.E0 if e == 0 else nw.EN, nw.M3, nw.v6,
                     nw.val0 if e == 0 else nw.valN)
    d = nw.d
    if st.solver == SOLVER_PLANAR:
        # right-hand sides reduced to the plane; an out-of-plane part means the line left
        # the plane (ignoring it would stall Newton instead of saying why)
        out = 0.0
        inp = 0.0
        for k in range(nb):
            for half in range(2):
                for a in range(3):
                    acc = 0.0
                    for i in range(6):
                        acc -= T[i, a] * ws.Fb[k, 6 * half + i]
                    nw.rb[k, 3 * half + a] = acc
                for i in range(6):
                    p = -(T[i, 0] * nw.rb[k, 3 * half] + T[i, 1] * nw.rb[k, 3 * half + 1]
                          + T[i, 2] * nw.rb[k, 3 * half + 2])
                    inp = max(inp, abs(p))
                    out = max(out, abs(ws.Fb[k, 6 * half + i] - p))
        for k in range(n):
            for a in range(3):
                acc = 0.0
                for i in range(6):
                    acc -= T[i, a] * ws.Fn[k, i]
                nw.sn[k, a] = acc
            for i in range(6):
                p = -(T[i, 0] * nw.sn[k, 0] + T[i, 1] * nw.sn[k, 1] + T[i, 2] * nw.sn[k, 2])
                inp = max(inp, abs(p))
                out = max(out, abs(ws.Fn[k, i] - p))
        share = out / inp if inp > 0.0 else (0.0 if out == 0.0 else np.inf)
        if share > OUT_OF_PLANE_TOLERANCE:
            return NOT_PLANAR
        for e in range(2):
            E = nw.E0 if e == 0 else nw.EN
            val = nw.val0 if e == 0 else nw.valN
            status, _ = reduce_end_to(E, ends.fix[e], val, T, 1e-9, nw.Er, nw.fr, nw.vr,
                                      nw.ps)
            if status != 0:
                return NOT_PLANAR
            for c in range(3):
                if e == 0:
                    nw.val0r[c] = nw.vr[c]
                else:
                    nw.valNr[c] = nw.vr[c]
        K, S, E0, f0, v0, EN, fN, vN, ndof = (ws.Kr, ws.Sr, nw.E0r, nw.fix0r, nw.val0r,
                                              nw.ENr, nw.fixNr, nw.valNr, 3)
    else:
        for k in range(nb):
            for i in range(12):
                nw.rb[k, i] = -ws.Fb[k, i]
        for k in range(n):
            for i in range(6):
                nw.sn[k, i] = -ws.Fn[k, i]
        if st.solver == SOLVER_CLASSIC:
            ok = classic_kernel(ws.Kb, nw.rb, ws.Sn, nw.sn, nw.E0, ends.fix[0], nw.val0, nw.EN,
                                ends.fix[1], nw.valN, d)
            be = np.inf
            if ok:
                be = backward_error_kernel(ws.Kb, nw.rb, ws.Sn, nw.sn, nw.E0, ends.fix[0],
                                           nw.val0, nw.EN, ends.fix[1], nw.valN, d)
            nw.info[I_BACKWARD_ERROR] = be
            if not (be <= CLASSIC_THRESHOLD):
                return LOSS_OF_ACCURACY
            for k in range(n):
                for i in range(6):
                    if not np.isfinite(d[k, i]):
                        return NONFINITE_SOLVE
            return OK
        K, S, E0, f0, v0, EN, fN, vN, ndof = (ws.Kb, ws.Sn, nw.E0, ends.fix[0], nw.val0, nw.EN,
                                              ends.fix[1], nw.valN, 6)
    riccati_solve(K, S, nw.rb, nw.sn, ndof, E0, f0, v0, EN, fN, vN, nw.fac, nw.y)
    if ndof == 3:
        lift_to(nw.y, T, d)
    else:
        for k in range(n):
            for i in range(6):
                d[k, i] = nw.y[k, i]
    for k in range(n):
        for i in range(6):
            if not np.isfinite(d[k, i]):
                return NONFINITE_SOLVE
    return OK


@njit(cache=True)
def _ends_reached(ends, tg, r, R, st, nw) -> bool:
    """The prescribed end components are at their targets (to 1e-12 of the line length),
    each in its basis at the current configuration."""
    n = r.shape[0]
    for e in range(2):
        k = 0 if e == 0 else n - 1
        end_basis_to(ends, tg, e, R[k], nw.E)
        end_steps_to(ends, tg, e, r[k], R[k], nw.E, nw.M3, nw.v6, nw.w6)
        for c in range(6):
            if ends.fix[e, c] and not abs(nw.w6[c]) < 1e-12 * st.length:
                return False
    return True


@njit(cache=True)
def ga_newton(la, ends, tg, r0, R0, vn, qn, an, t0, h, st, T, ws, nw, r1, R1, v1, q1,
              a1) -> int:
    """One generalized-alpha step of size h [s] from the state (r0, R0, vn, qn, an) at t0
    towards the end targets ``tg``; on success (status OK) the new state is written into
    (r1, R1, v1, q1, a1) and ws holds its residual (Fb, Fn, res). ``nw.info`` receives
    the iterations, the final norm, the classic backward error, the factorisations and
    evaluations of the step.

    Predictor: qdd_n+1 = qdd_n. Each iteration: convergence test (free norm <= tolerance,
    prescribed ends at their targets, after at least one correction), the correction
    from the (refreshed or reused) factorisation, and a backtracking line search: a
    correction that raises the out-of-balance force (a node crossing the seabed's contact
    onset, say) is halved, at most 3 times, which breaks the two-cycles plain Newton falls
    into there. A correction at rounding level ends the iteration too (in a line with
    little load the out-of-balance force bottoms out at ~EA eps |r| / h above 1e-6 F_ref),
    but only a correction from an iteration matrix factored at that iterate."""
    am, af, gamma, beta = st.am, st.af, st.gamma, st.beta
    n = r0.shape[0]
    t1 = t0 + h
    for i in range(N_INFO):
        nw.info[i] = 0.0
    for i in range(MAX_HISTORY):
        nw.history[i] = np.nan
        nw.steps[i] = np.nan
    ra, Ra, va, qa, aa = nw.r_a, nw.R_a, nw.v_a, nw.q_a, nw.a_a
    rb, Rb, vb, qb, ab = nw.r_b, nw.R_b, nw.v_b, nw.q_b, nw.a_b
    # predictor: qdd_n+1 = qdd_n
    for k in range(n):
        for i in range(6):
            a_pred = (af * qn[k, i] - am * an[k, i] + (1.0 - af) * qn[k, i]) / (1.0 - am)
            nw.d[k, i] = h * vn[k, i] + h * h * ((0.5 - beta) * an[k, i] + beta * a_pred)
        for i in range(3):
            ra[k, i] = r0[k, i] + nw.d[k, i]
        rotate_to(R0[k], nw.d[k, 3:], 1.0, nw.E3, Ra[k])
    cK, cC = 1.0, gamma / (h * beta)
    cM = (1.0 - am) / ((1.0 - af) * h * h * beta)
    # the first iteration always factors at the predictor: its residual comes with the
    # iteration matrix in one assembly
    _kinematics(r0, R0, vn, qn, an, h, st, ends, tg, ra, Ra, va, qa, aa, nw)
    _assemble_tangent(la, ends, tg, ra, Ra, va, qa, t1, cK, cC, cM, st, T, ws, nw)
    norm = _free_norm(ws.res, Ra, ends, tg, st, nw)
    if not np.isfinite(norm):
        norm = np.inf
    assembled = True  # ws holds the iteration matrix at the current iterate
    status = NO_CONVERGENCE
    iterations = st.max_iterations
    refresh = True
    for it in range(1, st.max_iterations + 1):
        if it - 1 < MAX_HISTORY:
            nw.history[it - 1] = norm
        if not np.isfinite(norm):
            status = NONFINITE_RESIDUAL
            iterations = it
            break
        if norm <= st.tolerance and it > 1 and _ends_reached(ends, tg, ra, Ra, st, nw):
            status = OK
            iterations = it - 1
            break
        fresh = refresh or st.newton == NEWTON_FULL
        if fresh:
            s = _factor(la, ends, tg, ra, Ra, va, qa, t1, cK, cC, cM, st, T, ws, nw,
                        assembled)
            if s != OK:
                status = s
                iterations = it
                break
            refresh = False
        s = _solve(ends, tg, ra, Ra, st, T, ws, nw)
        if s != OK:
            status = s
            iterations = it
            break
        d = nw.d
        alpha = 1.0
        used = 1.0
        trial = np.inf
        for _ in range(4):
            used = alpha
            for k in range(n):
                for i in range(3):
                    rb[k, i] = ra[k, i] + alpha * d[k, i]
                rotate_to(Ra[k], d[k, 3:], alpha, nw.E3, Rb[k])
            trial = _evaluate(la, ends, tg, r0, R0, vn, qn, an, h, t1, st, T, rb, Rb, vb, qb,
                              ab, ws, nw)
            if trial < norm or trial <= st.tolerance:
                break
            alpha *= 0.5
        if it - 1 < MAX_HISTORY:
            nw.steps[it - 1] = -used if fresh else used
        if used < 1.0 or not (trial <= REFRESH_RATIO * norm):
            refresh = True
        assembled = False
        ra, rb = rb, ra
        Ra, Rb = Rb, Ra
        va, vb = vb, va
        qa, qb = qb, qa
        aa, ab = ab, aa
        norm = trial
        step = 0.0
        for k in range(n):
            for i in range(3):
                step = max(step, abs(d[k, i]), st.h_ref * abs(d[k, 3 + i]))
        if used == 1.0 and step <= 1e-10 * st.h_ref and np.isfinite(norm):
            if fresh:
                status = OK
                iterations = it
                break
            # a small correction from a reused factorisation proves nothing (a stale
            # contact stiffness, say, makes every correction small): refresh and go on
            refresh = True
    nw.info[I_ITERATIONS] = iterations
    nw.info[I_NORM] = norm
    if status == OK:
        # the largest rotation across a body: cos = (trace(R_k+1 R_k^T) - 1) / 2
        worst = 1.0
        body = -1
        for k in range(n - 1):
            tr = 0.0
            for i in range(3):
                for j in range(3):
                    tr += Ra[k + 1, i, j] * Ra[k, i, j]
            c = 0.5 * (tr - 1.0)
            if c < worst:
                worst = c
                body = k
        nw.info[I_BEND] = np.arccos(max(-1.0, min(1.0, worst)))
        nw.info[I_BEND_BODY] = body
        if nw.info[I_BEND] > BEND_LIMIT:
            status = TOO_BENT
    if status == OK:
        for k in range(n):
            for i in range(3):
                r1[k, i] = ra[k, i]
                for j in range(3):
                    R1[k, i, j] = Ra[k, i, j]
            for i in range(6):
                v1[k, i] = va[k, i]
                q1[k, i] = qa[k, i]
                a1[k, i] = aa[k, i]
    return status


@njit(cache=True)
def newton_iterations_at(la, ends, tg, r0, R0, vn, qn, an, t0, h, st, ws, nw,
                         repeats) -> float:
    """``repeats`` full Newton iterations (3-D Riccati) of the step (t0, h) from the state
    (r0, R0, vn, qn, an), all at the step's predictor and none accepted, so that each
    repeat does the same work: assemble the residual and c_K K + c_C C + c_M M, factor,
    solve, update on SO(3) into the trial configuration, the GA kinematics and the
    residual there. The unit of examples/bench_iteration.py (timed compiled, flops
    counted by running the same source uncompiled). Returns the last trial's free norm."""
    am, af, gamma, beta = st.am, st.af, st.gamma, st.beta
    n = r0.shape[0]
    nb = n - 1
    t1 = t0 + h
    ra, Ra, va, qa, aa = nw.r_a, nw.R_a, nw.v_a, nw.q_a, nw.a_a
    rb, Rb, vb, qb, ab = nw.r_b, nw.R_b, nw.v_b, nw.q_b, nw.a_b
    for k in range(n):
        for i in range(6):
            a_pred = (af * qn[k, i] - am * an[k, i] + (1.0 - af) * qn[k, i]) / (1.0 - am)
            nw.d[k, i] = h * vn[k, i] + h * h * ((0.5 - beta) * an[k, i] + beta * a_pred)
        for i in range(3):
            ra[k, i] = r0[k, i] + nw.d[k, i]
        rotate_to(R0[k], nw.d[k, 3:], 1.0, nw.E3, Ra[k])
    _kinematics(r0, R0, vn, qn, an, h, st, ends, tg, ra, Ra, va, qa, aa, nw)
    cK, cC = 1.0, gamma / (h * beta)
    cM = (1.0 - am) / ((1.0 - af) * h * h * beta)
    norm = 0.0
    T = nw.E0r  # unused by the 3-D assembly
    for _ in range(repeats):
        nw.mode[M_TANGENT] = 1
        nw.mode[M_PLANAR] = 0
        nw.coef[C_K] = cK
        nw.coef[C_C] = cC
        nw.coef[C_M] = cM
        assemble(la, ends, tg, ra, Ra, va, qa, t1, nw.mode, nw.coef, la.w_sub, T, ws)
        for e in range(2):
            end_basis_to(ends, tg, nw.index[e], Ra[0 if e == 0 else n - 1],
                         nw.E0 if e == 0 else nw.EN)
        riccati_factor(ws.Kb, ws.Sn, 6, nw.E0, ends.fix[0], nw.EN, ends.fix[1], nw.fac)
        for e in range(2):
            k = 0 if e == 0 else n - 1
            end_steps_to(ends, tg, nw.index[e], ra[k], Ra[k], nw.E0 if e == 0 else nw.EN,
                         nw.M3, nw.v6, nw.val0 if e == 0 else nw.valN)
        for k in range(nb):
            for i in range(12):
                nw.rb[k, i] = -ws.Fb[k, i]
        for k in range(n):
            for i in range(6):
                nw.sn[k, i] = -ws.Fn[k, i]
        riccati_solve(ws.Kb, ws.Sn, nw.rb, nw.sn, 6, nw.E0, ends.fix[0], nw.val0, nw.EN,
                      ends.fix[1], nw.valN, nw.fac, nw.d)
        for k in range(n):
            for i in range(3):
                rb[k, i] = ra[k, i] + nw.d[k, i]
            rotate_to(Ra[k], nw.d[k, 3:], 1.0, nw.E3, Rb[k])
        _kinematics(r0, R0, vn, qn, an, h, st, ends, tg, rb, Rb, vb, qb, ab, nw)
        nw.mode[M_TANGENT] = 0
        assemble(la, ends, tg, rb, Rb, vb, qb, t1, nw.mode, nw.coef, la.w_sub, T, ws)
        norm = _free_norm(ws.res, Rb, ends, tg, st, nw)
    nw.coef[C_K] = 1.0
    nw.coef[C_C] = 0.0
    nw.coef[C_M] = 0.0
    return norm


# ----------------------------------------------------------------------------------------
# the integrator (Python: halving, planar fallback, messages)
# ----------------------------------------------------------------------------------------

def solver_code(solver: LinearSolver) -> int:
    if isinstance(solver, PlanarTMM):
        return SOLVER_PLANAR
    if isinstance(solver, RiccatiTMM):
        return SOLVER_RICCATI
    if isinstance(solver, ClassicTMM):
        return SOLVER_CLASSIC
    raise ValueError(f"the time step solves with the 'riccati' transfer matrix method (or "
                     f"'classic', kept to show its loss of accuracy); {solver.name!r} is a "
                     "reference solver of the statics and the tests")


class GeneralizedAlpha(Integrator):
    name = "generalized-alpha"

    def __init__(self, dyn: DynamicModel, solver: LinearSolver, rho_inf: float = 0.8,
                 max_iterations: int = 20, tolerance: float = 1e-8, max_halvings: int = 4,
                 newton: str = "modified"):
        super().__init__(dyn, solver)
        self.rho_inf = rho_inf
        self.am, self.af, self.gamma, self.beta = ga_coefficients(rho_inf)
        self.max_iterations = int(max_iterations)
        self.tolerance = float(tolerance)
        self.max_halvings = int(max_halvings)
        if newton not in NEWTON_VARIANTS:
            raise ValueError(f"newton must be one of {sorted(NEWTON_VARIANTS)}, got {newton!r}")
        self.newton = newton
        self.F_ref, self.h_ref = force_scale(dyn.model)
        n = dyn.model.n_bodies
        self.ws = workspace(n)
        self.nw = newton_workspace(n)
        self.tg = targets(dyn.ends)
        self._bufs = [tuple(np.zeros_like(a) for a in (self.nw.r_a, self.nw.R_a, self.nw.v_a,
                                                        self.nw.v_a, self.nw.v_a))
                      for _ in range(2)]
        self.solver = solver

    @property
    def solver(self) -> LinearSolver:
        return self._solver

    @solver.setter
    def solver(self, solver: LinearSolver) -> None:
        self._code = solver_code(solver)
        self._solver = solver
        self._T = np.ascontiguousarray(solver.T) if self._code == SOLVER_PLANAR \
            else np.zeros((6, 3))

    def settings(self) -> NewtonSettings:
        m = self.dyn.model
        return NewtonSettings(self.am, self.af, self.gamma, self.beta, self.tolerance,
                              float(self.F_ref), float(self.h_ref), float(m.length),
                              self.max_iterations, self._code, NEWTON_VARIANTS[self.newton])

    def set_targets(self, top: EndTarget | None, bottom: EndTarget | None) -> Targets:
        tg = self.tg
        tg.active[:] = False
        tg.spring_R[:] = self.dyn.ends.orientation
        for e, tgt in ((0, top), (1, bottom)):
            if tgt is not None:
                set_target(tg, self.dyn.ends, e, tgt.position, tgt.R, tgt.velocity,
                           tgt.angular_velocity, tgt.R_rel)
        T = self.dyn.ends.tension
        tension = None if top is None else top.tension
        tg.tension[:] = T if tension is None else tension
        return tg

    def _single(self, st: MotionState, h: float, top: EndTarget, bottom: EndTarget,
                out: tuple) -> int:
        tg = self.set_targets(top, bottom)
        r1, R1, v1, q1, a1 = out
        return ga_newton(self.dyn.arrays, self.dyn.ends, tg, st.cfg.r, st.cfg.R, st.vel,
                         st.acc, st.ga_acc, float(st.t), float(h), self.settings(), self._T,
                         self.ws, self.nw, r1, R1, v1, q1, a1)

    def _fail(self, state: MotionState, status: int) -> str | None:
        """The reason of a failed substep; raises at once for failures a smaller step
        does not cure (a linear solver that lost its digits, a line that left the plane)."""
        if status == LOSS_OF_ACCURACY:
            exc = LossOfAccuracyError("classic", float(self.nw.info[I_BACKWARD_ERROR]),
                                      CLASSIC_THRESHOLD)
            raise StepFailure(f"generalized-alpha at t = {state.t:.6g} s: {exc}") from exc
        if status == TOO_BENT:
            n = self.dyn.model.n_bodies
            angle = float(self.nw.info[I_BEND])
            need = int(np.ceil(n * angle / BEND_ADVICE))
            raise StepFailure(
                f"generalized-alpha at t = {state.t:.6g} s: body {int(self.nw.info[I_BEND_BODY])}"
                f" of {n} would bend by {angle:.4f} rad between its end nodes, more than a "
                f"body represents ({BEND_LIMIT:g} rad): the line curves more than {n} bodies "
                f"can follow here (a smaller time step does not help); use about {need} "
                f"bodies or more ([discretisation] bodies, or --bodies)")
        if status == NOT_PLANAR:
            from ..tmm.planar import NotPlanarError
            raise NotPlanarError("the out-of-balance forces have an out-of-plane part (the "
                                 "line left the plane)")
        return {NO_CONVERGENCE: f"no convergence in {self.max_iterations} iterations",
                NONFINITE_RESIDUAL: "the residual became non-finite",
                SINGULAR: "singular matrix in the Riccati sweep",
                NONFINITE_SOLVE: "the linear solve returned non-finite values"}[status]

    def step(self, state: MotionState, dt: float, top: EndTarget,
             bottom: EndTarget) -> tuple[MotionState, StepInfo]:
        if state.ga_acc is None:
            state.ga_acc = state.acc.copy()
        info = StepInfo(newton_iterations=0, substeps=0)
        reason = ""
        for level in range(self.max_halvings + 1):
            n_sub = 2**level
            h = dt / n_sub
            st = state
            ok = True
            for i in range(n_sub):
                tgt_top = _interpolate_target(state, top, (i + 1) / n_sub, 0)
                tgt_bot = _interpolate_target(state, bottom, (i + 1) / n_sub, -1)
                out = self._bufs[i % 2]
                status = self._single(st, h, tgt_top, tgt_bot, out)
                info.newton_iterations += int(self.nw.info[I_ITERATIONS])
                if status != OK:
                    reason = self._fail(state, status)
                    ok = False
                    break
                r1, R1, v1, q1, a1 = out
                st = MotionState(Configuration(r1, R1), v1, q1, st.t + h, a1)
            info.substeps = n_sub
            if ok:
                new = st.copy()
                new.t = state.t + dt
                return new, info
        raise StepFailure(
            f"generalized-alpha: Newton did not converge at t = {state.t:.6g} s with dt = "
            f"{dt:.3g} s halved {self.max_halvings} times (tolerance {self.tolerance:g}): "
            f"{reason}")


def _interpolate_target(state: MotionState, target: EndTarget | None, frac: float,
                        k: int) -> EndTarget | None:
    """Target for a sub-step: the end moves from its current pose to the step's target
    along the chord (positions linear, rotations by the exponential map)."""
    if target is None or frac >= 1.0:
        return target
    r0 = state.cfg.r[k]
    R0 = state.cfg.R[k]
    pos = r0 + frac * (target.position - r0)
    R = None
    if target.R is not None:
        R = expm(frac * log(target.R @ R0.T)) @ R0
    return EndTarget(pos, R, target.velocity, target.angular_velocity, target.R_rel,
                     target.tension)
