"""Verification of the transient solver (generalized-alpha and explicit RK4 on the chain).

- energy of a flexible pendulum in vacuum (rho_inf = 1, no damping) over 20 swings;
- observed order of accuracy of generalized-alpha in time;
- the spin-up beam (Simo & Vu-Quoc type) against an independent consistently linearised
  beam model (with centrifugal stiffening), with and without the quadratic velocity terms;
- the riser under regular heave (period of the tension, top force sanity);
- explicit RK4: stable below its step estimate (agrees with generalized-alpha), a clean
  ExplicitInstability above it;
- the classic (non-Riccati) transfer matrix method in the riser's dynamics;
- J-lay: tensioner stroke under a constant and a stepped tensioner force;
- the CLI on bad motion tables.

Run with ``pytest -s`` to see the measured numbers.
"""
from __future__ import annotations

import functools
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from pipeline_fmu.dynamics import energy
from pipeline_fmu.integrators import ExplicitInstability, ExplicitRK4, StepFailure
from pipeline_fmu.motion import TopMotion, TopState, load_motion
from pipeline_fmu.scene import load_scene, scene_from_dict
from pipeline_fmu.simulation import Simulation, simulate
from pipeline_fmu.statics import solve_statics
from pipeline_fmu.tmm import LossOfAccuracyError

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"
HEAVE = ROOT / "examples" / "data" / "heave_2m_10s.csv"
JLAY = MODELS / "jlay_500m.toml"


@functools.lru_cache(maxsize=None)
def riser_scene():
    return load_scene(MODELS / "scr_1000m.toml")


def smooth_motion(duration: float, samples: int, amplitude: float, period: float,
                  axis: int = 0) -> TopMotion:
    """Top end moving along ``axis`` by x(t) = A/4 (1 - cos(w t))^2 (zero velocity and
    acceleration at t = 0, so the static start is consistent), exact velocity column."""
    t = np.linspace(0.0, duration, samples)
    w = 2.0 * math.pi / period
    pos = np.zeros((t.size, 3))
    vel = np.zeros_like(pos)
    pos[:, axis] = amplitude / 4.0 * (1.0 - np.cos(w * t)) ** 2
    vel[:, axis] = amplitude / 2.0 * (1.0 - np.cos(w * t)) * w * np.sin(w * t)
    zero = np.zeros_like(pos)
    return TopMotion(t, pos, zero, vel, zero, source="smooth_motion")


# ---------------------------------------------------------------------------------------
# 4. Energy of a flexible pendulum
# ---------------------------------------------------------------------------------------
PEND_L = 2.0  # m
PEND_M = 1.0  # kg/m
PEND_G = 9.81


def pendulum_dict(gravity: float, top: dict, bottom_position, bodies: int = 10) -> dict:
    return {
        "scene": {"name": "flexible_pendulum"},
        "environment": {"gravity": gravity, "medium": "air"},
        "line": {"sections": [{"length": PEND_L, "EA": 1.0e6, "EI": 10.0, "GJ": 10.0,
                               "mass_per_length": PEND_M, "outer_diameter": 0.02}]},
        "top": top,
        "bottom": {"type": "free", "position": list(bottom_position)},
        "discretisation": {"bodies": bodies},
        "statics": {"start": "straight", "increments": 1},
    }


