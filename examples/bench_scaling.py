"""Cost per step against the number of bodies, statics and dynamics, 10 ... 10,000 bodies.

On the riser (models/scr_1000m.toml), for N bodies:

- ``statics_iteration``: one Newton iteration of the statics at the catenary start: the
  static terms (internal forces, tangent, loads), the Newton system and its linear solve
  (Riccati TMM) -- the unit the statics repeats 5-ish times;
- ``statics_full``: the whole static solve (solve_statics, the scene's settings) where
  affordable (its estimate, 10 iterations, below --full-statics-limit seconds);
- ``dynamics_step``: one generalized-alpha step at dt 0.1 s under the 2 m / 10 s heave
  from the static equilibrium (the first step untimed).

Each: median over repeats after an untimed warm-up (the numba kernels compiled/loaded),
wall time (time.perf_counter) and CPU time of this process (time.process_time; on a shared
machine the wall time of long runs is inflated by other processes, the CPU time is the
algorithm's cost). Log-log least-squares slope over N >= 100 per kind, for CPU and wall;
target <= 1.15 (O(N) solver). N = 10: the riser's statics may not converge with 10 bodies
(184 m bodies); such N are recorded as failed with the reason, and the sweep goes on at 20.

Plus the real-time factor (simulated / wall time of the stepping) of the tuned riser
(models/scr_1000m_tuned.toml if it exists, else models/scr_1000m.toml; the printout and the
CSV header say which) over 100 s of the heave, at the scene's own bodies and time step.

Outputs: examples/results/bench_scaling.csv, examples/figures/bench_scaling.png
(``--quick``: *_quick, N up to 1000, fewer repeats, 30 s of heave).

Run:  .venv/bin/python examples/bench_scaling.py [--quick] [--no-rtf] [--kinds dynamics_step ...]

"""
from __future__ import annotations

import argparse
import csv
import math
import statistics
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
from pipeline_fmu.scene import load_scene  # noqa: E402

SCENE = ROOT / "models" / "scr_1000m.toml"
TUNED = ROOT / "models" / "scr_1000m_tuned.toml"
MOTION = HERE / "data" / "heave_2m_10s.csv"
RESULTS = HERE / "results"
FIGURES = HERE / "figures"
TARGET_SLOPE = 1.15
N_FULL = (10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000)
N_QUICK = (10, 20, 100, 300, 1000)
KINDS = ("statics_iteration", "statics_full", "dynamics_step")


def log(msg: str = "") -> None:
    print(msg, flush=True)


def _timed(fn) -> tuple[float, float, object]:
    """(wall [s], CPU [s] of this process, fn's result)."""
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w, time.process_time() - c, out


def fit_slope(n: list[float], y: list[float], n_min: float = 100.0) -> float:
    """Least-squares slope of log y against log n over n >= n_min (nan if < 2 points)."""
    pts = [(a, b) for a, b in zip(n, y) if a >= n_min and b > 0 and math.isfinite(b)]
    if len(pts) < 2:
        return math.nan
    x = np.log([p[0] for p in pts])
    return float(np.polyfit(x, np.log([p[1] for p in pts]), 1)[0])


_STATICS: dict[int, object] = {}


def equilibrium(scene, bodies: int):
    """Static equilibrium: the scene's statics settings, else a straight start in 10
    increments; raises the first error if both fail (shared with accuracy_vs_speed.py)."""
    from pipeline_fmu.statics import solve_statics
    try:
        return solve_statics(scene, bodies=bodies)
    except Exception as first:
        try:
            return solve_statics(scene, bodies=bodies, init="straight", increments=10,
                                 cutbacks=10)
        except Exception:
            raise first from None


def statics_for(scene, bodies: int):
    """:func:`equilibrium`, cached per body count."""
    if bodies not in _STATICS:
        _STATICS[bodies] = equilibrium(scene, bodies)
    return _STATICS[bodies]


def _row(kind: str, n: int, walls: list[float], cpus: list[float], newton=math.nan,
         status: str = "ok", reason: str = "") -> dict:
    return dict(kind=kind, bodies=n, repeats=len(walls),
                wall_ms=1e3 * statistics.median(walls) if walls else math.nan,
                cpu_ms=1e3 * statistics.median(cpus) if cpus else math.nan,
                newton=newton, status=status, reason=reason)


