"""Verification of the static solver against independent references.

- large-deflection cantilever under a dead tip load vs the planar elastica BVP
  (tests/reference/elastica.py, scipy solve_bvp), and its convergence with the number of bodies;
- the seed paper's example (models/paper_example.toml) at each of its 5 load increments;
- the riser (models/scr_1000m.toml) in the EI -> 0 limit vs the elastic catenary with
  touchdown, and the bending boundary layer at the touchdown with the real EI;
- Newton iteration counts from the catenary and the straight start; a straight start in one
  increment either converges to the same answer or fails loudly;
- global force balance of the lazy-wave and the riser scenes.

Run with ``pytest -s`` to see the measured numbers.
"""
from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np
import pytest

from pipeline_fmu import load_scene, solve_statics
from pipeline_fmu.catenary import solve_catenary
from pipeline_fmu.line import build_line
from pipeline_fmu.loads import seabed_contact
from pipeline_fmu.scene import scene_from_dict
from pipeline_fmu.statics import StaticsConvergenceError
from pipeline_fmu.waterline import quadrature_scratch, wetted_quadrature
from reference.elastica import cantilever_tip_load_elliptic, paper_example, solve_elastica

MODELS = Path(__file__).resolve().parents[1] / "models"


@functools.lru_cache(maxsize=None)
def scene(name: str):
    return load_scene(MODELS / f"{name}.toml")


def tip_error(res, ref) -> float:
    """Distance between the tip node and the BVP tip [m]."""
    x, z, _ = ref.tip
    return float(np.hypot(res.positions[-1, 0] - x, res.positions[-1, 2] - z))


def shape_error(positions, arc_length, ref) -> float:
    """Max distance between the nodes and the BVP at the same unstretched arc length [m]."""
    at = ref.at(arc_length)
    return float(np.max(np.hypot(positions[:, 0] - at["x"], positions[:, 2] - at["z"])))


# ============================================================ large-deflection cantilever
L_C, EI_C = 1.0, 1.0
EA_C = 1e7 * EI_C / L_C**2  # inextensible limit (axial strain P/EA <= 1e-6)
ALPHAS = (1.0, 2.0, 5.0, 10.0)  # P L^2 / EI
INCREMENTS_C = 5


def cantilever_scene(EA: float, P: float, bodies: int):
    """Clamped at the origin along +x, dead tip force P in +z, in air; weightless up to a
    negligible mass per length (a scene needs gravity > 0 and mass > 0)."""
    return scene_from_dict({
        "scene": {"name": "cantilever"},
        "environment": {"gravity": 9.81, "medium": "air"},
        "line": {"sections": [{"length": L_C, "EA": EA, "EI": EI_C, "GJ": EI_C / 1.3,
                               "mass_per_length": 1e-12, "outer_diameter": 0.01}]},
        "top": {"type": "clamped", "position": [0.0, 0.0, 0.0], "axis": [1.0, 0.0, 0.0]},
        "bottom": {"type": "free", "position": [L_C, 0.0, 0.0]},
        "point_loads": [{"node": -1, "force": [0.0, 0.0, P]}],
        "discretisation": {"bodies": bodies},
        "statics": {"start": "straight", "increments": INCREMENTS_C},
    })


@functools.lru_cache(maxsize=None)
def elastica_tip_load(alpha: float, EA: float = EA_C):
    return solve_elastica(L_C, EA, EI_C, P=(0.0, alpha * EI_C / L_C**2))


@functools.lru_cache(maxsize=None)
def cantilever(alpha: float, bodies: int, EA: float = EA_C):
    return solve_statics(cantilever_scene(EA, alpha * EI_C / L_C**2, bodies))


