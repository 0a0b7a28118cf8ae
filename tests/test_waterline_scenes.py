"""The splash-zone scenes (issue 12) and the [waves] stretching key: they load with the
scene loader, round-trip, and a bad stretching gives a clear message (exit code 2 from the
CLI, no traceback)."""
from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pipeline_fmu.catenary_two_weights import solve_two_weight_catenary
from pipeline_fmu.scene import (SceneError, load_scene, scene_from_dict, scene_to_dict,
                                write_scene)
from pipeline_fmu.stretching import STRETCHING_CODES

MODELS = Path(__file__).resolve().parents[1] / "models"
G = 9.81

BASE = """[scene]
name = "stretch"
[environment]
water_depth = 1000.0
[[line.sections]]
length = 1835.0
outer_diameter = 0.2731
wall_thickness = 0.0206
youngs_modulus = 207e9
steel_density = 7850.0
[top]
type = "pinned"
position = [0.0, 0.0, 0.0]
[bottom]
type = "pinned"
position = [-1200.0, 0.0, -1000.0]
[waves]
type = "regular"
height = 2.0
period = 10.0
"""


def test_stretching_codes_follow_the_scene_names():
    assert STRETCHING_CODES == {"none": 0, "vertical": 1, "wheeler": 2}


@pytest.mark.parametrize("name", ["splash_zone_hose", "jlay_500m_tower_top"])
def test_scenes_load_and_round_trip(tmp_path, name):
    s = load_scene(MODELS / f"{name}.toml")
    assert scene_from_dict(scene_to_dict(s), s.path) == s
    out = write_scene(s, tmp_path / f"{name}.toml")
    assert load_scene(out) == dataclasses.replace(s, path=str(out))


def test_splash_zone_scene_is_what_its_comments_say():
    s = load_scene(MODELS / "splash_zone_hose.toml")
    assert s.top.position == (0.0, 0.0, 15.0)
    assert s.waves.stretching == "wheeler" and s.waves.height == 10.0
    sec = s.sections[0]
    env = s.environment
    w_dry = sec.mass_per_length * G
    w_sub = sec.submerged_weight(env)
    assert w_sub == pytest.approx(317.18, abs=0.01)
    cat = solve_two_weight_catenary(s.top.position, s.bottom.position, s.length, w_dry,
                                    w_sub, sec.EA, seabed_z=-env.water_depth)
    assert cat.H == pytest.approx(17.31e3, abs=10.0)
    assert cat.top_tension == pytest.approx(82.54e3, abs=10.0)
    assert cat.waterline_tension == pytest.approx(64.88e3, abs=10.0)
    assert cat.dry_length == pytest.approx(15.44, abs=0.005)
    assert cat.touchdown == pytest.approx(212.58, abs=0.005)
    assert math.degrees(math.atan2(cat.H, cat.V_top)) == pytest.approx(12.1, abs=0.05)
    # the waterline's travel along the line under the wave: crest and trough heights
    # +-5 m over the local inclination (12 deg from vertical near the surface)
    st = cat.evaluate(np.linspace(0.0, 40.0, 4001))
    z = st.positions[:, 2]
    s_crest = float(np.interp(-5.0, -z, st.s))
    s_trough = float(np.interp(5.0, -z, st.s))
    assert s_crest == pytest.approx(10.3, abs=0.05)
    assert s_trough == pytest.approx(20.6, abs=0.05)


def test_jlay_tower_top_scene_is_what_its_comments_say():
    s = load_scene(MODELS / "jlay_500m_tower_top.toml")
    sec = s.sections[0]
    env = s.environment
    w_dry = sec.mass_per_length * G
    w_sub = sec.submerged_weight(env)
    assert s.top.position == (0.0, 0.0, 20.0) and s.top.tension == 348500.0
    for EA, T_top, angle in ((math.inf, 348.498e3, 5.0), (sec.EA, 348.469e3, 4.998)):
        cat = solve_two_weight_catenary(s.top.position, s.bottom.position, s.length, w_dry,
                                        w_sub, EA, seabed_z=-env.water_depth)
        assert cat.top_tension == pytest.approx(T_top, abs=5.0)
        assert math.degrees(math.atan2(cat.H, cat.V_top)) == pytest.approx(angle, abs=5e-4)
        assert cat.dry_length == pytest.approx(20.083, abs=0.002)


@pytest.mark.parametrize("value, phrase", [
    ('"wheelr"', "unknown stretching; expected one of none, vertical, wheeler; did you "
                 "mean 'wheeler'?"),
    ('"linear"', "unknown stretching; expected one of none, vertical, wheeler"),
    ("3", "expected a string"),
])
def test_bad_stretching(tmp_path, value, phrase):
    path = tmp_path / "bad.toml"
    path.write_text(BASE + f"stretching = {value}\n", encoding="utf-8")
    with pytest.raises(SceneError) as info:
        load_scene(path)
    msg = str(info.value)
    assert info.value.key == "waves.stretching"
    assert msg.startswith(f"{path}: waves.stretching = ")
    assert phrase in msg, msg


def test_stretching_default_and_values(tmp_path):
    path = tmp_path / "ok.toml"
    path.write_text(BASE, encoding="utf-8")
    assert load_scene(path).waves.stretching == "none"
    assert "stretching" not in scene_to_dict(load_scene(path))["waves"]
    for name in ("none", "vertical", "wheeler"):
        path.write_text(BASE + f'stretching = "{name}"\n', encoding="utf-8")
        s = load_scene(path)
        assert s.waves.stretching == name
        assert scene_from_dict(scene_to_dict(s), s.path) == s
    # DNV's name for linear extrapolation is read as the "vertical"
    path.write_text(BASE + 'stretching = "extrapolation"\n', encoding="utf-8")
    assert load_scene(path).waves.stretching == "vertical"


def test_cli_bad_stretching(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(BASE + 'stretching = "wheelr"\n', encoding="utf-8")
    proc = subprocess.run([sys.executable, "-m", "pipeline_fmu", "statics", str(path)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert str(path) in proc.stderr and "waves.stretching" in proc.stderr