def statics_iteration(scene, n: int, repeats: int) -> dict:
    """One Newton iteration of the statics at the catenary start (terms + Newton system +
    Riccati solve), median of ``repeats`` after one untimed."""
    from pipeline_fmu.chain import newton_system, static_terms
    from pipeline_fmu.line import build_line
    from pipeline_fmu.start import start_configuration
    from pipeline_fmu.tmm import get_solver
    try:
        m = build_line(scene, n)
        start = start_configuration(m, "catenary")
        load = start.load_path(m, 1.0)
        solver = get_solver("riccati")
        z = np.zeros(6)

        def one():
            terms = static_terms(m, start.cfg, *load)
            return solver.solve(newton_system(m, terms, z, z, start.cfg)).x
        one()
    except Exception as exc:
        return _row("statics_iteration", n, [], [], status="failed",
                    reason=f"{type(exc).__name__}: {exc}"[:200])
    walls, cpus = [], []
    for _ in range(repeats):
        w, c, _x = _timed(one)
        walls.append(w)
        cpus.append(c)
    return _row("statics_iteration", n, walls, cpus, newton=1.0)


def statics_full(scene, n: int, repeats: int) -> dict:
    """The whole static solve (solve_statics), median of ``repeats`` after one untimed
    (which also tells whether it converges at n bodies)."""
    from pipeline_fmu.statics import solve_statics
    try:
        first = solve_statics(scene, bodies=n)
    except Exception as exc:
        return _row("statics_full", n, [], [], status="failed",
                    reason=f"{type(exc).__name__}: {exc}"[:200])
    walls, cpus = [], []
    for _ in range(repeats):
        w, c, _r = _timed(lambda: solve_statics(scene, bodies=n))
        walls.append(w)
        cpus.append(c)
    its = float(np.sum(getattr(first, "iterations", [math.nan])))
    return _row("statics_full", n, walls, cpus, newton=its)


def dynamics_step(scene, motion, n: int, steps: int, dt: float = 0.1) -> dict:
    """One generalized-alpha step at ``dt`` [s] from the static equilibrium under
    ``motion``: median over ``steps`` timed steps after one untimed step."""
    from pipeline_fmu.simulation import Simulation
    try:
        st = statics_for(scene, n)
    except Exception as exc:
        return _row("dynamics_step", n, [], [], status="failed",
                    reason=f"statics: {type(exc).__name__}: {exc}"[:200])
    sim = Simulation(scene, bodies=n, dt=dt, statics=st)
    t, walls, cpus, its = 0.0, [], [], []
    for k in range(steps + 1):
        tgt = motion.at(t + dt)
        try:
            w, c, info = _timed(lambda: sim.step(t, dt, tgt))
        except StepFailure as exc:
            return _row("dynamics_step", n, walls, cpus, status="failed",
                        reason=f"step {k + 1}: {exc}"[:200])
        t += dt
        if k > 0:
            walls.append(w)
            cpus.append(c)
            its.append(info.newton_iterations)
    return _row("dynamics_step", n, walls, cpus, newton=float(np.mean(its)))


def dynamics_scaling(scene, motion, n_list, dt: float = 0.1) -> tuple[list[dict], float, float]:
    """Cost of one generalized-alpha step against bodies. Returns (rows, CPU slope, wall slope) over
    N >= 100."""
    rows = []
    log(f"\ndynamics: one generalized-alpha step, dt {dt} s, heave, from the static "
        f"equilibrium; median of the timed steps after one untimed step")
    log(f"{'bodies':>7} {'steps':>5} {'wall ms':>10} {'cpu ms':>10} {'us/body':>9} "
        f"{'newton':>6}  status")
    for n in n_list:
        steps = 2 if n >= 10000 else (3 if n >= 2000 else 6)
        r = dynamics_step(scene, motion, n, steps, dt)
        rows.append(r)
        log(f"{n:>7d} {r['repeats']:>5d} {r['wall_ms']:>10.2f} {r['cpu_ms']:>10.2f} "
            f"{1e3 * r['cpu_ms'] / n:>9.1f} {r['newton']:>6.2f}  {r['status']} "
            f"{r['reason'][:100]}")
    ok = [r for r in rows if r["status"] == "ok"]
    cs = fit_slope([r["bodies"] for r in ok], [r["cpu_ms"] for r in ok])
    ws = fit_slope([r["bodies"] for r in ok], [r["wall_ms"] for r in ok])
    ci = fit_slope([r["bodies"] for r in ok], [r["cpu_ms"] / max(r["newton"], 1e-9) for r in ok])
    log(f"log-log slope (N >= 100): CPU {cs:.3f}, wall {ws:.3f}; target <= {TARGET_SLOPE}: "
        f"{'PASS' if cs <= TARGET_SLOPE else 'FAIL'} (CPU); per Newton iteration (the count "
        f"drifts with N): CPU {ci:.3f}")
    return rows, cs, ws


