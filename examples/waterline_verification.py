"""Issue 12's verification of lines through the water surface, measured: prints the
README's table (statics, the rod moved in dynamics, Wheeler stretching).

    .venv/bin/python examples/waterline_verification.py

The same checks, with tolerances, are tests/test_waterline_verification.py,
tests/test_waterline_integration.py and tests/test_stretching.py.
"""
from __future__ import annotations

import dataclasses
import math
import tempfile
from pathlib import Path

import numpy as np

from pipeline_fmu.catenary_two_weights import solve_two_weight_catenary
from pipeline_fmu.motion import TopMotion
from pipeline_fmu.scene import load_scene
from pipeline_fmu.simulation import simulate
from pipeline_fmu.statics import solve_statics
from pipeline_fmu.verification import ROD_DIAMETER, ROD_LENGTH, ROD_MASS, vertical_rod
from pipeline_fmu.stretching import stretched_kinematics
from pipeline_fmu.waves import regular_wave

ROOT = Path(__file__).resolve().parents[1]
G, RHO = 9.81, 1025.0
ROD_L, ROD_D, ROD_M = ROD_LENGTH, ROD_DIAMETER, ROD_MASS
ROD_B = RHO * G * math.pi * ROD_D**2 / 4




def rod_statics(folder: Path) -> None:
    worst = {}
    for bodies in (1, 2, 5, 10, 40):
        errs = []
        for z_top in np.linspace(0.5, 19.5, 20):
            res = solve_statics(vertical_rod(float(z_top), bodies))
            z = res.positions[:, 2]
            s_wl = float(np.interp(0.0, -z, res.arc_length))
            exact = ROD_M * G * ROD_L - ROD_B * (ROD_L - s_wl)
            errs.append(abs(res.reaction_top[2] / exact - 1.0))
        worst[bodies] = max(errs)
    print("| vertical rod through the surface, statics, top 0.5..19.5 m above the water "
          "| closed form m g L - b l_wet | largest relative error: "
          + ", ".join(f"{b} bodies {e:.1e}" for b, e in worst.items()) + " |")
    zs = 6.0 + np.arange(-10, 11) * 1e-3  # node 3 of 10 crosses at z_top = 6 m
    F = np.array([solve_statics(vertical_rod(float(z), 10)).reaction_top[2] for z in zs])
    steps = np.diff(F) / (ROD_B * 1e-3)
    print(f"| the same, 1 mm steps while a node crosses (10 bodies) | no jump: every step "
          f"b dz | steps / (b dz) in [{steps.min():.7f}, {steps.max():.7f}], largest change "
          f"between steps {np.max(np.abs(np.diff(steps))):.1e} |")


def rod_dynamics(folder: Path) -> None:
    T, lift = 200.0, 10.0
    t = np.arange(0.0, T + 1e-9, 0.05)
    s = t / T
    pos = np.zeros((t.size, 3))
    vel = np.zeros((t.size, 3))
    pos[:, 2] = 4.0 + lift * s**3 * (10 - 15 * s + 6 * s**2)
    vel[:, 2] = lift * 30 * s**2 * (1 - s) ** 2 / T
    z3 = np.zeros((t.size, 3))
    motion = TopMotion(time=t, position=pos, attitude=z3, velocity=vel, angular_velocity=z3)
    out = []
    for bodies in (5, 10, 20):
        res = simulate(vertical_rod(4.0, bodies), motion, T, bodies=bodies)
        tt = res.time
        ss = tt / T
        a_z = lift * 60 * ss * (1 - ss) * (1 - 2 * ss) / T**2
        v_z = lift * 30 * ss**2 * (1 - ss) ** 2 / T
        z_top, z_bot = res.position[:, 0, 2], res.position[:, -1, 2]
        stretch = (z_top - z_bot) / ROD_L
        l_wet = np.clip(-z_bot / stretch, 0.0, ROD_L)
        ct = 0.5 * RHO * 0.008 * math.pi * ROD_D
        exact = (ROD_M * G * ROD_L - ROD_B * l_wet + ROD_M * ROD_L * a_z
                 + ct * v_z * np.abs(v_z) * l_wet * stretch)
        err = res.top_force[:, 2] + exact
        out.append(f"{bodies} bodies {np.max(np.abs(err)):.1e} N "
                   f"(steps {np.max(np.abs(np.diff(err))):.0e} N)")
    print(f"| the rod lifted 4 -> 14 m in 200 s, dynamics (dt 0.1 s) | closed form + m L a_z "
          f"+ axial drag; buoyancy change {ROD_B * lift / 1e3:.2f} kN | largest error: "
          + ", ".join(out) + " |")


