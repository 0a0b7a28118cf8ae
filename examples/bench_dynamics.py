"""Dynamics benchmark: the scr_1000m riser under 2 m / 10 s heave, ours against MoorDyn.

What it does (one process, both codes):

1. Our converged reference. A body ladder (100/200/400 bodies at dt 0.01 s) and a time-step
   ladder (dt 0.05/0.02/0.01 s at 400 bodies) meet at the finest run, 400 bodies at
   dt 0.01 s, which is the reference. Key outputs: peak (max) and minimum top tension over
   t >= 20 s. The table prints each run's change against the previous rung and the
   reference; how converged the reference is = the change between the two finest rungs of
   each ladder.
2. Our side at bodies 25/50/100/200 x dt 0.05/0.1/0.2 s (generalized-alpha, rho_inf 0.8):
   wall time (stepping only, statics excluded; median of 3 repeats after a JIT warm-up;
   a run whose first repeat takes > 20 s is timed once), real-time factor, peak/min error
   against the reference.
3. MoorDyn (MoorDyn-C 2.7 through its Python wrapper, RK2, dynamic-relaxation initial
   condition; see pipeline_fmu/peer_moordyn.py) at 100 segments over dtM 0.2/0.5/1/2/3/4 ms
   (4 ms is what a new user tries first: it fails in the initial condition, recorded as
   status failed; 3 ms is added because it is the largest stable step at 100 segments, so
   MoorDyn's fastest stable run is in the table), then short dtM ladders at 200 and 400
   segments around the stability limit (the stable step scales like the segment length;
   the finest 400-segment run is MoorDyn's own converged value). 25 and 50 segments are
   run too (not in the brief, but fair: we test 25 and 50 bodies). A run counts as stable
   if its peak and min are within 0.5 % of the finest dtM at the same segment count (RK2
   can finish just below its limit with noise-polluted tensions). Wall time = stepping only
   (the initial condition is reported separately as init), median of 3 like ours.
   Driver: MoorDyn is stepped every MD_DT_OUT = 0.01 s with the coupled point's secant
   velocity (x(t+h) - x(t))/h, precomputed, so the point follows the heave without
   position jumps. run_moordyn's own driver (the motion's velocity at the start of each
   interval, dt_out 0.05 s) leaves the point 0.5 a h^2 ~ 1 mm off at every Step and cuts
   the dynamic tension range by ~5 % (peak -2..-3 %); two such runs are kept as
   "md-naive" rows to show it (not counted for the target).
4. The target: at equal accuracy (peak top tension within 1 % of the reference), our
   wall time is at most one third of MoorDyn's fastest run within 1 %. PASS/FAIL, against
   all MoorDyn runs and against the brief's 100/200/400-segment set. If FAIL, our cheapest
   run within 1 % is profiled with cProfile and the hot spots printed.
5. Cost per time step against the number of bodies (10 ... 10,000; dt 0.1 s; median over a
   few steps after one untimed step), log-log least-squares slope over N >= 100, target
   <= 1.15: examples/bench_scaling.py's dynamics_scaling (shared code; CPU time, the wall
   time is in the CSV too). bench_scaling.py also does the statics and the real-time
   factor; the secant-velocity MoorDyn driver is pipeline_fmu.peer_moordyn.secant_driver.

Outputs: examples/results/bench_dynamics.csv (one row per run), examples/results/
bench_dynamics_scaling.csv, examples/figures/bench_dynamics.png (error vs wall time,
log-log, with the 1 % line), examples/figures/bench_dynamics_scaling.png.

What differs between the two models (so "MoorDyn's converged value" need not equal ours):
MoorDyn is a lumped-mass model: point masses at the nodes joined by axial springs-dampers
(internal damping BA = -0.8, i.e. 80 % of critical damping of each segment's axial mode,
set by our peer driver), bending from the angle between neighbouring segments (EI at the
nodes, no rotational inertia), drag and added mass evaluated per node on the node velocity
(direction from the neighbouring segments), a seabed spring-damper per node on its
tributary length (sharp onset), and explicit RK2 time stepping (dtM limited by the axial
wave speed over one segment). Ours is a chain of flexible floating-frame-of-reference
bodies with Hermite modes: consistent mass (incl. added mass, rotary inertia, quadratic
velocity terms), drag per body evaluated at the body midpoint on the mean of the two node
velocities, seabed contact per node with a smoothed (C1) onset, no structural
damping (only the generalized-alpha numerical damping, rho_inf 0.8), implicit time stepping
(dt limited by accuracy, not stability).

Run:   .venv/bin/python examples/bench_dynamics.py            (full: ~45 min on 2 shared
                                                               cores, most of it ours)
       .venv/bin/python examples/bench_dynamics.py --quick    (smoke test, ~3 min)
       ... --report-from examples/results/bench_dynamics.csv  (re-print tables/target, redraw)
       ... --scaling-only | --profile-run BODIES DT [--profile-duration S]
"""
from __future__ import annotations

import argparse
import cProfile
import csv
import io
import math
import pstats
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
try:
    import pipeline_fmu  # noqa: F401
except ImportError:  # run from a checkout without installing
    sys.path.insert(0, str(ROOT))

from pipeline_fmu.integrators import StepFailure  # noqa: E402
from pipeline_fmu.motion import load_motion  # noqa: E402
from pipeline_fmu.peer_moordyn import (moordyn_available, run_moordyn,  # noqa: E402
                                       secant_driver)
from pipeline_fmu.scene import load_scene  # noqa: E402
from pipeline_fmu.simulation import Simulation, simulate  # noqa: E402
from pipeline_fmu.statics import solve_statics  # noqa: E402

SCENE = ROOT / "models" / "scr_1000m.toml"
MOTION = HERE / "data" / "heave_2m_10s.csv"
RESULTS = HERE / "results"
FIGURES = HERE / "figures"

