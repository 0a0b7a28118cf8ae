"""The compiled time step and statics against the step as it was before it was compiled
(issue 11).

1. In-process oracle (tests/oracle_step.py: the pre-change Python Newton loops, verbatim):
   the compiled generalized-alpha with ``newton="full"`` (the same algorithm: the same
   predictor, iteration matrix at every iteration, backtracking, convergence test) must
   agree with it to 1e-10 on positions, velocities, tensions and bending moments (relative
   to each quantity's largest value), with the same Newton iteration counts; the compiled
   statics likewise with the pre-change static Newton. Both run in the same process on
   the same CPU, so only the order of floating-point operations differs.
2. The committed pre-change results (tests/data/step_reference.npz, written by the
   Python step of main at 3ef1e3f through tests/step_cases.py): the default compiled step
   (modified Newton) on the same four cases: statics to 1e-10, and the key outputs of
   20 s of dynamics within the accuracy study's reference tolerance (0.1 %; measured
   <= 0.01 %). Instantaneous values are not compared: Newton stops at 1e-6 of the line's
   weight, and where a touchdown node lands a step may need halving under one Newton
   variant and not under the other, which changes the time discretisation of that step:
   the samples of the flexjoint riser's tension differ from the reference by 0.47 %, those
   of the other three cases by at most 6.4e-6 (the riser's key outputs at Newton
   tolerance 1e-6 against 1e-9: at most 0.008 %).
"""
from __future__ import annotations

import functools

import numpy as np
import pytest

from oracle_step import oracle_newton, oracle_simulate
from step_cases import CASES, REFERENCE, case_setup, run_case

from pipeline_fmu.line import build_line
from pipeline_fmu.plane import planar_solver
from pipeline_fmu.simulation import Simulation, simulate
from pipeline_fmu.start import start_configuration
from pipeline_fmu.statics import solve_statics


def rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@functools.lru_cache(maxsize=None)
def setup(name):
    sc, bodies, motion = case_setup(name)
    return sc, bodies, motion, solve_statics(sc, bodies=bodies)


ORACLE_SECONDS = 20.0


@pytest.mark.parametrize("name", CASES)
def test_full_newton_matches_the_pre_change_step(name):
    sc, bodies, motion, st = setup(name)
    new = simulate(sc, motion, ORACLE_SECONDS, bodies=bodies, statics=st, newton="full")
    sim = Simulation(sc, bodies=bodies, statics=st, vessel_attitude=tuple(motion.attitude[0]),
                     motion=motion)
    old = oracle_simulate(sim, motion, ORACLE_SECONDS)
    errs = {k: rel(getattr(new, k), old[k]) for k in
            ("position", "velocity", "tension", "bending_moment", "top_force")}
    print(f"\n{name}: " + ", ".join(f"{k} {v:.1e}" for k, v in errs.items())
          + f"; iterations {new.newton_iterations.sum()} / {old['newton_iterations'].sum()}")
    assert np.array_equal(new.newton_iterations, old["newton_iterations"])
    for k, v in errs.items():
        assert v <= 1e-10, (k, errs)
    td_new, td_old = new.touchdown, old["touchdown"]
    assert np.array_equal(td_new < 0.0, td_old < 0.0)  # -1: no seabed contact
    ok = td_old >= 0.0
    assert np.all(np.abs(td_new[ok] - td_old[ok]) <= 1e-10 * sc.length)


@pytest.mark.parametrize("name", ["riser_planar", "jlay_barge", "lazy_wave_loads"])
def test_statics_newton_matches_the_pre_change_one(name):
    sc, bodies, _, st = setup(name)
    model = build_line(sc, bodies)
    start = start_configuration(model, sc.statics.start)
    solver, _ = planar_solver(sc, "riccati", sc.discretisation.planar)
    s = sc.statics
    cfg, its, cuts = oracle_newton(model, start, solver, s.increments, s.force_tolerance,
                                   s.displacement_tolerance, s.max_iterations, s.cutbacks)
    print(f"\n{name}: statics iterations {st.iterations_per_increment} (oracle {its}), "
          f"cut-backs {st.cutbacks} ({cuts}), positions {rel(st.positions, cfg.r):.1e}")
    assert st.iterations_per_increment == its and st.cutbacks == cuts
    assert rel(st.positions, cfg.r) <= 1e-10
    assert rel(st.orientations, cfg.R) <= 1e-10


