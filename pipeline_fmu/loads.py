"""External loads on the chain: submerged weight, steady current drag, seabed contact and
dead point loads.

Distributed loads act per body. A uniform load Q (total force on the body, N, global) is
passed to the two interface nodes consistently with the Hermite interface modes: Q/2 on
each node, plus end moments +-(1/12) d x Q (d = r_j - r_i), the consistent nodal moments of
a uniformly loaded beam. The seabed's normal reaction is distributed the same way (linear
between the nodes' penetrations); its friction acts per node on its tributary length.

Every kernel returns the load (the generalized external force, 12 per body or 6 per node)
and its stiffness contribution K = -dQ/dx in the same coordinates as :mod:`.body`, so that
the chain tangent is  K_int + K_load.
"""
from __future__ import annotations

import numpy as np
from numba import njit



@njit(cache=True)
def current_velocity(z: float, depths: np.ndarray, vel: np.ndarray) -> np.ndarray:
    """Current [m/s, global] at height z from a (depth, velocity) profile, linear in depth."""
    out = np.zeros(3)
    if depths.shape[0] == 0 or z > 0.0:
        return out
    for c in range(3):
        out[c] = np.interp(-z, depths, vel[:, c])
    return out


@njit(cache=True)
def morison_drag(d, v, cn, ct, Jd, Jv):
    """Drag force on a straight body of chord d in a flow of relative velocity v (global).
    Normal: cn |v_n| v_n |d|, tangential: ct |v_t| v_t |d|, with cn = rho Cdn D / 2 and
    ct = rho Cdt pi D / 2 (MoorDyn's convention). Returns Q (3) and writes dQ/dd into Jd
    and dQ/dv into Jv (3x3 each); written with scalar loops, it runs once per body and
    Newton iteration."""
    ell = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    t = d / ell
    vt = v[0] * t[0] + v[1] * t[1] + v[2] * t[2]
    vn = v - vt * t
    vn_mag = np.sqrt(vn[0] * vn[0] + vn[1] * vn[1] + vn[2] * vn[2])
    avt = abs(vt)
    Q = cn * vn_mag * ell * vn + ct * avt * vt * d
    # v.Pn = v - vt t
    vP = vn
    for i in range(3):
        for j in range(3):
            Jd[i, j] = cn * vn_mag * vn[i] * t[j] + 2.0 * ct * avt * d[i] * vP[j] / ell \
                + (ct * avt * vt if i == j else 0.0)
            Jv[i, j] = 2.0 * ct * avt * d[i] * t[j]
            if vn_mag > 1e-12:
                # An = |vn| I + vn vn^T / |vn| applied to dvn (config) or Pn (velocity)
                s_d = 0.0
                s_v = 0.0
                for k in range(3):
                    An_ik = (vn_mag if i == k else 0.0) + vn[i] * vn[k] / vn_mag
                    Pn_kj = (1.0 if k == j else 0.0) - t[k] * t[j]
                    dvn_kj = -(t[k] * vP[j] + vt * Pn_kj) / ell
                    s_d += An_ik * dvn_kj
                    s_v += An_ik * Pn_kj
                Jd[i, j] += cn * ell * s_d
                Jv[i, j] += cn * ell * s_v
    return Q


@njit(cache=True)
def spread_body_load(Qout, Kout, k, d, Qb, Jd):
    """Pass a uniform body load Qb (total force, global) to its two nodes: Qb/2 each and
    the consistent end moments +-(1/12) d x Qb; with Jd = dQb/dd, write the stiffness
    -dQ/dx of the 12 components into Kout[k] (d = r_j - r_i). Scalar loops: it runs once
    per body and Newton iteration."""
    Mi0 = (d[1] * Qb[2] - d[2] * Qb[1]) / 12.0
    Mi1 = (d[2] * Qb[0] - d[0] * Qb[2]) / 12.0
    Mi2 = (d[0] * Qb[1] - d[1] * Qb[0]) / 12.0
    for i in range(3):
        Qout[k, i] = 0.5 * Qb[i]
        Qout[k, 6 + i] = 0.5 * Qb[i]
    Qout[k, 3], Qout[k, 4], Qout[k, 5] = Mi0, Mi1, Mi2
    Qout[k, 9], Qout[k, 10], Qout[k, 11] = -Mi0, -Mi1, -Mi2
    # dM/dd = (-Qb~ + d~ Jd) / 12, dF/dd = Jd / 2; d = r_j - r_i
    for i in range(3):
        i1 = (i + 1) % 3
        i2 = (i + 2) % 3
        for j in range(3):
            # (d~ Jd)[i, j] = d[i1] Jd[i2, j] - d[i2] Jd[i1, j]
            dM = d[i1] * Jd[i2, j] - d[i2] * Jd[i1, j]
            if j == i1:
                dM += Qb[i2]
            elif j == i2:
                dM -= Qb[i1]
            dM /= 12.0
            dF = 0.5 * Jd[i, j]
            # columns of r_i (sign -1 through d) and of r_j (sign +1)
            Kout[k, i, j] = dF
            Kout[k, 3 + i, j] = dM
            Kout[k, 6 + i, j] = dF
            Kout[k, 9 + i, j] = -dM
            Kout[k, i, 6 + j] = -dF
            Kout[k, 3 + i, 6 + j] = -dM
            Kout[k, 6 + i, 6 + j] = -dF
            Kout[k, 9 + i, 6 + j] = dM