T_FROM = 20.0  # s: peak/min top tension over t >= T_FROM (after the 10 s ramp + 10 s)
TOL = 1.0  # %: "equal accuracy"
TARGET_RATIO = 1.0 / 3.0
TARGET_SLOPE = 1.15
SINGLE_REPEAT_ABOVE = 20.0  # s: a run slower than this is timed once
MD_DT_OUT = 0.01  # s: MoorDyn coupling (Step) interval, secant-velocity driver
HARMONICS = 6  # hf = max |T - fit of harmonics 0..HARMONICS of the heave frequency|
HEAVE_PERIOD = 10.0  # s
HF_CLEAN = 0.02  # "clean" run: hf <= 2 % of the reference peak (a secondary view only)


# ----------------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------------

def log(msg: str = "") -> None:
    print(msg, flush=True)


def peak_min(t: np.ndarray, tension: np.ndarray) -> tuple[float, float]:
    sel = t >= T_FROM - 1e-9
    if not np.any(sel) or not np.all(np.isfinite(tension[sel])):
        return math.nan, math.nan
    return float(np.max(tension[sel])), float(np.min(tension[sel]))


def high_frequency(t: np.ndarray, tension: np.ndarray) -> float:
    """max |T - T_fit| over t >= T_FROM [N], T_fit = least-squares fit of the mean and the
    first HARMONICS harmonics of the heave period: the size of the high-frequency content
    (axial ringing, seabed-contact bursts, numerical noise) riding on the response."""
    sel = t >= T_FROM - 1e-9
    if sel.sum() < 4 * HARMONICS or not np.all(np.isfinite(tension[sel])):
        return math.nan
    ts, ys = t[sel], tension[sel]
    w = 2.0 * np.pi / HEAVE_PERIOD
    cols = [np.ones_like(ts)]
    for k in range(1, HARMONICS + 1):
        cols += [np.cos(k * w * ts), np.sin(k * w * ts)]
    A = np.column_stack(cols)
    c, *_ = np.linalg.lstsq(A, ys, rcond=None)
    return float(np.max(np.abs(ys - A @ c)))


def pct(x: float, ref: float) -> float:
    return 100.0 * (x - ref) / ref if (math.isfinite(x) and math.isfinite(ref)) else math.nan


_STATICS: dict[int, object] = {}


def statics_for(scene, bodies: int):
    """Static equilibrium for ``bodies`` (cached): the scene's settings, else a straight
    start in 10 increments (the catenary start can fail at very coarse discretisations);
    raises the first error if both fail."""
    if bodies not in _STATICS:
        try:
            _STATICS[bodies] = solve_statics(scene, bodies=bodies)
        except Exception as first:
            try:
                _STATICS[bodies] = solve_statics(scene, bodies=bodies, init="straight",
                                                 increments=10, cutbacks=10)
            except Exception:
                raise first from None
    return _STATICS[bodies]


def run_ours(scene, motion, duration: float, bodies: int, dt: float, repeats: int = 3,
             group: str = "grid") -> dict:
    st = statics_for(scene, bodies)
    walls, res, status = [], None, "ok"
    for k in range(repeats):
        try:
            res = simulate(scene, motion, duration, dt=dt, bodies=bodies, statics=st)
        except StepFailure as exc:
            status = f"failed: {exc}"
            res = getattr(exc, "partial", None)
            if res is not None:
                walls.append(res.wall_time)
            break
        walls.append(res.wall_time)
        if res.wall_time > SINGLE_REPEAT_ABOVE:
            break
    wall = statistics.median(walls) if walls else math.nan
    ok = res is not None and status == "ok"
    pk, mn = peak_min(res.time, res.top_tension) if ok else (math.nan, math.nan)
    hf = high_frequency(res.time, res.top_tension) if ok else math.nan
    steps = res.steps if res is not None else 0
    its = float(np.mean(res.newton_iterations[1:])) if (res is not None and steps) else math.nan
    return dict(code="ours", n=bodies, dt=dt, wall=wall, repeats=len(walls),
                rtf=duration / wall if wall > 0 else math.nan, peak=pk, min=mn,
                status=status, group=group, init=getattr(st, "solve_time", math.nan),
                ms_per_step=1e3 * wall / steps if steps else math.nan, newton=its, hf=hf)


def run_md(scene, driver, duration: float, segments: int, dtM: float, repeats: int = 3,
           group: str = "moordyn", dt_out: float = MD_DT_OUT) -> dict:
    walls, inits, r = [], [], None
    for k in range(repeats):
        r = run_moordyn(scene, driver, duration, segments, dtM, dt_out=dt_out)
        if r["status"] != "ok":
            break
        walls.append(r["wall_time"])
        inits.append(r["init_time"])
        if r["wall_time"] + r["init_time"] > SINGLE_REPEAT_ABOVE:
            break
    ok = r["status"] == "ok"
    wall = statistics.median(walls) if walls else r["wall_time"]
    pk, mn = peak_min(r["time"], r["top_tension"]) if ok else (math.nan, math.nan)
    hf = high_frequency(r["time"], r["top_tension"]) if ok else math.nan
    return dict(code="moordyn", n=segments, dt=dtM, wall=wall, repeats=max(len(walls), 1),
                rtf=duration / wall if (ok and wall > 0) else math.nan, peak=pk, min=mn,
                status=r["status"], group=group,
                init=statistics.median(inits) if inits else r["init_time"],
                ms_per_step=math.nan, newton=math.nan, cfl=r.get("cfl", math.nan), hf=hf,
                dt_out=dt_out)


def fmt(x, spec: str) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, spec)


def add_errors(rows: list[dict], ref_peak: float, ref_min: float) -> None:
    for r in rows:
        r["err_peak"] = pct(r["peak"], ref_peak)
        r["err_min"] = pct(r["min"], ref_min)


def within(r: dict, key: str = "err_peak") -> bool:
    return r["status"] == "ok" and math.isfinite(r[key]) and abs(r[key]) <= TOL