@pytest.mark.parametrize("alpha", ALPHAS)
def test_cantilever_tip_load_40_bodies(alpha):
    ref = elastica_tip_load(alpha)
    # the BVP itself against the exact inextensible elliptic-integral solution
    x_e, d_e, phi_e = cantilever_tip_load_elliptic(alpha)
    x_b, z_b, th_b = ref.tip
    bvp_vs_elliptic = max(abs(x_b - x_e * L_C), abs(z_b - d_e * L_C)) / L_C
    assert bvp_vs_elliptic < 1e-5  # EA/P >= 1e6: extensibility moves the tip by ~1e-6 L

    res = cantilever(alpha, 40)
    err = tip_error(res, ref) / L_C
    shape = shape_error(res.positions, res.arc_length, ref) / L_C
    t = res.orientations[-1][:, 0]
    dphi = abs(np.arctan2(t[2], t[0]) - th_b)
    print(f"\n  PL^2/EI = {alpha:g}: tip ({res.positions[-1, 0]:.6f}, {res.positions[-1, 2]:.6f}) "
          f"BVP ({x_b:.6f}, {z_b:.6f}); tip error {err:.2e} L, shape error {shape:.2e} L, "
          f"tip angle error {dphi:.2e} rad; BVP vs elliptic {bvp_vs_elliptic:.1e} L; "
          f"{res.iterations} Newton iterations ({res.cutbacks} cut-backs)")
    assert err < 1e-3
    assert shape < 1e-3


def _convergence(alpha: float, EA: float, ns) -> np.ndarray:
    ref = elastica_tip_load(alpha, EA)
    errs = np.array([tip_error(cantilever(alpha, n, EA), ref) / L_C for n in ns])
    orders = np.log2(errs[:-1] / errs[1:])
    print(f"\n  PL^2/EI = {alpha:g}, EA L^2/EI = {EA * L_C**2 / EI_C:.0e}: tip errors "
          + ", ".join(f"n={n}: {e:.3e}" for n, e in zip(ns, errs))
          + "; observed orders " + ", ".join(f"{o:.2f}" for o in orders))
    return orders


def _check_orders(orders: np.ndarray) -> None:
    # At least second order. The tip position converges at third order in the
    # inextensible limit (measured 3.01-3.03 on the last pairs for PL^2/EI = 1..10): the
    # Hermite interface modes are exact for the linear tip-load problem, and the measured
    # nonlinear error at the nodes is O(h^3) (nodal superconvergence). The upper bound only
    # guards against a pre-asymptotic fluke; an order of ~2 (1.7..2.5) was the expectation
    # when this test was specified, and the measurement exceeds it.
    assert np.all(orders[-2:] >= 1.7), orders
    assert np.all(orders[-2:] <= 3.3), orders


def test_cantilever_convergence_order():
    _check_orders(_convergence(5.0, EA_C, (5, 10, 20, 40, 80)))


@pytest.mark.slow
@pytest.mark.parametrize("alpha", ALPHAS)
def test_cantilever_convergence_order_all_loads(alpha):
    """Slow (~30 s for the four loads): 20 solves of up to 80 bodies, each needing several
    hundred Newton iterations at EA L^2/EI = 1e7 (see the report on the line search)."""
    _check_orders(_convergence(alpha, EA_C, (5, 10, 20, 40, 80)))


@pytest.mark.xfail(strict=True, reason=(
    "With a finite axial strain eps the tip error has a first-order term, measured "
    "e = 0.246 eps h / L * L (eps = P/EA; EA L^2/EI = 1e2..1e5, 20..160 bodies), so the "
    "observed order drops to 1 once it dominates: the stretch-bending coupling of the body "
    "is only first-order consistent with the extensible elastica."))
def test_cantilever_convergence_order_extensible():
    EA = 1e2 * EI_C / L_C**2  # eps = P/EA = 1e-2 at PL^2/EI = 1
    ns = (20, 40, 80, 160)
    orders = _convergence(1.0, EA, ns)
    ref = elastica_tip_load(1.0, EA)
    for n in ns:
        e = tip_error(cantilever(1.0, n, EA), ref) / L_C
        print(f"    n={n}: e * n * EA / P = {e * n * EA / (EI_C / L_C**2):.4f}")
    assert np.all(orders[-2:] >= 1.7), orders


# ============================================================ the seed paper's example
@functools.lru_cache(maxsize=None)
def paper_solution(bodies: int):
    return solve_statics(scene("paper_example"), bodies=bodies, record_increments=True)


