"""External loads on the chain: submerged weight, steady current drag, seabed contact and
dead point loads.

Distributed loads act per body. A uniform load Q (total force on the body, N, global) is
passed to the two interface nodes consistently with the Hermite interface modes: Q/2 on
each node, plus end moments +-(1/12) d x Q (d = r_j - r_i), the consistent nodal moments of
a uniformly loaded beam. The seabed's normal reaction is distributed the same way (linear
between the nodes' penetrations); its friction acts per node on its tributary length.

Every kernel gives the load (the generalized external force, 12 per body or 6 per node)
and its stiffness contribution K = -dQ/dx (and damping C = -dQ/dv) in the same
coordinates as :mod:`.body`, so that the chain tangent is  K_int + K_load. The per-body and
per-node kernels *add* into the arrays they are given (the compiled assembly accumulates
every load of a body in one pass, :mod:`pipeline_fmu.assembly`) and allocate nothing; the
chain-level functions (``distributed_loads``, ``hydro_loads``, ``seabed_contact``,
``seabed_friction``) loop them over the line into new arrays, for tests and set-up.

Hydrodynamic loads of a body are scaled by its wetted fraction (``wet``, 0 or 1 today: a
body whose chord midpoint is above the mean water level is dry, :func:`wetted_fraction`),
the hook for partly submerged bodies.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit


class LoadScratch(NamedTuple):
    """Work arrays of the load kernels (allocated once)."""

    t: np.ndarray  # (3,)
    vn: np.ndarray  # (3,)
    vrel: np.ndarray  # (3,)
    U: np.ndarray  # (3,)
    Qb: np.ndarray  # (3,)
    Qd: np.ndarray  # (3,)
    Jd: np.ndarray  # (3,3)
    Jv: np.ndarray  # (3,3)
    d: np.ndarray  # (3,)


def load_scratch() -> LoadScratch:
    return LoadScratch(np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3),
                       np.empty(3), np.empty((3, 3)), np.empty((3, 3)), np.empty(3))


@njit(cache=True, inline="always")
def current_at(z: float, depths: np.ndarray, vel: np.ndarray, scale: float,
               out: np.ndarray) -> None:
    """Current [m/s, global] at height z from a (depth, velocity) profile, linear in depth
    (held constant beyond the first and last depth), times ``scale``; zero above z = 0."""
    out[0] = out[1] = out[2] = 0.0
    m = depths.shape[0]
    if m == 0 or z > 0.0:
        return
    x = -z
    if x <= depths[0] or m == 1:
        for c in range(3):
            out[c] = scale * vel[0, c]
        return
    if x >= depths[m - 1]:
        for c in range(3):
            out[c] = scale * vel[m - 1, c]
        return
    j = 0
    while depths[j + 1] < x:
        j += 1
    f = (x - depths[j]) / (depths[j + 1] - depths[j])
    for c in range(3):
        out[c] = scale * (vel[j, c] + f * (vel[j + 1, c] - vel[j, c]))


@njit(cache=True)
def current_velocity(z: float, depths: np.ndarray, vel: np.ndarray) -> np.ndarray:
    """Current [m/s, global] at height z from a (depth, velocity) profile, linear in depth."""
    out = np.empty(3)
    current_at(z, depths, vel, 1.0, out)
    return out


@njit(cache=True, inline="always")
def morison_drag_to(d, v, cn, ct, Q, Jd, Jv, jac):
    """Drag force on a straight body of chord d in a flow of relative velocity v (global),
    written into Q (3). Normal: cn |v_n| v_n |d|, tangential: ct |v_t| v_t |d|, with
    cn = rho Cdn D / 2 and ct = rho Cdt pi D / 2 (MoorDyn's convention). With ``jac``,
    writes dQ/dd into Jd and dQ/dv into Jv (3x3 each). Scalar loops, no allocation."""
    ell = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    t0, t1, t2 = d[0] / ell, d[1] / ell, d[2] / ell
    vt = v[0] * t0 + v[1] * t1 + v[2] * t2
    n0, n1, n2 = v[0] - vt * t0, v[1] - vt * t1, v[2] - vt * t2
    vn_mag = np.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    avt = abs(vt)
    Q[0] = cn * vn_mag * ell * n0 + ct * avt * vt * d[0]
    Q[1] = cn * vn_mag * ell * n1 + ct * avt * vt * d[1]
    Q[2] = cn * vn_mag * ell * n2 + ct * avt * vt * d[2]
    if not jac:
        return
    t = (t0, t1, t2)
    vn = (n0, n1, n2)
    # v.Pn = v - vt t
    for i in range(3):
        for j in range(3):
            Jd[i, j] = cn * vn_mag * vn[i] * t[j] + 2.0 * ct * avt * d[i] * vn[j] / ell \
                + (ct * avt * vt if i == j else 0.0)
            Jv[i, j] = 2.0 * ct * avt * d[i] * t[j]
            if vn_mag > 1e-12:
                # An = |vn| I + vn vn^T / |vn| applied to dvn (config) or Pn (velocity)
                s_d = 0.0
                s_v = 0.0
                for k in range(3):
                    An_ik = (vn_mag if i == k else 0.0) + vn[i] * vn[k] / vn_mag
                    Pn_kj = (1.0 if k == j else 0.0) - t[k] * t[j]
                    dvn_kj = -(t[k] * vn[j] + vt * Pn_kj) / ell
                    s_d += An_ik * dvn_kj
                    s_v += An_ik * Pn_kj
                Jd[i, j] += cn * ell * s_d
                Jv[i, j] += cn * ell * s_v


@njit(cache=True)
def morison_drag(d, v, cn, ct, Jd, Jv):
    """:func:`morison_drag_to` returning Q (3) and writing both Jacobians."""
    Q = np.empty(3)
    morison_drag_to(d, v, cn, ct, Q, Jd, Jv, True)
    return Q


@njit(cache=True, inline="always")
def spread_add(Q, K, d, Qb, Jd, tangent):
    """Pass a uniform body load Qb (total force, global) to its two nodes: add Qb/2 each and
    the consistent end moments +-(1/12) d x Qb to Q (12); with ``tangent`` and Jd = dQb/dd,
    add the stiffness -dQ/dx of the 12 components to K (12x12) (d = r_j - r_i)."""
    Mi0 = (d[1] * Qb[2] - d[2] * Qb[1]) / 12.0
    Mi1 = (d[2] * Qb[0] - d[0] * Qb[2]) / 12.0
    Mi2 = (d[0] * Qb[1] - d[1] * Qb[0]) / 12.0
    for i in range(3):
        Q[i] += 0.5 * Qb[i]
        Q[6 + i] += 0.5 * Qb[i]
    Q[3] += Mi0
    Q[4] += Mi1
    Q[5] += Mi2
    Q[9] -= Mi0
    Q[10] -= Mi1
    Q[11] -= Mi2
    if not tangent:
        return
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
            K[i, j] += dF
            K[3 + i, j] += dM
            K[6 + i, j] += dF
            K[9 + i, j] -= dM
            K[i, 6 + j] -= dF
            K[3 + i, 6 + j] -= dM
            K[6 + i, 6 + j] -= dF
            K[9 + i, 6 + j] += dM


@njit(cache=True, inline="always")
def line_load_body(d, zmid, w, L, D, cdn, cdt, rho, cur_depths, cur_vel, scale, tangent, s,
                   Q, K):
    """Weight (w per length, N/m, along -z) and the steady current's drag (where rho > 0
    and a current profile is given) of one body of chord d and midpoint height zmid, times
    the load factor ``scale``: added to Q (12) and, with ``tangent``, K (12x12) = -dQ/dx."""
    Qb = s.Qb
    Jd = s.Jd
    Qb[0] = 0.0
    Qb[1] = 0.0
    Qb[2] = -w * L
    for i in range(3):
        for j in range(3):
            Jd[i, j] = 0.0
    if cur_depths.shape[0] > 0 and rho > 0.0:
        U = s.U
        current_at(zmid, cur_depths, cur_vel, 1.0, U)
        if U[0] * U[0] + U[1] * U[1] + U[2] * U[2] > 0.0:
            cn = 0.5 * rho * cdn * D
            ct = 0.5 * rho * cdt * np.pi * D
            morison_drag_to(d, U, cn, ct, s.Qd, Jd, s.Jv, tangent)
            for i in range(3):
                Qb[i] += s.Qd[i]
    for i in range(3):
        Qb[i] *= scale
        for j in range(3):
            Jd[i, j] *= scale
    spread_add(Q, K, d, Qb, Jd, tangent)


@njit(cache=True)
def distributed_loads(r, L, w_sub, D, cdn, cdt, rho, cur_depths, cur_vel, scale):
    """Weight and steady current drag on every body, times the load factor ``scale``.
    r (N+1,3); per-body arrays of shape (N,). Returns Q (N,12), K (N,12,12) = -dQ/dx."""
    nb = L.shape[0]
    Q = np.zeros((nb, 12))
    K = np.zeros((nb, 12, 12))
    s = LoadScratch(np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3),
                    np.empty(3), np.empty((3, 3)), np.empty((3, 3)), np.empty(3))
    d = np.empty(3)
    for k in range(nb):
        for i in range(3):
            d[i] = r[k + 1, i] - r[k, i]
        zmid = 0.5 * (r[k, 2] + r[k + 1, 2])
        line_load_body(d, zmid, w_sub[k], L[k], D[k], cdn[k], cdt[k], rho, cur_depths,
                       cur_vel, scale, True, s, Q[k], K[k])
    return Q, K


# Seabed contact onset is smoothed over this penetration [m]: the force k p^2 / (2 delta)
# below it and k (p - delta/2) beyond is C1, and the damping ramps in linearly over the
# same band (ramp = p / delta). With 1 cm the riser's static top tension moves by 6e-7 and
# its peak bending moment by 1e-4 against 1 mm (a resting pipe sinks by
# sqrt(2 delta w / (k D)) ~ 4 mm); 1 mm gave two-cycles and 40 % more Newton iterations on
# the riser under heave. The linear ramp puts a kink of c v_z / delta into the contact
# stiffness at p = 0 and p = delta; a smoothstep ramp (3 s^2 - 2 s^3) removes it, but moves
# the riser's peak top tension over 20 s of heave by 0.5 % (more than the accuracy study's
# reference tolerance, 0.1 %), so the law stays as it was (docs/compiled_step.md).
CONTACT_SMOOTHING = 0.01


@njit(cache=True)
def contact_law(pen: float) -> tuple[float, float, float]:
    """(effective penetration, its derivative, damping ramp) of the smoothed contact at
    penetration ``pen`` [m]; the ramp's slope is :func:`ramp_slope` (1/delta in the band,
    0 outside: the ramp is continuous, its slope is not)."""
    d = CONTACT_SMOOTHING
    if pen <= 0.0:
        return 0.0, 0.0, 0.0
    if pen < d:
        s = pen / d
        return 0.5 * pen * pen / d, s, s
    return pen - 0.5 * d, 1.0, 1.0


@njit(cache=True)
def ramp_slope(pen: float) -> float:
    """d ramp / d pen [1/m] of :func:`contact_law`'s damping ramp."""
    d = CONTACT_SMOOTHING
    if pen <= 0.0 or pen >= d:
        return 0.0
    return 1.0 / d


