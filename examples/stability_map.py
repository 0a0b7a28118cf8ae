"""Stability map: where each method works, fails or is inaccurate.

One panel per method, colour-coded cells (ok / inaccurate / failed), with the boundary we
document drawn as a line; one CSV row per cell.

=====================  ==============================================================
method                 axes, and what counts as ok / inaccurate / failed
=====================  ==============================================================
explicit RK4           dt / stability estimate (``Simulation(...).integrator.dt_estimate``,
                       0.25 .. 8) x case: a short stiff line (20 m steel tube in air, the
                       line of tests/test_dynamics.py, 10 and 20 bodies; top moved 2 cm
                       sideways in 0.2 s) and the riser (scr_1000m under the 2 m / 10 s heave)
                       at 25 ... 200 bodies; 150 estimates of simulated time.
                       failed = ExplicitInstability; inaccurate = ran, but the top tension
                       history is off the 0.25 x run by more than 1 % of the static tension.
generalized-alpha      dt (0.005 .. 2 s) x rho_inf (0, 0.5, 0.8, 1) on the riser (100 bodies)
                       under the heave for 20 s. ok = runs and the peak top tension is within
                       1 % of the reference (dt = 0.0025 s, rho_inf = 0.8); inaccurate = off
                       by more; failed = StepFailure.
classic TMM            L/lambda (1 .. 400) x bodies (25 .. 400) on the tensioned beam of
                       tests/test_tmm.py (straight, clamped-clamped, stretched to T = 100 kN,
                       EI = T (L / ratio)^2, lateral load). failed = LossOfAccuracyError;
                       inaccurate = returned, but forward error > 1e-6 against 'banded'.
Riccati TMM            the same axes and criteria.
Newton from straight   load increments (1 .. 20, cutbacks = 0) x bodies on the riser.
                       failed = StaticsConvergenceError; inaccurate = converged, but to a
                       different equilibrium (top tension > 1 % off the catenary-start one).
Newton from catenary   the same.
MoorDyn                dtM (0.1 .. 5 ms) x segments (25 .. 400) on the riser, the top held
                       (run_moordyn, 5 s, the peer driver's default dynamic-relaxation initial
                       condition). failed = status 'failed'; inaccurate = ran, but the hold's
                       top tension strays > 1 % from our static top tension.
=====================  ==============================================================

Measured (full map; the boundaries are the constants below, tests/test_stability_map.py
pins them):

- explicit RK4: runs at 1.0 x its estimate and blows up from 1.1 x (short line at 10 and 20
  bodies, riser at 50/100/200). Riser at 25 bodies: the seabed damping limits it (~8.0 ms
  ok, 8.7 ms blows up, at any mesh); the estimate includes it (6.4 ms), so 1.5 x runs.
- generalized-alpha: peak top tension within 1 % up to dt = 0.5 s for rho_inf 0.5 ... 1
  (0.09-0.25 %), 0.2 s for rho_inf = 0 (0.17 %; 2.4 % at 0.5 s); 2.4-3 % off at 1 s;
  StepFailure only at 2 s with rho_inf = 1 (the others run there, 20-56 % off). With the
  seabed reaction lumped at the nodes (before the distributed contact of loads.seabed_contact)
  it was within 1 % only up to 0.1 s and Newton stalled at the touchdown node from 0.5 s.
- classic TMM: ok up to L/lambda = 15, LossOfAccuracyError from 20, at 25 ... 400 bodies;
  never a silent wrong answer. Riccati: ok everywhere.
- Newton from the catenary: converges everywhere. From straight: never at 50 and 100 bodies,
  once at 25 (7 increments), sporadically at 200 (4, 6, 7, 10-18) and 400 (3, 4, 7-20);
  never to a wrong branch.
- MoorDyn: stable up to dtM = 4 ms at 25/50 segments (seabed damping), 3 ms at 100, 1 ms at
  200, 0.5 ms at 400; one step beyond, the hold runs but its tension strays 13-15 %, then
  Init fails (NaN). The stable holds are within 0.15 % of our static top tension.

Outputs: examples/figures/stability_map.png and examples/results/stability_map.csv (with
--quick: stability_map_quick.png / .csv, so the full map is not overwritten). CSV columns:
method, case, x_name, x, y_name, y, status, metric_name, metric, threshold, wall_time_s,
detail.

Run:   .venv/bin/python examples/stability_map.py --jobs 2    (full map, ~12 min on 2 cores;
                                                               ~22 min in one process)
       .venv/bin/python examples/stability_map.py --quick     (small grids, ~1 min)
       .venv/bin/python examples/stability_map.py --only explicit   (rerun one section, keep
                                                               the other cells of the CSV)
       .venv/bin/python examples/stability_map.py --plot-only (redraw from the CSV)

The CSV starts with '#' lines: the git commit (and uncommitted package files) each
section was run on.

Only MoorDyn needs the ``moordyn`` package; without it its panel is left empty.
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run from a checkout without installing
    sys.path.insert(0, str(ROOT))

from pipeline_fmu.integrators import ExplicitInstability, StepFailure  # noqa: E402
from pipeline_fmu.motion import TopMotion, load_motion  # noqa: E402
from pipeline_fmu.scene import load_scene, scene_from_dict  # noqa: E402
from pipeline_fmu.simulation import Simulation, simulate  # noqa: E402
from pipeline_fmu.statics import StaticsConvergenceError, solve_statics  # noqa: E402
from pipeline_fmu.tmm import LossOfAccuracyError, solve_chain  # noqa: E402
from pipeline_fmu.verification import taut_beam  # noqa: E402

RISER = ROOT / "models" / "scr_1000m.toml"
HEAVE = ROOT / "examples" / "data" / "heave_2m_10s.csv"
FIGURE = ROOT / "examples" / "figures" / "stability_map.png"
TABLE = ROOT / "examples" / "results" / "stability_map.csv"

OK, INACCURATE, FAILED = "ok", "inaccurate", "failed"
STATUSES = (OK, INACCURATE, FAILED)

# ----------------------------------------------------------------------------- what we document
# (examples/data/documented_limits.toml; tests/test_stability_map.py and tests/test_tmm.py
# read the same file and pin the limits on small cases)
LIMITS_FILE = ROOT / "examples" / "data" / "documented_limits.toml"
with open(LIMITS_FILE, "rb") as _fh:
    LIMITS = tomllib.load(_fh)
EXPLICIT_STABLE_UP_TO = LIMITS["explicit"]["stable_up_to"]  # x dt_estimate
EXPLICIT_FAILS_FROM = LIMITS["explicit"]["fails_from"]
CLASSIC_WORKS_UP_TO = LIMITS["classic_tmm"]["works_up_to"]  # L/lambda
CLASSIC_DETECT_FROM = LIMITS["classic_tmm"]["detect_from"]
GA_ACCURATE_UP_TO = {float(r): dt for r, dt in
                     LIMITS["generalized_alpha"]["accurate_up_to"].items()}  # rho_inf -> dt [s]
GA_FAILS_FROM = LIMITS["generalized_alpha"]["fails_from"]  # s
MOORDYN_DTM_100 = LIMITS["moordyn"]["dtm_100"]  # s
MOORDYN_DTM_CAP = LIMITS["moordyn"]["dtm_cap"]  # s

ACCURACY = 0.01  # relative tolerance of 'ok' for tensions
FORWARD_ERROR = 1e-6  # TMM forward error tolerance against 'banded'


# ----------------------------------------------------------------------------- grids
def grids(quick: bool) -> dict:
    if quick:
        return dict(
            explicit_factors=(0.5, 1.0, 1.5, 2.0, 4.0),
            explicit_cases=(("line", 10), ("riser", 25), ("riser", 50)),
            ga_dts=(0.05, 0.2, 1.0), ga_rhos=(0.0, 0.8), ga_bodies=50, ga_duration=20.0,
            ga_ref_dt=0.01,
            tmm_ratios=(1, 10, 15, 25, 100, 400), tmm_bodies=(25, 400),
            newton_increments=(1, 2, 5, 10, 20), newton_bodies=(25, 100),
            md_dtms=(0.5e-3, 2e-3, 5e-3), md_segments=(25, 100), md_duration=5.0,
        )
    return dict(
        explicit_factors=(0.25, 0.5, 0.75, 0.9, 1.0, 1.1, 1.25, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0),
        explicit_cases=(("line", 10), ("line", 20), ("riser", 25), ("riser", 50),
                        ("riser", 100), ("riser", 200)),
        ga_dts=(0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0),
        ga_rhos=(0.0, 0.5, 0.8, 1.0), ga_bodies=100, ga_duration=20.0, ga_ref_dt=0.0025,
        tmm_ratios=(1, 2, 5, 10, 15, 20, 25, 30, 40, 50, 100, 200, 400),
        tmm_bodies=(25, 50, 100, 200, 400),
        newton_increments=tuple(range(1, 21)), newton_bodies=(25, 50, 100, 200, 400),
        md_dtms=(0.1e-3, 0.2e-3, 0.5e-3, 1e-3, 2e-3, 3e-3, 4e-3, 5e-3),
        md_segments=(25, 50, 100, 200, 400), md_duration=5.0,
    )


def cell(method, case, x_name, x, y_name, y, status, metric_name="", metric=float("nan"),
         threshold=float("nan"), wall=float("nan"), detail="") -> dict:
    return dict(method=method, case=case, x_name=x_name, x=x, y_name=y_name, y=y,
                status=status, metric_name=metric_name, metric=metric, threshold=threshold,
                wall_time_s=wall, detail=" ".join(str(detail).split())[:200])


def log(msg: str) -> None:
    print(msg, flush=True)


# ----------------------------------------------------------------------------- scenes
def riser_scene():
    return load_scene(RISER)


def short_line_scene(bodies: int = 10):
    """20 m steel tube (D 0.1 m, wall 10 mm: EA = 5.9e8 N, 22 kg/m, c = 5.2 km/s) hanging
    in air from a pinned top, free bottom (tests/test_dynamics.py: steel_line_scene)."""
    return scene_from_dict({
        "scene": {"name": "steel_line"},
        "environment": {"gravity": 9.81, "medium": "air"},
        "line": {"sections": [{"length": 20.0, "outer_diameter": 0.1, "wall_thickness": 0.01,
                               "youngs_modulus": 2.07e11, "steel_density": 7850.0}]},
        "top": {"type": "pinned", "position": [0.0, 0.0, 0.0]},
        "bottom": {"type": "free", "position": [0.0, 0.0, -20.0]},
        "discretisation": {"bodies": bodies},
        "statics": {"start": "straight", "increments": 1},
    })


def smooth_motion(duration: float, samples: int, amplitude: float, period: float,
                  axis: int = 0) -> TopMotion:
    """Top end moving along ``axis`` by x(t) = A/4 (1 - cos(2 pi t / period))^2 (zero
    velocity and acceleration at t = 0), exact velocity column."""
    t = np.linspace(0.0, duration, samples)
    w = 2.0 * math.pi / period
    pos = np.zeros((t.size, 3))
    vel = np.zeros_like(pos)
    pos[:, axis] = amplitude / 4.0 * (1.0 - np.cos(w * t)) ** 2
    vel[:, axis] = amplitude / 2.0 * (1.0 - np.cos(w * t)) * w * np.sin(w * t)
    zero = np.zeros_like(pos)
    return TopMotion(t, pos, zero, vel, zero, source="smooth_motion")


def explicit_setup(kind: str, bodies: int):
    """(scene, motion, statics, dt_estimate) of an explicit-RK4 case."""
    if kind == "line":
        scene = short_line_scene(bodies)
        motion = smooth_motion(0.2, 2001, 0.02, 0.2)
    else:
        scene = riser_scene()
        motion = load_motion(HEAVE)
    statics = solve_statics(scene, bodies=bodies)
    est = Simulation(scene, bodies=bodies, integrator="explicit",
                     statics=statics).integrator.dt_estimate
    return scene, motion, statics, est


def run_explicit(kind: str, bodies: int, factor: float, estimates: float = 150.0,
                 setup=None):
    """Explicit RK4 at dt = factor x dt_estimate for ``estimates`` x dt_estimate of
    simulated time. Returns (SimulationResult or the ExplicitInstability, dt_estimate)."""
    scene, motion, statics, est = setup or explicit_setup(kind, bodies)
    try:
        return simulate(scene, motion, estimates * est, dt=factor * est, bodies=bodies,
                        integrator="explicit", statics=statics), est
    except ExplicitInstability as exc:
        return exc, est


def tmm_cell(method: str, ratio: float, bodies: int):
    """(status, forward error or reported backward error, detail) of one TMM solve."""
    s = taut_beam(ratio, bodies)
    ref = solve_chain(s, "banded").x
    try:
        x = solve_chain(s, method).x
    except LossOfAccuracyError as exc:
        return FAILED, exc.backward_error, "LossOfAccuracyError"
    err = float(np.max(np.abs(x - ref)) / np.max(np.abs(ref)))
    if not np.isfinite(err) or err > FORWARD_ERROR:
        return INACCURATE, err, "returned silently"
    return OK, err, ""


# ----------------------------------------------------------------------------- sections
def section_explicit(g: dict) -> list[dict]:
    rows = []
    for kind, n in g["explicit_cases"]:
        setup = explicit_setup(kind, n)
        scene, motion, statics, est = setup
        T0 = statics.top_tension
        case = f"{'short line' if kind == 'line' else 'riser'} {n}"
        ref = None
        for f in sorted(g["explicit_factors"]):
            t0 = time.perf_counter()
            res, _ = run_explicit(kind, n, f, setup=setup)
            wall = time.perf_counter() - t0
            if isinstance(res, ExplicitInstability):
                status, metric = FAILED, float("nan")
                detail = f"ExplicitInstability after {res.partial.steps} steps"
            else:
                if ref is None:
                    ref = res
                dev = np.interp(res.time, ref.time, ref.top_tension) - res.top_tension
                metric = float(np.max(np.abs(dev)) / T0)
                status = OK if metric <= ACCURACY else INACCURATE
                detail = f"{res.steps} steps"
            rows.append(cell("explicit RK4", case, "dt / estimate", f, "case", case, status,
                             "max |T - T_ref| / T_static", metric, ACCURACY, wall,
                             f"estimate {est:.4g} s, dt {f * est:.4g} s; {detail}"))
            log(f"  explicit {case:14} {f:5.2f} x {est:.3g} s: {status:10} {detail}")
    return rows


def section_ga(g: dict) -> list[dict]:
    scene = riser_scene()
    motion = load_motion(HEAVE)
    n, duration = g["ga_bodies"], g["ga_duration"]
    statics = solve_statics(scene, bodies=n)
    t0 = time.perf_counter()
    ref = simulate(scene, motion, duration, dt=g["ga_ref_dt"], bodies=n, rho_inf=0.8,
                   statics=statics)
    peak_ref = float(ref.top_tension.max())
    log(f"  GA reference ({n} bodies, dt {g['ga_ref_dt']} s, rho_inf 0.8): peak top tension "
        f"{peak_ref / 1e3:.2f} kN ({time.perf_counter() - t0:.0f} s)")
    rows = []
    for rho in g["ga_rhos"]:
        for dt in g["ga_dts"]:
            t0 = time.perf_counter()
            try:
                res = simulate(scene, motion, duration, dt=dt, bodies=n, rho_inf=rho,
                               statics=statics)
                peak = float(res.top_tension.max())
                metric = abs(peak / peak_ref - 1.0)
                status = OK if metric <= ACCURACY else INACCURATE
                detail = (f"peak {peak / 1e3:.1f} kN vs {peak_ref / 1e3:.1f} kN; "
                          f"{int(res.newton_iterations.sum())} Newton iterations")
            except StepFailure as exc:
                status, metric = FAILED, float("nan")
                detail = f"StepFailure: {exc}"
            wall = time.perf_counter() - t0
            rows.append(cell("generalized-alpha", f"riser {n}", "dt [s]", dt, "rho_inf", rho,
                             status, f"|peak T / peak T_ref - 1| (T_ref: dt {g['ga_ref_dt']:g} s, "
                             "rho_inf 0.8)", metric, ACCURACY, wall,
                             detail))
            log(f"  GA rho_inf {rho:3.1f} dt {dt:6.3f} s: {status:10} {metric:.2%}  "
                f"({wall:.0f} s) {detail[:110]}")
    return rows


def section_tmm(g: dict) -> list[dict]:
    rows = []
    for method, label in (("classic", "classic TMM"), ("riccati", "Riccati TMM")):
        for n in g["tmm_bodies"]:
            line = []
            for ratio in g["tmm_ratios"]:
                t0 = time.perf_counter()
                status, metric, detail = tmm_cell(method, ratio, n)
                name = ("reported backward error" if status == FAILED
                        else "forward error vs banded")
                rows.append(cell(label, "tensioned beam", "L/lambda", ratio, "bodies", n,
                                 status, name, metric, FORWARD_ERROR,
                                 time.perf_counter() - t0, detail))
                line.append(status[0])
            log(f"  {label:12} {n:4d} bodies: {' '.join(line)}  (L/lambda {g['tmm_ratios']})")
    return rows


def section_newton(g: dict) -> list[dict]:
    scene = riser_scene()
    rows = []
    for n in g["newton_bodies"]:
        try:
            T_ref = solve_statics(scene, bodies=n, init="catenary", increments=1,
                                  cutbacks=0).top_tension
        except StaticsConvergenceError:
            T_ref = float("nan")
        for init in ("straight", "catenary"):
            line = []
            for inc in g["newton_increments"]:
                t0 = time.perf_counter()
                try:
                    res = solve_statics(scene, bodies=n, init=init, increments=inc, cutbacks=0)
                    metric = abs(res.top_tension / T_ref - 1.0)
                    status = INACCURATE if metric > ACCURACY else OK
                    detail = (f"top tension {res.top_tension / 1e3:.1f} kN, "
                              f"{sum(res.iterations_per_increment)} iterations")
                except StaticsConvergenceError as exc:
                    status, metric, detail = FAILED, float("nan"), str(exc)
                rows.append(cell(f"Newton from {init}", f"riser {n}", "increments", inc,
                                 "bodies", n, status, "|T_top / T_top(catenary) - 1|", metric,
                                 ACCURACY, time.perf_counter() - t0, detail))
                line.append(status[0])
            log(f"  Newton {init:9} {n:4d} bodies: {' '.join(line)}")
    return rows


def section_moordyn(g: dict) -> list[dict]:
    from pipeline_fmu.peer_moordyn import moordyn_available, run_moordyn

    if not moordyn_available():
        log("  MoorDyn is not installed: its panel stays empty")
        return []
    scene = riser_scene()
    rows = []
    for seg in g["md_segments"]:
        T_ours = solve_statics(scene, bodies=seg).top_tension
        for dtM in g["md_dtms"]:
            t0 = time.perf_counter()
            out = run_moordyn(scene, None, g["md_duration"], seg, dtM)
            wall = time.perf_counter() - t0
            T = out["top_tension"]
            metric = float(np.max(np.abs(T / T_ours - 1.0))) if T.size else float("nan")
            if out["status"] != "ok":
                status = FAILED
            else:
                status = OK if metric <= ACCURACY else INACCURATE
            detail = (f"{out['status']}; init {out['init_time']:.1f} s, mean "
                      f"{np.mean(T) / 1e3 if T.size else float('nan'):.1f} kN vs ours "
                      f"{T_ours / 1e3:.1f} kN")
            rows.append(cell("MoorDyn", "riser hold", "dtM [ms]", dtM * 1e3, "segments", seg,
                             status, "max |T / T_ours - 1| over the hold", metric, ACCURACY,
                             wall, detail))
            log(f"  MoorDyn {seg:4d} segments dtM {dtM * 1e3:4.1f} ms: {status:10} "
                f"{metric:.2%} ({wall:.0f} s) {out['status'][:60]}")
    return rows


SECTIONS = {"explicit": section_explicit, "ga": section_ga, "moordyn": section_moordyn,
            "newton": section_newton, "tmm": section_tmm}
COST_ORDER = ("ga", "moordyn", "explicit", "newton", "tmm")  # most expensive first
SECTION_METHODS = {"explicit": ("explicit RK4",), "ga": ("generalized-alpha",),
                   "moordyn": ("MoorDyn",), "tmm": ("classic TMM", "Riccati TMM"),
                   "newton": ("Newton from straight", "Newton from catenary")}


def _run_section(name: str, quick: bool) -> tuple[str, list[dict], float]:
    t0 = time.perf_counter()
    log(f"[{name}] ...")
    rows = SECTIONS[name](grids(quick))
    log(f"[{name}] done in {time.perf_counter() - t0:.0f} s")
    return name, rows, time.perf_counter() - t0


# ----------------------------------------------------------------------------- output
FIELDS = ("method", "case", "x_name", "x", "y_name", "y", "status", "metric_name", "metric",
          "threshold", "wall_time_s", "detail")


def provenance() -> str:
    """git commit and the package files that differ from it (others edit concurrently)."""
    import subprocess

    def git(*a):
        try:
            return subprocess.run(["git", *a], cwd=ROOT, capture_output=True, text=True,
                                  timeout=10).stdout.strip()
        except Exception:
            return ""
    sha = git("rev-parse", "--short", "HEAD") or "unknown"
    dirty = [ln[3:] for ln in git("status", "--porcelain", "--", "pipeline_fmu",
                                  "models").splitlines()]
    return f"git {sha}" + (f" + uncommitted changes in {', '.join(dirty)}" if dirty else "")


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(ln for ln in fh if not ln.startswith("#")))
    for r in rows:
        for k in ("x", "metric", "threshold", "wall_time_s"):
            r[k] = float(r[k])
        if r["y_name"] != "case":
            r["y"] = float(r["y"])
    return rows


def write_csv(rows: list[dict], path: Path, header: str = "") -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".csv.tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        for line in header.splitlines():
            fh.write(f"# {line}\n")
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{r[k]:.6g}" if isinstance(r[k], float) else r[k])
                        for k in FIELDS})
    tmp.replace(path)


PANELS = (  # method, title
    ("explicit RK4", "explicit RK4 (150 estimates of simulated time)"),
    ("generalized-alpha", "generalized-alpha (riser, 2 m / 10 s heave, 20 s)"),
    ("MoorDyn", "MoorDyn (riser held, 5 s)"),
    ("classic TMM", "classic TMM (tensioned beam, clamped-clamped)"),
    ("Riccati TMM", "Riccati TMM (tensioned beam, clamped-clamped)"),
    ("Newton from straight", "Newton from straight (riser, cutbacks 0)"),
    ("Newton from catenary", "Newton from catenary (riser, cutbacks 0)"),
)
NO_BOUNDARY = {
    "Riccati TMM": "no boundary: accurate everywhere (forward error <= 1e-6)",
    "Newton from catenary": "no boundary: converges everywhere (scene default)",
    "Newton from straight": "no reliable region (converges sporadically): use the catenary start",
}
COLOURS = {OK: "#4daf4a", INACCURATE: "#ffb000", FAILED: "#d7301f"}


def boundaries(method: str):
    """Documented boundaries of a panel: [(label, line style, kind, y -> x or None)]. kind
    'upto': the line is drawn right of the last cell with x <= value (claimed good up to
    there); 'from': left of the first cell with x >= value (claimed bad from there)."""
    if method == "explicit RK4":
        return [(f"stable up to {EXPLICIT_STABLE_UP_TO:g} x the estimate, ExplicitInstability "
                 f"from {EXPLICIT_FAILS_FROM:g} x", "-", "upto",
                 lambda y: EXPLICIT_STABLE_UP_TO)]
    if method == "generalized-alpha":
        return [("peak within 1 % up to dt = " + ", ".join(
                    f"{dt:g}" for dt in GA_ACCURATE_UP_TO.values()) + " s (rho_inf = " + ", ".join(
                    f"{r:g}" for r in GA_ACCURATE_UP_TO) + ")", "-", "upto",
                 lambda y: GA_ACCURATE_UP_TO.get(round(float(y), 6))),
                (f"StepFailure from dt = {GA_FAILS_FROM:g} s", "--", "from",
                 lambda y: GA_FAILS_FROM)]
    if method == "Newton from straight":
        return []
    if method == "Riccati TMM":
        return []
    if method == "MoorDyn":
        return [(f"stable up to dtM = min({MOORDYN_DTM_100 * 1e3:g} ms x 100 / segments, "
                 f"{MOORDYN_DTM_CAP * 1e3:g} ms)", "-", "upto",
                 lambda y: 1e3 * min(MOORDYN_DTM_100 * 100.0 / y, MOORDYN_DTM_CAP))]
    if method == "classic TMM":
        return [(f"works up to L/lambda = {CLASSIC_WORKS_UP_TO:g}", "-", "upto",
                 lambda y: CLASSIC_WORKS_UP_TO),
                (f"LossOfAccuracyError from L/lambda = {CLASSIC_DETECT_FROM:g}", "--", "from",
                 lambda y: CLASSIC_DETECT_FROM)]
    return []


def _edge(values, v: float, kind: str) -> float:
    """Cell edge (cell centres at 0, 1, ...) right of the last value <= v ('upto') or left
    of the first value >= v ('from')."""
    xs = np.asarray(values, float)
    tol = 1e-9 * abs(v)
    if kind == "upto":
        return float(np.sum(xs <= v + tol)) - 0.5
    return float(len(xs) - np.sum(xs >= v - tol)) - 0.5


def draw(rows: list[dict], path: Path, quick: bool) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig, axes = plt.subplots(2, 4, figsize=(22, 10.5))
    cmap = ListedColormap(["#dddddd"] + [COLOURS[s] for s in STATUSES])
    for ax, (method, title) in zip(axes.flat, PANELS):
        mine = [r for r in rows if r["method"] == method]
        ax.set_title(title, fontsize=11)
        if not mine:
            ax.text(0.5, 0.5, "not run", ha="center", va="center", transform=ax.transAxes)
            ax.set_xticks([])
            ax.set_yticks([])
            continue
        xs = sorted({r["x"] for r in mine})
        ys = list(dict.fromkeys(r["y"] for r in mine))
        if not isinstance(ys[0], str):
            ys = sorted(ys)
        grid = np.zeros((len(ys), len(xs)))
        for r in mine:
            grid[ys.index(r["y"]), xs.index(r["x"])] = 1 + STATUSES.index(r["status"])
        ax.pcolormesh(np.arange(len(xs) + 1) - 0.5, np.arange(len(ys) + 1) - 0.5, grid,
                      cmap=cmap, vmin=0, vmax=3, edgecolors="white", linewidth=1.0)
        if method in ("generalized-alpha", "MoorDyn"):  # print the error in the cells
            for r in mine:
                m = r["metric"]
                if np.isfinite(m):
                    ax.text(xs.index(r["x"]), ys.index(r["y"]),
                            f"{100 * m:.1f}" if m < 0.995 else f"{100 * m:.0f}",
                            ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(xs)))
        ax.set_xticklabels([f"{x:g}" for x in xs], rotation=90 if len(xs) > 10 else 0,
                           fontsize=8)
        ax.set_yticks(range(len(ys)))
        ax.set_yticklabels([y if isinstance(y, str) else f"{y:g}" for y in ys], fontsize=8)
        ax.set_xlabel(mine[0]["x_name"])
        ax.set_ylabel(mine[0]["y_name"] if mine[0]["y_name"] != "case" else "")
        handles = []
        for label, style, kind, bound in boundaries(method):
            px, py = [], []
            for i, y in enumerate(ys):
                b = bound(y)
                if b is None:
                    px += [np.nan]
                    py += [np.nan]
                    continue
                xi = _edge(xs, b, kind)
                px += [xi, xi]
                py += [i - 0.5, i + 0.5]
            ax.plot(px, py, style, color="black", lw=2.2)
            handles.append(Line2D([], [], color="black", ls=style, lw=2.2, label=label))
        if not handles:
            handles.append(Line2D([], [], color="none", label=NO_BOUNDARY.get(
                method, "no boundary documented")))
        ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.16),
                  fontsize=8, frameon=False)
    # the last slot: legend and notes
    ax = axes.flat[-1]
    ax.axis("off")
    ax.legend(handles=[Patch(color=COLOURS[OK], label="ok"),
                       Patch(color=COLOURS[INACCURATE], label="inaccurate (ran, > tolerance)"),
                       Patch(color=COLOURS[FAILED], label="failed (raised / status failed)"),
                       Patch(color="#dddddd", label="not run")],
              loc="upper left", fontsize=10, frameon=False)
    ax.text(0.0, 0.62, "\n".join([
        "explicit: failed = ExplicitInstability; inaccurate = top tension",
        "   history > 1 % of static off the 0.25 x run. riser 25: limited",
        "   by the seabed damping (~8 ms at any mesh), which the estimate",
        "   includes (6.4 ms), so it is conservative there",
        "generalized-alpha: cell text = peak top tension error [%]",
        "   vs a fine reference (rho_inf 0.8); failed = StepFailure",
        "TMM: failed = LossOfAccuracyError; inaccurate = forward",
        "   error > 1e-6 vs banded, returned silently",
        "Newton: failed = StaticsConvergenceError; inaccurate =",
        "   converged > 1 % off the catenary-start top tension",
        "MoorDyn: cell text = max |T / T_ours - 1| over the hold [%]",
        "", "tolerance on tensions: 1 %" + ("   (--quick grids)" if quick else ""),
    ]), transform=ax.transAxes, va="top", fontsize=9, family="monospace")
    fig.suptitle("Where each method works (green), is inaccurate (amber) or fails (red)",
                 fontsize=14)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def summary(rows: list[dict]) -> None:
    """Print the measured boundaries."""
    def of(method):
        return [r for r in rows if r["method"] == method]

    log("\nMeasured boundaries")
    for case in dict.fromkeys(r["case"] for r in of("explicit RK4")):
        rs = [r for r in of("explicit RK4") if r["case"] == case]
        good = [r["x"] for r in rs if r["status"] == OK]
        bad = [r["x"] for r in rs if r["status"] != OK]
        log(f"  explicit {case:14}: ok up to {max(good, default=float('nan')):g} x, "
            f"first not ok at {min(bad, default=float('nan')):g} x  "
            f"({rs[0]['detail'].split(';')[0]})")
    for rho in sorted({r["y"] for r in of("generalized-alpha")}):
        rs = sorted((r for r in of("generalized-alpha") if r["y"] == rho), key=lambda r: r["x"])
        log(f"  GA rho_inf {rho:g}: " + ", ".join(
            f"{r['x']:g}:{r['status'][0]}" for r in rs))
    for method in ("classic TMM", "Riccati TMM"):
        for n in sorted({r["y"] for r in of(method)}):
            rs = [r for r in of(method) if r["y"] == n]
            good = [r["x"] for r in rs if r["status"] == OK]
            bad = [r["x"] for r in rs if r["status"] != OK]
            log(f"  {method} {n:4g} bodies: ok up to L/lambda {max(good, default=float('nan')):g}"
                f", not ok from {min(bad, default=float('nan')):g}; "
                + ("all not-ok cells raised" if all(r["status"] == FAILED for r in rs
                                                   if r["status"] != OK) else "SILENT ERRORS"))
    for method in ("Newton from straight", "Newton from catenary"):
        for n in sorted({r["y"] for r in of(method)}):
            rs = [r for r in of(method) if r["y"] == n]
            log(f"  {method} {n:4g} bodies: converged at increments "
                f"{[int(r['x']) for r in rs if r['status'] == OK]}"
                + (f", wrong branch at {[int(r['x']) for r in rs if r['status'] == INACCURATE]}"
                   if any(r["status"] == INACCURATE for r in rs) else ""))
    for seg in sorted({r["y"] for r in of("MoorDyn")}):
        rs = [r for r in of("MoorDyn") if r["y"] == seg]
        good = [r["x"] for r in rs if r["status"] == OK]
        log(f"  MoorDyn {seg:4g} segments: ok up to dtM {max(good, default=float('nan')):g} ms;"
            " " + ", ".join(f"{r['x']:g}:{r['status'][0]}" for r in rs))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="small grids (~1 min)")
    ap.add_argument("--only", nargs="+", choices=sorted(SECTIONS),
                    help="run only these sections (the others' rows are kept from the CSV)")
    ap.add_argument("--jobs", type=int, default=1, help="sections run in parallel processes")
    ap.add_argument("--plot-only", action="store_true",
                    help="redraw the figure and the summary from the CSV")
    ap.add_argument("--figure", type=Path, default=None,
                    help=f"default {FIGURE.relative_to(ROOT)} (--quick: ..._quick.png)")
    ap.add_argument("--table", type=Path, default=None,
                    help=f"default {TABLE.relative_to(ROOT)} (--quick: ..._quick.csv)")
    args = ap.parse_args(argv)
    suffix = "_quick" if args.quick else ""
    if args.figure is None:
        args.figure = FIGURE.with_stem(FIGURE.stem + suffix)
    if args.table is None:
        args.table = TABLE.with_stem(TABLE.stem + suffix)
    if args.plot_only:
        rows = read_csv(args.table)
        draw(rows, args.figure, args.quick)
        summary(rows)
        return 0
    names = [n for n in COST_ORDER if not args.only or n in args.only]
    t0 = time.perf_counter()
    results: dict[str, list[dict]] = {}
    if args.jobs > 1 and len(names) > 1:
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            futures = [pool.submit(_run_section, n, args.quick) for n in names]
            for fut in futures:
                name, rows, _ = fut.result()
                results[name] = rows
    else:
        for n in names:
            results[n] = _run_section(n, args.quick)[1]
    rows = [r for n in COST_ORDER if n in results for r in results[n]]
    header = [f"{provenance()}; {'quick' if args.quick else 'full'} grids; "
              f"{time.strftime('%Y-%m-%d %H:%M')}; sections {', '.join(names)}"]
    if args.only and args.table.exists():  # keep the other sections' cells
        with open(args.table, encoding="utf-8") as fh:
            header += [ln[2:].rstrip() for ln in fh if ln.startswith("# ")]
        kept_methods = {r["method"] for r in rows}
        old = [r for r in read_csv(args.table) if r["method"] not in kept_methods]
        rows = [r for n in COST_ORDER for r in old + rows
                if r["method"] in SECTION_METHODS[n]]
    write_csv(rows, args.table, "\n".join(header))
    draw(rows, args.figure, args.quick)
    summary(rows)
    log(f"\nwrote {args.table.relative_to(ROOT) if args.table.is_relative_to(ROOT) else args.table}"
        f" ({len(rows)} cells) and {args.figure}; total {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