@njit(cache=True)
def distributed_loads(r, L, w_sub, D, cdn, cdt, rho, cur_depths, cur_vel, scale):
    """Weight and steady current drag on every body, times the load factor ``scale``.
    r (N+1,3); per-body arrays of shape (N,). Returns Q (N,12), K (N,12,12) = -dQ/dx."""
    nb = L.shape[0]
    Q = np.zeros((nb, 12))
    K = np.zeros((nb, 12, 12))
    for k in range(nb):
        d = r[k + 1] - r[k]
        Qb = np.zeros(3)
        Qb[2] = -w_sub[k] * L[k]
        Jb = np.zeros((3, 3))
        if cur_depths.shape[0] > 0 and rho > 0.0:
            zmid = 0.5 * (r[k, 2] + r[k + 1, 2])
            v = current_velocity(zmid, cur_depths, cur_vel)
            if v @ v > 0.0:
                cn = 0.5 * rho * cdn[k] * D[k]
                ct = 0.5 * rho * cdt[k] * np.pi * D[k]
                Jv = np.empty((3, 3))
                Jd = np.empty((3, 3))
                Qb += morison_drag(d, v, cn, ct, Jd, Jv)
                Jb += Jd
        spread_body_load(Q, K, k, d, scale * Qb, scale * Jb)
    return Q, K


# Seabed contact onset is smoothed over this penetration [m]: the force k p^2 / (2 delta)
# below it and k (p - delta/2) beyond is C1, and the damping ramps in over the same band,
# so that Newton does not two-cycle between "in" and "out" of contact at the touchdown
# node. With 1 cm the riser's static top tension moves by 6e-7 and its peak bending
# moment by 1e-4 against 1 mm (a resting pipe sinks by sqrt(2 delta w / (k D)) ~ 4 mm);
# 1 mm gave two-cycles and 40 % more Newton iterations on the riser under heave.
CONTACT_SMOOTHING = 0.01


@njit(cache=True)
def contact_law(pen: float) -> tuple[float, float, float]:
    """(effective penetration, its derivative, damping ramp) of the smoothed contact."""
    d = CONTACT_SMOOTHING
    if pen <= 0.0:
        return 0.0, 0.0, 0.0
    if pen < d:
        return 0.5 * pen * pen / d, pen / d, pen / d
    return pen - 0.5 * d, 1.0, 1.0