@njit(cache=True, inline="always")
def seabed_body(zi, zj, vzi, vzj, d, L, D, z_bed, k_bed, c_bed, tangent, Q, K, C):
    """Normal seabed reaction on one body (node heights zi, zj and vertical velocities
    vzi, vzj; chord d), distributed over the body (MoorDyn's convention for the intensity:
    k D pen + c D pen_rate per unit length, the onset smoothed by :func:`contact_law`, the
    damping ramped in over the same band), added to Q (12) and, with ``tangent``, to
    K = -dQ/dx and C = -dQ/dv (12x12).

    The intensity q (N/m, +z) is evaluated at both nodes of a body and taken as linear
    between them; its consistent Hermite loads are F_i = L (7 q_i + 3 q_j)/20,
    F_j = L (3 q_i + 7 q_j)/20 and the end moments d x e_z L (3 q_i + 2 q_j)/60,
    -d x e_z L (2 q_i + 3 q_j)/60. On a pipe resting on a flat seabed they cancel the
    weight's consistent loads body by body, so the pipe there shows no bending. Lumped at
    the nodes instead (the previous model, and MoorDyn's), the reaction leaves every body
    between two supports with the fixed-end moment w L^2/12 (75 kN.m on the riser at 50
    bodies), and the touchdown node, where the reaction switches on, with a spike."""
    pen_i = z_bed - zi
    pen_j = z_bed - zj
    if pen_i <= 0.0 and pen_j <= 0.0:
        return
    kk = k_bed * D
    cc = c_bed * D
    q0 = q1 = 0.0
    dz0 = dz1 = 0.0
    dv0 = dv1 = 0.0
    # like MoorDyn the damping may pull on a node that lifts off fast: clamping the force
    # at zero would put a kink into the equations exactly there
    if pen_i > 0.0:
        pe, dpe, ramp = contact_law(pen_i)
        q0 = kk * pe - cc * ramp * vzi
        dz0 = -(kk * dpe - cc * vzi * ramp_slope(pen_i))
        dv0 = -cc * ramp
    if pen_j > 0.0:
        pe, dpe, ramp = contact_law(pen_j)
        q1 = kk * pe - cc * ramp * vzj
        dz1 = -(kk * dpe - cc * vzj * ramp_slope(pen_j))
        dv1 = -cc * ramp
    wF00, wF01, wF10, wF11 = 7.0 / 20.0, 3.0 / 20.0, 3.0 / 20.0, 7.0 / 20.0
    wM00, wM01, wM10, wM11 = 3.0 / 60.0, 2.0 / 60.0, -2.0 / 60.0, -3.0 / 60.0
    for b in range(2):  # receiving node
        wFa = wF00 if b == 0 else wF10
        wFb = wF01 if b == 0 else wF11
        wMa = wM00 if b == 0 else wM10
        wMb = wM01 if b == 0 else wM11
        Q[6 * b + 2] += L * (wFa * q0 + wFb * q1)
        # moment d x (0, 0, s) = (d_y s, -d_x s, 0)
        sm = L * (wMa * q0 + wMb * q1)
        Q[6 * b + 3] += d[1] * sm
        Q[6 * b + 4] -= d[0] * sm
        if not tangent:
            continue
        for a in range(2):  # source node
            dF = L * (wFa if a == 0 else wFb)
            dS = L * (wMa if a == 0 else wMb)
            dqz = dz0 if a == 0 else dz1
            dqv = dv0 if a == 0 else dv1
            K[6 * b + 2, 6 * a + 2] -= dF * dqz
            C[6 * b + 2, 6 * a + 2] -= dF * dqv
            K[6 * b + 3, 6 * a + 2] -= d[1] * dS * dqz
            K[6 * b + 4, 6 * a + 2] += d[0] * dS * dqz
            C[6 * b + 3, 6 * a + 2] -= d[1] * dS * dqv
            C[6 * b + 4, 6 * a + 2] += d[0] * dS * dqv
        # the moment also turns with the chord d = r_j - r_i
        K[6 * b + 3, 1] += sm
        K[6 * b + 3, 7] -= sm
        K[6 * b + 4, 0] -= sm
        K[6 * b + 4, 6] += sm