def test_pendulum_energy_conservation():
    """A 2 m flexible pendulum (EI = 10 N.m^2: its first bending frequency, ~0.45 Hz as a
    cantilever, is of the order of the swing frequency, so it flexes strongly), 10 bodies,
    pinned at the origin, released from rest straight and horizontal along +x, in air
    (no drag, no buoyancy), no structural damping, generalized-alpha with rho_inf = 1.

    Start: the straight horizontal line is the static solution of the same line *clamped*
    horizontally under negligible gravity (the pinned-free line has no static solution
    there: it is a mechanism); that StaticResult is handed to the pinned scene under
    g = 9.81, and the initial accelerations are made consistent (acceleration-level TMM
    of the explicit integrator at the start state), so that generalized-alpha starts
    without an acceleration error.

    Normalised by the potential energy drop of the straight line from horizontal to
    hanging, w L^2 / 2 = 19.62 J. Measured: |E - E0| <= 5.6e-4 of it over ~22 swings with
    dt = 0.005 s. (Observed, not asserted: with dt = 0.01 s this 10-body line's energy
    stays within 6e-4 for ~10 s, then grows (1e-2 at 12 s, 0.4 at 15 s) until Newton
    fails at t = 16 s; with 5 bodies dt = 0.01 s stays within 2.3e-3 over 60 s.
    rho_inf = 1 has no numerical damping of the stiff nodal rotation/axial modes, and
    the trapezoidal-like scheme is not energy-stable on this nonlinear problem at that
    step, a known property of undamped Newmark/generalized-alpha in nonlinear
    elastodynamics.)"""
    clamped = {"type": "clamped", "position": [0.0, 0.0, 0.0], "axis": [1.0, 0.0, 0.0]}
    straight = solve_statics(scene_from_dict(pendulum_dict(1e-9, clamped, (PEND_L, 0, 0))))
    assert straight.converged
    assert np.max(np.abs(straight.positions[:, 1:])) < 1e-8
    scene = scene_from_dict(pendulum_dict(PEND_G, {"type": "pinned", "position": [0, 0, 0]},
                                          (PEND_L, 0.0, 0.0)))
    sim = Simulation(scene, statics=straight, rho_inf=1.0)
    top = TopState(np.zeros(3), np.eye(3), np.zeros(3), np.zeros(3))
    explicit = ExplicitRK4(sim.dyn, sim.solver)
    sim.state.acc = explicit.accelerations(sim.state.cfg, sim.state.vel, 0.0,
                                           sim.top_target(top), None, np.zeros(6), None)
    sim.state.ga_acc = None
    scale = PEND_M * PEND_G * PEND_L ** 2 / 2.0
    e0 = energy(sim.dyn, sim.state)
    dt, duration = 0.005, 56.0
    steps = int(round(duration / dt))
    total = np.empty(steps + 1)
    kinetic = np.empty(steps + 1)
    tip_x = np.empty(steps + 1)
    total[0], kinetic[0], tip_x[0] = e0["total"], e0["kinetic"], sim.positions[-1, 0]
    wall = time.perf_counter()
    for i in range(steps):
        sim.step(i * dt, dt, top)
        e = energy(sim.dyn, sim.state)
        total[i + 1], kinetic[i + 1], tip_x[i + 1] = e["total"], e["kinetic"], \
            sim.positions[-1, 0]
    wall = time.perf_counter() - wall
    dev = (total - total[0]) / scale
    # one swing = one full period: the tip crosses x = 0 going towards -x once per period
    swings = int(np.sum((tip_x[:-1] > 0.0) & (tip_x[1:] <= 0.0)))
    t = dt * np.arange(steps + 1)
    crossings = t[1:][(tip_x[:-1] > 0.0) & (tip_x[1:] <= 0.0)]
    period = float(np.mean(np.diff(crossings))) if crossings.size > 1 else float("nan")
    print(f"\nflexible pendulum: {steps} steps in {wall:.1f} s; {swings} swings, "
          f"period {period:.3f} s; max kinetic energy {kinetic.max() / scale:.3f} of w L^2/2")
    print(f"  E0 = {total[0]:.3e} J, max |E - E0| / (w L^2/2) = {np.abs(dev).max():.2e}, "
          f"final {dev[-1]:+.2e}; per 5 swings: "
          + ", ".join(f"{np.abs(dev[t <= k * 5 * period]).max():.1e}" for k in range(1, 5)))
    assert swings >= 20
    assert kinetic.max() > 0.5 * scale  # the energy really is exchanged
    assert np.abs(dev).max() < 0.005


# ---------------------------------------------------------------------------------------
# 5. Time convergence of generalized-alpha
# ---------------------------------------------------------------------------------------
def test_generalized_alpha_order():
    """The 2 m pendulum line (10 bodies, EI = 10 N.m^2, EA = 1e6 N) hanging from a pinned
    top that moves horizontally by x = A/4 (1 - cos(2 pi t / 2 s))^2, A = 0.2 m (zero
    velocity and acceleration at t = 0, so the static start is consistent), for 3 s;
    rho_inf = 0.8 (the scene default). The motion table is sampled at the finest step, so
    every step ends on a table sample. Error = max over nodes of |r(3 s) - r_ref(3 s)|
    with the reference at dt/16. Measured orders ~1.94 and ~2.11."""
    scene = scene_from_dict(pendulum_dict(PEND_G, {"type": "pinned", "position": [0, 0, 0]},
                                          (0.0, 0.0, -PEND_L)))
    dt, duration = 0.02, 3.0
    motion = smooth_motion(duration, int(round(duration / (dt / 16))) + 1, 0.2, 2.0)
    runs = {k: simulate(scene, motion, duration, dt=dt / k, rho_inf=0.8) for k in (1, 2, 4, 16)}
    ref = runs[16]
    err = {k: float(np.max(np.abs(runs[k].position[-1] - ref.position[-1]))) for k in (1, 2, 4)}
    verr = {k: float(np.max(np.abs(runs[k].velocity[-1] - ref.velocity[-1]))) for k in (1, 2, 4)}
    orders = [math.log2(err[1] / err[2]), math.log2(err[2] / err[4])]
    vorders = [math.log2(verr[1] / verr[2]), math.log2(verr[2] / verr[4])]
    print(f"\ngeneralized-alpha order: tip at 3 s {np.round(ref.position[-1, -1], 5)} m")
    for k in (1, 2, 4):
        print(f"  dt = {dt / k:.4f} s: position error {err[k]:.3e} m, velocity error "
              f"{verr[k]:.3e} m/s")
    print(f"  observed order: positions {orders[0]:.2f}, {orders[1]:.2f}; "
          f"velocities {vorders[0]:.2f}, {vorders[1]:.2f}")
    for p in orders:
        assert 1.7 <= p <= 2.5