def eligible(r: dict) -> bool:
    """A run that counts for "cheapest within 1 %": status ok, not the naive-driver
    demonstration, and for MoorDyn stable (see :func:`flag_moordyn_stability`)."""
    return (r["status"] == "ok" and r["group"] != "md-naive" and r.get("stable", True)
            and math.isfinite(r["wall"]))


def cheapest(rows: list[dict], keys=("err_peak",)) -> dict | None:
    ok = [r for r in rows if eligible(r) and all(within(r, k) for k in keys)]
    return min(ok, key=lambda r: r["wall"]) if ok else None


def run_table(rows: list[dict], title: str, n_name: str, dt_unit: str = "s") -> None:
    log(f"\n{title}")
    scale = 1e3 if dt_unit == "ms" else 1.0
    head = (f"{n_name:>8} {'dt[' + dt_unit + ']':>8} {'wall[s]':>8} {'rep':>3} {'RTF':>7} "
            f"{'ms/step':>8} {'init[s]':>7} {'peak[kN]':>9} {'err%':>7} {'min[kN]':>8} "
            f"{'err%':>7} {'hf[kN]':>6} {'<=1%':>8}  status")
    log(head)
    log("-" * len(head))
    for r in rows:
        flag = ("peak" if within(r) else "") + ("+min" if within(r, "err_min") else "")
        status = r["status"]
        if r["status"] == "ok" and not r.get("stable", True):
            status = "ok but not stable (" + r.get("stable_note", "") + ")"
        if r["group"] == "md-naive":
            status += f" [naive driver: motion velocity, dt_out {r.get('dt_out', 0):g} s]"
        log(f"{r['n']:>8d} {fmt(r['dt'] * scale, '8.3g')} {fmt(r['wall'], '8.3f')} "
            f"{r['repeats']:>3d} {fmt(r['rtf'], '7.1f')} {fmt(r['ms_per_step'], '8.2f')} "
            f"{fmt(r['init'], '7.2f')} {fmt(r['peak'] / 1e3, '9.2f')} "
            f"{fmt(r['err_peak'], '+7.3f')} {fmt(r['min'] / 1e3, '8.2f')} "
            f"{fmt(r['err_min'], '+7.3f')} {fmt(r.get('hf', math.nan) / 1e3, '6.2f')} "
            f"{flag:>8}  {status[:110]}")


def git_state() -> str:
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                              capture_output=True, text=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--short", "--untracked-files=no"],
                               cwd=ROOT, capture_output=True, text=True).stdout.split("\n")
        dirty = [d.strip() for d in dirty if d.strip()]
        return f"{head}" + (f" + uncommitted changes in {', '.join(dirty)}" if dirty else "")
    except Exception:
        return "unknown"


# ----------------------------------------------------------------------------------------
# parts
# ----------------------------------------------------------------------------------------

def convergence(scene, motion, duration, bodies_ladder, dt_bodies, dt_ladder, dt_fine):
    """Body ladder at dt_fine and time-step ladder at the finest body count; the common
    finest run is the reference."""
    runs: dict[tuple[int, float], dict] = {}
    plan = [(b, dt_fine) for b in bodies_ladder] + [(dt_bodies, h) for h in dt_ladder]
    for b, h in plan:
        if (b, h) in runs:
            continue
        t0 = time.perf_counter()
        runs[(b, h)] = run_ours(scene, motion, duration, b, h, repeats=1, group="convergence")
        r = runs[(b, h)]
        log(f"  convergence run {b} bodies dt {h}: wall {r['wall']:.1f} s "
            f"(total {time.perf_counter() - t0:.1f} s), peak {r['peak']:.1f} N, "
            f"min {r['min']:.1f} N, {r['status']}")
    ref = runs[(dt_bodies, dt_fine)]
    if ref["status"] != "ok":
        raise SystemExit(f"the reference run failed: {ref['status']}")
    ref_peak, ref_min = ref["peak"], ref["min"]
    add_errors(list(runs.values()), ref_peak, ref_min)

    log(f"\n1. Convergence of our solution (peak/min top tension over t >= {T_FROM:g} s)")
    head = (f"{'ladder':>8} {'bodies':>6} {'dt[s]':>6} {'wall[s]':>8} {'peak[N]':>11} "
            f"{'d(prev)%':>9} {'vs ref%':>8} {'min[N]':>11} {'d(prev)%':>9} {'vs ref%':>8}")
    log(head)
    log("-" * len(head))
    notes = {}
    for name, keys in (("bodies", [(b, dt_fine) for b in bodies_ladder]),
                       ("dt", [(dt_bodies, h) for h in dt_ladder])):
        prev = None
        for key in keys:
            r = runs[key]
            dp = pct(r["peak"], prev["peak"]) if prev else math.nan
            dm = pct(r["min"], prev["min"]) if prev else math.nan
            log(f"{name:>8} {key[0]:>6d} {key[1]:>6.3g} {fmt(r['wall'], '8.1f')} "
                f"{fmt(r['peak'], '11.1f')} {fmt(dp, '+9.4f')} {fmt(r['err_peak'], '+8.4f')} "
                f"{fmt(r['min'], '11.1f')} {fmt(dm, '+9.4f')} {fmt(r['err_min'], '+8.4f')}")
            prev = r
        notes[name] = (dp, dm)
    log(f"\nReference = {dt_bodies} bodies, dt {dt_fine} s: peak {ref_peak / 1e3:.3f} kN, "
        f"min {ref_min / 1e3:.3f} kN.")
    log(f"How converged: last body refinement ({bodies_ladder[-2]} -> {bodies_ladder[-1]}) "
        f"changes peak by {notes['bodies'][0]:+.4f} %, min by {notes['bodies'][1]:+.4f} %; "
        f"last dt refinement ({dt_ladder[-2]} -> {dt_ladder[-1]} s) changes peak by "
        f"{notes['dt'][0]:+.4f} %, min by {notes['dt'][1]:+.4f} %.")
    # observed order of the body ladder (if the three rungs are monotone, ratio 2)
    if len(bodies_ladder) >= 3 and all(bodies_ladder[i + 1] == 2 * bodies_ladder[i]
                                       for i in range(len(bodies_ladder) - 1)):
        for key, label in (("peak", "peak"), ("min", "min")):
            f = [runs[(b, dt_fine)][key] for b in bodies_ladder[-3:]]
            d1, d2 = f[1] - f[0], f[2] - f[1]
            if d1 * d2 > 0 and abs(d1) > abs(d2) > 0:
                p = math.log2(abs(d1) / abs(d2))
                est = d2 / (2.0 ** p - 1.0)
                log(f"  body ladder, {label}: observed order {p:.2f}; Richardson estimate of "
                    f"the reference's remaining discretisation error {100 * est / f[2]:+.4f} %")
            else:
                log(f"  body ladder, {label}: changes not monotone-decreasing "
                    f"({d1:+.1f} N, {d2:+.1f} N): no order estimate")
    return list(runs.values()), ref_peak, ref_min


