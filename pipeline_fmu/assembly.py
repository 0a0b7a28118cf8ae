"""The line's equations at one state, assembled in one compiled pass into a preallocated
workspace: the residual and, on request, the iteration matrix c_K K + c_C C + c_M M that
the statics and the time step hand to the Riccati solver.

    M(q) qdd + Q_v(q, qd) + C_s qd + g(q) = Q_ext(q, qd, t)

per body (12 coordinates: nodes k, k+1) and per node (6). The same function serves the
statics (``static=True``: internal forces, weight and steady current drag times the load
factor, the seabed's normal spring, point loads, tensioner, flexjoint) and the dynamics
(inertia with the quadratic velocity terms, Morison drag on the relative velocity,
Froude-Krylov and added-mass inertia in waves, the seabed spring-damper with friction,
Rayleigh damping a M + b B^T K_e B on the elastic rates). One pass over the bodies calls
each kernel of :mod:`.body`, :mod:`.inertia` and :mod:`.loads` once per body and adds its
contribution straight into that body's 12x12 block; nothing is allocated.

Sign convention: ``Fb`` (N,12) is the body residual (inertia + internal + damping -
loads), ``Fn`` (N+1,6) the node residual (rotary inertia - node loads), ``res`` (N+1,6)
their sum per node (the out-of-balance force; at a supported end the support reaction).
The iteration matrix of a body goes to ``Kb`` (N,12,12) and of a node to ``Sn``
(N+1,6,6); with ``planar`` they are reduced to the 3 in-plane unknowns per node on the fly
into ``Kr`` (N,6,6) and ``Sr`` (N+1,3,3) (:mod:`pipeline_fmu.tmm.planar`).

Everything the kernels need comes as arrays: :class:`LineArrays` (the model), the end
conditions as :class:`EndArrays` with integer type codes, the prescribed end targets of a
step as :class:`Targets`, the outputs in :class:`Workspace`.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from .body import BodyScratch, body_internal, body_scratch
from .inertia import (InertiaScratch, inertia_scratch, node_rotary_inertia,
                      quadratic_velocity_force, reference_gauss_data, reference_mass,
                      rotated_mass, rotated_mass_apply)
from .line import LineModel
from .loads import (LoadScratch, friction_node, hydro_body, line_load_body, load_scratch,
                    seabed_body, wetted_fraction)
from .rotations import jac_inv_coefficients, log_to
from .tmm.planar import reduce_body, reduce_node
from .stretching import STRETCHING_CODES, stretched_kinematics_at
from .waterline import (BAND_BELOW, BAND_IN, WaterlineScratch, band_body_loads,
                        band_body_mass, body_band, near_surface_heights, waterline_scratch)
from .waves import water_kinematics_at

# end type codes (EndArrays.kind)
END_CLAMPED, END_PINNED, END_FLEXJOINT, END_TENSIONER, END_FREE = 0, 1, 2, 3, 4
END_CODES = {"clamped": END_CLAMPED, "pinned": END_PINNED, "flexjoint": END_FLEXJOINT,
             "tensioner": END_TENSIONER, "free": END_FREE}

# LineArrays.par: scalar parameters
P_RHO, P_SEABED_Z, P_K_BED, P_C_BED, P_MU_AX, P_MU_LAT, P_V_SLIP = 0, 1, 2, 3, 4, 5, 6
P_RAY_A, P_RAY_B, P_WAVE_DEPTH, P_CURRENT_SCALE = 7, 8, 9, 10
# the waterline (pipeline_fmu.waterline): the stretching code (pipeline_fmu.stretching) and
# the height below which a body is below the band wherever the surface is [m]
P_STRETCH, P_Z_CUT = 11, 12
N_PAR = 13
# LineArrays.flags (F_WATERLINE: bodies near the surface get their wetted loads)
F_QV, F_DRAG, F_SEABED, F_WAVES, F_WATERLINE = 0, 1, 2, 3, 4
N_FLAGS = 5


class LineArrays(NamedTuple):
    """The discretised line as contiguous arrays (SI, global frame): per body (N,...) and
    per node (N+1,...), plus the scalar parameters ``par`` (P_* indices) and switches
    ``flags`` (F_* indices)."""

    props: np.ndarray  # (N,5) [L, EA, EIy, EIz, GJ]
    mass: np.ndarray  # (N,) kg/m
    added_mass: np.ndarray  # (N,) kg/m, normal
    w_sub: np.ndarray  # (N,) N/m
    D: np.ndarray  # (N,) m
    cdn: np.ndarray
    cdt: np.ndarray
    ca: np.ndarray
    M0: np.ndarray  # (N,12,12) reference mass (with added mass), body frame
    LgT: np.ndarray  # (N,4,12,3) undeformed shapes at the Gauss points
    J_loc: np.ndarray  # (N+1,3) nodal rotary inertia, node frame [kg.m^2]
    node_D: np.ndarray  # (N+1,) m
    node_len: np.ndarray  # (N+1,) m
    point_loads: np.ndarray  # (N+1,6) N, N.m
    cur_depths: np.ndarray  # (m,) m
    cur_vel: np.ndarray  # (m,3) m/s
    wave_amp: np.ndarray  # (c,) m
    wave_omega: np.ndarray  # (c,) rad/s
    wave_k: np.ndarray  # (c,) rad/m
    wave_cos: np.ndarray  # (c,) cos(direction)
    wave_sin: np.ndarray  # (c,)
    wave_phase: np.ndarray  # (c,) rad
    par: np.ndarray  # (N_PAR,) float64
    flags: np.ndarray  # (N_FLAGS,) int64
    w_dry: np.ndarray  # (N,) dry weight m g [N/m]
    buoy: np.ndarray  # (N,) buoyancy of a wet length, w_dry - w_sub [N/m]
    half_band: np.ndarray  # (N,) D/2 [m], the half band of the section wet proportion
    M0_dry: np.ndarray  # (N,12,12) reference mass without added mass, body frame


class EndArrays(NamedTuple):
    """The two end conditions (index 0 = top, node 0; 1 = bottom, node N), see
    :mod:`pipeline_fmu.ends`."""

    kind: np.ndarray  # (2,) int64 END_* code
    fix: np.ndarray  # (2,6) bool prescribed local components
    basis: np.ndarray  # (2,6,6) local basis (columns), static
    stiffness: np.ndarray  # (2,) flexjoint [N.m/rad]
    tension: np.ndarray  # (2,) tensioner [N] (scene value)
    axis: np.ndarray  # (2,3) unit, into the line (0 where none)
    axis_local: np.ndarray  # (2,3) the axis in the end's orientation frame
    orientation: np.ndarray  # (2,3,3) target orientation (identity where none)


class Targets(NamedTuple):
    """The prescribed motion of both ends at the end of a step (or the static targets),
    global frame."""

    active: np.ndarray  # (2,) bool: the end has a target
    pos: np.ndarray  # (2,3) m
    R: np.ndarray  # (2,3,3)
    has_R: np.ndarray  # (2,) bool: R is prescribed (ends that fix their rotation; a
    #                    pinned end's twist, the rotation about its own axis)
    vel: np.ndarray  # (2,6) [v, w]
    R_rel: np.ndarray  # (2,3,3) vessel attitude relative to the start (turns a tensioner)
    tension: np.ndarray  # (2,) tensioner force in use [N]
    spring_R: np.ndarray  # (2,3,3) orientation at which a flexjoint spring is relaxed


class AssemblyScratch(NamedTuple):
    body: BodyScratch
    inertia: InertiaScratch
    loads: LoadScratch
    Kt: np.ndarray  # (12,12) internal tangent
    K: np.ndarray  # (12,12) load stiffness
    C: np.ndarray  # (12,12) damping
    M: np.ndarray  # (12,12) mass
    Keff: np.ndarray  # (12,12)
    Q: np.ndarray  # (12,) distributed loads
    Qv: np.ndarray  # (12,)
    qd: np.ndarray  # (12,)
    qdd: np.ndarray  # (12,)
    y: np.ndarray  # (12,)
    uw: np.ndarray  # (3,) water velocity at the midpoint
    aw: np.ndarray  # (3,)
    Kn: np.ndarray  # (6,6)
    Cn: np.ndarray  # (6,6)
    Mn: np.ndarray  # (6,6)
    Sn: np.ndarray  # (6,6)
    Qf: np.ndarray  # (6,)
    J: np.ndarray  # (3,3)
    gyro: np.ndarray  # (3,)
    psi: np.ndarray  # (3,)
    R3: np.ndarray  # (3,3)
    rr: np.ndarray  # (6,) reduced right-hand side (discarded)


class Workspace(NamedTuple):
    """What :func:`assemble` writes (allocated once per line, :func:`workspace`)."""

    Fb: np.ndarray  # (N,12) body residual
    g: np.ndarray  # (N,12) internal forces
    Fn: np.ndarray  # (N+1,6) node residual
    res: np.ndarray  # (N+1,6) residual per node
    Kb: np.ndarray  # (N,12,12) body iteration matrices
    Sn: np.ndarray  # (N+1,6,6) node iteration matrices
    Kr: np.ndarray  # (N,6,6) planar reduction of Kb
    Sr: np.ndarray  # (N+1,3,3) planar reduction of Sn
    s: AssemblyScratch
    wl: WaterlineScratch


def assembly_scratch() -> AssemblyScratch:
    z = np.zeros
    return AssemblyScratch(body_scratch(), inertia_scratch(), load_scratch(), z((12, 12)),
                           z((12, 12)), z((12, 12)), z((12, 12)), z((12, 12)), z(12), z(12),
                           z(12), z(12), z(12), z(3), z(3), z((6, 6)), z((6, 6)), z((6, 6)),
                           z((6, 6)), z(6), z((3, 3)), z(3), z(3), z((3, 3)), z(6))


def workspace(n_bodies: int) -> Workspace:
    nb, nn = int(n_bodies), int(n_bodies) + 1
    z = np.zeros
    return Workspace(z((nb, 12)), z((nb, 12)), z((nn, 6)), z((nn, 6)), z((nb, 12, 12)),
                     z((nn, 6, 6)), z((nb, 6, 6)), z((nn, 3, 3)), assembly_scratch(),
                     waterline_scratch(nb))


# ----------------------------------------------------------------------------------------
# set-up (Python)
# ----------------------------------------------------------------------------------------

def added_mass(model: LineModel) -> np.ndarray:
    """Normal added mass per length Ca rho pi D^2 / 4 [kg/m] per body."""
    return model.ca * model.rho * np.pi * model.diameter**2 / 4.0


def rotary_inertia(model: LineModel) -> np.ndarray:
    """Lumped nodal rotary inertia (N+1,3) in the node frame [kg.m^2]: thin-wall tube,
    polar m D^2/4 and transverse m D^2/8 per unit length, half a body to each node."""
    per = np.stack([model.mass * model.diameter**2 / 4.0,
                    model.mass * model.diameter**2 / 8.0,
                    model.mass * model.diameter**2 / 8.0], axis=1) * model.L[:, None] * 0.5
    J = np.zeros((model.n_bodies + 1, 3))
    J[:-1] += per
    J[1:] += per
    return J


def line_arrays(model: LineModel, quadratic_velocity_terms: bool = True, drag: bool = True,
                rayleigh_mass: float = 0.0, rayleigh_stiffness: float = 0.0,
                slip_velocity: float = 0.01, waves=None, inertia: bool = True,
                waterline: bool | None = None) -> LineArrays:
    """The model as :class:`LineArrays` (``waves``: a :class:`pipeline_fmu.waves.WaveField`
    or None for still water; ``inertia=False`` leaves the mass arrays empty, for statics).
    ``waterline``: whether bodies near the water surface get their wetted loads
    (:mod:`pipeline_fmu.waterline`); None = the scene's ``environment.partial_submergence``
    (off wherever there is no buoyancy, e.g. in air)."""
    c = lambda a: np.ascontiguousarray(np.asarray(a, dtype=np.float64))  # noqa: E731
    ma = added_mass(model)
    env = model.scene.environment
    w_dry = model.mass * env.gravity
    buoy = w_dry - model.w_sub
    if waterline is None:
        waterline = bool(env.partial_submergence)
    waterline = bool(waterline) and bool(np.any(buoy != 0.0))
    if inertia:
        M0 = np.stack([reference_mass(float(L), float(mk), float(a))
                       for L, mk, a in zip(model.L, model.mass, ma)])
        LgT = np.stack([reference_gauss_data(float(L))[1] for L in model.L])
    else:
        M0, LgT = np.zeros((0, 12, 12)), np.zeros((0, 4, 12, 3))
    if inertia and waterline:
        M0_dry = np.stack([reference_mass(float(L), float(mk), 0.0)
                           for L, mk in zip(model.L, model.mass)])
    else:
        M0_dry = np.zeros((0, 12, 12))
    depths, cvel = model.current_profile
    sb = env.seabed
    par = np.zeros(N_PAR)
    par[P_RHO] = model.rho
    par[P_SEABED_Z] = model.seabed_z
    if sb is not None:
        par[P_K_BED], par[P_C_BED] = sb.stiffness, sb.damping
        par[P_MU_AX], par[P_MU_LAT] = sb.friction_axial, sb.friction_lateral
    par[P_V_SLIP] = slip_velocity
    par[P_RAY_A], par[P_RAY_B] = rayleigh_mass, rayleigh_stiffness
    par[P_CURRENT_SCALE] = 1.0
    flags = np.zeros(N_FLAGS, np.int64)
    flags[F_QV] = int(bool(quadratic_velocity_terms))
    flags[F_DRAG] = int(bool(drag))
    flags[F_SEABED] = int(sb is not None)
    if waves is not None and waves.n_components > 0:
        flags[F_WAVES] = 1
        par[P_WAVE_DEPTH] = waves.depth
        wa = (c(waves.amplitude), c(waves.omega), c(waves.k), c(np.cos(waves.direction)),
              c(np.sin(waves.direction)), c(waves.phase))
    else:
        par[P_WAVE_DEPTH] = np.inf
        wa = tuple(np.zeros(0) for _ in range(6))
    flags[F_WATERLINE] = int(waterline)
    half_band = 0.5 * np.asarray(model.diameter, dtype=float)
    wv = model.scene.waves
    par[P_STRETCH] = STRETCHING_CODES[wv.stretching] if wv is not None else 0
    par[P_Z_CUT] = -(float(np.sum(np.abs(wa[0]))) + float(np.max(half_band, initial=0.0)))
    return LineArrays(
        props=c(model.props), mass=c(model.mass), added_mass=c(ma), w_sub=c(model.w_sub),
        D=c(model.diameter), cdn=c(model.cdn), cdt=c(model.cdt), ca=c(model.ca), M0=c(M0),
        LgT=c(LgT), J_loc=c(rotary_inertia(model)), node_D=c(model.node_diameter),
        node_len=c(model.node_length), point_loads=c(model.point_loads), cur_depths=c(depths),
        cur_vel=c(np.reshape(cvel, (-1, 3))), wave_amp=wa[0], wave_omega=wa[1], wave_k=wa[2],
        wave_cos=wa[3], wave_sin=wa[4], wave_phase=wa[5], par=par, flags=flags,
        w_dry=c(w_dry), buoy=c(buoy), half_band=c(half_band), M0_dry=c(M0_dry))


def end_arrays(model: LineModel) -> EndArrays:
    ends = (model.top, model.bottom)
    kind = np.array([END_CODES[e.type] for e in ends], np.int64)
    fix = np.ascontiguousarray(np.stack([np.asarray(e.prescribed, bool) for e in ends]))
    basis = np.ascontiguousarray(np.stack([e.basis for e in ends]).astype(np.float64))
    orient = np.stack([np.eye(3) if e.orientation is None else e.orientation for e in ends])
    axis = np.stack([np.zeros(3) if e.axis is None else e.axis for e in ends])
    axis_local = np.einsum("kji,kj->ki", orient, axis)
    return EndArrays(kind=kind, fix=fix, basis=basis,
                     stiffness=np.array([e.stiffness for e in ends], float),
                     tension=np.array([e.tension for e in ends], float),
                     axis=np.ascontiguousarray(axis, dtype=np.float64),
                     axis_local=np.ascontiguousarray(axis_local),
                     orientation=np.ascontiguousarray(orient, dtype=np.float64))


def targets(ends: EndArrays) -> Targets:
    """Targets that hold nothing (fill them with :func:`set_target`)."""
    eye = np.repeat(np.eye(3)[None], 2, axis=0)
    return Targets(active=np.zeros(2, np.bool_), pos=np.zeros((2, 3)), R=eye.copy(),
                   has_R=np.zeros(2, np.bool_), vel=np.zeros((2, 6)), R_rel=eye.copy(),
                   tension=ends.tension.copy(), spring_R=ends.orientation.copy())


def set_target(tg: Targets, ends: EndArrays, e: int, position, R, velocity, angular_velocity,
               R_rel) -> None:
    """Give end ``e`` (0 top, 1 bottom) a target pose at the end of the step: position [m],
    orientation R (or None: rotation not driven), velocity [m/s], angular velocity [rad/s]
    and the vessel attitude R_rel relative to the start (identity for the bottom), which
    turns a tensioner's axis and a flexjoint's housing (the spring's relaxed orientation
    R_rel R_static, :meth:`pipeline_fmu.ends.EndCondition.rest_orientation`)."""
    tg.active[e] = True
    tg.pos[e] = position
    fixes_rotation = bool(ends.fix[e, 3:].all()) or ends.kind[e] == END_PINNED
    tg.has_R[e] = R is not None and fixes_rotation
    if R is not None:
        tg.R[e] = R
    tg.vel[e, :3] = velocity
    tg.vel[e, 3:] = angular_velocity
    tg.R_rel[e] = np.eye(3) if R_rel is None else R_rel
    # a flexjoint's housing turns with the vessel: its spring is relaxed at R_rel R_static
    tg.spring_R[e] = tg.R_rel[e] @ ends.orientation[e]


# ----------------------------------------------------------------------------------------
# ends (compiled)
# ----------------------------------------------------------------------------------------

@njit(cache=True)
def end_basis_to(ends, tg, e, R_node, E) -> None:
    """The local basis of end ``e`` at its node's orientation (a pinned end: its rotation
    directions are the node frame's; a tensioner turns with the vessel, tg.R_rel) into E
    (6,6)."""
    kind = ends.kind[e]
    if kind == END_PINNED:
        for i in range(6):
            for j in range(6):
                E[i, j] = 1.0 if i == j else 0.0
        for i in range(3):
            for j in range(3):
                E[3 + i, 3 + j] = R_node[i, j]
        return
    B = ends.basis[e]
    if kind == END_TENSIONER and tg.active[e]:
        Rr = tg.R_rel[e]
        for i in range(6):
            for j in range(6):
                E[i, j] = 0.0
        for b in range(2):
            for i in range(3):
                for j in range(3):
                    E[3 * b + i, 3 * b + j] = (Rr[i, 0] * B[3 * b, 3 * b + j]
                                               + Rr[i, 1] * B[3 * b + 1, 3 * b + j]
                                               + Rr[i, 2] * B[3 * b + 2, 3 * b + j])
        return
    for i in range(6):
        for j in range(6):
            E[i, j] = B[i, j]


@njit(cache=True)
def end_steps_to(ends, tg, e, r_node, R_node, E, M3, dx, out) -> None:
    """Prescribed local components (in basis E) of the remaining move of end ``e`` to its
    target into out (6,); zero without a target. M3 (3,3), dx (6,) scratch.

    A pinned end's prescribed twist (local component 3, about its own axis) is that of
    the target orientation, the support's (turned with the vessel at the top), not "no
    increment from the current iterate": Newton starts from the predictor, which turns
    the end with its last angular velocity, so a zero increment would let the end keep
    spinning about its axis at any rate it once had (a rigid spin no stiffness resists:
    under 30 min of irregular barge motion through the FMU it grew to 1.7 rad/s and the
    Newton iteration failed; found by the FMU soak, examples/fmu_soak.py)."""
    if not tg.active[e]:
        for i in range(6):
            out[i] = 0.0
        return
    for i in range(3):
        dx[i] = tg.pos[e, i] - r_node[i]
    if tg.has_R[e]:
        Rt = tg.R[e]
        for i in range(3):
            for j in range(3):
                M3[i, j] = Rt[i, 0] * R_node[j, 0] + Rt[i, 1] * R_node[j, 1] \
                    + Rt[i, 2] * R_node[j, 2]
        log_to(M3, dx[3:])
    else:
        dx[3] = dx[4] = dx[5] = 0.0
    for c in range(6):
        acc = 0.0
        for i in range(6):
            acc += E[i, c] * dx[i]
        out[c] = acc


@njit(cache=True)
def flexjoint_moments_to(ends, tg, R, M3, psi, out) -> None:
    """The spring moment -k psi [N.m, global] of each flexjoint end on its node into out
    (2,3) (0 at other ends), psi = log(R_node spring_R^T) (:meth:`EndCondition.spring`).
    M3 (3,3), psi (3,) scratch."""
    n = R.shape[0]
    for e in range(2):
        for i in range(3):
            out[e, i] = 0.0
        if ends.kind[e] != END_FLEXJOINT:
            continue
        k = 0 if e == 0 else n - 1
        Rs = tg.spring_R[e]
        for i in range(3):
            for j in range(3):
                M3[i, j] = R[k, i, 0] * Rs[j, 0] + R[k, i, 1] * Rs[j, 1] + R[k, i, 2] * Rs[j, 2]
        log_to(M3, psi)
        for i in range(3):
            out[e, i] = -ends.stiffness[e] * psi[i]


# ----------------------------------------------------------------------------------------
# the assembly (compiled)
# ----------------------------------------------------------------------------------------

# assemble's mode (int64 array) and coefficients (float64 array)
M_TANGENT, M_STATIC, M_PLANAR = 0, 1, 2
C_K, C_C, C_M, C_SCALE, C_TSCALE = 0, 1, 2, 3, 4


def mode_array(tangent: bool, static: bool = False, planar: bool = False) -> np.ndarray:
    return np.array([int(tangent), int(static), int(planar)], np.int64)


def coefficient_array(cK: float = 1.0, cC: float = 0.0, cM: float = 0.0, scale: float = 1.0,
                      tscale: float = 1.0) -> np.ndarray:
    return np.array([cK, cC, cM, scale, tscale], np.float64)


@njit(cache=True)
def assemble(la, ends, tg, r, R, vel, acc, t, mode, coef, w_sub, T, ws) -> None:
    """Evaluate the equations at positions r (N+1,3), orientations R (N+1,3,3), velocities
    vel and accelerations acc (N+1,6: [linear; angular], global) at time t [s] into ``ws``
    (Fb, g, Fn, res; with mode[M_TANGENT] also the iteration matrices cK K + cC C + cM M
    (coef[C_K], coef[C_C], coef[C_M]) into Kb/Sn, or their planar reduction with basis T
    (6,3) into Kr/Sr when mode[M_PLANAR]).

    mode[M_STATIC]: the static equations (velocities and accelerations ignored): the
    weight per length ``w_sub`` (N,), current drag and point loads times coef[C_SCALE],
    the tensioner's force times coef[C_TSCALE]; the seabed's normal spring unscaled.
    Dynamic: the weight per length of the model, the tensioner force tg.tension. The
    switches and coefficients are arrays so that every caller compiles the same
    specialisation (numba compiles one per literal constant)."""
    tangent = mode[M_TANGENT] != 0
    static = mode[M_STATIC] != 0
    planar = mode[M_PLANAR] != 0
    cK = coef[C_K]
    cC = coef[C_C]
    cM = coef[C_M]
    scale = coef[C_SCALE]
    tscale = coef[C_TSCALE]
    nb = la.props.shape[0]
    nn = nb + 1
    par = la.par
    s = ws.s
    rho = par[P_RHO]
    z_bed = par[P_SEABED_Z]
    k_bed = par[P_K_BED]
    c_bed = 0.0 if static else par[P_C_BED]
    has_seabed = la.flags[F_SEABED] != 0
    qv = la.flags[F_QV] != 0
    drag_on = la.flags[F_DRAG] != 0
    has_waves = la.flags[F_WAVES] != 0 and not static
    ray_a = 0.0 if static else par[P_RAY_A]
    ray_b = 0.0 if static else par[P_RAY_B]
    cur_scale = par[P_CURRENT_SCALE]
    Kt = s.Kt
    K = s.K
    C = s.C
    M = s.M
    Keff = s.Keff
    Q = s.Q
    qd = s.qd
    qdd = s.qdd
    y = s.y
    d = s.body.d
    # the waterline: bodies below the band take the submerged path (the code as it was
    # before the waterline, bit for bit); the others pipeline_fmu.waterline's wetted loads
    wl_on = la.flags[F_WATERLINE] != 0
    wl = ws.wl
    z_cut = par[P_Z_CUT]
    stretch = int(par[P_STRETCH])
    if wl_on:
        near_surface_heights(r, t, z_cut, not has_waves, la.wave_amp, la.wave_omega,
                             la.wave_k, la.wave_cos, la.wave_sin, la.wave_phase, wl.h, wl.gh)
    for k in range(nb):
        ri = r[k]
        rj = r[k + 1]
        Ri = R[k]
        Rj = R[k + 1]
        p = la.props[k]
        L = p[0]
        Fb = ws.Fb[k]
        gk = ws.g[k]
        for i in range(12):
            Q[i] = 0.0
        if tangent:
            for i in range(12):
                for j in range(12):
                    K[i, j] = 0.0
                    C[i, j] = 0.0
        body_internal(ri, Ri, rj, Rj, L, p[1], p[2], p[3], p[4], tangent, ray_b > 0.0,
                      s.body, gk, Kt)
        zmid = 0.5 * (ri[2] + rj[2])
        band = BAND_BELOW
        if wl_on:
            band = body_band(ri[2], rj[2], wl.h[k], wl.h[k + 1], la.half_band[k], z_cut)
        if static:
            if band == BAND_BELOW:
                line_load_body(d, zmid, w_sub[k], L, la.D[k], la.cdn[k], la.cdt[k], rho,
                               la.cur_depths, la.cur_vel, scale, tangent, s.loads, Q, K)
            else:
                # w_sub is the weight of a wet length on the load path: dry = w_sub + buoy
                band_body_loads(True, band, d, ri, vel[0], vel[0], t, L, w_sub[k] + la.buoy[k],
                                la.buoy[k], la.half_band[k], la.D[k], la.cdn[k], la.cdt[k],
                                la.ca[k], rho, la.cur_depths, la.cur_vel, 1.0, drag_on, False,
                                la.wave_amp, la.wave_omega, la.wave_k, la.wave_cos,
                                la.wave_sin, la.wave_phase, par[P_WAVE_DEPTH], stretch,
                                wl.h[k], wl.h[k + 1], wl.gh[k], wl.gh[k + 1], scale, tangent,
                                s.loads, wl, Q, K, C)
            if has_seabed:
                seabed_body(ri[2], rj[2], 0.0, 0.0, d, L, la.D[k], z_bed, k_bed, 0.0,
                            tangent, Q, K, C)
            for i in range(12):
                Fb[i] = gk[i] - Q[i]
            if tangent:
                for i in range(12):
                    for j in range(12):
                        Keff[i, j] = cK * (Kt[i, j] + K[i, j])
        else:
            vi = vel[k]
            vj = vel[k + 1]
            for i in range(6):
                qd[i] = vi[i]
                qd[6 + i] = vj[i]
                qdd[i] = acc[k, i]
                qdd[6 + i] = acc[k + 1, i]
            ma_k = la.added_mass[k]
            if band == BAND_BELOW:
                line_load_body(d, zmid, la.w_sub[k], L, la.D[k], la.cdn[k], la.cdt[k], 0.0,
                               la.cur_depths, la.cur_vel, 1.0, tangent, s.loads, Q, K)
                if has_waves:
                    if stretch == 0:
                        water_kinematics_at(0.5 * (ri[0] + rj[0]), 0.5 * (ri[1] + rj[1]), zmid,
                                            t, la.wave_amp, la.wave_omega, la.wave_k,
                                            la.wave_cos, la.wave_sin, la.wave_phase,
                                            par[P_WAVE_DEPTH], s.uw, s.aw)
                    else:
                        stretched_kinematics_at(0.5 * (ri[0] + rj[0]), 0.5 * (ri[1] + rj[1]),
                                                zmid, t, la.wave_amp, la.wave_omega, la.wave_k,
                                                la.wave_cos, la.wave_sin, la.wave_phase,
                                                par[P_WAVE_DEPTH], stretch, s.uw, s.aw)
                else:
                    for i in range(3):
                        s.uw[i] = 0.0
                        s.aw[i] = 0.0
                # with the waterline on, a body below the band is wholly wet (also under a
                # crest, above z = 0); without it, the midpoint switch of the old model
                # under a crest the current above z = 0 is the surface value (the
                # profile starts at z = 0), as in the band (waterline.band_body_loads)
                wet = 1.0 if wl_on else wetted_fraction(ri[2], rj[2])
                zc = min(zmid, 0.0) if wl_on else zmid
                hydro_body(d, vi, vj, s.uw, s.aw, zc, wet, L,
                           la.D[k], la.cdn[k], la.cdt[k], la.ca[k], rho, la.cur_depths,
                           la.cur_vel, cur_scale, drag_on, tangent, s.loads, Q, K, C)
                M0k = la.M0[k]
            else:
                fw, _ = band_body_loads(False, band, d, ri, vi, vj, t, L, la.w_dry[k],
                                        la.buoy[k], la.half_band[k], la.D[k], la.cdn[k],
                                        la.cdt[k], la.ca[k], rho, la.cur_depths, la.cur_vel,
                                        cur_scale, drag_on, has_waves, la.wave_amp,
                                        la.wave_omega, la.wave_k, la.wave_cos, la.wave_sin,
                                        la.wave_phase, par[P_WAVE_DEPTH], stretch, wl.h[k],
                                        wl.h[k + 1], wl.gh[k], wl.gh[k + 1], 1.0, tangent,
                                        s.loads, wl, Q, K, C)
                if band == BAND_IN:
                    fw = band_body_mass(L, la.M0_dry[k], ma_k, wl.h[k], wl.h[k + 1],
                                        la.half_band[k], wl)
                    M0k = wl.Mw
                else:
                    M0k = la.M0_dry[k]
                ma_k = ma_k * fw
            if has_seabed:
                seabed_body(ri[2], rj[2], vi[2], vj[2], d, L, la.D[k], z_bed, k_bed, c_bed,
                            tangent, Q, K, C)
            # inertia: M qdd + Q_v (M also for the Rayleigh mass damping)
            if qv:
                quadratic_velocity_force(ri, Ri, rj, Rj, vi[:3], vi[3:], vj[:3], vj[3:], L,
                                         la.mass[k], ma_k, la.LgT[k], s.inertia, s.Qv)
            else:
                for i in range(12):
                    s.Qv[i] = 0.0
            if tangent:
                rotated_mass(M0k, Ri, M)
                for i in range(12):
                    a_i = 0.0
                    for j in range(12):
                        a_i += M[i, j] * qdd[j]
                    y[i] = a_i
            else:
                rotated_mass_apply(M0k, Ri, qdd, y, s.inertia)
            for i in range(12):
                Fb[i] = s.Qv[i] + gk[i] - Q[i] + y[i]
            if ray_a > 0.0:
                rotated_mass_apply(M0k, Ri, qd, y, s.inertia)
                for i in range(12):
                    Fb[i] += ray_a * y[i]
                if tangent:
                    for i in range(12):
                        for j in range(12):
                            C[i, j] += ray_a * M[i, j]
            if ray_b > 0.0:
                _rayleigh_stiffness_add(s.body.B, L, p[1], p[2], p[3], p[4], ray_b, qd,
                                        tangent, s.body.HB, y, Fb, C)
            if tangent:
                for i in range(12):
                    for j in range(12):
                        Keff[i, j] = (cK * (Kt[i, j] + K[i, j]) + cC * C[i, j]
                                      + cM * M[i, j])
        if tangent:
            if planar:
                reduce_body(Keff, Fb, T, ws.Kr[k], s.rr)
            else:
                Kb = ws.Kb[k]
                for i in range(12):
                    for j in range(12):
                        Kb[i, j] = Keff[i, j]

    # nodes: rotary inertia, friction, point loads, tensioner, flexjoint
    Kn = s.Kn
    Cn = s.Cn
    Mn = s.Mn
    Sn = s.Sn
    for k in range(nn):
        Fn = ws.Fn[k]
        if tangent:
            for i in range(6):
                for j in range(6):
                    Kn[i, j] = 0.0
                    Cn[i, j] = 0.0
                    Mn[i, j] = 0.0
        if static:
            for i in range(6):
                Fn[i] = -scale * la.point_loads[k, i]
        else:
            node_rotary_inertia(R[k], vel[k, 3:], la.J_loc[k], qv, s.J, s.gyro)
            for i in range(3):
                Fn[i] = 0.0
                Fn[3 + i] = (s.J[i, 0] * acc[k, 3] + s.J[i, 1] * acc[k, 4]
                             + s.J[i, 2] * acc[k, 5] + s.gyro[i])
            if tangent:
                for i in range(3):
                    for j in range(3):
                        Mn[3 + i, 3 + j] = s.J[i, j]
            if has_seabed:
                for i in range(6):
                    s.Qf[i] = 0.0
                friction_node(r[k], vel[k], R[k], la.node_D[k], la.node_len[k], z_bed, k_bed,
                              c_bed, par[P_MU_AX], par[P_MU_LAT], par[P_V_SLIP], tangent,
                              s.Qf, Kn, Cn)
                for i in range(6):
                    Fn[i] -= s.Qf[i]
            for i in range(6):
                Fn[i] -= la.point_loads[k, i]
        if k == 0 or k == nn - 1:
            e = 0 if k == 0 else 1
            kind = ends.kind[e]
            if kind == END_TENSIONER:
                if static:
                    for i in range(3):
                        Fn[i] -= tscale * (-ends.tension[e] * ends.axis[e, i])
                else:
                    # the tensioner axis turns with the end node (the vessel turns it)
                    al = ends.axis_local[e]
                    Tn = tg.tension[e]
                    for i in range(3):
                        ax = R[k, i, 0] * al[0] + R[k, i, 1] * al[1] + R[k, i, 2] * al[2]
                        Fn[i] -= -Tn * ax
            elif kind == END_FLEXJOINT:
                Rs = tg.spring_R[e]
                for i in range(3):
                    for j in range(3):
                        s.R3[i, j] = (R[k, i, 0] * Rs[j, 0] + R[k, i, 1] * Rs[j, 1]
                                      + R[k, i, 2] * Rs[j, 2])
                psi = s.psi
                log_to(s.R3, psi)
                ks = ends.stiffness[e]
                for i in range(3):
                    Fn[3 + i] += ks * psi[i]  # minus the spring moment -k psi
                if tangent:
                    pp = psi[0] * psi[0] + psi[1] * psi[1] + psi[2] * psi[2]
                    a, _ = jac_inv_coefficients(np.sqrt(pp))
                    # k J^-1(psi) = k (I - psi~/2 + a psi~^2)
                    for i in range(3):
                        for j in range(3):
                            Kn[3 + i, 3 + j] += ks * ((1.0 if i == j else 0.0)
                                                      + a * (psi[i] * psi[j]
                                                             - (pp if i == j else 0.0)))
                    Kn[3, 4] += ks * 0.5 * psi[2]
                    Kn[3, 5] -= ks * 0.5 * psi[1]
                    Kn[4, 3] -= ks * 0.5 * psi[2]
                    Kn[4, 5] += ks * 0.5 * psi[0]
                    Kn[5, 3] += ks * 0.5 * psi[1]
                    Kn[5, 4] -= ks * 0.5 * psi[0]
        if tangent:
            for i in range(6):
                for j in range(6):
                    Sn[i, j] = cK * Kn[i, j] + cC * Cn[i, j] + cM * Mn[i, j]
            if planar:
                reduce_node(Sn, Fn, T, ws.Sr[k], s.rr)
            else:
                for i in range(6):
                    for j in range(6):
                        ws.Sn[k, i, j] = Sn[i, j]
    # the out-of-balance force per node
    for k in range(nn):
        for i in range(6):
            acc_i = ws.Fn[k, i]
            if k < nb:
                acc_i += ws.Fb[k, i]
            if k > 0:
                acc_i += ws.Fb[k - 1, 6 + i]
            ws.res[k, i] = acc_i


@njit(cache=True)
def _rayleigh_stiffness_add(B, L, EA, EIy, EIz, GJ, b, qd, tangent, KB, y, Fb, C) -> None:
    """Rayleigh stiffness damping of one body: Fb += b B^T K_e B qd and, with ``tangent``,
    C += b B^T K_e B (K_e: the clamped-free stiffness with EA/L, no bowing; it acts on the
    elastic rates only, so a rigid motion of the line is not damped). KB (6,12) and y (12,)
    scratch."""
    # KB = K_e B row by row (K_e of body.bending_stiffness with K_e[0, 0] = EA / L)
    kz1 = 12.0 * EIz / L**3
    kz2 = -6.0 * EIz / L**2
    kz3 = 4.0 * EIz / L
    ky1 = 12.0 * EIy / L**3
    ky2 = 6.0 * EIy / L**2
    ky3 = 4.0 * EIy / L
    for j in range(12):
        KB[0, j] = EA / L * B[0, j]
        KB[1, j] = kz1 * B[1, j] + kz2 * B[5, j]
        KB[2, j] = ky1 * B[2, j] + ky2 * B[4, j]
        KB[3, j] = GJ / L * B[3, j]
        KB[4, j] = ky2 * B[2, j] + ky3 * B[4, j]
        KB[5, j] = kz2 * B[1, j] + kz3 * B[5, j]
    for i in range(6):
        acc = 0.0
        for j in range(12):
            acc += KB[i, j] * qd[j]
        y[i] = acc
    for i in range(12):
        acc = 0.0
        for k in range(6):
            acc += B[k, i] * y[k]
        Fb[i] += b * acc
    if tangent:
        for k in range(6):
            for i in range(12):
                bk = b * B[k, i]
                if bk != 0.0:
                    for j in range(12):
                        C[i, j] += bk * KB[k, j]