# ---------------------------------------------------------------------------------------
# 6. Spin-up beam
# ---------------------------------------------------------------------------------------
SPIN_L, SPIN_EA, SPIN_EI, SPIN_RHOA = 10.0, 2.8e7, 1.4e4, 1.2
SPIN_OMEGA, SPIN_TS = 6.0, 15.0


def spin_angle(t):
    t = np.asarray(t, float)
    c = SPIN_TS / (2.0 * math.pi)
    return np.where(t < SPIN_TS,
                    SPIN_OMEGA / SPIN_TS * (t ** 2 / 2.0 + c ** 2 * (np.cos(t / c) - 1.0)),
                    SPIN_OMEGA * (t - SPIN_TS / 2.0))


def spin_rate(t):
    t = np.asarray(t, float)
    c = SPIN_TS / (2.0 * math.pi)
    return np.where(t < SPIN_TS, SPIN_OMEGA / SPIN_TS * (t - c * np.sin(t / c)), SPIN_OMEGA)


def spin_scene(bodies: int):
    return scene_from_dict({
        "scene": {"name": "spin_up_beam"},
        "environment": {"gravity": 1e-9, "medium": "air"},
        "line": {"sections": [{"length": SPIN_L, "EA": SPIN_EA, "EI": SPIN_EI,
                               "mass_per_length": SPIN_RHOA, "outer_diameter": 0.05}]},
        "top": {"type": "clamped", "position": [0.0, 0.0, 0.0], "axis": [1.0, 0.0, 0.0]},
        "bottom": {"type": "free", "position": [SPIN_L, 0.0, 0.0]},
        "discretisation": {"bodies": bodies},
        "statics": {"start": "straight", "increments": 1},
        "dynamics": {"newton_tolerance": 1e-6},  # absolute [N]: weightless scene
    })


def spin_motion(duration: float) -> TopMotion:
    t = np.linspace(0.0, duration, int(round(duration / 0.01)) + 1)
    zero = np.zeros((t.size, 3))
    att = zero.copy()
    att[:, 2] = spin_angle(t)
    w = zero.copy()
    w[:, 2] = spin_rate(t)
    return TopMotion(t, zero, att, zero, w, source="spin-up")


def spin_run(bodies: int, dt: float, duration: float, qv: bool = True):
    """(time, tip deflection along the rotated y axis, wall time)."""
    res = simulate(spin_scene(bodies), spin_motion(duration), duration, dt=dt,
                   quadratic_velocity_terms=qv)
    psi = spin_angle(res.time)
    tip = res.position[:, -1]
    return res.time, -tip[:, 0] * np.sin(psi) + tip[:, 1] * np.cos(psi), res.wall_time


