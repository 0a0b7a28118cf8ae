"""A top end heaved through the surface against MoorDyn's partial submergence (issue 12,
study A; docs/peer_waterline.md).

Data made elsewhere: MoorDyn's finest run (200 segments, dtM 0.2 ms) of
examples/peer_waterline_dynamics.py, its phase means in
examples/results/peer_waterline_dynamics.csv and its top tension every 0.05 s in
examples/results/peer_waterline_dynamics_series.csv. Ours runs here: the same scene and
motion at 20 bodies, dt 0.05 s (~5 s). Measured: the mean while the top is out of the
water +0.06 kN, the largest difference there 0.20 kN, in the water -0.07 kN (before the
wetted loads: -3.8 kN and 6.1 kN). Tolerances: 10x (0.6 kN on the means, 2 kN on the
largest difference).
"""
import csv
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))
import peer_waterline_dynamics as W  # noqa: E402


def moordyn_finest() -> dict:
    with open(W.OUT_CSV, newline="") as f:
        rows = [r for r in csv.DictReader(ln for ln in f if not ln.startswith("#"))
                if r["code"] == "moordyn"]
    return {k: float(v) for k, v in max(rows, key=lambda r: int(r["resolution"])).items()
            if k.endswith("_kN")}


@pytest.fixture(scope="module")
def ours():
    return W.run_ours(W.heave_through_surface(), 20, 0.05)


def test_top_tension_out_of_the_water_follows_moordyn(ours):
    row, t, T = ours
    md = moordyn_finest()
    assert abs(row["mean_out_kN"] - md["mean_out_kN"]) < 0.6, (row, md)
    assert abs(row["mean_in_kN"] - md["mean_in_kN"]) < 0.6, (row, md)
    series = W.read_series(W.SERIES_CSV)
    grid, z = series["time"], series["z_top"]
    _, out, _ = W.phases(grid, z)
    assert out.sum() > 200  # three out-of-water phases of ~10 s, sampled every 0.05 s
    d = np.interp(grid, t, T) - series["moordyn"]
    assert np.max(np.abs(d[out])) < 2.0e3, np.max(np.abs(d[out]))
