"""The boundaries examples/stability_map.py maps and we document, pinned on small cases so
that a regression shows up (the map itself: examples/figures/stability_map.png and
examples/results/stability_map.csv).

* Explicit RK4 runs at its step estimate (``Simulation(...).integrator.dt_estimate``) and
  stops with ExplicitInstability beyond it. Measured with the map (150 estimates of
  simulated time): the short stiff line (20 m steel tube, 10 and 20 bodies) and the riser
  at 50 ... 200 bodies run at 1.0 x and blow up from 1.1 x (the axial estimate is tight).
  The riser at 25 bodies is limited by the seabed damping instead (ok at 8.0 ms, blow-up
  from 8.7 ms); the estimate includes it (6.4 ms), so there it runs up to 1.25 x and blows
  up at 1.5 x (docs/design.md).
* Classic TMM on the tensioned beam: works (forward error <= 1e-6) up to L/lambda = 15,
  raises LossOfAccuracyError from 20 on (we document 25), at every body count 25 ... 400,
  never silently. tests/test_tmm.py pins this at 50, 100 and 200 bodies; here the same at
  25 and 400 bodies. Riccati: forward error <= 1e-6 everywhere.
* Generalized-alpha at 100 x the explicit limit on the riser (dt = 0.29 s) runs, stays
  finite and its peak top tension is within 1 % of the dt = 0.02 s run (measured 0.18 %
  over 8 s of the heave ramp).
  (The map: peak within 1 % up to dt = 0.5 s for rho_inf 0.5 ... 1, 0.2 s for rho_inf = 0,
  2.4-3 % off at 1 s, StepFailure only at 2 s with rho_inf = 1. With the seabed reaction
  lumped at the nodes, Newton stalled at the touchdown node from 0.5 s on.)
* Statics of the riser: the straight start in one increment without cut-backs fails,
  the catenary start converges (the map: from the catenary at every increment count 1 ... 20
  and body count 25 ... 400; from straight only sporadically, mostly at 200-400 bodies).
"""
from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from pipeline_fmu.integrators import ExplicitInstability, StepFailure
from pipeline_fmu.motion import load_motion
from pipeline_fmu.scene import load_scene
from pipeline_fmu.simulation import Simulation, simulate
from pipeline_fmu.statics import StaticsConvergenceError, solve_statics
from pipeline_fmu.tmm import LossOfAccuracyError, solve_chain
from pipeline_fmu.verification import taut_beam

ROOT = Path(__file__).resolve().parents[1]
RISER = ROOT / "models" / "scr_1000m.toml"
HEAVE = ROOT / "examples" / "data" / "heave_2m_10s.csv"