def floating_hose(folder: Path) -> None:
    w_dry, w_sub = 400.0, -200.0
    D = math.sqrt((w_dry - w_sub) * 4 / (RHO * G * math.pi))
    path = folder / "hose.toml"
    path.write_text(f"""[scene]
name = "floating_hose"
[environment]
water_depth = 100.0
[[line.sections]]
length = 97.0
outer_diameter = {D!r}
EA = 5.0e7
EI = 10.0
GJ = 10.0
mass_per_length = {w_dry / G!r}
[top]
type = "pinned"
position = [0.0, 0.0, 10.0]
[bottom]
type = "pinned"
position = [-80.0, 0.0, -40.0]
[discretisation]
bodies = 194
[statics]
start = "catenary"
force_tolerance = 1e-10
displacement_tolerance = 1e-12
max_iterations = 500
""", encoding="utf-8")
    res = solve_statics(load_scene(path))
    cat = solve_two_weight_catenary((0, 0, 10), (-80, 0, -40), 97.0, w_dry, w_sub, 5.0e7)
    ref = cat.evaluate(res.arc_length)
    dp = np.max(np.linalg.norm(res.positions - ref.positions, axis=1))
    print(f"| floating hose (400 / -200 N/m, 10 m up, 194 bodies, EI 10 N.m^2) | two-weight "
          f"catenary | positions within {dp * 1e3:.1f} mm, top tension "
          f"{res.top_tension / cat.top_tension - 1:+.1e}, {res.iterations} iterations "
          f"({res.note}) |")


def riser_lifted() -> None:
    src = load_scene(ROOT / "models" / "scr_1000m.toml")
    lifted = dataclasses.replace(src, top=dataclasses.replace(src.top, position=(0, 0, 5.0)))
    r0, r5 = solve_statics(src), solve_statics(lifted)
    sec = src.sections[0]
    w_dry = sec.mass_per_length * G
    w_sub = sec.submerged_weight(src.environment)
    c0 = solve_two_weight_catenary((0, 0, 0), src.bottom.position, src.length, w_dry, w_sub,
                                   sec.EA, seabed_z=-1000.0)
    c5 = solve_two_weight_catenary((0, 0, 5), src.bottom.position, src.length, w_dry, w_sub,
                                   sec.EA, seabed_z=-1000.0)
    fe = r5.top_tension - r0.top_tension
    cf = c5.top_tension - c0.top_tension
    wl = r5.top_tension - r5.waterline_tension
    print(f"| riser hang-off lifted 0 -> 5 m | two-weight catenary {cf:.1f} N; closed form "
          f"of the emerged metres (w_dry - w_sub) 5 m = {(w_dry - w_sub) * 5:.1f} N | FE "
          f"{fe:.1f} N ({fe / cf - 1:+.1%}: bending in the sag bend); top - waterline "
          f"tension {wl:.1f} N vs w_dry 5 m = {w_dry * 5:.1f} N; {r5.iterations} iterations |")


def scenes() -> None:
    for name, ref in (("splash_zone_hose", "scr_1000m"), ("jlay_500m_tower_top", "jlay_500m")):
        res = solve_statics(load_scene(ROOT / "models" / f"{name}.toml"))
        other = solve_statics(load_scene(ROOT / "models" / f"{ref}.toml"))
        print(f"| {name}, statics from the two-weight start | {ref}: {other.iterations} "
              f"iterations | top tension {res.top_tension / 1e3:.3f} kN, waterline at s = "
              f"{res.waterline_arc_length:.2f} m, {res.iterations} iterations, top at z = "
              f"{res.positions[0, 2]:.3f} m |")


def wheeler() -> None:
    field = regular_wave(6.0, 9.0)
    a, w = 3.0, 2 * math.pi / 9.0
    k = w * w / G
    p = np.array([[0.0, 0.0, 3.0], [0.0, 0.0, 0.0]])
    u = stretched_kinematics(field, p, 0.0, "wheeler")[0][:, 0]
    p_tr = np.array([[0.0, 0.0, -3.0], [0.0, 0.0, -6.0]])
    u_tr = stretched_kinematics(field, p_tr, 4.5, "wheeler")[0][:, 0]
    print(f"| Wheeler, H 6 m T 9 s deep water | DNV-RP-C205: crest surface a w = "
          f"{a * w:.4f}, crest z = 0: a w e^(-k a) = {a * w * math.exp(-k * a):.4f}, trough "
          f"surface -a w = {-a * w:.4f}, trough z = -6: -a w e^(-3 k) = "
          f"{-a * w * math.exp(-3 * k):.4f} m/s | {u[0]:.4f}, {u[1]:.4f}, {u_tr[0]:.4f}, "
          f"{u_tr[1]:.4f} m/s |")


def main() -> int:
    print("| check | reference | result |\n|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        rod_statics(folder)
        rod_dynamics(folder)
        floating_hose(folder)
    riser_lifted()
    scenes()
    wheeler()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
