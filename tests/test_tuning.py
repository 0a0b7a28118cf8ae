"""pipeline-fmu tune: the cheapest setting within the tolerance of a refined reference.

A short (170 m) steel line hanging in 100 m of water between two pinned ends (no seabed),
a few bodies and a 12 s heave keep every run well under a second.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pipeline_fmu.cli import main
from pipeline_fmu.key_outputs import key_outputs, relative_errors, worst_error
from pipeline_fmu.motion import regular_heave
from pipeline_fmu.scene import load_scene
from pipeline_fmu.simulation import simulate
from pipeline_fmu.tuning import (TIMING_TIE, Setting, TuningInputError, parse_tolerance,
                                 tune, write_tuned_scene)

SCENE = """\
[scene]
name = "hang_100m"
description = "170 m steel pipe hanging between two pinned ends, 100 m water, no seabed"

[environment]
gravity = 9.81
medium = "water"
water_depth = 100.0
water_density = 1025.0

[[line.sections]]
name = "pipe"
length = 170.0
outer_diameter = 0.2731
wall_thickness = 0.0206
youngs_modulus = 207e9
poisson_ratio = 0.3
steel_density = 7850.0
contents_density = 0.0
drag_normal = 1.2
drag_tangential = 0.008
added_mass_normal = 1.0

[top]
type = "pinned"
position = [0.0, 0.0, 0.0]

[bottom]
type = "pinned"
position = [-120.0, 0.0, -100.0]

[discretisation]
bodies = 12

