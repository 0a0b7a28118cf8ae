"""Curvature-graded bodies (pipeline_fmu.grading): counts and bounds, the measured
accuracy gain over uniform bodies on the default riser, a dynamic run, scene round trip.

Fast: the statics of the riser take well under a second each (numba cache warm)."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from pipeline_fmu.grading import curvature_estimate, grade
from pipeline_fmu.line import build_line
from pipeline_fmu.motion import load_motion
from pipeline_fmu.scene import (Discretisation, SceneError, body_counts, load_scene,
                                scene_from_dict, scene_to_dict, write_scene)
from pipeline_fmu.simulation import simulate
from pipeline_fmu.statics import solve_statics

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"
HEAVE = ROOT / "examples" / "data" / "heave_2m_10s.csv"


def _graded(scene, **disc):
    return dataclasses.replace(scene, discretisation=dataclasses.replace(
        scene.discretisation, grading="curvature", **disc))


@pytest.fixture(scope="module")
def riser():
    return load_scene(MODELS / "scr_1000m.toml")


# ----------------------------------------------------------------------------------------
# (1) counts, bounds, sums
# ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("name, bodies", [("scr_1000m", 30), ("scr_1000m", 100),
                                          ("scr_1000m", 7), ("lazy_wave", 120),
                                          ("lazy_wave", 3)])
def test_exact_count_and_section_sums(name, bodies):
    scene = _graded(load_scene(MODELS / f"{name}.toml"), bodies=bodies)
    g = grade(scene)
    assert g.kind == "curvature" and g.note == ""
    assert sum(g.counts) == bodies and min(g.counts) >= 1
    assert body_counts(scene) == g.counts
    for sec, lengths in zip(scene.sections, g.lengths):
        assert np.all(lengths > 0.0)
        assert abs(math.fsum(lengths) - sec.length) <= 1e-12 * sec.length
    model = build_line(scene)
    assert model.n_bodies == bodies
    assert model.s[0] == 0.0 and abs(model.s[-1] - scene.length) <= 1e-12 * scene.length
    assert np.allclose(np.diff(model.s), model.L, rtol=0, atol=1e-12 * scene.length)
    assert abs(model.node_length.sum() - scene.length) <= 1e-12 * scene.length
    # tributary diameter: the length-weighted mean of the two half bodies
    DL = np.zeros(bodies + 1)
    DL[:-1] += 0.5 * model.diameter * model.L
    DL[1:] += 0.5 * model.diameter * model.L
    assert np.allclose(model.node_diameter * model.node_length, DL, rtol=1e-14)
    if bodies >= 30:  # really graded: the touchdown zone is finer than the rest
        assert model.L.max() / model.L.min() > 5.0


def test_grading_refines_touchdown(riser):
    model = build_line(_graded(riser), 100)
    st = solve_statics(riser, bodies=100)
    near = np.abs(0.5 * (model.s[1:] + model.s[:-1]) - st.touchdown_arc_length) < 20.0
    assert model.L[near].max() < 0.5 * riser.length / 100  # shorter than uniform there
    assert model.L.max() > riser.length / 100  # and longer elsewhere


def test_min_and_max_body_length_bounds(riser):
    for disc, h_min, h_max in ((dict(bodies=100, min_body_length=5.0), 5.0, None),
                               (dict(bodies=None, max_body_length=30.0), None, 30.0),
                               (dict(bodies=None, max_body_length=30.0, min_body_length=2.0),
                                2.0, 30.0)):
        scene = _graded(riser, **disc)
        L = np.concatenate(grade(scene).lengths)
        unbounded = np.concatenate(grade(_graded(riser, **{**disc, "min_body_length": None}))
                                   .lengths)
        if h_min is not None:
            assert unbounded.min() < h_min  # the bound is active, not vacuous
            assert L.min() >= h_min * (1.0 - 1e-12)
        if h_max is not None:
            assert L.max() <= h_max * (1.0 + 1e-12)
            assert L.max() > 0.8 * h_max  # straight parts get bodies of about h_max
        if "bodies" in disc and disc["bodies"] is not None:
            assert L.size == disc["bodies"]
        assert abs(math.fsum(L) - riser.length) <= 1e-12 * riser.length


def test_bodies_override_keeps_grading(riser):
    scene = _graded(riser, bodies=None, max_body_length=30.0)
    model = build_line(scene, 40)
    assert model.n_bodies == 40 and model.scene.discretisation.grading == "curvature"
    assert model.L.max() / model.L.min() > 5.0


def test_section_max_body_length_raises_count():
    lw = load_scene(MODELS / "lazy_wave.toml")
    secs = list(lw.sections)
    secs[1] = dataclasses.replace(secs[1], max_body_length=5.0)
    scene = _graded(dataclasses.replace(lw, sections=tuple(secs)), bodies=120)
    g = grade(scene)
    assert g.counts[1] >= 80 and g.lengths[1].max() <= 5.0 * (1 + 1e-12)


def test_infeasible_min_body_length_is_a_scene_error(riser, tmp_path):
    data = scene_to_dict(riser)
    data["discretisation"] = {"bodies": 100, "grading": "curvature", "min_body_length": 100.0}
    with pytest.raises(SceneError) as err:
        scene_from_dict(data, tmp_path / "bad.toml")
    assert err.value.key == "discretisation.min_body_length"
    assert "bad.toml" in str(err.value) and "do not fit" in str(err.value)
    data["discretisation"] = {"max_body_length": 10.0, "grading": "curvature",
                              "min_body_length": 20.0}
    with pytest.raises(SceneError, match="must not exceed"):
        scene_from_dict(data, tmp_path / "bad.toml")


def test_degenerate_scenes_degrade_to_uniform_with_a_reason(riser):
    cantilever = _graded(load_scene(MODELS / "paper_example.toml"))
    g = grade(cantilever)
    assert g.kind == "uniform" and "free end" in g.note
    assert build_line(cantilever).grading_note == g.note
    env = dataclasses.replace(riser.environment, seabed=None, water_depth=3000.0)
    vertical = _graded(dataclasses.replace(
        riser, environment=env, bottom=dataclasses.replace(riser.bottom,
                                                           position=(0.0, 0.0, -1000.0))))
    g = grade(vertical)
    assert g.kind == "uniform" and "straight" in g.note
    assert np.allclose(g.lengths[0], riser.length / 100)
    # free hanging (no seabed): graded by the catenary alone, and it solves
    hanging = _graded(dataclasses.replace(
        riser, environment=env, bottom=dataclasses.replace(riser.bottom,
                                                           position=(-1200.0, 0.0, -800.0))),
        bodies=40)
    g = grade(hanging)
    assert g.kind == "curvature" and sum(g.counts) == 40
    assert np.ptp(g.lengths[0]) > 1.0
    assert solve_statics(hanging).converged


def test_clamped_end_boundary_layer(riser):
    """A clamped top along the vertical, 12 deg off the catenary: the moment there decays
    within sqrt(EI/T) ~ 6 m; the grading puts its shortest bodies at the top."""
    clamped = _graded(dataclasses.replace(riser, top=dataclasses.replace(
        riser.top, type="clamped", axis=(0.0, 0.0, -1.0))))
    L = grade(clamped).lengths[0]
    assert np.argmin(L) == 0 and L[0] < 1.0
    est = curvature_estimate(clamped, np.array([0.0]))
    EI, T = riser.sections[0].EI, 8.5e5
    assert est.boundary_layer[0] == pytest.approx(math.radians(12.5) / math.sqrt(EI / T),
                                                  rel=0.05)


def test_point_loads_keep_node_index(riser):
    data = scene_to_dict(riser)
    data["discretisation"] = {"bodies": 50, "grading": "curvature"}
    data["point_loads"] = [{"node": 10, "force": [0.0, 0.0, -1000.0]},
                           {"node": -1, "force": [0.0, 0.0, -7.0]}]
    model = build_line(scene_from_dict(data))
    assert model.point_loads[10, 2] == -1000.0 and model.point_loads[50, 2] == -7.0
    data["point_loads"] = [{"node": 51, "force": [0.0, 0.0, -1.0]}]
    with pytest.raises(SceneError, match="out of range"):
        scene_from_dict(data)


# ----------------------------------------------------------------------------------------
# (2) measured accuracy gain, statics of the default riser
# ----------------------------------------------------------------------------------------

REFERENCE_BODIES = 800


def _key(st) -> tuple[float, float, float]:
    return float(np.max(st.bending_moment)), float(st.touchdown_arc_length), float(st.tension[0])


@pytest.fixture(scope="module")
def reference(riser):
    return _key(solve_statics(riser, bodies=REFERENCE_BODIES))


@pytest.mark.parametrize("bodies", [30, 50, 100])
def test_graded_beats_uniform_at_equal_bodies(riser, reference, bodies):
    M_ref, td_ref, T_ref = reference
    errs = {}
    for grading in ("uniform", "curvature"):
        scene = _graded(riser) if grading == "curvature" else riser
        M, td, T = _key(solve_statics(scene, bodies=bodies))
        errs[grading] = (abs(M / M_ref - 1.0), abs(td - td_ref), abs(T / T_ref - 1.0))
        print(f"{bodies:4d} bodies {grading:9s}: peak bending moment {errs[grading][0]:.2e}, "
              f"touchdown {errs[grading][1]:.3f} m, top tension {errs[grading][2]:.2e} "
              f"(reference {REFERENCE_BODIES} uniform bodies)")
    u, c = errs["uniform"], errs["curvature"]
    assert c[0] < u[0], "graded peak bending moment is not more accurate"
    assert c[1] < u[1], "graded touchdown point is not more accurate"


def test_graded_dynamics_run(riser):
    scene = _graded(riser, bodies=30)
    model = build_line(scene)
    assert model.L.max() / model.L.min() > 5.0
    res = simulate(scene, load_motion(HEAVE), duration=5.0)
    assert res.position.shape[1] == 31
    assert np.all(np.isfinite(res.top_tension))
    # the heave changes the top tension, but stays a few tens of percent about its mean
    assert 0.5e6 < np.min(res.top_tension) < np.max(res.top_tension) < 1.3e6


# ----------------------------------------------------------------------------------------
# (3) round trip
# ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("disc", [{"bodies": 60, "grading": "curvature"},
                                  {"bodies": 60, "grading": "curvature", "min_body_length": 2.5},
                                  {"max_body_length": 25.0, "grading": "curvature"}])
def test_round_trip_keeps_grading(riser, tmp_path, disc):
    data = scene_to_dict(riser)
    data["discretisation"] = dict(disc)
    scene = scene_from_dict(data, tmp_path / "g.toml")
    assert scene.discretisation == Discretisation(**disc)
    again = scene_from_dict(scene_to_dict(scene), scene.path)
    assert again == scene
    path = write_scene(scene, tmp_path / "written.toml")
    loaded = load_scene(path)
    assert loaded.discretisation == scene.discretisation
    assert body_counts(loaded) == body_counts(scene)
    assert all(np.array_equal(a, b) for a, b in zip(grade(loaded).lengths,
                                                     grade(scene).lengths))