@njit(cache=True)
def seabed_contact(r, v, L, D, z_bed, k_bed, c_bed):
    """:func:`seabed_body` on every body: ``v`` (N+1,3) node velocities (static use: zeros
    and c_bed = 0). Returns Q (N,12), K (N,12,12) = -dQ/dx and C (N,12,12) = -dQ/dv."""
    nb = L.shape[0]
    Q = np.zeros((nb, 12))
    K = np.zeros((nb, 12, 12))
    C = np.zeros((nb, 12, 12))
    d = np.empty(3)
    for k in range(nb):
        for i in range(3):
            d[i] = r[k + 1, i] - r[k, i]
        seabed_body(r[k, 2], r[k + 1, 2], v[k, 2], v[k + 1, 2], d, L[k], D[k], z_bed, k_bed,
                    c_bed, True, Q[k], K[k], C[k])
    return Q, K, C


@njit(cache=True, inline="always")
def wetted_fraction(zi: float, zj: float) -> float:
    """Share of a body (node heights zi, zj [m]) that the hydrodynamic loads act on: 1 when
    its chord midpoint is at or below the mean water level, else 0."""
    return 1.0 if 0.5 * (zi + zj) <= 0.0 else 0.0


@njit(cache=True, inline="always")
def hydro_body(d, vi, vj, uw, aw, zmid, wet, L, D, cdn, cdt, ca, rho, cur_depths, cur_vel,
               cur_scale, drag_on, tangent, s, Q, K, C):
    """Morison loads on one body (chord d, midpoint height zmid, wetted fraction ``wet``)
    in a flow of current (profile times ``cur_scale``) plus the wave particle velocity
    ``uw`` and acceleration ``aw`` (3,) at its midpoint, for node velocities vi, vj: drag on
    the relative velocity (normal and tangential) and Froude-Krylov plus hydrodynamic-mass
    inertia (1 + Ca) rho A a_w,n; added to Q (12) and, with ``tangent``, to K = -dQ/dx and
    C = -dQ/dv (12x12, translational columns only)."""
    if wet == 0.0 or rho == 0.0:
        return
    ell = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    t = s.t
    vrel = s.vrel
    Qb = s.Qb
    Jd = s.Jd
    Jv = s.Jv
    for i in range(3):
        t[i] = d[i] / ell
        vrel[i] = uw[i] - 0.5 * (vi[i] + vj[i])
    if cur_depths.shape[0] > 0:
        U = s.U
        current_at(zmid, cur_depths, cur_vel, cur_scale, U)
        for i in range(3):
            vrel[i] += U[i]
    for i in range(3):
        Qb[i] = 0.0
        for j in range(3):
            Jd[i, j] = 0.0
            Jv[i, j] = 0.0
    if drag_on and vrel[0] ** 2 + vrel[1] ** 2 + vrel[2] ** 2 > 0.0:
        cn = 0.5 * rho * cdn * D
        ct = 0.5 * rho * cdt * np.pi * D
        morison_drag_to(d, vrel, cn, ct, Qb, Jd, Jv, tangent)
    a2 = aw[0] ** 2 + aw[1] ** 2 + aw[2] ** 2
    if a2 > 0.0:
        cfk = (1.0 + ca) * rho * 0.25 * np.pi * D ** 2 * L
        at = aw[0] * t[0] + aw[1] * t[1] + aw[2] * t[2]
        for i in range(3):
            an_i = aw[i] - at * t[i]
            Qb[i] += cfk * an_i
            if tangent:
                # d a_n / d d = -(t (a.Pn) + (a.t) Pn) / |d|, Pn = I - t t^T
                for j in range(3):
                    an_j = aw[j] - at * t[j]
                    Pn = (1.0 if i == j else 0.0) - t[i] * t[j]
                    Jd[i, j] -= cfk * (t[i] * an_j + at * Pn) / ell
    if wet != 1.0:
        for i in range(3):
            Qb[i] *= wet
            for j in range(3):
                Jd[i, j] *= wet
                Jv[i, j] *= wet
    spread_add(Q, K, d, Qb, Jd, tangent)
    if not tangent:
        return
    # v_rel = U - (v_i + v_j)/2: both node velocities enter with -1/2
    for i in range(3):
        i1 = (i + 1) % 3
        i2 = (i + 2) % 3
        for j in range(3):
            vF = 0.5 * Jv[i, j]
            vM = (d[i1] * Jv[i2, j] - d[i2] * Jv[i1, j]) / 12.0  # (d~ Jv)[i, j] / 12
            for col in (0, 6):
                C[i, col + j] += 0.5 * vF
                C[3 + i, col + j] += 0.5 * vM
                C[6 + i, col + j] += 0.5 * vF
                C[9 + i, col + j] -= 0.5 * vM