def test_paper_example_increments():
    sc = scene("paper_example")
    n_inc = sc.statics.increments
    assert n_inc == 5 and sc.statics.start == "straight"
    L = sc.length
    errs = {}
    for n in (10, 80):
        res = paper_solution(n)
        assert len(res.increment_positions) == n_inc
        rows = []
        for i, pos in enumerate(res.increment_positions):
            lam = (i + 1) / n_inc
            ref = paper_example(lam)
            x, z, _ = ref.tip
            tip = float(np.hypot(pos[-1, 0] - x, pos[-1, 2] - z)) / L
            shape = shape_error(pos, res.arc_length, ref) / L
            rows.append((lam, tip, shape))
            print(f"\n  paper example, {n} bodies, lambda = {lam:.1f}: tip ({pos[-1, 0]:.6f}, "
                  f"{pos[-1, 2]:.6f}) BVP ({x:.6f}, {z:.6f}); tip error {tip:.2e} L, "
                  f"shape error {shape:.2e} L", end="")
        print(f"\n  iterations per increment ({n} bodies): {res.iterations_per_increment}")
        errs[n] = np.array(rows)
        np.testing.assert_allclose(res.increment_positions[-1], res.positions)
    e10, e80 = errs[10], errs[80]
    # measured: 10 bodies tip error 0.28 % .. 0.68 % L (growing with lambda), 80 bodies
    # 2.7e-5 .. 4.6e-5 L; ratio e10/e80 = 106 .. 148 (order ~2.3 between 10 and 80 bodies)
    assert np.all(e10[:, 1] < 1e-2)
    assert np.all(e80[:, 1] < 1e-4)
    assert np.all(e80[:, 1] < e10[:, 1] / 50.0)
    assert np.all(e10[:, 2] < 1e-2) and np.all(e80[:, 2] < 1e-4)


# ============================================================ the riser, EI -> 0 and real EI
RISER_BODIES = 400


def riser_with_EI_factor(factor: float):
    sc = scene("scr_1000m")
    sec = sc.sections[0]
    return dataclasses.replace(sc, sections=(dataclasses.replace(sec, EI=sec.EI * factor,
                                                                 GJ=sec.GJ * factor),))


@functools.lru_cache(maxsize=None)
def riser_solution(factor: float, bodies: int = RISER_BODIES):
    return solve_statics(riser_with_EI_factor(factor), bodies=bodies)


@functools.lru_cache(maxsize=None)
def riser_catenary():
    sc = scene("scr_1000m")
    sec, env = sc.sections[0], sc.environment
    return solve_catenary(sc.top.position, sc.bottom.position, sec.length,
                          sec.submerged_weight(env), EA=sec.EA, seabed_z=-env.water_depth)


def test_riser_EI_to_zero_matches_catenary():
    cat = riser_catenary()
    res = riser_solution(1e-4)
    dT = res.top_tension / cat.top_tension - 1.0
    dtd = res.touchdown_arc_length / cat.touchdown - 1.0
    print(f"\n  riser, EI x 1e-4, {RISER_BODIES} bodies: top tension {res.top_tension:.1f} N "
          f"(catenary {cat.top_tension:.1f}, {dT:+.2e}), touchdown {res.touchdown_arc_length:.2f} m"
          f" (catenary {cat.touchdown:.2f}, {dtd:+.2e}); {res.iterations} iterations")
    assert abs(dT) < 2e-3
    assert abs(dtd) < 2e-3


def test_riser_real_EI_touchdown_boundary_layer():
    """With the real EI the touchdown moves by O(lambda), lambda = sqrt(EI/H): the catenary
    (EI = 0) meets the seabed with a jump of curvature from w/H to 0; a pipe with bending
    stiffness cannot carry that jump, and the equilibrium of a tensioned beam,
    EI y'''' - H y'' = -w (+ seabed reaction), smooths it over the boundary-layer length
    lambda = sqrt(EI/H) on both sides of the touchdown. The suspended profile away from the
    touchdown is still the catenary (to O(lambda/L)), so the top tension barely moves, while
    the point where the pipe first reaches the seabed shifts along the line by a fraction
    of lambda."""
    cat = riser_catenary()
    sec = scene("scr_1000m").sections[0]
    lam = float(np.sqrt(sec.EI / cat.H))
    soft, real = riser_solution(1e-4), riser_solution(1.0)
    dT = real.top_tension / soft.top_tension - 1.0
    dtd = real.touchdown_arc_length - soft.touchdown_arc_length
    h = sec.length / RISER_BODIES
    print(f"\n  riser, real EI = {sec.EI:.4g} N.m^2, {RISER_BODIES} bodies (h = {h:.2f} m): "
          f"lambda = sqrt(EI/H) = {lam:.2f} m; top tension {real.top_tension:.1f} N ({dT:+.2e} "
          f"vs EI x 1e-4), touchdown {real.touchdown_arc_length:.2f} m (moved {dtd:+.2f} m = "
          f"{dtd / lam:+.2f} lambda); max bending moment {real.max_bending_moment:.4g} N.m, "
          f"w EI / H = {sec.submerged_weight(scene('scr_1000m').environment) * sec.EI / cat.H:.4g}")
    assert abs(dT) < 1e-3
    assert 0.2 * lam < abs(dtd) < 2.0 * lam