# statics: the same equations and the same Newton (measured ~1e-16 on positions and 5e-12
# on tensions); dynamics: the key outputs may move by less than the accuracy study's
# reference tolerance (examples/accuracy_vs_speed.py REF_TOL, 0.1 %; "a result that moves by
# more than the tolerance of the reference is a bug", issue 11)
STATICS_TOLERANCE = {"statics_positions": 1e-10, "statics_tension": 1e-9}
KEY_OUTPUT_TOLERANCE = 0.1  # %


@pytest.mark.parametrize("name", CASES)
def test_default_step_matches_the_committed_pre_change_results(name):
    from pipeline_fmu.key_outputs import KEYS

    ref = np.load(REFERENCE)
    out = run_case(name)
    errs = {k: rel(out[k], ref[f"{name}/{k}"]) for k in STATICS_TOLERANCE}
    ko, ko_ref = out["key_outputs"], ref[f"{name}/key_outputs"]
    # a tensioner holds the top tension constant: its RMS is Newton's residual noise
    # (0.1 N on 318 kN in the reference), not compared, as in examples/accuracy_vs_speed.py;
    # it must stay noise
    tensioner = case_setup(name)[0].top.type == "tensioner"
    if tensioner:
        rms = dict(zip(KEYS, ko))["top_tension_rms"]
        assert rms <= 1e-5 * dict(zip(KEYS, ko))["top_tension_max"], rms
    ko_err = {k: 100.0 * abs(a - b) / abs(b) for k, a, b in zip(KEYS, ko, ko_ref)
              if np.isfinite(b) and b != 0.0 and not (tensioner and k == "top_tension_rms")}
    print(f"\n{name} (reference made in {ref['commit']}): "
          + ", ".join(f"{k} {v:.1e}" for k, v in errs.items()) + "; key outputs "
          + ", ".join(f"{k} {v:.3f} %" for k, v in ko_err.items())
          + f"; iterations {out['newton_iterations'].sum()} (pre-change "
            f"{ref[f'{name}/newton_iterations'].sum()})")
    assert bool(out["planar"]) == bool(ref[f"{name}/planar"])
    for k, v in errs.items():
        assert v <= STATICS_TOLERANCE[k], (k, errs)
    assert np.array_equal(np.isfinite(ko), np.isfinite(ko_ref))
    for k, v in ko_err.items():
        assert v <= KEY_OUTPUT_TOLERANCE, (k, ko_err)


def test_a_coarse_slack_line_is_refused_with_what_to_change():
    """The 170 m slack jumper at 10 bodies under a 10 m / 27 s surge: one body's ends
    turn by more than BEND_LIMIT relative to each other at t ~ 80 s (before the check, the
    run went on through a spurious state, a body stretched at almost no tension, and
    stopped at 89.6 s with "Newton did not converge ... halved 4 times"). It stops with
    the body, its rotation and the number of bodies to use; at 20 bodies the largest
    rotation across a body is 0.35 rad and the run finishes."""
    from pipeline_fmu.integrators import StepFailure
    from pipeline_fmu.integrators.generalized_alpha import BEND_LIMIT
    from pipeline_fmu.motion import TopMotion
    from pipeline_fmu.scene import load_scene

    sc = load_scene(REFERENCE.parents[2] / "models" / "jumper_170m.toml")
    t = np.arange(0.0, 90.0 + 1e-9, 0.01)
    s = np.minimum(t / 27.0, 1.0)
    f = s**3 * (6 * s**2 - 15 * s + 10)
    df = np.where(t < 27.0, 30 * s**2 * (s - 1) ** 2 / 27.0, 0.0)
    w = 2 * np.pi / 27.0
    pos = np.tile([0.0, 0.0, -5.0], (t.size, 1))
    pos[:, 0] += 10.0 * f * np.sin(w * t)
    vel = np.zeros_like(pos)
    vel[:, 0] = 10.0 * (df * np.sin(w * t) + f * w * np.cos(w * t))
    z = np.zeros_like(pos)
    motion = TopMotion(time=t, position=pos, attitude=z, velocity=vel, angular_velocity=z,
                       tensioner_force=None)
    with pytest.raises(StepFailure) as info:
        simulate(sc, motion, 90.0, dt=0.1, bodies=10)
    msg = str(info.value)
    print("\n" + msg)
    import re
    need = re.search(r"use about (\d+) bodies", msg)
    assert f"({BEND_LIMIT:g} rad)" in msg and need and 15 <= int(need.group(1)) <= 30
    assert "did not converge" not in msg
    assert info.value.partial.time[-1] > 70.0  # it ran most of the way
    res = simulate(sc, motion, 90.0, dt=0.2, bodies=20)
    assert np.all(np.isfinite(res.tension))
