"""What `pipeline-fmu tune` writes and chooses: ties within the timing noise go to the
more accurate setting; the tuned file keeps the input's sections and comments and gets
its own name."""
import tomllib
from pathlib import Path

import pytest

from pipeline_fmu.scene import load_scene, scene_from_dict
from pipeline_fmu.tomledit import TomlEditError, set_keys
from pipeline_fmu.tuning import (TIMING_TIE, Candidate, Setting, choose, tuned_name,
                                 tuned_scene_text)

MODELS = Path(__file__).resolve().parents[1] / "models"


def _cand(wall, worst):
    return Candidate(Setting(10), 10, wall, {}, worst_percent=worst, status="ok")


def test_timing_ties_go_to_the_more_accurate():
    # the case: 80 uniform bodies 0.69 % in 12.3 ms vs the scene 0.42 % in 12.1 ms
    given, uniform80 = _cand(12.1e-3, 0.42), _cand(12.3e-3, 0.69)
    assert choose([uniform80, given]) is given and choose([given, uniform80]) is given
    slower_better = _cand(12.3e-3, 0.30)  # tied in cost and more accurate: it wins
    assert choose([given, uniform80, slower_better]) is slower_better
    # clearly cheaper (beyond the tie) wins even if less accurate
    fast = _cand(12.1e-3 / (1 + TIMING_TIE) * 0.99, 0.9)
    assert choose([given, uniform80, slower_better, fast]) is fast
    assert choose([]) is None


def test_tuned_file_keeps_geometry_comments_and_gets_its_name():
    scene = load_scene(MODELS / "scr_1000m.toml")
    tuned = Setting(64, "curvature", "auto", 0.2, 0.8).apply(scene)
    tuned = tuned.__class__(**{**tuned.__dict__, "name": tuned_name(scene.name)})
    text = tuned_scene_text(scene, tuned)
    original = (MODELS / "scr_1000m.toml").read_text()
    # every comment of the input survives, and the section keeps its geometry route
    assert [ln for ln in original.splitlines() if ln.lstrip().startswith("#")] == \
        [ln for ln in text.splitlines() if ln.lstrip().startswith("#")]
    data = tomllib.loads(text)
    assert data["line"]["sections"][0]["wall_thickness"] == 0.0206
    assert "EA" not in data["line"]["sections"][0]
    assert data["scene"]["name"] == "scr_1000m_tuned"
    assert data["discretisation"] == {"bodies": 64, "grading": "curvature", "planar": "auto"}
    assert scene_from_dict(data, scene.path) == tuned
    assert tuned_name("scr_1000m_tuned") == "scr_1000m_tuned"


def test_tuned_lazy_wave_keeps_its_buoyancy_modules():
    scene = load_scene(MODELS / "lazy_wave.toml")
    tuned = Setting(80, "uniform", "off").apply(scene)
    tuned = tuned.__class__(**{**tuned.__dict__, "name": tuned_name(scene.name)})
    data = tomllib.loads(tuned_scene_text(scene, tuned))
    assert data["line"]["sections"][1]["buoyancy_modules"]["net_buoyancy"] == 4322.5
    assert data["discretisation"]["bodies"] == 80 and data["discretisation"]["planar"] == "off"


def test_set_keys_edits_in_place():
    text = "# head\n[a]\nx = 1  # keep me\ny = 'q'\n\n[b]\nz = 2\n"
    out = set_keys(text, {"a": {"x": 5, "y": None, "w": True}, "c": {"k": 1.5}})
    assert out == "# head\n[a]\nx = 5  # keep me\nw = true\n\n[b]\nz = 2\n\n[c]\nk = 1.5\n"
    with pytest.raises(TomlEditError):
        set_keys("a = { x = 1 }\n", {"a": {"x": 2}})