def ours_grid(scene, motion, duration, bodies_list, dt_list):
    rows = []
    for b in bodies_list:
        for h in dt_list:
            r = run_ours(scene, motion, duration, b, h, repeats=3, group="grid")
            log(f"  ours {b} bodies dt {h}: wall {r['wall']:.2f} s x{r['repeats']}, "
                f"peak {r['peak']:.1f} N, min {r['min']:.1f} N, {r['status']}")
            rows.append(r)
    return rows


STABLE_TOL = 0.5  # %: a MoorDyn run is "stable" if within this of the finest dtM run


def flag_moordyn_stability(rows: list[dict]) -> None:
    """MoorDyn's explicit RK2 can finish a run (status ok) at a dtM just below its
    stability limit with the response polluted by growing noise; such a run is not counted
    as stable. Stable = status ok and peak and min within STABLE_TOL % of the finest-dtM run
    of the same segment count (the finest one itself is stable by definition)."""
    for r in rows:
        if r["code"] != "moordyn":
            continue
        same = [q for q in rows if q["code"] == "moordyn" and q["n"] == r["n"]
                and q["status"] == "ok" and q["group"] != "md-naive"]
        if r["status"] != "ok" or not same:
            r["stable"] = False
            continue
        fine = min(same, key=lambda q: q["dt"])
        dp, dm = pct(r["peak"], fine["peak"]), pct(r["min"], fine["min"])
        r["stable"] = r is fine or (abs(dp) <= STABLE_TOL and abs(dm) <= STABLE_TOL)
        if not r["stable"]:
            r["stable_note"] = (f"{dp:+.2f} % / {dm:+.2f} % vs dtM "
                                f"{fine['dt'] * 1e3:g} ms")


def moordyn_runs(scene, motion, duration, ladder100, seg_ladders, naive=()):
    """``ladder100``: dtM at 100 segments; ``seg_ladders``: (segments, [dtM, ...]) run in
    full (every rung, so the largest stable one can be told from the finest); ``naive``:
    (segments, dtM, dt_out) runs with the motion's own velocity as the driver."""
    rows = []
    driver = secant_driver(motion, MD_DT_OUT, duration)

    def one(seg, dtM, group, drv=driver, dt_out=MD_DT_OUT):
        t0 = time.perf_counter()
        r = run_md(scene, drv, duration, seg, dtM, group=group, dt_out=dt_out)
        log(f"  MoorDyn {seg} segments dtM {dtM * 1e3:g} ms ({group}, dt_out {dt_out:g} s): "
            f"{r['status'][:100]}; wall {fmt(r['wall'], '.2f')} s x{r['repeats']}, init "
            f"{fmt(r['init'], '.2f')} s, peak {fmt(r['peak'], '.1f')} N, min "
            f"{fmt(r['min'], '.1f')} N (total {time.perf_counter() - t0:.1f} s)")
        rows.append(r)
        return r

    for dtM in ladder100:
        one(100, dtM, "md-100")
    for seg, ladder in seg_ladders:
        for dtM in ladder:
            one(seg, dtM, f"md-{seg}")
    for seg, dtM, dt_out in naive:
        one(seg, dtM, "md-naive", drv=motion, dt_out=dt_out)
    flag_moordyn_stability(rows)
    return rows


def profile_run(scene, motion, duration, bodies, dt) -> None:
    st = statics_for(scene, bodies)
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    res = simulate(scene, motion, duration, dt=dt, bodies=bodies, statics=st)
    prof.disable()
    total = time.perf_counter() - t0
    log(f"\ncProfile of ours, {bodies} bodies, dt {dt} s, {duration:g} s "
        f"({res.steps} steps, {int(res.newton_iterations.sum())} Newton iterations): "
        f"{total:.2f} s under the profiler ({1e3 * res.wall_time / res.steps:.2f} ms per step, "
        f"{res.newton_iterations[1:].mean():.2f} Newton iterations per step)")
    for key in ("tottime", "cumulative"):
        s = io.StringIO()
        pstats.Stats(prof, stream=s).strip_dirs().sort_stats(key).print_stats(22)
        text = s.getvalue()
        start = text.find("   ncalls")
        log(f"\n-- top by {key} --")
        log(text[start:].rstrip())


def scaling(scene, motion, n_list, dt=0.1):
    """Part 5, cost per time step against bodies: examples/bench_scaling.py's
    :func:`dynamics_scaling` (shared; it also reports CPU time). Returns (rows, slope),
    the slope from the CPU time over N >= 100."""
    sys.path.insert(0, str(HERE))
    from bench_scaling import dynamics_scaling

    log("\n5. Cost per time step vs bodies (examples/bench_scaling.py)")
    rows, cpu_slope, _wall_slope = dynamics_scaling(scene, motion, n_list, dt)
    out = [dict(bodies=r["bodies"], steps=r["repeats"], ms_per_step=r["cpu_ms"],
                wall_ms=r["wall_ms"], newton=r["newton"], us_per_body=1e3 * r["cpu_ms"] / r["bodies"])
           for r in rows if r["status"] == "ok"]
    return out, cpu_slope