@functools.lru_cache(maxsize=None)
def spin_reference(stiffening: bool = True, elements: int = 10, modes: int = 6,
                   duration: float = 30.0):
    """Independent reference: the consistently linearised planar beam in the rotating
    frame (Kane, Ryan & Banerjee 1987; the EI-dominated limit of Simo & Vu-Quoc 1986),
        rho A (v_tt - omega^2 v) + EI v'''' - (N v')' = -rho A alpha x,
        N(x) = rho A omega^2 (L^2 - x^2) / 2   (centrifugal tension: dynamic stiffening),
    clamped at x = 0, free tip; Hermite cubic finite elements projected on their lowest
    ``modes`` non-rotating cantilever modes (Galerkin; 6 modes reproduce the full 10-element
    model's peak to 1e-5), scipy solve_ivp (RK45, rtol 1e-10). ``stiffening=False`` drops
    N: the 'linear theory' that diverges once omega exceeds the first bending frequency
    (3.80 rad/s here). Returns (dense solution of the tip v, callable on t)."""
    h = SPIN_L / elements
    n = 2 * (elements + 1)
    gx, gw = np.polynomial.legendre.leggauss(6)
    M, K, G, f = (np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)), np.zeros(n))
    for e in range(elements):
        idx = slice(2 * e, 2 * e + 4)
        for xi, wq in zip(gx, gw):
            s = 0.5 * (xi + 1.0)
            x = (e + s) * h
            wt = 0.5 * wq * h
            N = np.array([1 - 3 * s**2 + 2 * s**3, h * (s - 2 * s**2 + s**3),
                          3 * s**2 - 2 * s**3, h * (s**3 - s**2)])
            dN = np.array([-6 * s + 6 * s**2, h * (1 - 4 * s + 3 * s**2),
                           6 * s - 6 * s**2, h * (3 * s**2 - 2 * s)]) / h
            ddN = np.array([-6 + 12 * s, h * (-4 + 6 * s), 6 - 12 * s, h * (6 * s - 2)]) / h**2
            M[idx, idx] += SPIN_RHOA * np.outer(N, N) * wt
            K[idx, idx] += SPIN_EI * np.outer(ddN, ddN) * wt
            G[idx, idx] += 0.5 * SPIN_RHOA * (SPIN_L**2 - x**2) * np.outer(dN, dN) * wt
            f[idx] += -SPIN_RHOA * x * N * wt
    free = slice(2, n)
    M, K, G, f = M[free, free], K[free, free], G[free, free], f[free]
    _, phi = scipy.linalg.eigh(K, M)
    P = phi[:, :modes]
    M, K, G, f = P.T @ M @ P, P.T @ K @ P, P.T @ G @ P, P.T @ f
    Minv = np.linalg.inv(M)
    tip = P[-2]  # tip displacement in the modal coordinates
    c = SPIN_TS / (2.0 * math.pi)

    def rhs(t, y):
        om = float(spin_rate(t))
        alpha = SPIN_OMEGA / SPIN_TS * (1.0 - math.cos(t / c)) if t < SPIN_TS else 0.0
        A = K + (om * om * G if stiffening else 0.0) - om * om * M
        return np.concatenate([y[modes:], Minv @ (alpha * f - A @ y[:modes])])

    sol = solve_ivp(rhs, (0.0, duration), np.zeros(2 * modes), rtol=1e-10, atol=1e-12,
                    dense_output=True, max_step=0.05)
    return lambda t: tip @ sol.sol(np.asarray(t, float))[:modes]


def reference_tip(t, stiffening=True):
    return spin_reference(stiffening, duration=30.0 if stiffening else SPIN_TS)(t)


def test_spin_up_beam():
    """Cantilever L = 10 m, EA = 2.8e7 N, EI = 1.4e4 N.m^2, rho A = 1.2 kg/m in vacuum,
    clamped at the origin along +x, spun about global z by the Simo & Vu-Quoc law
    (omega_s = 6 rad/s, T_s = 15 s), 8 bodies, dt = 0.02 s, 22.5 s.

    Measured: the tip deflection in the rotating frame dips to -0.5748 m at t = 6.78 s
    and returns to within +-4 mm after T_s; the independent linearised reference with
    centrifugal stiffening gives -0.5744 m at 6.76 s (peak within 0.1 %, whole history
    within 0.5 % of the peak, 2.9 mm); the reference without
    stiffening diverges (tip beyond 1e8 m by T_s) because omega_s exceeds the first
    bending frequency (3.80 rad/s).

    Quadratic velocity terms: dropping them (``quadratic_velocity_terms=False``) changes
    the answer by only 0.44 mm = 0.08 % of the peak in this absolute-coordinate
    formulation (the peak moves from -0.5748 to -0.5750 m).
    This is expected here, not a weakness of the test: the body's acceleration field is
    exact in the node accelerations for a rigid rotation (a_v = 0 when the elastic
    coordinates are constant), and the dynamic stiffening comes from the geometric
    stiffness of the co-rotational elastic forces under the centrifugal tension, not from
    Q_v. Q_v only carries the Coriolis/centrifugal terms of the elastic rates, which are
    small in this manoeuvre. The test asserts that measured small difference."""
    duration = 22.5
    t, defl, wall = spin_run(8, 0.02, duration, qv=True)
    t0, defl0, wall0 = spin_run(8, 0.02, duration, qv=False)
    ref = reference_tip(t)
    ref_lin = reference_tip(np.array([5.0, 7.5, 10.0, SPIN_TS]), stiffening=False)
    peak, peak_ref = defl.min(), ref.min()
    after = t >= SPIN_TS
    diff_ref = np.abs(defl - ref).max()
    diff_qv = np.abs(defl - defl0).max()
    print(f"\nspin-up beam, 8 bodies, dt 0.02 s ({wall:.1f} s / {wall0:.1f} s wall):")
    print(f"  with Q_v:    min {peak:+.4f} m at {t[np.argmin(defl)]:.2f} s; after T_s "
          f"[{defl[after].min():+.4f}, {defl[after].max():+.4f}] m")
    print(f"  without Q_v: min {defl0.min():+.4f} m at {t0[np.argmin(defl0)]:.2f} s; after "
          f"T_s [{defl0[after].min():+.4f}, {defl0[after].max():+.4f}] m")
    print(f"  reference (stiffened, linearised): min {peak_ref:+.4f} m at "
          f"{t[np.argmin(ref)]:.2f} s; after T_s [{ref[after].min():+.4f}, "
          f"{ref[after].max():+.4f}] m")
    print(f"  reference without stiffening at t = 5, 7.5, 10, 15 s: "
          f"{np.array2string(ref_lin, precision=3)} m (diverges)")
    print(f"  max |chain - reference| = {diff_ref * 1e3:.2f} mm ({diff_ref / abs(peak_ref):.2%}"
          f" of the peak); max |with - without Q_v| = {diff_qv * 1e3:.2f} mm "
          f"({diff_qv / abs(peak):.2%} of the peak)")
    assert abs(peak / peak_ref - 1.0) < 0.01
    assert diff_ref < 0.02 * abs(peak_ref)
    assert np.abs(defl[after]).max() < 0.01
    assert np.abs(ref_lin[-1]) > 10.0  # what a model without dynamic stiffening does
    # dropping the quadratic velocity terms: bounded too, and only a small difference
    assert np.abs(defl0).max() < 1.0
    assert diff_qv < 0.01 * abs(peak)