@njit(cache=True)
def seabed_contact(r, v, L, D, z_bed, k_bed, c_bed):
    """Normal seabed reaction, distributed over the bodies (MoorDyn's convention for the
    intensity: k D pen + c D pen_rate per unit length, the onset smoothed by
    :func:`contact_law`, the damping ramped in over the same band).

    The intensity q (N/m, +z) is evaluated at both nodes of a body and taken as linear
    between them; its consistent Hermite loads are F_i = L (7 q_i + 3 q_j)/20,
    F_j = L (3 q_i + 7 q_j)/20 and the end moments d x e_z L (3 q_i + 2 q_j)/60,
    -d x e_z L (2 q_i + 3 q_j)/60. On a pipe resting on a flat seabed they cancel the
    weight's consistent loads body by body, so the pipe there shows no bending. Lumped at
    the nodes instead (the previous model, and MoorDyn's), the reaction leaves every body
    between two supports with the fixed-end moment w L^2/12 (75 kN.m on the riser at 50
    bodies), and the touchdown node, where the reaction switches on, with a spike.
    ``v`` (N+1,3) node velocities; static use: zeros and c_bed = 0.
    Returns Q (N,12), K (N,12,12) = -dQ/dx and C (N,12,12) = -dQ/dv."""
    nb = L.shape[0]
    Q = np.zeros((nb, 12))
    K = np.zeros((nb, 12, 12))
    C = np.zeros((nb, 12, 12))
    q = np.zeros(2)
    dq_dz = np.zeros(2)
    dq_dv = np.zeros(2)
    wF = np.array([[7.0, 3.0], [3.0, 7.0]]) / 20.0
    wM = np.array([[3.0, 2.0], [-2.0, -3.0]]) / 60.0
    for k in range(nb):
        any_contact = False
        for a in range(2):
            n = k + a
            pen = z_bed - r[n, 2]
            q[a] = 0.0
            dq_dz[a] = 0.0
            dq_dv[a] = 0.0
            if pen <= 0.0:
                continue
            any_contact = True
            pe, dpe, ramp = contact_law(pen)
            kk = k_bed * D[k]
            cc = c_bed * D[k]
            # like MoorDyn the damping may pull on a node that lifts off fast: clamping the
            # force at zero would put a kink into the equations exactly there
            q[a] = kk * pe - cc * ramp * v[n, 2]
            dq_dz[a] = -(kk * dpe - (cc * v[n, 2] / CONTACT_SMOOTHING if ramp < 1.0 else 0.0))
            dq_dv[a] = -cc * ramp
        if not any_contact:
            continue
        Lk = L[k]
        d = r[k + 1] - r[k]
        for b in range(2):  # receiving node
            F = Lk * (wF[b, 0] * q[0] + wF[b, 1] * q[1])
            Q[k, 6 * b + 2] = F
            # moment d x (0, 0, s) = (d_y s, -d_x s, 0)
            sm = Lk * (wM[b, 0] * q[0] + wM[b, 1] * q[1])
            Q[k, 6 * b + 3] = d[1] * sm
            Q[k, 6 * b + 4] = -d[0] * sm
            for a in range(2):  # source node
                dF = Lk * wF[b, a]
                dS = Lk * wM[b, a]
                K[k, 6 * b + 2, 6 * a + 2] = -dF * dq_dz[a]
                C[k, 6 * b + 2, 6 * a + 2] = -dF * dq_dv[a]
                K[k, 6 * b + 3, 6 * a + 2] = -d[1] * dS * dq_dz[a]
                K[k, 6 * b + 4, 6 * a + 2] = d[0] * dS * dq_dz[a]
                C[k, 6 * b + 3, 6 * a + 2] = -d[1] * dS * dq_dv[a]
                C[k, 6 * b + 4, 6 * a + 2] = d[0] * dS * dq_dv[a]
            # the moment also turns with the chord d = r_j - r_i
            K[k, 6 * b + 3, 1] += sm
            K[k, 6 * b + 3, 7] -= sm
            K[k, 6 * b + 4, 0] -= sm
            K[k, 6 * b + 4, 6] += sm
    return Q, K, C


