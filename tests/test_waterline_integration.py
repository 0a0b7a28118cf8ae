"""The wetted loads inside the compiled assembly (issue 12): the band classification of
pipeline_fmu.assembly.assemble (below the band: the submerged code as it was; above: dry
weight and dry mass; in the band: pipeline_fmu.waterline.band_body_loads and
band_body_mass), checked

* against a numpy + scipy reading of the same loads (wetted integrals by quad) and their
  tangent against central differences;
* bit for bit against the path that skips it, on a line that stays under water;
* in dynamics, a vertical rod moved slowly up through the surface, against the closed
  form of the immersed length;
* end to end: the two new scenes through simulate and the FMU, with the waterline outputs.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from pipeline_fmu.loads import load_scratch
from pipeline_fmu.motion import TopMotion, load_motion, regular_heave
from pipeline_fmu.scene import Waves, load_scene
from pipeline_fmu.simulation import simulate
from pipeline_fmu.statics import solve_statics
from pipeline_fmu.verification import (ROD_DIAMETER, ROD_DRAG_TANGENTIAL, ROD_LENGTH,
                                       ROD_MASS, vertical_rod)
from pipeline_fmu.waterline import (BAND_ABOVE, BAND_BELOW, BAND_IN, NO_WATERLINE,
                                    band_body_loads, body_band, section_wet_fraction,
                                    waterline_scratch)

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"
G = 9.81
RHO = 1025.0
E_Z = np.array([0.0, 0.0, 1.0])


# ---------------------------------------------------------------- the kernel, an oracle

def _hermite_rows(s: float, d: np.ndarray) -> np.ndarray:
    """(12, 3): the generalized force of a unit force at chord parameter s (Hermite shapes
    on the translations, d x F weighted by the slope shapes on the rotations)."""
    N1, N2 = 1 - 3 * s**2 + 2 * s**3, s * (1 - s) ** 2
    N3, N4 = 3 * s**2 - 2 * s**3, -(s**2) * (1 - s)
    X = np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]])
    return np.vstack([N1 * np.eye(3), N2 * X, N3 * np.eye(3), N4 * X])


def oracle_static_band_loads(ri, rj, L, w_dead, buoy, D, cdn, cdt, U):
    """numpy + quad reading of band_body_loads in statics (calm water, uniform current U):
    the dead weight over the whole body with today's consistent weights, the buoyancy and
    the current's drag per length over the wetted part, phi(z(s)) of the section wet
    proportion (pipeline_fmu.waterline)."""
    d = rj - ri
    ell = np.linalg.norm(d)
    t = d / ell
    Q = np.zeros(12)
    Q += _spread_uniform(d, np.array([0.0, 0.0, -w_dead * L]))
    un = U - (U @ t) * t
    ut = (U @ t) * t
    drag = (0.5 * RHO * cdn * D * np.linalg.norm(un) * un * ell
            + 0.5 * RHO * cdt * np.pi * D * abs(U @ t) * ut * ell)  # total if all wet
    q = np.array([0.0, 0.0, buoy * L]) + drag
    delta = 0.5 * D
    for c in range(12):
        def f(s, c=c):
            z = ri[2] + s * d[2]
            return (_hermite_rows(s, d) @ q)[c] * section_wet_fraction(z, delta)[0]
        brk = [min(max((z0 - ri[2]) / d[2], 0.0), 1.0) for z0 in (-delta, delta)]
        Q[c] += quad(f, 0.0, 1.0, points=sorted(brk), epsabs=1e-13, epsrel=1e-13)[0]
    return Q


def _spread_uniform(d, Qb):
    out = np.zeros(12)
    m = np.cross(d, Qb) / 12.0
    out[:3] = out[6:9] = 0.5 * Qb
    out[3:6], out[9:12] = m, -m
    return out


def kernel_static(ri, rj, L, w_dead, buoy, D, cdn, cdt, U, tangent=True):
    d = rj - ri
    wl = waterline_scratch(1)
    Q, K, C = np.zeros(12), np.zeros((12, 12)), np.zeros((12, 12))
    depths = np.array([0.0, 1000.0])
    vel = np.array([U, U])
    band = body_band(ri[2], rj[2], ri[2], rj[2], 0.5 * D, -0.5 * D)
    band_body_loads(True, band, d, ri, np.zeros(6), np.zeros(6), 0.0, L, w_dead, buoy,
                    0.5 * D, D, cdn, cdt, 1.0, RHO, depths, vel, 1.0, True, False,
                    *(np.zeros(0) for _ in range(6)), math.inf, 0, ri[2], rj[2], E_Z, E_Z,
                    1.0, tangent, load_scratch(), wl, Q, K, C)
    return band, Q, K


# an inclined 3 m body crossing the surface at several places, and one wholly above
GEOMETRIES = [
    (np.array([0.0, 0.0, 1.2]), np.array([1.5, 0.3, -1.4])),
    (np.array([0.2, 0.0, 0.05]), np.array([2.0, -0.4, -0.3])),
    (np.array([0.0, 0.0, 0.1]), np.array([0.0, 2.9, -0.02])),  # nearly horizontal, in band
    (np.array([0.0, 0.0, 2.3]), np.array([1.0, 0.0, 0.4])),  # above the band
]


@pytest.mark.parametrize("ri, rj", GEOMETRIES)
def test_static_band_loads_match_the_numpy_reading(ri, rj):
    L, w_dead, buoy, D = 3.0, 900.0, 320.0, 0.2
    U = np.array([0.7, 0.2, 0.0])
    band, Q, _ = kernel_static(ri, rj, L, w_dead, buoy, D, 1.2, 0.008, U)
    assert band == (BAND_ABOVE if min(ri[2], rj[2]) >= 0.1 else BAND_IN)
    ref = oracle_static_band_loads(ri, rj, L, w_dead, buoy, D, 1.2, 0.008, U)
    if band == BAND_ABOVE:  # the kernel adds no wetted part there
        ref = _spread_uniform(rj - ri, np.array([0.0, 0.0, -w_dead * L]))
    # measured 4e-13 of the largest component
    np.testing.assert_allclose(Q, ref, rtol=0, atol=5e-11 * np.max(np.abs(ref)))


@pytest.mark.parametrize("ri, rj", GEOMETRIES[:3])
def test_static_band_tangent_matches_central_differences(ri, rj):
    """K = -dQ/dx on the translations through the chord and the node heights (the
    waterline moving along the body); uniform current, so nothing else depends on x."""
    L, w_dead, buoy, D = 3.0, 900.0, 320.0, 0.2
    U = np.array([0.7, 0.2, 0.0])
    _, _, K = kernel_static(ri, rj, L, w_dead, buoy, D, 1.2, 0.008, U)
    eps = 1e-6
    worst = 0.0
    for node, r in ((0, ri), (1, rj)):
        for c in range(3):
            e = np.zeros(3)
            e[c] = eps
            p = [ri.copy(), rj.copy()]
            m = [ri.copy(), rj.copy()]
            p[node] += e
            m[node] -= e
            Qp = kernel_static(p[0], p[1], L, w_dead, buoy, D, 1.2, 0.008, U, False)[1]
            Qm = kernel_static(m[0], m[1], L, w_dead, buoy, D, 1.2, 0.008, U, False)[1]
            fd = -(Qp - Qm) / (2 * eps)
            worst = max(worst, float(np.max(np.abs(K[:, 6 * node + c] - fd))))
    scale = buoy * L / D  # the water-plane stiffness scale [N/m]
    assert worst <= 1e-6 * scale, worst  # measured ~3e-9 of it


def test_body_band_classification():
    assert body_band(-5.0, -3.0, 9.0, 9.0, 0.1, -2.0) == BAND_BELOW  # below the cut
    assert body_band(-1.0, -0.2, -1.0, -0.2, 0.1, -0.5) == BAND_BELOW
    assert body_band(-1.0, -0.05, -1.0, -0.05, 0.1, -0.5) == BAND_IN
    assert body_band(0.1, 2.0, 0.1, 2.0, 0.1, -0.5) == BAND_ABOVE
    assert body_band(-3.0, 2.0, -3.0, 2.0, 0.1, -0.5) == BAND_IN


# ---------------------------------------------------------------- bit for bit below

def test_a_line_under_water_gives_the_same_bits_with_the_waterline_on_or_off():
    """The riser hung off 3 m below the water, heaved 2 m in a 3 m regular wave whose
    crest rides with the heave (eta = 1.5 sin(w t) at the hang-off, the top at -3 + 2
    sin(w t)): the top rises above the height where the node pass evaluates the surface
    (-(1.5 + D/2) = -1.64 m), so the band classification runs, but the line never
    reaches the band. With the waterline on, statics and 20 s of dynamics are the same
    bits as with it off (``partial_submergence = false``, the path that skips it): the
    bodies below the band take the code as it was, by construction."""
    src = load_scene(MODELS / "scr_1000m.toml")
    top = dataclasses.replace(src.top, position=(0.0, 0.0, -3.0))
    waves = Waves(type="regular", height=3.0, period=10.0, phase=0.5 * math.pi)
    base = dataclasses.replace(src, top=top, waves=waves, dynamics=dataclasses.replace(
        src.dynamics, time_step=0.1))
    motion = regular_heave(2.0, 10.0, ramp=0.0, duration=25.0, dt=0.05,
                           position=(0.0, 0.0, -3.0))
    runs = []
    for partial in (True, False):
        sc = dataclasses.replace(base, environment=dataclasses.replace(
            base.environment, partial_submergence=partial))
        st = solve_statics(sc, bodies=40)
        runs.append((st, simulate(sc, motion, 20.0, bodies=40, statics=st)))
    (s1, d1), (s0, d0) = runs
    assert np.max(d1.position[:, 0, 2]) > -(1.5 + 0.5 * src.sections[0].outer_diameter)
    assert np.all(d1.waterline_arc_length == NO_WATERLINE)
    assert np.all(d1.wetted_length == pytest.approx(src.length, rel=1e-13))
    for a, b in ((s1.positions, s0.positions), (s1.tension, s0.tension),
                 (d1.position, d0.position), (d1.tension, d0.tension),
                 (d1.bending_moment, d0.bending_moment), (d1.top_force, d0.top_force),
                 (d1.newton_iterations, d0.newton_iterations)):
        assert np.array_equal(a, b)


# ---------------------------------------------------------------- the rod, in dynamics

ROD_L, ROD_D, ROD_M = ROD_LENGTH, ROD_DIAMETER, ROD_MASS
ROD_B = RHO * G * math.pi * ROD_D**2 / 4


def lift_shape(t: np.ndarray, T: float):
    """The quintic smoothstep f = s^3 (10 - 15 s + 6 s^2), s = t / T, and its first two
    time derivatives: a lift from rest to rest with zero acceleration at both ends."""
    s = t / T
    f = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
    df = 30.0 * s**2 * (1.0 - s) ** 2 / T
    ddf = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / T**2
    return f, df, ddf


def lift_motion(z0: float, lift: float, T: float, dt: float = 0.05) -> TopMotion:
    """z(t) = z0 + lift f(t / T) on [0, T] (:func:`lift_shape`)."""
    t = np.arange(0.0, T + 1e-9, dt)
    f, df, _ = lift_shape(t, T)
    pos = np.zeros((t.size, 3))
    vel = np.zeros((t.size, 3))
    pos[:, 2] = z0 + lift * f
    vel[:, 2] = lift * df
    zeros = np.zeros((t.size, 3))
    return TopMotion(time=t, position=pos, attitude=zeros, velocity=vel,
                     angular_velocity=zeros, source="lift_motion")


@pytest.mark.parametrize("bodies", [5, 10, 20])
def test_rod_lifted_through_the_surface_follows_the_immersed_length(tmp_path, bodies):
    """A vertical rod lifted slowly (0.094 m/s at most) from 4 m to 14 m above the water:
    quasi-static, so the top force is the closed form m g L - b l_wet + m L a_z (a_z the
    rod's acceleration, 1.4e-3 m/s^2 at most) at every step, for every body count, and
    has no jump when a node crosses the surface (the immersed length and the force are
    smooth; a 4 m, 2 m or 1 m node spacing crosses 2.5, 5 or 10 nodes). The closed form
    includes the tangential drag of the axial motion on the wetted length,
    0.5 rho Cdt pi D v^2 l_wet (MoorDyn's convention, 0.36 N at most)."""
    sc = vertical_rod(4.0, bodies)
    T = 200.0
    motion = lift_motion(4.0, 10.0, T)
    res = simulate(sc, motion, T, bodies=bodies)
    t = res.time
    z_top = res.position[:, 0, 2]
    a_z = 10.0 * lift_shape(t, T)[2]
    # the immersed length on the solved rod: z of the bottom end is where the rod ends
    z_bot = res.position[:, -1, 2]
    stretch = (z_top - z_bot) / ROD_L  # the rod's stretch (1 + T/EA), ~1 + 2e-5
    l_wet = np.clip(-z_bot / stretch, 0.0, ROD_L)
    v_z = 10.0 * lift_shape(t, T)[1]
    ct = 0.5 * RHO * ROD_DRAG_TANGENTIAL * math.pi * ROD_D
    exact = (ROD_M * G * ROD_L - ROD_B * l_wet + ROD_M * ROD_L * a_z
             + ct * v_z * np.abs(v_z) * l_wet * stretch)
    err = res.top_force[:, 2] - (-exact)
    assert np.all(np.diff(z_top) >= -1e-12)
    print(f"\nrod {bodies} bodies: top force error max {np.max(np.abs(err)):.3e} N "
          f"(buoyancy change {ROD_B * 10:.1f} N); wetted length {res.wetted_length[0]:.4f}"
          f" -> {res.wetted_length[-1]:.4f} m")
    # measured: 2.2e-2 N at 5 bodies, 2.3e-2 N at 10, 2.3e-2 N at 20 (of a 3.2 kN change;
    # the dynamic Newton's tolerance, 1e-6 of the line's weight, is 0.02 N): at every step,
    # also where a node crosses the surface
    assert np.max(np.abs(err)) < 0.15
    # no jump: from step to step the error moves by Newton's noise (measured 0.029-0.032 N)
    # against a force change of up to 3 N per step (b dz, dz = 9.4 mm)
    assert np.max(np.abs(np.diff(err))) < 0.3
    assert res.wetted_length[0] == pytest.approx(16.0, abs=1e-3)
    assert res.wetted_length[-1] == pytest.approx(6.0, abs=1e-3)
    np.testing.assert_allclose(res.waterline_arc_length, ROD_L - l_wet, atol=1e-3)
    assert np.all(res.waterline_position[:, 2] == pytest.approx(0.0, abs=1e-9))


# ---------------------------------------------------------------- the new scenes, end to end

@pytest.mark.parametrize("name", ["splash_zone_hose", "jlay_500m_tower_top"])
def test_new_scenes_simulate_with_the_waterline_outputs(name):
    sc = load_scene(MODELS / f"{name}.toml")
    st = solve_statics(sc)
    motion = load_motion(ROOT / "examples" / "data" / "heave_2m_10s.csv")
    if sc.top.position[2] != 0.0:
        motion = dataclasses.replace(motion, position=motion.position + np.array(
            sc.top.position)[None, :])
    res = simulate(sc, motion, 4.0, statics=st)
    assert np.all(np.isfinite(res.tension))
    wl = res.waterline_arc_length
    assert np.all(wl > 0.0) and np.all(wl < 40.0)
    assert np.all(np.abs(res.wetted_length - (sc.length - wl)) < 0.5)
    # the tension at the waterline is the top tension less the dry weight above it
    # (to the vertical dynamics and the bending there)
    w_dry = sc.sections[0].mass_per_length * G
    dz = res.position[:, 0, 2] - res.waterline_position[:, 2]
    assert np.all(np.abs(res.top_tension - res.waterline_tension - w_dry * dz)
                  < 0.05 * res.top_tension)
    assert st.waterline_arc_length is not None and st.wetted_length is not None


@pytest.mark.parametrize("name", ["splash_zone_hose", "jlay_500m_tower_top"])
def test_new_scenes_go_through_the_tuner(name, tmp_path):
    """The tuner (statics only, a short ladder) on the new scenes, like any other scene."""
    import subprocess
    import sys

    out = tmp_path / f"{name}_tuned.toml"
    proc = subprocess.run([sys.executable, "-m", "pipeline_fmu", "tune",
                           str(MODELS / f"{name}.toml"), "--tolerance", "1%", "--max-bodies",
                           "200", "--ladder", "25,50,100,200", "--grading", "uniform",
                           "--planar", "auto", "-o", str(out)], capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    chosen = [ln for ln in proc.stdout.splitlines() if ln.startswith("chosen: ")]
    assert len(chosen) == 1, proc.stdout
    assert load_scene(out).discretisation.bodies == int(chosen[0].split()[1])