@pytest.mark.slow
def test_spin_up_beam_convergence():
    """Slow (three 30 s runs at dt = 0.01 s, 7-13 s wall each, ~35 s in all; dt = 0.01 s
    because at the default test's 0.02 s the time error of the peak, ~0.2 %, would mask
    the discretisation error): the peak tip deflection against the reference for 4, 8
    and 16 bodies. Measured peak errors 0.36 %, 0.11 %, 0.055 %."""
    errors = []
    print("\nspin-up convergence with bodies (dt 0.01 s):")
    for bodies in (4, 8, 16):
        t, defl, wall = spin_run(bodies, 0.01, 30.0)
        ref = reference_tip(t)
        err = abs(defl.min() / ref.min() - 1.0)
        hist = np.abs(defl - ref).max() / abs(ref.min())
        errors.append(err)
        print(f"  {bodies:2d} bodies: min {defl.min():+.5f} m (reference {ref.min():+.5f}), "
              f"peak error {err:.2e}, max history error {hist:.2e} of the peak, "
              f"{wall:.1f} s wall")
    assert errors[0] > errors[1] > errors[2]
    assert errors[-1] < 0.002


# ---------------------------------------------------------------------------------------
# 7. The riser under the example heave
# ---------------------------------------------------------------------------------------
def test_riser_heave_response():
    """scr_1000m under the 2 m / 10 s heave table, dt = 0.1 s, 40 s. The top tension
    oscillates at the heave period (spectral peak of 10-40 s); the mean vertical top force
    over those three periods equals the static one; its dynamic amplitude is of the order
    of the line's mass times the heave acceleration amplitude A omega^2 (a rough sanity
    bound: between 0.3 and 3 times m L A omega^2). Measured: peak period 9.99 s (bound
    +-0.1 s), mean vertical top force 0.009 % from the static -833.6 kN (bound 0.1 %),
    amplitude 161 kN = 0.86 m L A omega^2."""
    scene = riser_scene()
    motion = load_motion(HEAVE)
    res = simulate(scene, motion, 40.0, dt=0.1)
    for name in ("position", "velocity", "tension", "top_force", "bending_moment"):
        assert np.all(np.isfinite(getattr(res, name))), name
    sel = res.time >= 10.0 - 1e-9
    tension = res.top_tension[sel]
    y = tension - tension.mean()
    pad = 16 * y.size
    spec = np.abs(np.fft.rfft(y * np.hanning(y.size), n=pad))
    freq = np.fft.rfftfreq(pad, 0.1)
    k = int(np.argmax(spec[1:])) + 1
    a, b, c = np.log(spec[k - 1:k + 2])
    f_peak = freq[k] + 0.5 * (a - c) / (a - 2 * b + c) * (freq[1] - freq[0])
    z = res.position[sel, 0, 2]
    up = res.time[sel][1:][(z[:-1] < 0.0) & (z[1:] >= 0.0)]
    fz = res.top_force[:, 2]
    fz_static = fz[0]
    fz_mean = fz[sel].mean()
    amp = 0.5 * (fz[sel].max() - fz[sel].min())
    line_mass = scene.sections[0].mass_per_length * scene.length
    inertia = line_mass * 2.0 * (2.0 * math.pi / 10.0) ** 2
    s = res.summary()
    print(f"\nriser heave: {res.steps} steps in {res.wall_time:.1f} s "
          f"(real-time factor {s['real_time_factor']:.2f}), "
          f"{s['newton_iterations']} Newton iterations")
    print(f"  top tension {s['top_tension_min'] / 1e3:.1f} .. {s['top_tension_max'] / 1e3:.1f} kN "
          f"(static {res.top_tension[0] / 1e3:.1f} kN); spectral peak {f_peak:.4f} Hz "
          f"= period {1 / f_peak:.2f} s; top z up-crossings at {np.round(up, 2)} s")
    print(f"  top force z (pipe on vessel): static {fz_static / 1e3:.1f} kN, mean 10-40 s "
          f"{fz_mean / 1e3:.1f} kN, amplitude {amp / 1e3:.1f} kN = {amp / inertia:.2f} x "
          f"m L A omega^2 ({inertia / 1e3:.1f} kN)")
    assert abs(1.0 / f_peak - 10.0) < 0.1
    assert abs(fz_mean / fz_static - 1.0) < 1e-3
    assert 0.3 * inertia < amp < 3.0 * inertia