def target_section(conv_rows, grid, md, ref_peak, ref_min):
    """Section 4; returns (our cheapest run within TOL, verdict True/False/None)."""
    log(f"\n4. Target: at equal accuracy (peak top tension within {TOL:g} % of the "
        f"reference), our wall time <= 1/3 of MoorDyn's fastest stable run")
    # our candidates: the grid and the convergence runs, not the reference itself
    ours_rows = grid + [r for r in conv_rows if not (r["err_peak"] == 0.0 and r["err_min"] == 0.0)]
    ours_best = cheapest(ours_rows)
    verdict = None
    if ours_best:
        log(f"ours cheapest within {TOL:g} %: {ours_best['n']} bodies, dt {ours_best['dt']:g} s "
            f"({ours_best['group']} run), wall {ours_best['wall']:.3f} s (RTF "
            f"{ours_best['rtf']:.2f}), err peak {ours_best['err_peak']:+.3f} %, min "
            f"{ours_best['err_min']:+.3f} %")
        g = cheapest(grid)
        if g is None:
            log(f"  (no run of the bodies x dt grid is within {TOL:g} %; the cheapest one is "
                f"from the convergence ladder)")
    else:
        log("ours: no run within the tolerance")
    sets = [("all MoorDyn runs", md),
            ("brief's set: 100/200/400 segments", [r for r in md if r["n"] in (100, 200, 400)])]
    for label, subset in sets:
        mb = cheapest(subset)
        if not mb:
            log(f"[{label}] MoorDyn: no run within the tolerance")
            continue
        if not ours_best:
            log(f"[{label}] MoorDyn cheapest within {TOL:g} %: {mb['n']} segments, dtM "
                f"{mb['dt'] * 1e3:g} ms, wall {mb['wall']:.3f} s; ours has none: FAIL")
            verdict = False if verdict is None else verdict
            continue
        ratio = ours_best["wall"] / mb["wall"]
        ok = ratio <= TARGET_RATIO
        verdict = ok if verdict is None else verdict
        log(f"[{label}] MoorDyn cheapest within {TOL:g} %: {mb['n']} segments, dtM "
            f"{mb['dt'] * 1e3:g} ms, wall {mb['wall']:.3f} s (RTF {mb['rtf']:.0f}); ratio ours/"
            f"MoorDyn = {ratio:.3f} (target <= {TARGET_RATIO:.3f}): {'PASS' if ok else 'FAIL'}"
            f"; MoorDyn incl. its init: {mb['wall'] + mb['init']:.2f} s")
    both_o = cheapest(ours_rows, ("err_peak", "err_min"))
    both_m = cheapest(md, ("err_peak", "err_min"))
    if both_o and both_m:
        log(f"(within {TOL:g} % on peak AND min: ours {both_o['n']} bodies dt {both_o['dt']:g} s "
            f"{both_o['wall']:.3f} s, MoorDyn {both_m['n']} segments dtM "
            f"{both_m['dt'] * 1e3:g} ms {both_m['wall']:.3f} s, ratio "
            f"{both_o['wall'] / both_m['wall']:.3f})")
    clean = lambda rows: [r for r in rows if r.get("hf", math.nan) <= HF_CLEAN * ref_peak]
    co, cm = cheapest(clean(ours_rows)), cheapest(clean(md))
    log(f"(only runs with little high-frequency content, hf <= {100 * HF_CLEAN:g} % of the "
        f"reference peak: ours " + (f"{co['n']} bodies dt {co['dt']:g} s {co['wall']:.3f} s"
                                    if co else "none") + ", MoorDyn " +
        (f"{cm['n']} segments dtM {cm['dt'] * 1e3:g} ms {cm['wall']:.3f} s" if cm else "none")
        + (f", ratio {co['wall'] / cm['wall']:.3f})" if (co and cm) else ")"))
    md_ok = [r for r in md if r["status"] == "ok" and r["group"] != "md-naive"]
    if md_ok:
        # each code against its own converged value (MoorDyn: its finest run)
        fine = min(md_ok, key=lambda r: (-r["n"], r["dt"]))
        own = [dict(r, err_peak=pct(r["peak"], fine["peak"]), err_min=pct(r["min"], fine["min"]))
               for r in md]
        mo = cheapest(own)
        if mo and ours_best:
            log(f"(self-convergence view, each code within {TOL:g} % of its OWN finest value: "
                f"ours {ours_best['n']} bodies dt {ours_best['dt']:g} s {ours_best['wall']:.3f} s;"
                f" MoorDyn {mo['n']} segments dtM {mo['dt'] * 1e3:g} ms {mo['wall']:.3f} s "
                f"({mo['err_peak']:+.3f} % vs its {fine['n']} seg / {fine['dt'] * 1e3:g} ms); "
                f"ratio {ours_best['wall'] / mo['wall']:.3f})")
    return ours_best, verdict


def read_csv(path: Path) -> list[dict]:
    """Rows of a bench_dynamics CSV back as the dicts the tables use."""
    rows = []
    with open(path, encoding="utf-8") as fh:
        lines = [ln for ln in fh if not ln.startswith("#")]
    for rec in csv.DictReader(lines):
        def f(k):
            try:
                return float(rec[k])
            except (KeyError, ValueError):
                return math.nan
        rows.append(dict(code=rec["code"], n=int(rec["bodies_or_segments"]), dt=f("dt"),
                         wall=f("wall"), rtf=f("rtf"), peak=f("peak"), min=f("min"),
                         err_peak=f("err_peak"), err_min=f("err_min"), status=rec["status"],
                         group=rec["group"], repeats=int(rec["repeats"]), init=f("init"),
                         ms_per_step=f("ms_per_step"), newton=f("newton"), hf=f("hf"),
                         stable=rec.get("stable", "1") == "1", dt_out=f("dt_out")))
    return rows