# ============================================================ start, increments, robustness
@functools.lru_cache(maxsize=None)
def solve_cached(name: str, init: str, increments: int):
    return solve_statics(scene(name), init=init, increments=increments)


@pytest.mark.parametrize("name, straight_increments", [("scr_1000m", 10), ("paper_example", 5)])
def test_catenary_start_needs_fewer_iterations(name, straight_increments):
    cat = solve_cached(name, "catenary", 1)
    st = solve_cached(name, "straight", straight_increments)
    L = scene(name).length
    diff = float(np.max(np.linalg.norm(cat.positions - st.positions, axis=1))) / L
    print(f"\n  {name}: catenary start, 1 increment: {cat.iterations} iterations "
          f"({cat.cutbacks} cut-backs{'; ' + cat.note if cat.note else ''}); straight start, "
          f"{straight_increments} increments: {st.iterations} iterations "
          f"{st.iterations_per_increment} ({st.cutbacks} cut-backs); "
          f"max position difference {diff:.1e} L")
    assert cat.start == "catenary"
    assert cat.iterations < st.iterations
    assert diff < 1e-11  # measured 1.0e-12 L (riser), 6.2e-17 L (paper example)


@pytest.mark.parametrize("name, outcome", [("scr_1000m", "raises"),
                                           ("paper_example", "converges")])
def test_straight_single_increment_without_cutbacks(name, outcome):
    """The straight start in one load increment, no cut-backs. Measured: the 1835 m riser
    (100 bodies) does not converge (50 iterations, the residual still ~1e2 .. 5e3 of the
    force scale: far from the edge); the paper's cantilever (10 bodies) converges in 13
    iterations to the catenary start's equilibrium within 1.1e-16 L (the same
    floating-point fixed point; bound 2e-15 L, ~10 ulps of L)."""
    ref = solve_cached(name, "catenary", 1)
    L = scene(name).length
    if outcome == "raises":
        with pytest.raises(StaticsConvergenceError, match="did not converge") as info:
            solve_statics(scene(name), init="straight", increments=1, cutbacks=0)
        exc = info.value
        assert len(exc.history) == 1 and len(exc.history[0]) == scene(name).statics.max_iterations
        print(f"\n  {name}: straight start, 1 increment, no cut-backs: raised after "
              f"{len(exc.history[0])} residuals, last {exc.history[0][-1]:.2e}")
        assert exc.history[0][-1] > 1.0  # not a near miss: the residual is still large
        return
    res = solve_statics(scene(name), init="straight", increments=1, cutbacks=0)
    diff = float(np.max(np.linalg.norm(res.positions - ref.positions, axis=1))) / L
    print(f"\n  {name}: straight start, 1 increment, no cut-backs: converged in "
          f"{res.iterations} iterations; max position difference to the catenary start "
          f"{diff:.1e} L")
    assert res.converged and res.start == "straight"
    assert diff < 2e-15


# ============================================================ global equilibrium
def seabed_force(name: str, positions: np.ndarray) -> float:
    """Vertical force of the seabed on the line at the solved positions. The contact law is
    the package's own (pipeline_fmu.loads.seabed_contact: k D times a smoothed penetration per
    unit length, linear along each body), so this checks the force bookkeeping (reactions
    vs applied loads), not the law itself."""
    sc = scene(name)
    model = build_line(sc, bodies=positions.shape[0] - 1)
    pos = np.ascontiguousarray(positions)
    Q, _, _ = seabed_contact(pos, np.zeros_like(pos), model.L, model.diameter,
                             model.seabed_z, sc.environment.seabed.stiffness, 0.0)
    return float(np.sum(Q[:, 2]) + np.sum(Q[:, 8]))