# ---------------------------------------------------------------------------------------
# 8. Explicit stability
# ---------------------------------------------------------------------------------------
def steel_line_scene():
    """20 m steel tube (D 0.1 m, wall 10 mm: EA = 5.9e8 N, 22 kg/m, c = 5.2 km/s) hanging
    in air from a pinned top, free bottom, 10 bodies of 2 m."""
    return scene_from_dict({
        "scene": {"name": "steel_line"},
        "environment": {"gravity": 9.81, "medium": "air"},
        "line": {"sections": [{"length": 20.0, "outer_diameter": 0.1, "wall_thickness": 0.01,
                               "youngs_modulus": 2.07e11, "steel_density": 7850.0}]},
        "top": {"type": "pinned", "position": [0.0, 0.0, 0.0]},
        "bottom": {"type": "free", "position": [0.0, 0.0, -20.0]},
        "discretisation": {"bodies": 10},
        "statics": {"start": "straight", "increments": 1},
    })


def test_explicit_stability():
    """Top moved 2 cm sideways in 0.2 s (smooth, x = A/4 (1 - cos(2 pi t / 0.2 s))^2).
    Explicit RK4 at 0.5 x its step estimate runs and its whole history agrees with
    generalized-alpha at dt = 0.5 ms to within 1 % of the top displacement (measured
    ~0.3 %); at 4 x the estimate it stops with ExplicitInstability (a StepFailure), whose
    message names the step and the estimate, and the partial results carry no NaN."""
    scene = steel_line_scene()
    statics = solve_statics(scene)
    est = Simulation(scene, integrator="explicit", statics=statics).integrator.dt_estimate
    duration = 0.2
    motion = smooth_motion(duration, 401, 0.02, duration)
    dt = duration / math.ceil(duration / (0.5 * est))
    rx = simulate(scene, motion, duration, dt=dt, integrator="explicit", statics=statics)
    rg = simulate(scene, motion, duration, dt=duration / 400, statics=statics)
    ix = np.searchsorted(rx.time, rg.time - 1e-12)
    diff = np.abs(rx.position[ix] - rg.position).max()
    print(f"\nexplicit RK4: estimate {est:.3e} s (axial wave limit L_body / c = "
          f"{2.0 / math.sqrt(scene.sections[0].EA / scene.sections[0].mass_per_length):.3e} s);"
          f" {rx.steps} steps of {dt:.3e} s in {rx.wall_time:.1f} s")
    print(f"  max |explicit - generalized-alpha| over the history {diff * 1e3:.4f} mm "
          f"({diff / 0.02:.2%} of the top displacement); tip at 0.2 s "
          f"{np.round(rx.position[-1, -1], 6)} vs {np.round(rg.position[-1, -1], 6)} m")
    assert np.all(np.isfinite(rx.position)) and np.all(np.isfinite(rx.velocity))
    assert diff < 0.01 * 0.02
    with pytest.raises(ExplicitInstability) as info:
        simulate(scene, motion, duration, dt=4.0 * est, integrator="explicit", statics=statics)
    exc = info.value
    print(f"  at 4 x the estimate: {type(exc).__name__}: {exc}")
    assert isinstance(exc, StepFailure)
    assert "stability limit" in str(exc) and f"{est:.3g}" in str(exc)
    partial = exc.partial
    print(f"  partial result: {partial.steps + 1} records up to t = {partial.time[-1]:.4g} s")
    assert partial.time.size >= 1
    for name, value in vars(partial).items():
        if isinstance(value, np.ndarray) and value.dtype.kind == "f" and name != "touchdown":
            assert np.all(np.isfinite(value)), name