@njit(cache=True)
def hydro_loads(r, v, uw, aw, L, D, cdn, cdt, ca, rho, cur_depths, cur_vel, drag_on):
    """:func:`hydro_body` on every body (wave kinematics ``uw``, ``aw`` (N,3) at the body
    midpoints, node velocities v (N+1,3)). Returns Q (N,12), K (N,12,12) = -dQ/dx and
    C (N,12,12) = -dQ/dv (translational columns only)."""
    nb = L.shape[0]
    Q = np.zeros((nb, 12))
    K = np.zeros((nb, 12, 12))
    C = np.zeros((nb, 12, 12))
    s = LoadScratch(np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty(3),
                    np.empty(3), np.empty((3, 3)), np.empty((3, 3)), np.empty(3))
    d = np.empty(3)
    for k in range(nb):
        for i in range(3):
            d[i] = r[k + 1, i] - r[k, i]
        zmid = 0.5 * (r[k, 2] + r[k + 1, 2])
        hydro_body(d, v[k], v[k + 1], uw[k], aw[k], zmid,
                   wetted_fraction(r[k, 2], r[k + 1, 2]), L[k], D[k], cdn[k], cdt[k], ca[k],
                   rho, cur_depths, cur_vel, 1.0, drag_on, True, s, Q[k], K[k], C[k])
    return Q, K, C


