"""The riser's touchdown top tension against MoorDyn's converged run (issue 12, study B;
docs/peer_touchdown.md).

Data made elsewhere: examples/results/peer_touchdown_study.csv, MoorDyn 400 segments, dtM
0.2 ms, driven at a 2 ms coupling interval (``conv|base|moordyn|400|0.0002|0.002``). Ours
runs here: scr_1000m at 200 bodies, dt 0.05 s, planar, 50 s of the 2 m / 10 s heave
(~15 s). Measured (with the wetted loads, waterline 1daf10b): range +0.35 % (315.4
against 314.3 kN; the rest is MoorDyn's own segment and coupling convergence), mean
+0.1 kN, statics -0.1 kN. Tolerances: the mean and statics at 2 kN (10x the gap measured
before the wetted loads, 0.2 kN); the range at 3 % (about 10x): the issue's 8.6 %
(MoorDyn driven at 0.05 s intervals) fails it.
"""
import csv
import dataclasses
from pathlib import Path

import pytest

from pipeline_fmu.motion import load_motion
from pipeline_fmu.scene import load_scene
from pipeline_fmu.simulation import simulate
from pipeline_fmu.statics import solve_statics

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "examples" / "results" / "peer_touchdown_study.csv"
KEY = ("conv", "base", "moordyn", "400", "0.0002", "0.002")


def moordyn_row() -> dict:
    with open(STUDY, newline="") as f:
        rows = list(csv.DictReader(ln for ln in f if not ln.startswith("#")))
    for r in rows:
        if tuple(r[k] for k in ("group", "variant", "code", "resolution", "dt", "h")) == KEY:
            return {k: float(r[k]) for k in ("static_kN", "min_kN", "max_kN", "range_kN",
                                             "mean_kN")}
    raise AssertionError(f"{STUDY.name} has no row {KEY}")


@pytest.fixture(scope="module")
def ours():
    sc = load_scene(ROOT / "models" / "scr_1000m.toml")
    sc = dataclasses.replace(sc, discretisation=dataclasses.replace(
        sc.discretisation, bodies=200, planar="on"))
    res = simulate(sc, load_motion(ROOT / "examples" / "data" / "heave_2m_10s.csv"), 50.0,
                   dt=0.05, statics=solve_statics(sc))
    T = res.top_tension / 1e3
    s = res.time >= 20.0 - 1e-9
    return {"static_kN": T[0], "min_kN": T[s].min(), "max_kN": T[s].max(),
            "range_kN": T[s].max() - T[s].min(), "mean_kN": T[s].mean()}


def test_touchdown_range_and_mean_agree_with_converged_moordyn(ours):
    md = moordyn_row()
    assert abs(ours["static_kN"] - md["static_kN"]) < 2.0, (ours, md)
    assert abs(ours["mean_kN"] - md["mean_kN"]) < 2.0, (ours, md)
    assert abs(ours["range_kN"] / md["range_kN"] - 1.0) < 0.03, (ours, md)
    # and the extremes themselves, not only their difference (measured -0.9 / +0.3 kN)
    assert abs(ours["min_kN"] - md["min_kN"]) < 10.0 and abs(ours["max_kN"] - md["max_kN"]) \
        < 10.0, (ours, md)