# ---------------------------------------------------------------------------------------
# 9. Classic TMM in the riser's dynamics
# ---------------------------------------------------------------------------------------
def test_classic_tmm_riser_dynamics():
    """The plain transfer matrix product cannot solve the 1835 m riser (L/lambda in the
    hundreds): a step with solver='classic' must fail loudly (LossOfAccuracyError, or a
    StepFailure that says so) and leave the state unchanged; 'riccati' steps fine."""
    scene = riser_scene()
    motion = load_motion(HEAVE)
    statics = solve_statics(scene)
    sim = Simulation(scene, solver="classic", dt=0.1, statics=statics)
    before = sim.positions.copy()
    with pytest.raises((LossOfAccuracyError, StepFailure)) as info:
        sim.step(0.0, 0.1, motion.at(0.1))
    msg = str(info.value)
    print(f"\nclassic TMM: {type(info.value).__name__}: {msg}")
    assert isinstance(info.value, LossOfAccuracyError) or "lost accuracy" in msg
    assert np.array_equal(sim.positions, before)
    sim = Simulation(scene, solver="riccati", dt=0.1, statics=statics)
    for i in range(3):
        step = sim.step(0.1 * i, 0.1, motion.at(0.1 * (i + 1)))
        print(f"  riccati step {i + 1}: {step.newton_iterations} Newton iterations, top "
              f"tension {sim.outputs().tension[0] / 1e3:.2f} kN")
    assert np.all(np.isfinite(sim.positions))
    assert abs(sim.positions[0, 2] - motion.at(0.3).position[2]) < 1e-9


# ---------------------------------------------------------------------------------------
# 10. J-lay tensioner
# ---------------------------------------------------------------------------------------


@functools.lru_cache(maxsize=None)
def jlay_setup():
    scene = load_scene(JLAY)
    return scene, solve_statics(scene)


def test_jlay_stroke_drift():
    """No vessel motion, constant tensioner force equal to the static top tension (which
    at a tensioner is the pull along its axis, i.e. the scene's 317.64 kN): the stroke
    stays within 2e-8 m over 100 s (dt = 0.1 s; measured 1.5e-9 m). The tower's lateral
    reaction to the pipe's bending shear (1.5 kN) is part of the support force, not of the
    top tension."""
    scene, statics = jlay_setup()
    assert statics.top_tension == pytest.approx(scene.top.tension, rel=1e-9)
    motion = TopMotion.stationary(statics.positions[0], (0.0, 0.0, 0.0), 101.0)
    res = simulate(scene, motion, 100.0, dt=0.1, statics=statics,
                   tensioner_force=statics.top_tension)
    drift = np.abs(res.stroke).max()
    print(f"\nJ-lay: static top node {np.round(statics.positions[0], 4)} m, top tension "
          f"{statics.top_tension:.2f} N, support force "
          f"{np.linalg.norm(statics.reaction_top[:3]):.2f} N")
    print(f"  constant tensioner force: max |stroke| over 100 s = {drift:.3e} m "
          f"({res.wall_time:.1f} s wall)")
    assert np.all(np.isfinite(res.stroke))
    assert drift < 2e-8


def test_jlay_tension_step():
    """Tensioner force stepped by +10 % at t = 1 s (no vessel motion): the pipe is pulled
    up the tower (stroke, positive when paid out, decreases monotonically) and the top
    tension follows the new tensioner force. Measured: stroke -15 m after 20 s and still
    moving (the catenary is lifting off the seabed towards its new shape), shorter at
    every step (by >= 4.7 mm); top tension within 6.9e-7 of 1.1 x the static tensioner
    force (the Newton tolerance is 1e-6); before the step the stroke stays below 1.6e-13 m."""
    scene, statics = jlay_setup()
    t0 = scene.top.tension
    motion = TopMotion.stationary(statics.positions[0], (0.0, 0.0, 0.0), 21.0)

    def force(t):
        return t0 if t <= 1.0 + 1e-9 else 1.1 * t0

    res = simulate(scene, motion, 20.0, dt=0.1, statics=statics, tensioner_force=force)
    after = res.time > 1.0 + 1e-9
    before = ~after
    rel = res.top_tension[after] / (1.1 * t0) - 1.0
    print(f"\nJ-lay +10 % tension step: stroke at 2, 5, 10, 20 s = "
          f"{np.round(np.interp([2, 5, 10, 20], res.time, res.stroke), 4)} m; top tension "
          f"after the step {res.top_tension[after].min() / 1e3:.2f} .. "
          f"{res.top_tension[after].max() / 1e3:.2f} kN (1.1 T = {1.1 * t0 / 1e3:.2f} kN); "
          f"{res.wall_time:.1f} s wall")
    assert np.abs(res.stroke[before]).max() < 2e-12
    assert res.stroke[-1] < -10.0
    assert np.all(np.diff(res.stroke[after]) < 0.0)
    assert np.abs(rel).max() < 1e-5


