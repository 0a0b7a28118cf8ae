"""The compiled loop of :meth:`pipeline_fmu.simulation.Simulation.advance`: many
generalized-alpha steps of a run in one call, each step's results written into the run's
arrays. Kept out of simulation.py so that the simulation's Python (state handling, the
FMU's calls) can change without recompiling the kernels (pipeline_fmu.warmup keys numba's
cache by the files that hold kernels)."""
from __future__ import annotations

import numpy as np
from numba import njit

from ..assembly import END_PINNED, END_TENSIONER, end_basis_to, flexjoint_moments_to
from ..chain import line_outputs_to, touchdown_kernel
from .generalized_alpha import I_ITERATIONS, OK, ga_newton

NO_TOUCHDOWN = -1.0  # touchdown arc length [m] without seabed contact (the FMU's too)


@njit(cache=True)
def advance_kernel(la, ends, tg, st, T, ws, nw, r, R, vel, acc, ga, r1, R1, v1, q1, a1, times,
                    pos, Rv, vtop, wtop, tensions, vessel_R0, top_R0, i0, EI, s, zb,
                    scene_force, iface, body_t, reac, moment, rec_r, rec_v, rec_a, rec_f, rec_m,
                    rec_t, rec_b, rec_top, rec_stroke, rec_td, rec_its) -> int:
    """The compiled loop of :meth:`pipeline_fmu.simulation.Simulation.advance`: per step the top target of
    :meth:`pipeline_fmu.simulation.Simulation.top_target` (R_rel = R_vessel R_vessel(0)^T turns the static top
    orientation and a tensioner), one :func:`ga_newton`, the state update and the row of
    results of the simulation's recorder (line outputs, top force, stroke, touchdown)."""
    n_steps = times.shape[0] - 1
    tensioner = ends.kind[0] == END_TENSIONER
    fixes_R = ends.fix[0, 3] and ends.fix[0, 4] and ends.fix[0, 5]
    E = nw.E
    force = nw.u6
    for i in range(i0, n_steps):
        h = times[i + 1] - times[i]
        # the top target
        tg.active[0] = True
        for a in range(3):
            tg.pos[0, a] = pos[i, a]
            tg.vel[0, a] = vtop[i, a]
            tg.vel[0, 3 + a] = wtop[i, a]
            for b in range(3):
                tg.R_rel[0, a, b] = (Rv[i, a, 0] * vessel_R0[b, 0] + Rv[i, a, 1] * vessel_R0[b, 1]
                                     + Rv[i, a, 2] * vessel_R0[b, 2])
        for a in range(3):
            for b in range(3):
                tg.R[0, a, b] = (tg.R_rel[0, a, 0] * top_R0[0, b] + tg.R_rel[0, a, 1] * top_R0[1, b]
                                 + tg.R_rel[0, a, 2] * top_R0[2, b])
        tg.has_R[0] = fixes_R or ends.kind[0] == END_PINNED
        # a flexjoint's housing turns with the vessel
        for a in range(3):
            for b in range(3):
                tg.spring_R[0, a, b] = (tg.R_rel[0, a, 0] * ends.orientation[0, 0, b]
                                        + tg.R_rel[0, a, 1] * ends.orientation[0, 1, b]
                                        + tg.R_rel[0, a, 2] * ends.orientation[0, 2, b])
        for e in range(2):
            tg.tension[e] = tensions[i] if np.isfinite(tensions[i]) else ends.tension[e]
        status = ga_newton(la, ends, tg, r, R, vel, acc, ga, times[i], h, st, T, ws, nw, r1, R1,
                           v1, q1, a1)
        if status != OK:
            return i
        for k in range(r.shape[0]):
            for a in range(3):
                r[k, a] = r1[k, a]
                for b in range(3):
                    R[k, a, b] = R1[k, a, b]
            for a in range(6):
                vel[k, a] = v1[k, a]
                acc[k, a] = q1[k, a]
                ga[k, a] = a1[k, a]
        # the results of the new state (row i + 1)
        row = i + 1
        end_basis_to(ends, tg, nw.index[0], R[0], E)
        T_now = tg.tension[0]
        for a in range(3):
            force[a] = -T_now * E[a, 0] if tensioner else 0.0
        flexjoint_moments_to(ends, tg, R, nw.M3, nw.p6[:3], moment)
        line_outputs_to(r, ws.Fb, ws.res, EI, ends.kind, scene_force, force, tensioner,
                        ends.axis, moment, rec_t[row], rec_b[row], body_t, iface, reac)
        stroke = 0.0
        for k in range(r.shape[0]):
            for a in range(3):
                rec_r[row, k, a] = r[k, a]
                rec_v[row, k, a] = vel[k, a]
                rec_a[row, k, a] = acc[k, a]
                rec_f[row, k, a] = iface[k, a]
                rec_m[row, k, a] = iface[k, 3 + a]
        for a in range(6):
            rec_top[row, a] = -reac[0, a]
        if tensioner:
            for a in range(3):
                stroke += (r[0, a] - pos[i, a]) * E[a, 0]
        rec_stroke[row] = stroke
        td = touchdown_kernel(r, R, s, zb, True) if np.isfinite(zb) else -1.0
        rec_td[row] = td if td >= 0.0 else NO_TOUCHDOWN
        rec_its[row] = int(nw.info[I_ITERATIONS])
    return n_steps