[dynamics]
time_step = 0.1
rho_inf = 0.8
"""

TOLERANCE = 0.02  # 2 %
DURATION = 12.0  # s
T_FROM = 4.0  # s, after the 4 s ramp
SEARCH = dict(max_bodies=12, ladder=(3, 4, 6, 8, 12), dts=(0.2, 0.1, 0.05),
              gradings=("uniform",), planars=("auto", "off"))


def _motion():
    return regular_heave(amplitude=1.0, period=8.0, ramp=4.0, duration=DURATION, dt=0.05)


def work(setting, bodies: int) -> float:
    """A deterministic cost [arbitrary s] for the tuner in these tests (its choice must not
    depend on timing noise): unknowns x time steps, 3 unknowns per node for a planar
    solve ("auto": the scene and the heave are planar), 6 otherwise; statics: unknowns."""
    steps = DURATION / setting.dt if setting.dt is not None else 1.0
    return 1e-6 * (bodies + 1) * (3 if setting.planar == "auto" else 6) * steps


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("tune") / "hang.toml"
    path.write_text(SCENE, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def motion_file(scene_file) -> Path:
    return _motion().to_csv(scene_file.with_name("heave.csv"))


@pytest.fixture(scope="module")
def tuned(scene_file):
    scene = load_scene(scene_file)
    return scene, tune(scene, _motion(), tolerance=TOLERANCE, duration=DURATION,
                       t_from=T_FROM, cost=work, **SEARCH)


def test_chosen_is_within_tolerance_of_an_independent_reference_run(tuned):
    scene, res = tuned
    assert res.chosen is not None and res.chosen.status == "ok"
    ref = res.reference.setting
    assert ref.bodies == 24 and ref.dt == pytest.approx(0.025)  # refined beyond the finest
    motion = _motion()
    ko_ref = key_outputs(simulate(ref.apply(scene), motion, DURATION), T_FROM)
    ko = key_outputs(simulate(res.chosen.setting.apply(scene), motion, DURATION), T_FROM)
    err = relative_errors(ko, ko_ref)
    assert worst_error(err) <= 100.0 * TOLERANCE
    for k, v in res.chosen.errors.items():  # the tuner's own errors are these
        assert v == pytest.approx(err[k], abs=1e-9) or (np.isnan(v) and np.isnan(err[k]))


def test_tuner_chose_a_cheapest_passing_and_a_cheaper_one_fails(tuned):
    """With the deterministic cost the choice is pinned: 12 uniform bodies, planar, at
    the coarsest step 0.2 s (worst error 1.23 %, measured; 8 bodies at 0.2 s: 2.42 %)."""
    _, res = tuned
    ch = res.chosen
    assert ch.setting == Setting(12, "uniform", "auto", 0.2, 0.8)
    for c in res.candidates:  # the injected cost ranked them, not the clock
        assert c.status == "failed" or c.wall_time == work(c.setting, c.n_bodies)
    assert res.chosen_wall_time == work(ch.setting, ch.n_bodies)
    ok = [c for c in res.candidates if c.status == "ok"]
    # the cheapest up to the timing noise, and of those tied in cost the most accurate
    tied = [c for c in ok if c.wall_time <= min(o.wall_time for o in ok) * (1 + TIMING_TIE)]
    assert ch in tied and ch.worst_percent == min(c.worst_percent for c in tied)
    # a setting cheaper by construction (fewer bodies, no shorter step) is in the table
    # and fails the tolerance: the tuner chose, it did not just take the finest
    cheaper = [c for c in res.candidates
               if c.setting.bodies < ch.setting.bodies and c.setting.dt >= ch.setting.dt]
    assert any(c.status == "inaccurate" and c.worst_percent > 100.0 * TOLERANCE for c in cheaper)
    # no full cross product: fewer runs than the settings space
    assert len(res.candidates) < len(SEARCH["ladder"]) * len(SEARCH["dts"]) * 2
    assert set(res.convergence.changes) == set(res.keys)


def test_written_scene_loads_with_the_chosen_settings(tuned, tmp_path):
    scene, res = tuned
    out = write_tuned_scene(scene, res, tmp_path / "hang_tuned.toml", "heave.csv")
    back = load_scene(out)
    s = res.chosen.setting
    assert back.discretisation.bodies == s.bodies
    assert back.discretisation.grading == s.grading
    assert back.discretisation.planar == s.planar
    assert back.dynamics.time_step == s.dt
    assert back.dynamics.rho_inf == s.rho_inf
    assert back.sections == scene.sections and back.top == scene.top
    text = out.read_text()
    assert text.startswith("# Tuned by pipeline-fmu tune")
    assert "tolerance 2 %" in text and "reference: 24 bodies" in text


def test_step_failure_is_a_failed_candidate_not_a_crash(scene_file, monkeypatch):
    import pipeline_fmu.simulation as simulation
    from pipeline_fmu.integrators import StepFailure

    real = simulation.simulate

    def flaky(scene, motion, duration, **kw):
        if scene.discretisation.bodies == 6:
            raise StepFailure("generalized-alpha at t = 1 s: no convergence (test)")
        return real(scene, motion, duration, **kw)

    monkeypatch.setattr(simulation, "simulate", flaky)
    res = tune(load_scene(scene_file), _motion(), tolerance=0.5, duration=6.0, t_from=4.0,
               max_bodies=8, ladder=(6, 8), dts=(0.2,), gradings=("uniform",),
               planars=("auto",), cost=work)
    failed = [c for c in res.candidates if c.status == "failed"]
    assert [c.setting.bodies for c in failed] == [6]
    assert "StepFailure" in failed[0].message and not np.isfinite(failed[0].wall_time)
    assert res.chosen is not None and res.chosen.setting.bodies == 8


def test_parse_tolerance():
    assert parse_tolerance("1%") == pytest.approx(0.01)
    assert parse_tolerance("0.01") == pytest.approx(0.01)
    assert parse_tolerance(" 2.5 % ") == pytest.approx(0.025)
    for bad in ("abc", "0", "-1%", "100%", "1.5", "nan", "%"):
        with pytest.raises(TuningInputError):
            parse_tolerance(bad)


@pytest.mark.parametrize("args, words", [
    (["--tolerance", "abc"], ["tolerance", "abc"]),
    (["--tolerance", "150%"], ["tolerance", "150%"]),
    (["--dt", "0.1,x"], ["--dt"]),
])
def test_cli_bad_arguments_exit_2(scene_file, capsys, args, words):
    assert main(["tune", str(scene_file)] + args) == 2
    err = capsys.readouterr().err
    assert all(w in err for w in words) and "Traceback" not in err


def test_cli_missing_files_and_own_input_exit_2(scene_file, tmp_path, capsys):
    assert main(["tune", str(tmp_path / "nope.toml")]) == 2
    err = capsys.readouterr().err
    assert "nope.toml" in err and "file not found" in err
    assert main(["tune", str(scene_file), "--motion", str(tmp_path / "nope.csv")]) == 2
    assert "nope.csv" in capsys.readouterr().err
    assert main(["tune", str(scene_file), "-o", str(scene_file)]) == 2
    assert "input scene" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())  # nothing written


def _reference_fails(monkeypatch):
    """Statics of the reference (2 x max_bodies = 8 bodies here) do not converge."""
    import pipeline_fmu.statics as statics
    from pipeline_fmu.statics import StaticsConvergenceError

    real = statics.solve_statics

    def failing(scene, *a, **kw):
        if scene.discretisation.bodies == 8:
            raise StaticsConvergenceError("Newton did not converge (test)", [[1.0]], 1, 1.0)
        return real(scene, *a, **kw)

    monkeypatch.setattr(statics, "solve_statics", failing)


def _write_offset_motion(folder: Path) -> list[str]:
    path = folder / "offset.csv"
    regular_heave(amplitude=1.0, period=8.0, ramp=4.0, duration=DURATION, dt=0.05,
                  position=(5.0, 0.0, 0.0)).to_csv(path)  # 5 m from the scene's top end
    return ["--motion", str(path)]


def _write_short_motion(folder: Path) -> list[str]:
    path = folder / "short.csv"
    regular_heave(amplitude=1.0, period=8.0, ramp=4.0, duration=2.0, dt=0.05).to_csv(path)
    return ["--motion", str(path), "--duration", "6"]


STATICS_ONLY = ["--max-bodies", "4", "--ladder", "3,4", "--grading", "uniform",
                "--planar", "auto"]
TUNE_FAILURES = {
    # name: (extra arguments (or a function of the folder giving them), patch, exit code,
    #        words in stderr)
    "nothing_within_tolerance": (["--tolerance", "1e-9"], None, 1,
                                 ["no candidate is within the tolerance", "no scene written"]),
    "reference_fails": ([], _reference_fails, 1, ["reference", "failed",
                                                  "StaticsConvergenceError"]),
    "motion_off_the_top": (_write_offset_motion, None, 2, ["top", "5 m"]),
    "duration_past_the_motion": (_write_short_motion, None, 2,
                                 ["runs past the end of the motion table"]),
    "t_from_outside": (lambda folder: ["--motion", str(_motion().to_csv(folder / "h.csv")),
                                       "--t-from", "50"], None, 2, ["t_from 50 s"]),
}


@pytest.mark.parametrize("case", sorted(TUNE_FAILURES))
def test_cli_failure_exit_codes(case, scene_file, tmp_path, capsys, monkeypatch):
    """The tuner's failure paths through the CLI: exit 1 when it cannot finish (nothing
    passes, the reference fails), exit 2 for input that does not fit; a message naming
    the cause, no traceback, no tuned scene written."""
    extra, patch, code, words = TUNE_FAILURES[case]
    folder = tmp_path / "in"
    folder.mkdir()
    if callable(extra):
        extra = extra(folder)
    if patch is not None:
        patch(monkeypatch)
    out = tmp_path / "tuned.toml"
    assert main(["tune", str(scene_file), *STATICS_ONLY, "--dt", "0.2", *extra,
                 "-o", str(out)]) == code
    err = capsys.readouterr().err
    print(f"\n{case}: exit {code}: {err.strip()}")
    assert all(w in err for w in words), err
    assert "Traceback" not in err
    assert not out.exists()


def test_cli_statics_only_non_tty(scene_file, tmp_path):
    """Without --motion only the statics are tuned; through pipes (not a terminal) the
    progress bar stays out of both streams and the table is plain lines."""
    out = tmp_path / "statics_tuned.toml"
    proc = subprocess.run([sys.executable, "-m", "pipeline_fmu", "tune", str(scene_file),
                           "--tolerance", "1%", "--max-bodies", "12", "--ladder",
                           "3,4,6,8,12", "--grading", "uniform", "--planar", "auto",
                           "-o", str(out)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "\r" not in proc.stdout and "\r" not in proc.stderr
    assert "statics: top_tension, bending_moment_max, touchdown_arc_length" in proc.stdout
    assert "internal modes per body: not implemented" in proc.stdout
    chosen = [ln for ln in proc.stdout.splitlines() if ln.startswith("chosen: ")]
    assert len(chosen) == 1
    bodies = int(chosen[0].split()[1])
    back = load_scene(out)
    assert back.discretisation.bodies == bodies < 24
    assert back.dynamics == load_scene(scene_file).dynamics  # statics tuning leaves dt
    assert "mode statics" in out.read_text()
    assert "inaccurate" in proc.stdout  # a coarser ladder rung failed: it chose


def test_build_tune_bad_input_exit_2_before_tuning(scene_file, tmp_path, capsys):
    from pipeline_fmu.cli import build_main

    fmu = tmp_path / "hang.fmu"
    assert build_main([str(scene_file), "-o", str(fmu), "--tune",
                       str(tmp_path / "nope.csv")]) == 2
    assert "nope.csv" in capsys.readouterr().err
    assert build_main([str(scene_file), "-o", str(tmp_path / "hang.zip"), "--tune",
                       str(tmp_path / "nope.csv")]) == 2
    assert ".fmu" in capsys.readouterr().err
    assert build_main([str(scene_file), "-o", str(fmu), "--tune", "m.csv",
                       "--tolerance", "x"]) == 2
    assert "tolerance" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