def total_weight(name: str, positions: np.ndarray) -> float:
    """The line's weight less its buoyancy at the solved positions: the dry weight of every
    body less the buoyancy of its wetted fraction (both scenes hang off at z = 0, so the
    top body is partly in the band of the section wet proportion; the package's own
    wetted integral, pipeline_fmu.waterline.wetted_quadrature, checked against quad in
    test_waterline: as with the seabed, this checks the bookkeeping)."""
    sc = scene(name)
    model = build_line(sc, bodies=positions.shape[0] - 1)
    w_dry = model.mass * sc.environment.gravity
    buoy = w_dry - model.w_sub
    qs, qw, qv = quadrature_scratch()
    z = positions[:, 2]
    total = 0.0
    for k in range(model.n_bodies):
        n = wetted_quadrature(float(z[k]), float(z[k + 1]), 0.5 * float(model.diameter[k]),
                              qs, qw, qv)
        total += model.L[k] * (w_dry[k] - buoy[k] * float(np.sum(qw[:n])))
    return float(total)


def test_lazy_wave_solves_and_balances():
    res = solve_cached("lazy_wave", "catenary", 10)
    W = total_weight("lazy_wave", res.positions)
    Fs = seabed_force("lazy_wave", res.positions)
    Rt, Rb = res.reaction_top, res.reaction_bottom
    vert = Rt[2] + Rb[2] + Fs - W
    horiz = Rt[0] + Rb[0]
    print(f"\n  lazy wave, 10 increments: {res.iterations} iterations "
          f"{res.iterations_per_increment} ({res.cutbacks} cut-backs); top tension "
          f"{res.top_tension:.1f} N, touchdown {res.touchdown_arc_length} m; reactions top "
          f"{Rt[:3].round(1)}, bottom {Rb[:3].round(1)}; weight {W:.1f} N, seabed {Fs:.1f} N; "
          f"vertical imbalance {vert / W:.1e}, horizontal {horiz / res.top_tension:.1e}")
    assert Rt[2] > 0.0  # the support holds the line up
    assert abs(vert) < 1e-6 * W
    assert abs(horiz) < 1e-6 * res.top_tension
    assert abs(Rt[1]) + abs(Rb[1]) < 1e-6 * res.top_tension  # planar scene
    # the buoyancy section rises into a wave: a hog bend above a sag bend
    z = res.positions[:, 2]
    model = build_line(scene("lazy_wave"))
    buoy = np.flatnonzero(model.section == 1)
    i_sag = int(np.argmin(z[: buoy[0] + 5]))
    assert z[buoy].max() > z[i_sag] + 50.0


def test_riser_global_equilibrium():
    res = riser_solution(1.0)
    W = total_weight("scr_1000m", res.positions)
    Fs = seabed_force("scr_1000m", res.positions)
    Rt, Rb = res.reaction_top, res.reaction_bottom
    horiz = Rt[0] + Rb[0]
    vert = Rt[2] + Rb[2] + Fs - W
    print(f"\n  riser: reactions top {Rt[:3].round(1)}, bottom {Rb[:3].round(1)}; weight {W:.1f}"
          f" N, seabed {Fs:.1f} N; horizontal imbalance {horiz / res.top_tension:.1e}, "
          f"vertical {vert / W:.1e}")
    assert abs(horiz) < 1e-6 * res.top_tension
    assert abs(vert) < 1e-6 * W
    # the line hangs towards -x: the support pulls it back (+x) and holds it up (+z)
    assert Rt[0] > 0.0 and Rt[2] > 0.0


def test_straight_start_folding_is_not_reported_as_converged():
    """From a straight start in 2 load increments on a coarse mesh (25 bodies of 73 m)
    Newton lands in a folded state: a body stretched by 7 %. It satisfies the equations,
    but it is no pipe; the solver must say so instead of returning it. (With the seabed
    reaction lumped at the nodes this happened even with 10 increments; with it
    distributed over the bodies, 3 or more increments reach the true equilibrium.)"""
    scene = load_scene(MODELS / "scr_1000m.toml")
    with pytest.raises(StaticsConvergenceError, match="inadmissible"):
        solve_statics(scene, bodies=25, init="straight", increments=2)
    # the same mesh from the catenary start is fine
    res = solve_statics(scene, bodies=25)
    assert res.top_tension == pytest.approx(853.8e3, rel=5e-3)