def _load_map():
    spec = importlib.util.spec_from_file_location("stability_map",
                                                  ROOT / "examples" / "stability_map.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


smap = _load_map()


# ----------------------------------------------------------------------------- explicit RK4
@pytest.fixture(scope="module")
def short_line():
    return smap.explicit_setup("line", 10)


@pytest.mark.parametrize("factor", [0.5, 1.0])
def test_explicit_stable_up_to_its_estimate(short_line, factor):
    res, est = smap.run_explicit("line", 10, factor, setup=short_line)
    assert not isinstance(res, ExplicitInstability), f"{factor} x {est:.3g} s: {res}"
    assert res.steps >= math.floor(150 / factor)
    for name in ("position", "velocity", "tension"):
        assert np.all(np.isfinite(getattr(res, name))), name


@pytest.mark.parametrize("factor", [1.5, 2.0, 4.0])
def test_explicit_detected_beyond_its_estimate(short_line, factor):
    res, est = smap.run_explicit("line", 10, factor, setup=short_line)
    assert isinstance(res, ExplicitInstability), f"{factor} x {est:.3g} s ran"
    assert isinstance(res, StepFailure)
    assert f"{est:.3g}" in str(res)
    assert np.all(np.isfinite(res.partial.position))


def test_explicit_riser_boundary():
    """The riser at 50 bodies: runs at 1.0 x its estimate (5.8 ms), blows up at 1.5 x."""
    setup = smap.explicit_setup("riser", 50)
    ok, est = smap.run_explicit("riser", 50, 1.0, setup=setup)
    assert not isinstance(ok, ExplicitInstability), ok
    assert est == pytest.approx(5.78e-3, rel=0.01)
    bad, _ = smap.run_explicit("riser", 50, 1.5, setup=setup)
    assert isinstance(bad, ExplicitInstability)


def test_explicit_estimate_covers_seabed_damping():
    """The seabed damping rate cBot D / (m + m_a) limits RK4 on the riser at 25 bodies
    (measured: fine at 8.7 ms, blow-up from 9.3 ms, while the axial estimate alone is
    11.6 ms); the estimate includes it (6.4 ms), so 1.0 x the estimate runs."""
    res, est = smap.run_explicit("riser", 25, 1.0)
    assert est < 9e-3
    assert not isinstance(res, ExplicitInstability), res


# ----------------------------------------------------------------------------- classic TMM
@pytest.mark.parametrize("bodies", [25, 400])
def test_classic_tmm_boundary_at_few_and_many_bodies(bodies):
    """tests/test_tmm.py pins the documented WORKS_UP_TO = 15 and DETECT_FROM = 25
    (examples/data/documented_limits.toml) at 50/100/200 bodies; the same holds at 25 and
    400 (errors against the refined banded referee)."""
    from test_tmm import DETECT_FROM, WORKS_UP_TO, referee, rel_err

    for ratio in (1.0, 10.0, WORKS_UP_TO):
        s = taut_beam(ratio, bodies)
        err = rel_err(solve_chain(s, "classic").x, referee(s))
        assert err < 1e-6, (ratio, err)
    for ratio in (DETECT_FROM, 40.0, 400.0):
        s = taut_beam(ratio, bodies)
        with pytest.raises(LossOfAccuracyError) as info:
            solve_chain(s, "classic")
        assert not info.value.backward_error <= 1e-9
        assert rel_err(solve_chain(s, "riccati").x, referee(s)) < 1e-8, ratio


# ----------------------------------------------------------------------------- generalized-alpha
def test_generalized_alpha_at_100x_the_explicit_limit():
    scene = load_scene(RISER)
    motion = load_motion(HEAVE)
    statics = solve_statics(scene)
    est = Simulation(scene, integrator="explicit", statics=statics).integrator.dt_estimate
    duration = 8.0
    big = simulate(scene, motion, duration, dt=100.0 * est, statics=statics)
    small = simulate(scene, motion, duration, dt=0.02, statics=statics)
    peak, peak_ref = big.top_tension.max(), small.top_tension.max()
    print(f"\nGA at dt = 100 x {est:.3g} s: {big.steps} steps, peak top tension "
          f"{peak / 1e3:.1f} kN vs {peak_ref / 1e3:.1f} kN at dt = 0.02 s "
          f"({peak / peak_ref - 1:+.2%}; dynamic range "
          f"{(peak_ref - statics.top_tension) / 1e3:.0f} kN)")
    assert big.steps == math.ceil(duration / (100.0 * est) - 1e-9)
    for name in ("position", "velocity", "tension"):
        assert np.all(np.isfinite(getattr(big, name))), name
    assert peak == pytest.approx(peak_ref, rel=0.01)
    assert peak_ref - statics.top_tension > 1e5  # the heave really loads the riser


# ----------------------------------------------------------------------------- statics
def test_catenary_start_converges_where_straight_does_not():
    scene = load_scene(RISER)
    with pytest.raises(StaticsConvergenceError):
        solve_statics(scene, init="straight", increments=1, cutbacks=0)
    res = solve_statics(scene, init="catenary", increments=1, cutbacks=0)
    assert res.converged
    assert res.top_tension == pytest.approx(0.854e6, rel=0.01)
