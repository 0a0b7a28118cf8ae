"""Issue 12's closed-form verifications of lines that cross the water surface, statics,
through the compiled assembly (pipeline_fmu.assembly with the band classification of
pipeline_fmu.waterline) and the two-weight catenary start (pipeline_fmu.start).

The harness (scene text, reading the results, the closed forms) is also run with
``[environment] partial_submergence = false``, the fully submerged model of before issue
12, where the closed forms of that model hold instead.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from pipeline_fmu.catenary_two_weights import solve_two_weight_catenary
from pipeline_fmu.scene import load_scene
from pipeline_fmu.statics import solve_statics
from pipeline_fmu.verification import ROD_DIAMETER, ROD_LENGTH, ROD_MASS, vertical_rod

G = 9.81
RHO = 1025.0
MODELS = Path(__file__).resolve().parents[1] / "models"

# ---------------------------------------------------------------------- a vertical rod
ROD_L, ROD_D, ROD_M = ROD_LENGTH, ROD_DIAMETER, ROD_MASS  # m, m, kg/m
ROD_B = RHO * G * math.pi * ROD_D**2 / 4  # buoyancy per wetted length [N/m]


def rod_scene(tmp_path, z_top: float, bodies: int, partial: bool = True):
    """The vertical rod (pipeline_fmu.verification.vertical_rod) pinned at z_top [m]."""
    return vertical_rod(z_top, bodies, partial_submergence=partial)


def rod_top_force(z_top: float) -> float:
    """Closed form: dry weight of the whole rod minus the buoyancy of its immersed length
    (z_top in [0, L]: L - z_top immersed). Exact for the section wet proportion of
    pipeline_fmu.waterline while its band (+-D/2 about the surface) lies inside the rod."""
    immersed = min(max(ROD_L - z_top, 0.0), ROD_L)
    return ROD_M * G * ROD_L - ROD_B * immersed


def test_rod_harness_against_the_fully_submerged_model(tmp_path):
    """With partial_submergence = false every body carries its submerged weight: the top
    force is (m g - b) L wherever the rod is (the model before issue 12)."""
    for z_top in (5.0, 12.3):
        res = solve_statics(rod_scene(tmp_path, z_top, 4, partial=False))
        # to the Newton tolerance: measured 2.4e-12 relative
        assert res.reaction_top[2] == pytest.approx((ROD_M * G - ROD_B) * ROD_L, rel=5e-11)


def surface_arc_length(res) -> float:
    """Unstretched arc length at z = 0 on a solved vertical rod (nodes linear between)."""
    z = np.asarray(res.positions)[:, 2]
    return float(np.interp(0.0, -z, np.asarray(res.arc_length)))


def test_rod_top_force_follows_the_immersed_length(tmp_path):
    """A rod moved vertically through the surface: the top force is m g L - b l_wet for
    every body count (the wetted integral is exact, not a discretisation; l_wet from the
    solved rod, which stretches by up to 2e-4 m), and the top force has no jump when a
    node crosses the surface: 1 mm steps around a node crossing all move it by b dz (1 -
    T/EA) and agree with each other to Newton's tolerance. (Measured with the prototype
    integration, tests/test_waterline_prototype.py: 2.6e-10; steps -1.17e-5 of b dz,
    agreeing to 1.4e-6.)"""
    for bodies in (1, 2, 5, 10, 40):
        for z_top in np.linspace(0.5, 19.5, 20):
            res = solve_statics(rod_scene(tmp_path, float(z_top), bodies))
            exact = ROD_M * G * ROD_L - ROD_B * (ROD_L - surface_arc_length(res))
            assert res.reaction_top[2] == pytest.approx(exact, rel=3e-9)
    bodies = 10  # a node every 2 m: node 3 crosses the surface at z_top = 6 m
    zs = 6.0 + np.arange(-10, 11) * 1e-3
    F = np.array([solve_statics(rod_scene(tmp_path, float(z), bodies)).reaction_top[2]
                  for z in zs])
    steps = np.diff(F) / (ROD_B * 1e-3)
    assert np.all(np.abs(steps - 1.0) < 1e-4)
    assert np.max(np.abs(np.diff(steps))) < 1e-5


def test_rod_tension_converges_with_the_number_of_bodies(tmp_path):
    """The axial force along the rod against the closed form T(s) = the weight of the rod
    below s, dry weight less the buoyancy of its immersed part: exact at every node clear
    of the band (|z| > D), for every body count."""
    z_top = 7.3
    for bodies in (5, 10, 20, 40):
        res = solve_statics(rod_scene(tmp_path, z_top, bodies))
        s = np.asarray(res.arc_length)
        z = np.asarray(res.positions)[:, 2]
        s_wl = surface_arc_length(res)
        T_exact = ROD_M * G * (ROD_L - s) - ROD_B * np.minimum(ROD_L - s, ROD_L - s_wl)
        far = np.abs(z) > ROD_D  # nodes clear of the band
        # the free end carries Newton's residual, 3e-7 N (measured with the prototype)
        np.testing.assert_allclose(np.asarray(res.tension)[far], T_exact[far], rtol=1e-8,
                                   atol=1e-5)


# ---------------------------------------------------------------------- a floating hose
HOSE_W_DRY, HOSE_W_SUB = 400.0, -200.0  # N/m
HOSE_D = math.sqrt((HOSE_W_DRY - HOSE_W_SUB) * 4 / (RHO * G * math.pi))  # 0.2758 m
HOSE_TOP, HOSE_BOTTOM, HOSE_L = (0.0, 0.0, 10.0), (-80.0, 0.0, -40.0), 97.0


def hose_scene(tmp_path, bodies: int = 97):
    text = f"""[scene]