def report_from(path: Path) -> None:
    """Re-print the run tables and the target from a results CSV (no simulation)."""
    rows = read_csv(path)
    with open(path, encoding="utf-8") as fh:
        log("results of: " + fh.readline().lstrip("# ").strip())
    conv = [r for r in rows if r["group"] == "convergence"]
    grid = [r for r in rows if r["code"] == "ours" and r["group"] == "grid"]
    md = [r for r in rows if r["code"] == "moordyn"]
    ref = next(r for r in conv if r["err_peak"] == 0.0 and r["err_min"] == 0.0)
    log(f"reference: ours {ref['n']} bodies, dt {ref['dt']:g} s: peak {ref['peak'] / 1e3:.3f} kN, "
        f"min {ref['min'] / 1e3:.3f} kN")
    run_table(conv, "1. Convergence runs", "bodies")
    run_table(grid, "2. Ours", "bodies")
    run_table(md, "3. MoorDyn", "segments", "ms")
    target_section(conv, grid, md, ref["peak"], ref["min"])
    fig_path = path.with_name(path.stem).with_suffix(".png")
    fig_path = FIGURES / fig_path.name
    plot_accuracy(rows, fig_path, f"scr_1000m, 2 m / 10 s heave: error vs wall time "
                  f"(reference: ours, {ref['n']} bodies, dt {ref['dt']:g} s)")
    log(f"redrew {fig_path}")


# ----------------------------------------------------------------------------------------
# output
# ----------------------------------------------------------------------------------------

CSV_COLUMNS = ["code", "bodies_or_segments", "dt", "wall", "rtf", "peak", "min", "err_peak",
               "err_min", "status", "group", "repeats", "init", "ms_per_step", "newton",
               "hf", "stable", "dt_out"]


def write_csv(rows: list[dict], path: Path, header_note: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        fh.write(f"# {header_note}\n")
        w = csv.writer(fh)
        w.writerow(CSV_COLUMNS)
        for r in rows:
            vals = [r["code"], r["n"], r["dt"], r["wall"], r["rtf"], r["peak"], r["min"],
                    r["err_peak"], r["err_min"], r["status"].replace("\n", " "), r["group"],
                    r["repeats"], r["init"], r["ms_per_step"], r["newton"], r.get("hf", math.nan),
                    int(bool(r.get("stable", r["status"] == "ok"))),
                    r.get("dt_out", math.nan)]
            w.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in vals])


def write_scaling_csv(rows, path: Path, slope: float, header_note: str) -> None:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        fh.write(f"# {header_note}; log-log slope (N >= 100) = {slope:.4f}\n")
        w = csv.writer(fh)
        w.writerow(["bodies", "timed_steps", "ms_per_step", "us_per_step_per_body",
                    "newton_iterations_per_step", "wall_ms_per_step"])
        for r in rows:  # ms_per_step: CPU time (process_time); wall_ms_per_step: wall time
            w.writerow([r["bodies"], r["steps"], f"{r['ms_per_step']:.6g}",
                        f"{r['us_per_body']:.6g}", f"{r['newton']:.3g}",
                        f"{r.get('wall_ms', math.nan):.6g}"])