@njit(cache=True, inline="always")
def friction_node(r, v, R, node_D, node_len, z_bed, k_bed, c_bed, mu_ax, mu_lat, v_slip,
                  tangent, Q, K, C):
    """Coulomb friction of the seabed on one node (position r, velocity v (3,), frame R),
    regularised linearly below the slip velocity v_slip, axial (along the node tangent's
    horizontal part) and lateral, on the node's share of the normal reaction: the
    intensity of :func:`seabed_body` times the node's tributary length (lumped, where the
    normal reaction itself is distributed consistently: friction carries no bending).
    Added to Q (6) and, with ``tangent``, K (6x6) = -dQ/dx, C (6x6) = -dQ/dv."""
    if mu_ax <= 0.0 and mu_lat <= 0.0:
        return
    pen = z_bed - r[2]
    if pen <= 0.0:
        return
    pe, dpe, ramp = contact_law(pen)
    kk = k_bed * node_D * node_len
    cc = c_bed * node_D * node_len
    Fn = kk * pe - cc * ramp * v[2]
    if Fn <= 0.0:
        return
    dFn_dpen = kk * dpe - cc * v[2] * ramp_slope(pen)
    tx, ty = R[0, 0], R[1, 0]
    nt = np.sqrt(tx * tx + ty * ty)
    if nt < 1e-9:
        return
    tx /= nt
    ty /= nt
    for which in range(2):
        if which == 0:
            ex, ey, mu = tx, ty, mu_ax
        else:
            ex, ey, mu = -ty, tx, mu_lat
        if mu <= 0.0:
            continue
        ve = v[0] * ex + v[1] * ey
        slip = ve / v_slip if abs(ve) < v_slip else np.sign(ve)
        Q[0] -= mu * Fn * slip * ex
        Q[1] -= mu * Fn * slip * ey
        if not tangent:
            continue
        # the friction force follows the normal force (dFn/dz = -dFn/dpen); its
        # dependence on the node's heading is left out of the tangent
        K[0, 2] -= mu * slip * dFn_dpen * ex
        K[1, 2] -= mu * slip * dFn_dpen * ey
        C[0, 2] -= mu * slip * (cc * ramp) * ex
        C[1, 2] -= mu * slip * (cc * ramp) * ey
        if abs(ve) < v_slip:
            g = mu * Fn / v_slip
            C[0, 0] += g * ex * ex
            C[0, 1] += g * ex * ey
            C[1, 0] += g * ey * ex
            C[1, 1] += g * ey * ey


@njit(cache=True)
def seabed_friction(r, v, R, node_D, node_len, z_bed, k_bed, c_bed, mu_ax, mu_lat, v_slip):
    """:func:`friction_node` on every node. Returns Q (N+1,6), K (N+1,6,6) = -dQ/dx,
    C (N+1,6,6) = -dQ/dv."""
    nn = r.shape[0]
    Q = np.zeros((nn, 6))
    K = np.zeros((nn, 6, 6))
    C = np.zeros((nn, 6, 6))
    for i in range(nn):
        friction_node(r[i], v[i], R[i], node_D[i], node_len[i], z_bed, k_bed, c_bed, mu_ax,
                      mu_lat, v_slip, True, Q[i], K[i], C[i])
    return Q, K, C