def statics_scaling(scene, n_list, repeats: int, full_limit: float) -> list[dict]:
    rows = []
    log("\nstatics: one Newton iteration (terms + system + Riccati solve) at the catenary "
        "start; and the full solve where affordable")
    log(f"{'kind':>18} {'bodies':>7} {'rep':>4} {'wall ms':>10} {'cpu ms':>10} "
        f"{'iters':>6}  status")
    for n in n_list:
        rep = max(2, repeats if n < 2000 else repeats // 3)
        r = statics_iteration(scene, n, rep)
        rows.append(r)
        log(f"{r['kind']:>18} {n:>7d} {r['repeats']:>4d} {r['wall_ms']:>10.3f} "
            f"{r['cpu_ms']:>10.3f} {r['newton']:>6.0f}  {r['status']} {r['reason'][:90]}")
        est = 10 * r["wall_ms"] / 1e3 if math.isfinite(r["wall_ms"]) else 0.0
        if est * (1 + 2) > full_limit:
            rows.append(_row("statics_full", n, [], [], status="skipped",
                             reason=f"not affordable: ~{est:.0f} s per solve (10 iterations)"))
            log(f"{'statics_full':>18} {n:>7d}  skipped (~{est:.0f} s per solve)")
            continue
        r = statics_full(scene, n, 2 if n >= 1000 else 3)
        rows.append(r)
        log(f"{r['kind']:>18} {n:>7d} {r['repeats']:>4d} {r['wall_ms']:>10.3f} "
            f"{r['cpu_ms']:>10.3f} {r['newton']:>6.0f}  {r['status']} {r['reason'][:90]}")
    return rows


def realtime_factor(duration: float) -> dict:
    """Real-time factor of the tuned riser (or the default one) under the heave: simulated
    time / stepping wall time, median of 3 runs (1 if the first takes > 30 s)."""
    from pipeline_fmu.simulation import simulate
    path = TUNED if TUNED.exists() else SCENE
    scene = load_scene(path)
    motion = load_motion(MOTION)
    st = statics_for_scene(scene)
    simulate(scene, motion, 1.0, statics=st)  # warm-up
    walls, res = [], None
    for _ in range(3):
        res = simulate(scene, motion, duration, statics=st)
        walls.append(res.wall_time)
        if res.wall_time > 30.0:
            break
    wall = statistics.median(walls)
    out = dict(scene=path.name, tuned=path == TUNED, duration=duration,
               bodies=st.positions.shape[0] - 1, dt=res.dt, wall=wall, repeats=len(walls),
               rtf=duration / wall, ms_per_step=1e3 * wall / res.steps)
    log(f"\nreal-time factor: {path.relative_to(ROOT)} "
        f"({'the tuned riser' if out['tuned'] else 'models/scr_1000m_tuned.toml does not exist (yet): the default riser'}"
        f"), {out['bodies']} bodies, dt {out['dt']:g} s, {duration:g} s of heave: stepping "
        f"{wall:.2f} s (median of {len(walls)}), RTF {out['rtf']:.2f}, "
        f"{out['ms_per_step']:.2f} ms per step")
    return out


def statics_for_scene(scene):
    from pipeline_fmu.statics import solve_statics
    return solve_statics(scene)


def write_csv(rows: list[dict], path: Path, header: list[str]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        for h in header:
            fh.write(f"# {h}\n")
        w = csv.writer(fh)
        cols = ["kind", "bodies", "repeats", "wall_ms", "cpu_ms", "newton", "status", "reason"]
        w.writerow(cols)
        for r in rows:
            w.writerow([f"{r[c]:.6g}" if isinstance(r[c], float) else r[c] for c in cols])


def plot(rows: list[dict], slopes: dict, path: Path, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    styles = {"statics_iteration": ("o", "tab:blue"), "statics_full": ("s", "tab:green"),
              "dynamics_step": ("D", "tab:red")}
    for kind, (mk, col) in styles.items():
        ok = [r for r in rows if r["kind"] == kind and r["status"] == "ok"]
        if not ok:
            continue
        n = np.array([r["bodies"] for r in ok], float)
        cpu = np.array([r["cpu_ms"] for r in ok])
        wall = np.array([r["wall_ms"] for r in ok])
        ax.loglog(n, cpu, mk + "-", color=col,
                  label=f"{kind} CPU (slope {slopes.get((kind, 'cpu'), math.nan):.2f})")
        ax.loglog(n, wall, mk + ":", color=col, mfc="none",
                  label=f"{kind} wall (slope {slopes.get((kind, 'wall'), math.nan):.2f})")
        big = n >= 100
        if big.sum() >= 2:
            xx = np.array([100.0, n.max()])
            y0 = np.interp(np.log(100.0), np.log(n), np.log(cpu))
            ax.loglog(xx, np.exp(y0) * xx / 100.0, color="grey", lw=0.6, ls="--")
    ax.plot([], [], color="grey", lw=0.6, ls="--", label="slope 1 (from N = 100)")
    ax.set_xlabel("bodies N")
    ax.set_ylabel("time per unit [ms] (median)")
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="N <= 1000, fewer repeats")
    ap.add_argument("--kinds", nargs="+", choices=KINDS + ("statics",), default=None)
    ap.add_argument("--no-rtf", action="store_true", help="skip the real-time factor run")
    ap.add_argument("--full-statics-limit", type=float, default=60.0,
                    help="run the full static solve only if ~3 solves fit in this [s]")
    ap.add_argument("--suffix", default=None)
    args = ap.parse_args(argv)
    suffix = args.suffix if args.suffix is not None else ("_quick" if args.quick else "")
    n_list = N_QUICK if args.quick else N_FULL
    kinds = set(args.kinds or KINDS)
    if "statics" in kinds:
        kinds |= {"statics_iteration", "statics_full"}
    scene = load_scene(SCENE)
    motion = load_motion(MOTION)
    t0 = time.perf_counter()
    log(f"bench_scaling: {SCENE.name}, N = {list(n_list)}; {time.strftime('%Y-%m-%d %H:%M:%S')}")
    # warm-up: numba kernels of the statics and of generalized-alpha
    w = time.perf_counter()
    statics_iteration(scene, 50, 1)
    dynamics_step(scene, motion, 50, 1)
    log(f"warm-up {time.perf_counter() - w:.1f} s")
    rows: list[dict] = []
    slopes: dict = {}
    if kinds & {"statics_iteration", "statics_full"}:
        rows += statics_scaling(scene, n_list, 5 if args.quick else 9, args.full_statics_limit)
    if "dynamics_step" in kinds:
        drows, _, _ = dynamics_scaling(scene, motion, n_list)
        rows += drows
    for kind in KINDS:
        ok = [r for r in rows if r["kind"] == kind and r["status"] == "ok"]
        for what in ("cpu", "wall"):
            slopes[(kind, what)] = fit_slope([r["bodies"] for r in ok],
                                             [r[f"{what}_ms"] for r in ok])
        slopes[(kind, "cpu/iteration")] = fit_slope(
            [r["bodies"] for r in ok], [r["cpu_ms"] / max(r["newton"], 1e-9) for r in ok])
    log("\nlog-log slopes over N >= 100 (target <= 1.15):")
    for kind in KINDS:
        c, wl = slopes[(kind, "cpu")], slopes[(kind, "wall")]
        if math.isfinite(c) or math.isfinite(wl):
            log(f"  {kind:18s} CPU {c:.3f} ({'PASS' if c <= TARGET_SLOPE else 'FAIL'}), "
                f"wall {wl:.3f}, CPU per Newton iteration {slopes[(kind, 'cpu/iteration')]:.3f}")
    failed_small = [r for r in rows if r["status"] == "failed" and r["bodies"] <= 20]
    for r in failed_small:
        log(f"  N = {r['bodies']}: {r['kind']} failed ({r['reason'][:120]}); the sweep starts "
            f"at the next N")
    rtf = None if args.no_rtf else realtime_factor(30.0 if args.quick else 100.0)
    header = [f"bench_scaling (examples/bench_scaling.py): {SCENE.name}; wall_ms / cpu_ms = "
              "median time per unit [ms] (wall: perf_counter, cpu: process_time); "
              "statics_iteration = terms + Newton system + Riccati solve at the catenary "
              "start; statics_full = solve_statics; dynamics_step = one generalized-alpha "
              "step, dt 0.1 s, heave; newton = iterations (per step / per solve)",
              "slopes (N >= 100, target <= 1.15): " + "; ".join(
                  f"{k} cpu {slopes[(k, 'cpu')]:.3f} wall {slopes[(k, 'wall')]:.3f} cpu per "
                  f"Newton iteration {slopes[(k, 'cpu/iteration')]:.3f}" for k in KINDS)]
    if rtf:
        header.append(f"real-time factor: {rtf['scene']} ({'tuned' if rtf['tuned'] else 'scr_1000m_tuned.toml absent: default riser'}), "
                      f"{rtf['bodies']} bodies, dt {rtf['dt']:g} s, {rtf['duration']:g} s of "
                      f"heave: stepping {rtf['wall']:.3f} s (median of {rtf['repeats']}), "
                      f"RTF {rtf['rtf']:.3f}")
    csv_path = RESULTS / f"bench_scaling{suffix}.csv"
    fig_path = FIGURES / f"bench_scaling{suffix}.png"
    write_csv(rows, csv_path, header)
    plot(rows, slopes, fig_path, "cost vs bodies, scr_1000m (target slope <= 1.15)"
         + (f"; RTF {rtf['rtf']:.2f} ({rtf['scene']})" if rtf else ""))
    log(f"\nwrote {csv_path.relative_to(ROOT)}, {fig_path.relative_to(ROOT)}; total "
        f"{time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