def plot_accuracy(rows: list[dict], path: Path, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(13, 6.0), sharey=True)
    floor = 1e-4
    for ax, key, label in ((axes[0], "err_peak", "peak"), (axes[1], "err_min", "minimum")):
        ours = [r for r in rows if r["code"] == "ours" and r["group"] == "grid"
                and r["status"] == "ok"]
        dts = sorted({r["dt"] for r in ours})
        markers = dict(zip(dts, "osD^v"))
        bodies = sorted({r["n"] for r in ours})
        cmap = plt.get_cmap("Blues")
        for b_i, b in enumerate(bodies):
            col = cmap(0.35 + 0.65 * b_i / max(len(bodies) - 1, 1))
            for r in (r for r in ours if r["n"] == b):
                ax.loglog(r["wall"], max(abs(r[key]), floor), markers[r["dt"]], color=col,
                          ms=8, mec="k", mew=0.5)
            xs = [r["wall"] for r in ours if r["n"] == b]
            ys = [max(abs(r[key]), floor) for r in ours if r["n"] == b]
            order = np.argsort(xs)
            ax.plot(np.array(xs)[order], np.array(ys)[order], "-", color=col, lw=1,
                    label=f"ours {b} bodies")
        ladder = [r for r in rows if r["code"] == "ours" and r["group"] == "convergence"
                  and r["status"] == "ok" and not (r["err_peak"] == 0.0 and r["err_min"] == 0.0)]
        for r in ladder:
            ax.loglog(r["wall"], max(abs(r[key]), floor), "^", color="none", mec="navy",
                      ms=9, mew=1.2)
            ax.annotate(f"{r['n']}/{r['dt']:g}", (r["wall"], max(abs(r[key]), floor)),
                        textcoords="offset points", xytext=(5, -3), fontsize=7, color="navy")
        if ladder:
            ax.plot([], [], "^", color="none", mec="navy", mew=1.2,
                    label="ours, convergence ladder (bodies/dt)")
        md = [r for r in rows if r["code"] == "moordyn" and eligible(r)]
        odd = [r for r in rows if r["code"] == "moordyn" and r["status"] == "ok"
               and not eligible(r)]
        for r in odd:
            naive_run = r["group"] == "md-naive"
            ax.loglog(r["wall"], max(abs(r[key]), floor), "x" if naive_run else "*",
                      color="grey" if naive_run else "none", mec="grey", ms=9)
            ax.annotate(f"{r['n']} seg {r['dt'] * 1e3:g} ms"
                        + (f", naive dt_out {r.get('dt_out', 0):g}" if naive_run
                           else ", not stable"),
                        (r["wall"], max(abs(r[key]), floor)), textcoords="offset points",
                        xytext=(4, -9), fontsize=6, color="grey")
        segs = sorted({r["n"] for r in md})
        cmap2 = plt.get_cmap("Oranges")
        for s_i, s in enumerate(segs):
            col = cmap2(0.35 + 0.65 * s_i / max(len(segs) - 1, 1))
            pts = sorted((r for r in md if r["n"] == s), key=lambda r: r["wall"])
            ax.plot([r["wall"] for r in pts], [max(abs(r[key]), floor) for r in pts],
                    "*-", color=col, ms=12, mec="k", mew=0.5, lw=1,
                    label=f"MoorDyn {s} segments")
            for r in pts:
                ax.annotate(f"{r['dt'] * 1e3:g} ms", (r["wall"], max(abs(r[key]), floor)),
                            textcoords="offset points", xytext=(4, 4), fontsize=7,
                            color="saddlebrown")
        ax.axhline(TOL, color="r", ls="--", lw=1.2, label=f"{TOL:g} % of the reference")
        ax.set_xlabel("wall time [s] (stepping only)")
        ax.set_title(f"{label} top tension (t >= {T_FROM:g} s)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("|error| vs our converged reference [%]")
    for dt, m in markers.items():
        axes[1].plot([], [], m, color="grey", mec="k", label=f"ours dt {dt:g} s")
    handles, labels = axes[1].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="lower center", ncol=6, frameon=False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def plot_scaling(rows, slope: float, path: Path, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = np.array([r["bodies"] for r in rows], float)
    ms = np.array([r["ms_per_step"] for r in rows])
    fig, ax = plt.subplots(figsize=(6.5, 5))
    ax.loglog(n, ms, "o-", label="ours, median CPU time per step (dt 0.1 s)")
    big = n >= 100
    if big.sum() >= 2:
        c = np.polyfit(np.log(n[big]), np.log(ms[big]), 1)
        xx = np.array([100.0, n.max()])
        ax.loglog(xx, np.exp(np.polyval(c, np.log(xx))), "k--",
                  label=f"fit N >= 100: slope {slope:.3f}")
        ax.loglog(xx, ms[big][0] * xx / xx[0], ":", color="grey", label="slope 1")
    ax.set_xlabel("bodies N")
    ax.set_ylabel("CPU time per time step [ms]")
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


# ----------------------------------------------------------------------------------------
# main
# ----------------------------------------------------------------------------------------

def run_scaling(scene, motion, n_list, suffix: str, note: str) -> None:
    srows, slope = scaling(scene, motion, n_list)
    spath = RESULTS / f"bench_dynamics_scaling{suffix}.csv"
    write_scaling_csv(srows, spath, slope, note)
    fpath = FIGURES / f"bench_dynamics_scaling{suffix}.png"
    plot_scaling(srows, slope, fpath, f"cost per time step vs bodies (scr_1000m, heave; "
                 f"target slope <= {TARGET_SLOPE})")
    log(f"wrote {spath.relative_to(ROOT)}, {fpath.relative_to(ROOT)}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="short smoke version (~2 min)")
    ap.add_argument("--duration", type=float, default=None,
                    help="simulated seconds (default 100; 30 with --quick)")
    ap.add_argument("--no-moordyn", action="store_true", help="skip the MoorDyn runs")
    ap.add_argument("--no-scaling", action="store_true", help="skip the cost-vs-bodies part")
    ap.add_argument("--profile", action="store_true",
                    help="profile our cheapest run within 1 %% even if the target passes")
    ap.add_argument("--profile-duration", type=float, default=30.0,
                    help="simulated seconds of the profiled run (default 30)")
    ap.add_argument("--suffix", default="", help="appended to the output file names")
    ap.add_argument("--report-from", type=Path, metavar="CSV",
                    help="only re-print the tables and the target from a results CSV")
    ap.add_argument("--scaling-only", action="store_true",
                    help="only part 5 (cost per step vs bodies)")
    ap.add_argument("--profile-run", nargs=2, type=float, metavar=("BODIES", "DT"),
                    help="only profile one of our runs (--profile-duration seconds)")
    args = ap.parse_args(argv)
    if args.report_from:
        report_from(args.report_from)
        return 0

    duration = args.duration if args.duration is not None else (30.0 if args.quick else 100.0)
    if duration <= T_FROM:
        ap.error(f"--duration must exceed {T_FROM:g} s (peak/min are taken over t >= {T_FROM:g})")
    if args.quick:
        conv = dict(bodies_ladder=[25, 50, 100], dt_bodies=100, dt_ladder=[0.1, 0.05],
                    dt_fine=0.05)
        grid_b, grid_dt = [25, 50], [0.1, 0.2]
        ladder100 = [0.001, 0.003, 0.004]
        seg_ladders = [(200, [0.002, 0.0015, 0.001])]
        naive = [(100, 0.001, 0.05)]
        n_list = [10, 100, 300, 1000]
    else:
        conv = dict(bodies_ladder=[100, 200, 400], dt_bodies=400,
                    dt_ladder=[0.05, 0.02, 0.01], dt_fine=0.01)
        grid_b, grid_dt = [25, 50, 100, 200], [0.05, 0.1, 0.2]
        ladder100 = [0.0002, 0.0005, 0.001, 0.002, 0.003, 0.004]
        seg_ladders = [(25, [0.016, 0.012, 0.010, 0.008, 0.004]),
                       (50, [0.008, 0.006, 0.005, 0.004, 0.002]),
                       (200, [0.002, 0.0015, 0.00125, 0.001, 0.0005]),
                       (400, [0.001, 0.00075, 0.0006, 0.0005, 0.00025])]
        naive = [(100, 0.001, 0.05), (400, 0.0005, 0.05)]
        n_list = [10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000]

    scene = load_scene(SCENE)
    motion = load_motion(MOTION)
    note = (f"scr_1000m, heave 2 m / 10 s ({MOTION.name}), {duration:g} s, peak/min over "
            f"t >= {T_FROM:g} s; git {git_state()}")
    log(f"bench_dynamics: {note}")
    log(f"python {sys.version.split()[0]}, {time.strftime('%Y-%m-%d %H:%M:%S')}")
    t_start = time.perf_counter()

    # JIT warm-up (numba kernels are cached on disk; this loads/compiles them)
    t0 = time.perf_counter()
    simulate(scene, motion, 2.0, dt=0.1, bodies=25, statics=statics_for(scene, 25))
    log(f"JIT warm-up: {time.perf_counter() - t0:.1f} s")
    suffix = args.suffix or ("_quick" if args.quick else "")
    if args.scaling_only:
        run_scaling(scene, motion, n_list, suffix, note)
        return 0
    if args.profile_run:
        profile_run(scene, motion, args.profile_duration, int(args.profile_run[0]),
                    args.profile_run[1])
        return 0

    # 1. reference
    conv_rows, ref_peak, ref_min = convergence(scene, motion, duration, **conv)
    log(f"[elapsed {time.perf_counter() - t_start:.0f} s]")

    # 2. our grid
    log("\n2. Our side (generalized-alpha, rho_inf 0.8)")
    grid = ours_grid(scene, motion, duration, grid_b, grid_dt)
    add_errors(grid, ref_peak, ref_min)
    run_table(grid, f"2. Ours vs our reference (wall = median of 3 after warm-up; 'rep' = "
                    f"repeats, 1 if > {SINGLE_REPEAT_ABOVE:g} s; init = statics time)",
              "bodies")
    log(f"[elapsed {time.perf_counter() - t_start:.0f} s]")

    # 3. MoorDyn
    md = []
    if not args.no_moordyn:
        if not moordyn_available():
            log("\n3. MoorDyn: the moordyn package is not installed; skipped")
        else:
            log("\n3. MoorDyn runs")
            md = moordyn_runs(scene, motion, duration, ladder100, seg_ladders, naive)
            add_errors(md, ref_peak, ref_min)
            run_table(md, "3. MoorDyn vs our reference (wall = stepping, median of 3; init = "
                          "its dynamic-relaxation initial condition, not in wall)",
                      "segments", "ms")
            ok = [r for r in md if r["status"] == "ok" and r["group"] != "md-naive"]
            if ok:
                fine = min(ok, key=lambda r: (-r["n"], r["dt"]))
                log(f"\nMoorDyn's own converged value (finest run: {fine['n']} segments, "
                    f"dtM {fine['dt'] * 1e3:g} ms): peak {fine['peak'] / 1e3:.3f} kN "
                    f"({fine['err_peak']:+.3f} % vs ours), min {fine['min'] / 1e3:.3f} kN "
                    f"({fine['err_min']:+.3f} % vs ours); difference MoorDyn - ours: peak "
                    f"{(fine['peak'] - ref_peak) / 1e3:+.3f} kN, min "
                    f"{(fine['min'] - ref_min) / 1e3:+.3f} kN")
                by_seg = {}
                for r in ok:
                    if r["n"] not in by_seg or r["dt"] < by_seg[r["n"]]["dt"]:
                        by_seg[r["n"]] = r
                log("MoorDyn's segment convergence (finest dtM per segment count): " + "; ".join(
                    f"{s} seg {by_seg[s]['peak'] / 1e3:.3f}/{by_seg[s]['min'] / 1e3:.3f} kN"
                    for s in sorted(by_seg)) + " (peak/min)")
                for keys, what in ((("err_peak",), "peak"), (("err_min",), "min"),
                                   (("err_peak", "err_min"), "peak and min")):
                    c = cheapest(md, keys)
                    log(f"MoorDyn's cheapest run within {TOL:g} % on {what}: " + (
                        f"{c['n']} segments, dtM {c['dt'] * 1e3:g} ms, wall {c['wall']:.3f} s "
                        f"(RTF {c['rtf']:.0f}), errors {c['err_peak']:+.3f} / "
                        f"{c['err_min']:+.3f} %" if c else "none"))
        log(f"[elapsed {time.perf_counter() - t_start:.0f} s]")

    # 4. target
    ours_best, verdict = target_section(conv_rows, grid, md, ref_peak, ref_min)
    log(f"[elapsed {time.perf_counter() - t_start:.0f} s]")

    # write the run table now (the scaling part is separate)
    all_rows = conv_rows + grid + md
    csv_path = RESULTS / f"bench_dynamics{suffix}.csv"
    write_csv(all_rows, csv_path, note + "; wall = stepping only [s]; dt [s] (MoorDyn: dtM); "
              "err in % of our reference; hf = max |T - harmonic fit| [N]; MoorDyn driver: "
              f"secant velocity every {MD_DT_OUT:g} s except group md-naive")
    fig_path = FIGURES / f"bench_dynamics{suffix}.png"
    plot_accuracy(all_rows, fig_path, f"scr_1000m, 2 m / 10 s heave, {duration:g} s: error vs "
                  f"wall time (reference: ours, {conv['dt_bodies']} bodies, dt {conv['dt_fine']} s)")
    log(f"\nwrote {csv_path.relative_to(ROOT)}, {fig_path.relative_to(ROOT)}")

    if args.profile or verdict is not True:
        b, h = ((ours_best["n"], ours_best["dt"]) if ours_best else (100, 0.05))
        profile_run(scene, motion, min(duration, args.profile_duration), b, h)

    # 5. scaling
    if not args.no_scaling:
        run_scaling(scene, motion, n_list, suffix, note)
    log(f"\ntotal {time.perf_counter() - t_start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