@njit(cache=True)
def hydro_loads(r, v, uw, aw, L, D, cdn, cdt, ca, rho, cur_depths, cur_vel, drag_on):
    """Morison loads on every body in a flow (current + wave particle velocity ``uw`` and
    acceleration ``aw`` at the body midpoints, (N,3)), for node velocities v (N+1,3):
    drag on the relative velocity (normal and tangential) and Froude-Krylov plus
    hydrodynamic-mass inertia (1 + Ca) rho A a_w,n. Returns Q (N,12), K (N,12,12) = -dQ/dx
    and C (N,12,12) = -dQ/dv (translational columns only)."""
    nb = L.shape[0]
    Q = np.zeros((nb, 12))
    K = np.zeros((nb, 12, 12))
    C = np.zeros((nb, 12, 12))
    # per-body scratch, allocated once: this runs once per Newton iteration
    d = np.empty(3)
    t = np.empty(3)
    vrel = np.empty(3)
    Qb = np.empty(3)
    Jd = np.empty((3, 3))
    Jv = np.empty((3, 3))
    has_current = cur_depths.shape[0] > 0
    for k in range(nb):
        for i in range(3):
            d[i] = r[k + 1, i] - r[k, i]
        ell = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        zmid = 0.5 * (r[k, 2] + r[k + 1, 2])
        if zmid > 0.0 or rho == 0.0:
            continue
        for i in range(3):
            t[i] = d[i] / ell
            vrel[i] = uw[k, i] - 0.5 * (v[k, i] + v[k + 1, i])
        if has_current:
            U = current_velocity(zmid, cur_depths, cur_vel)
            for i in range(3):
                vrel[i] += U[i]
        Qb[:] = 0.0
        Jd[:, :] = 0.0
        Jv[:, :] = 0.0
        if drag_on and vrel[0] ** 2 + vrel[1] ** 2 + vrel[2] ** 2 > 0.0:
            cn = 0.5 * rho * cdn[k] * D[k]
            ct = 0.5 * rho * cdt[k] * np.pi * D[k]
            Qb += morison_drag(d, vrel, cn, ct, Jd, Jv)
        a2 = aw[k, 0] ** 2 + aw[k, 1] ** 2 + aw[k, 2] ** 2
        if a2 > 0.0:
            cfk = (1.0 + ca[k]) * rho * 0.25 * np.pi * D[k] ** 2 * L[k]
            at = aw[k, 0] * t[0] + aw[k, 1] * t[1] + aw[k, 2] * t[2]
            for i in range(3):
                an_i = aw[k, i] - at * t[i]
                Qb[i] += cfk * an_i
                # d a_n / d d = -(t (a.Pn) + (a.t) Pn) / |d|, Pn = I - t t^T
                for j in range(3):
                    an_j = aw[k, j] - at * t[j]
                    Pn = (1.0 if i == j else 0.0) - t[i] * t[j]
                    Jd[i, j] -= cfk * (t[i] * an_j + at * Pn) / ell
        spread_body_load(Q, K, k, d, Qb, Jd)
        # v_rel = U - (v_i + v_j)/2: both node velocities enter with -1/2
        for i in range(3):
            i1 = (i + 1) % 3
            i2 = (i + 2) % 3
            for j in range(3):
                vF = 0.5 * Jv[i, j]
                vM = (d[i1] * Jv[i2, j] - d[i2] * Jv[i1, j]) / 12.0  # (d~ Jv)[i, j] / 12
                for col in (0, 6):
                    C[k, i, col + j] = 0.5 * vF
                    C[k, 3 + i, col + j] = 0.5 * vM
                    C[k, 6 + i, col + j] = 0.5 * vF
                    C[k, 9 + i, col + j] = -0.5 * vM
    return Q, K, C


@njit(cache=True)
def seabed_friction(r, v, R, node_D, node_len, z_bed, k_bed, c_bed, mu_ax, mu_lat, v_slip):
    """Coulomb friction of the seabed per node, regularised linearly below the slip velocity
    v_slip, axial (along the node tangent's horizontal part) and lateral, on the node's
    share of the normal reaction: the intensity of :func:`seabed_contact` times the node's
    tributary length (lumped, where the normal reaction itself is distributed consistently:
    friction carries no bending). Returns Q (N+1,6), K (N+1,6,6) = -dQ/dx,
    C (N+1,6,6) = -dQ/dv."""
    nn = r.shape[0]
    Q = np.zeros((nn, 6))
    K = np.zeros((nn, 6, 6))
    C = np.zeros((nn, 6, 6))
    if mu_ax <= 0.0 and mu_lat <= 0.0:
        return Q, K, C
    for i in range(nn):
        pen = z_bed - r[i, 2]
        if pen <= 0.0:
            continue
        pe, dpe, ramp = contact_law(pen)
        kk = k_bed * node_D[i] * node_len[i]
        cc = c_bed * node_D[i] * node_len[i]
        Fn = kk * pe - cc * ramp * v[i, 2]
        if Fn <= 0.0:
            continue
        dFn_dpen = kk * dpe - (cc * v[i, 2] / CONTACT_SMOOTHING if ramp < 1.0 else 0.0)
        t = R[i][:, 0].copy()
        t[2] = 0.0
        nt = np.sqrt(t @ t)
        if nt < 1e-9:
            continue
        t /= nt
        lat = np.array([-t[1], t[0], 0.0])
        for e, mu in ((t, mu_ax), (lat, mu_lat)):
            if mu <= 0.0:
                continue
            ve = v[i] @ e
            slip = ve / v_slip if abs(ve) < v_slip else np.sign(ve)
            Q[i, :3] -= mu * Fn * slip * e
            # the friction force follows the normal force (dFn/dz = -dFn/dpen); its
            # dependence on the node's heading is left out of the tangent
            K[i, :3, 2] -= mu * slip * dFn_dpen * e
            C[i, :3, 2] -= mu * slip * (cc * ramp) * e
            if abs(ve) < v_slip:
                C[i, :3, :3] += (mu * Fn / v_slip) * np.outer(e, e)
    return Q, K, C