# ---------------------------------------------------------------------------------------
# 11. Bad motion tables through the CLI
# ---------------------------------------------------------------------------------------
HEADER = "time,top.x,top.y,top.z,top.roll,top.pitch,top.yaw"
BAD_TABLES = {
    # name: (text, row, column)
    "missing_column": ("time,top.x,top.y,top.roll,top.pitch,top.yaw\n0,0,0,0,0,0\n"
                       "0.1,0,0,0,0,0\n", 1, "top.z"),
    "non_monotonic": (f"{HEADER}\n0,0,0,0,0,0,0\n0.2,0,0,0,0,0,0\n0.1,0,0,0,0,0,0\n", 4,
                      "time"),
    "nan": (f"{HEADER}\n0,0,0,0,0,0,0\n0.1,0,0,nan,0,0,0\n0.2,0,0,0,0,0,0\n", 3, "top.z"),
}


@pytest.mark.parametrize("case", sorted(BAD_TABLES))
def test_cli_bad_motion(case, tmp_path):
    text, row, column = BAD_TABLES[case]
    path = tmp_path / f"{case}.csv"
    path.write_text(text)
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline_fmu", "simulate", str(MODELS / "scr_1000m.toml"),
         "--motion", str(path), "--duration", "0.2"],
        capture_output=True, text=True, cwd=tmp_path, timeout=300)
    print(f"\nCLI {case}: exit {proc.returncode}; stderr: {proc.stderr.strip()}")
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert path.name in proc.stderr
    assert f"row {row}" in proc.stderr
    assert column in proc.stderr


def test_body_terms_equal_their_numpy_reading():
    """DynamicModel.terms combines the kernels in one compiled pass
    (pipeline_fmu.assembly.assemble); the numpy reading of the same sum, kernel by kernel,
    must give the same residual,
    stiffness and damping (the riser moving, in seabed contact; its scene has no waves: the
    wave terms of hydro_loads are checked against finite differences in test_loads). The
    reading sums the submerged kernels, so the riser, whose top body at z = 0 reaches into
    the band of the wetted loads, runs with every body submerged
    (``partial_submergence = false``); the bodies near the surface have their own numpy
    reading in test_waterline_integration."""
    import dataclasses

    from pipeline_fmu.body import chain_internal
    from pipeline_fmu.inertia import chain_inertia_rotated
    from pipeline_fmu.loads import distributed_loads, hydro_loads, seabed_contact

    scene = load_scene(MODELS / "scr_1000m.toml")
    scene = dataclasses.replace(scene, environment=dataclasses.replace(
        scene.environment, partial_submergence=False))
    sim = Simulation(scene, bodies=30)
    dyn, m = sim.dyn, sim.model
    rng = np.random.default_rng(2)
    cfg = sim.state.cfg
    vel = rng.normal(size=(31, 6)) * np.array([0.5, 0.5, 0.5, 0.01, 0.01, 0.01])
    acc = rng.normal(size=(31, 6)) * 0.2
    terms = dyn.terms(cfg, vel, acc, 3.0)
    r, R = cfg.r, cfg.R
    v, w = np.ascontiguousarray(vel[:, :3]), np.ascontiguousarray(vel[:, 3:])
    g, Kt, _ = chain_internal(r, R, m.props)
    M, Qv = chain_inertia_rotated(r, R, v, w, m.L, m.mass, dyn.added_mass, dyn.M0, None,
                                  dyn.LgT, True)
    Qw, Kw = distributed_loads(r, m.L, m.w_sub, m.diameter, m.cdn, m.cdt, 0.0, np.zeros(0),
                               np.zeros((0, 3)), 1.0)
    uw, aw = dyn.water_kinematics(cfg, 3.0)
    depths, cvel = m.current_profile
    Qh, Kh, Ch = hydro_loads(r, v, uw, aw, m.L, m.diameter, m.cdn, m.cdt, m.ca, m.rho, depths,
                             cvel, True)
    sb = scene.environment.seabed
    Qs, Ks, Cs = seabed_contact(r, v, m.L, m.diameter, m.seabed_z, sb.stiffness, sb.damping)
    assert np.abs(Qs).max() > 0.0  # the seabed takes part
    qdd = np.concatenate([acc[:-1], acc[1:]], axis=1)
    Fb = np.einsum("kij,kj->ki", M, qdd) + Qv + g - Qw - Qh - Qs
    np.testing.assert_allclose(terms.Fb, Fb, rtol=0, atol=1e-12 * np.abs(Fb).max())
    np.testing.assert_allclose(terms.Kb, Kt + Kw + Kh + Ks, rtol=0,
                               atol=1e-12 * np.abs(Kt).max())
    np.testing.assert_allclose(terms.Cb, Ch + Cs, rtol=0, atol=1e-12 * np.abs(Ch + Cs).max())
    np.testing.assert_array_equal(terms.Mb, M)