name = "floating_hose"
description = "buoyant hose from a hang-off 10 m above the water to an anchor 40 m below"
[environment]
water_depth = 100.0
[[line.sections]]
length = {HOSE_L!r}
outer_diameter = {HOSE_D!r}
EA = 5.0e7
EI = 10.0
GJ = 10.0
mass_per_length = {HOSE_W_DRY / G!r}
[top]
type = "pinned"
position = [{HOSE_TOP[0]!r}, 0.0, {HOSE_TOP[2]!r}]
[bottom]
type = "pinned"
position = [{HOSE_BOTTOM[0]!r}, 0.0, {HOSE_BOTTOM[2]!r}]
[discretisation]
bodies = {bodies}
[statics]
start = "catenary"
"""
    path = tmp_path / "hose.toml"
    path.write_text(text, encoding="utf-8")
    return load_scene(path)


def test_hose_scene_has_the_two_weights(tmp_path):
    s = hose_scene(tmp_path)
    sec = s.sections[0]
    assert sec.mass_per_length * G == pytest.approx(HOSE_W_DRY, rel=1e-14)
    assert sec.submerged_weight(s.environment) == pytest.approx(HOSE_W_SUB, rel=1e-12)


def test_floating_hose_statics_matches_the_two_weight_catenary(tmp_path):
    """The static FE hose (EI = 10 N.m^2, nearly a cable) against the independent
    two-weight catenary (itself checked against solve_bvp in test_catenary_two_weights):
    node positions within 2 cm and the top tension within 0.3 % (the prototype measured
    4.2 mm and 4.8e-4 at 194 bodies with tight tolerances; the band smooths the weight
    switch over D = 0.28 m)."""
    cat = solve_two_weight_catenary(HOSE_TOP, HOSE_BOTTOM, HOSE_L, HOSE_W_DRY, HOSE_W_SUB,
                                    5.0e7)
    h = hose_scene(tmp_path, 194)
    res = solve_statics(dataclasses.replace(h, statics=dataclasses.replace(
        h.statics, force_tolerance=1e-10, displacement_tolerance=1e-12, max_iterations=500)))
    ref = cat.evaluate(np.asarray(res.arc_length))
    np.testing.assert_allclose(np.asarray(res.positions), ref.positions, rtol=0, atol=0.02)
    np.testing.assert_allclose(res.top_tension, cat.top_tension, rtol=3e-3)


# ---------------------------------------------------------------------- the riser lifted
W_RISER_DRY = 7850.0 * math.pi / 4 * (0.2731**2 - 0.2319**2) * G
W_RISER_SUB = W_RISER_DRY - RHO * G * math.pi * 0.2731**2 / 4


def test_riser_hang_off_lifted_5m_statics():
    """The bundled riser with its hang-off at z = 0 and lifted to z = +5 m. The FE top
    tension change is what the prototype integration measured with the same kernels
    through today's statics (tests/test_waterline_prototype.py: 10536.9 N, 100 bodies),
    and 1.9 % below the two-weight catenary's 10741.0 N: the gap between FE and catenary
    that bending in the sag bend makes (190 N in today's submerged model, 204 N here)."""
    src = load_scene(MODELS / "scr_1000m.toml")
    lifted = dataclasses.replace(src, top=dataclasses.replace(src.top,
                                                              position=(0.0, 0.0, 5.0)))
    r0 = solve_statics(src)
    r5 = solve_statics(lifted)
    c0 = solve_two_weight_catenary((0.0, 0.0, 0.0), src.bottom.position, src.length,
                                   W_RISER_DRY, W_RISER_SUB, src.sections[0].EA,
                                   seabed_z=-1000.0)
    c5 = solve_two_weight_catenary((0.0, 0.0, 5.0), src.bottom.position, src.length,
                                   W_RISER_DRY, W_RISER_SUB, src.sections[0].EA,
                                   seabed_z=-1000.0)
    lift = r5.top_tension - r0.top_tension
    assert lift == pytest.approx(10536.9, abs=1.0)
    assert lift == pytest.approx(c5.top_tension - c0.top_tension, rel=2.5e-2)
    assert r5.iterations <= 8
    # the waterline output: top minus waterline tension = the dry weight of the 5 m in air
    # (measured 6291.54 N against 6291.98 N, 7e-5)
    assert r5.waterline_position[2] == pytest.approx(0.0, abs=1e-9)
    assert r5.top_tension - r5.waterline_tension == pytest.approx(W_RISER_DRY * 5.0,
                                                                  rel=7e-4)
    assert r0.waterline_arc_length == 0.0  # hung off at z = 0: the crossing is the top


@pytest.mark.parametrize("name, submerged", [("splash_zone_hose", "scr_1000m"),
                                             ("jlay_500m_tower_top", "jlay_500m")])
def test_newton_from_the_two_weight_start_converges_in_few_iterations(name, submerged):
    """From the two-weight catenary start (pipeline_fmu.start using
    catenary_two_weights when the top is above the surface) Newton converges in about as
    many iterations as the like scene hung off at the water line (today: scr_1000m 5,
    jlay_500m 17; jlay_500m_tower_top takes 26 today, from a one-weight start and with the
    top node sliding 17.5 m up its tower)."""
    res = solve_statics(load_scene(MODELS / f"{name}.toml"))
    ref = solve_statics(load_scene(MODELS / f"{submerged}.toml"))
    assert res.converged and res.iterations <= ref.iterations + 3
