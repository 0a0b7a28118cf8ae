"""Benchmark of the static solver and of the four linear chain solvers.

(a) The riser (models/scr_1000m.toml): static solve wall time and Newton iterations at
    25 ... 1000 bodies, from the catenary start (scene default: 1 increment) and from the
    straight start (10 load increments). A StaticsConvergenceError is marked 'failed'; a
    converged answer whose top tension differs by more than 5 % from the catenary-start
    answer at the same discretisation is marked 'SPURIOUS' (a different, unphysical
    equilibrium branch).
(b) One linear solve of the Newton system at the catenary start of the riser discretised
    at n bodies, n = 10 ... 10,000, for 'riccati', 'classic', 'banded' and 'sparse': the
    median of repeated runs after a JIT warm-up ('detected' = the classic solver raised
    LossOfAccuracyError; its time to detection is still shown). Log-log slope of cost vs N
    (least squares over N >= 100) and the ratio riccati/banded at 1000 bodies. Wall and
    CPU time (time.process_time) are both reported: on a shared machine the wall time of
    the larger runs is inflated by other processes, the CPU time is the algorithm's cost.

Targets (printed PASS/FAIL): Riccati slope <= 1.15; Riccati at 1000 bodies within 2x of
banded or faster; riser at 100 bodies from the catenary in <= 8 Newton iterations and
<= 0.5 s after warm-up.

    .venv/bin/python examples/bench_statics.py           # full run (a few minutes)
    .venv/bin/python examples/bench_statics.py --quick   # ~ 20 s
"""
from __future__ import annotations

import argparse
import inspect
import os
import statistics
import time
from pathlib import Path

import numpy as np

from pipeline_fmu import StaticsConvergenceError, load_scene, solve_statics
from pipeline_fmu.chain import newton_system, static_terms
from pipeline_fmu.line import build_line
from pipeline_fmu.start import start_configuration
from pipeline_fmu.tmm import LossOfAccuracyError, solve_chain

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "models" / "scr_1000m.toml"
FIGURE = ROOT / "examples" / "figures" / "bench_statics.png"
SOLVERS = ("riccati", "classic", "banded", "sparse")


def newton_start_system(scene, bodies: int):
    m = build_line(scene, bodies)
    st = start_configuration(m, "catenary")
    terms = static_terms(m, st.cfg)
    z = np.zeros(6)
    if "cfg" in inspect.signature(newton_system).parameters:
        return newton_system(m, terms, z, z, cfg=st.cfg)
    return newton_system(m, terms, z, z)


# ----------------------------------------------------------------------------- (a) statics
def bench_statics(scene, bodies_list, repeats_at_100: int):
    rows = []
    for n in bodies_list:
        ref_tension = None
        for init, inc in (("catenary", None), ("straight", 10)):
            runs = repeats_at_100 if (n == 100 and init == "catenary") else 1
            times, cpus, res, err = [], [], None, None
            for _ in range(runs):
                t0, c0 = time.perf_counter(), time.process_time()
                try:
                    res = solve_statics(scene, bodies=n, init=init, increments=inc)
                except StaticsConvergenceError as exc:
                    err = exc
                cpus.append(time.process_time() - c0)
                times.append(time.perf_counter() - t0)
            row = dict(bodies=n, start=init, increments=inc or scene.statics.increments,
                       time=statistics.median(times), cpu=statistics.median(cpus),
                       ok=err is None)
            if err is None:
                row.update(iterations=int(sum(res.iterations_per_increment)),
                           per_increment=list(res.iterations_per_increment),
                           cutbacks=int(res.cutbacks), top_tension=float(res.tension[0]),
                           touchdown=res.touchdown_arc_length)
                if init == "catenary":
                    ref_tension = row["top_tension"]
                row["spurious"] = (ref_tension is not None and
                                   abs(row["top_tension"] - ref_tension) > 0.05 * abs(ref_tension))
            else:
                row.update(iterations=int(sum(len(h) for h in err.history)), error=str(err))
            rows.append(row)
            print_statics_row(row)
    return rows


def print_statics_header():
    print(f"{'bodies':>6} {'start':>9} {'incr':>4} {'status':>9} {'wall [s]':>9} {'cpu [s]':>8} "
          f"{'Newton it':>9} {'cutbacks':>8} {'top T [kN]':>10} {'touchdown [m]':>13}")


def print_statics_row(r):
    if r["ok"]:
        status = "SPURIOUS" if r.get("spurious") else "ok"
        td = "-" if r["touchdown"] is None else f"{r['touchdown']:.1f}"
        print(f"{r['bodies']:6d} {r['start']:>9} {r['increments']:4d} {status:>9} "
              f"{r['time']:9.3f} {r['cpu']:8.3f} {r['iterations']:9d} {r['cutbacks']:8d} "
              f"{r['top_tension'] / 1e3:10.1f} {td:>13}", flush=True)
    else:
        print(f"{r['bodies']:6d} {r['start']:>9} {r['increments']:4d} {'failed':>9} "
              f"{r['time']:9.3f} {r['cpu']:8.3f} {r['iterations']:9d} {'-':>8} {'-':>10} "
              f"{'-':>13}", flush=True)


# ----------------------------------------------------------------------------- (b) linear
def time_solver(system, method: str, repeats: int, budget: float):
    """Median wall time and median CPU time (time.process_time) of solve_chain(system,
    method), and the fastest wall time; the first call is a warm-up. The number of repeats
    is cut so that the repeats take about ``budget`` seconds at most. The CPU time is the
    cost measure that other load on the machine does not inflate."""
    detected = False
    t0 = time.perf_counter()
    try:
        solve_chain(system, method)
    except LossOfAccuracyError:
        detected = True
    first = time.perf_counter() - t0
    reps = max(1, min(repeats, int(budget / max(first, 1e-9))))
    wall, cpu = [], []
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            solve_chain(system, method)
        except LossOfAccuracyError:
            detected = True
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - t0)
    return dict(wall=statistics.median(wall), cpu=statistics.median(cpu), min=min(wall),
                detected=detected, repeats=reps)


def bench_linear(scene, sizes, repeats: int, budget: float, sparse_max: int):
    """table[method][n] = timing dict of time_solver."""
    table = {m: {} for m in SOLVERS}
    print(f"{'N':>6} " + " ".join(f"{m + ' wall|cpu [ms]':>26}" for m in SOLVERS))
    for n in sizes:
        s = newton_start_system(scene, n)
        cells = []
        for m in SOLVERS:
            if m == "sparse" and n > sparse_max:
                cells.append(f"{'skipped':>26}")
                continue
            reps = repeats if n >= 1000 else 3 * repeats
            t = time_solver(s, m, reps, budget)
            table[m][n] = t
            tag = " det" if t["detected"] else ""
            cells.append(f"{t['wall'] * 1e3:10.3f}|{t['cpu'] * 1e3:<10.3f}{tag:>4}"
                         f"({t['repeats']:d})".rjust(26))
        print(f"{n:6d} " + " ".join(cells), flush=True)
    return table


def loglog_slope(ns, ts) -> float:
    ns, ts = np.asarray(ns, float), np.asarray(ts, float)
    keep = ns >= 100
    return float(np.polyfit(np.log(ns[keep]), np.log(ts[keep]), 1)[0])


def _cpu_median_ms(f, repeats: int) -> float:
    f()
    ts = []
    for _ in range(repeats):
        c0 = time.process_time()
        f()
        ts.append(time.process_time() - c0)
    return statistics.median(ts) * 1e3


def riccati_breakdown(scene, n: int, repeats: int):
    """Where the Riccati solve spends its time at n bodies."""
    from pipeline_fmu.tmm.common import backward_error, reactions
    from pipeline_fmu.tmm.riccati import interface_forces, riccati_kernel
    from pipeline_fmu.tmm.solution import ChainSolution

    s = newton_start_system(scene, n)
    args = (s.Kb, s.rb, s.Sn, s.sn, s.E0, s.fix0, s.val0, s.EN, s.fixN, s.valN)
    x = riccati_kernel(*args)

    def med(f):
        return _cpu_median_ms(f, repeats)

    parts = {
        "riccati_kernel (forward sweep + back substitution)": med(lambda: riccati_kernel(*args)),
        "ChainSolution (F/reactions/backward error on demand)": med(lambda: ChainSolution(s, x)),
        "  backward_error (node_equations pass 1)": med(lambda: backward_error(s, x)),
        "  reactions (node_equations pass 2)": med(lambda: reactions(s, x)),
        "  interface_forces": med(lambda: interface_forces(s.Kb, s.rb, x)),
        "solve_chain('riccati') (total)": med(lambda: solve_chain(s, "riccati")),
        "solve_chain('riccati') + .backward_error": med(
            lambda: solve_chain(s, "riccati").backward_error),
    }
    return parts


def banded_breakdown(scene, n: int, repeats: int):
    import scipy.linalg

    from pipeline_fmu.tmm.banded import BW, assemble_dense_blocks, to_banded
    from pipeline_fmu.tmm.solution import ChainSolution

    s = newton_start_system(scene, n)
    Dg, Lo, Up, b = assemble_dense_blocks(s)
    ab = to_banded(Dg, Lo, Up)
    x = scipy.linalg.solve_banded((BW, BW), ab, b.ravel()).reshape(-1, 6)

    def med(f):
        return _cpu_median_ms(f, repeats)

    return {
        "assemble_dense_blocks": med(lambda: assemble_dense_blocks(s)),
        "to_banded (Python loop over blocks)": med(lambda: to_banded(Dg, Lo, Up)),
        "scipy.linalg.solve_banded (LAPACK gbsv)": med(
            lambda: scipy.linalg.solve_banded((BW, BW), ab, b.ravel(), check_finite=False)),
        "ChainSolution": med(lambda: ChainSolution(s, x)),
    }


# ----------------------------------------------------------------------------- figure
def draw(statics_rows, table, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 5))
    for init, style in (("catenary", "o-"), ("straight", "s--")):
        rows = [r for r in statics_rows if r["start"] == init]
        ok = [r for r in rows if r["ok"] and not r.get("spurious")]
        line, = ax1.loglog([r["bodies"] for r in ok], [r["time"] for r in ok], style,
                           label=f"{init} start" + (" (10 increments)" if init == "straight"
                                                    else "") + ": wall time")
        ax1.loglog([r["bodies"] for r in ok], [r["cpu"] for r in ok], ":", color=line.get_color(),
                   lw=1.0, label=f"{init} start: CPU time")
        bad = [r for r in rows if not r["ok"] or r.get("spurious")]
        if bad:
            ax1.loglog([r["bodies"] for r in bad], [r["time"] for r in bad], "rx", ms=10,
                       label=f"{init}: failed / spurious branch")
        for r in ok:
            ax1.annotate(str(r["iterations"]), (r["bodies"], r["time"]),
                         textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax1.set_xlabel("bodies")
    ax1.set_ylabel("static solve time [s]")
    ax1.set_title("Riser scr_1000m statics (labels: Newton iterations)")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)

    markers = {"riccati": "o-", "classic": "^:", "banded": "s-", "sparse": "d-"}
    for m in SOLVERS:
        ns = sorted(table[m])
        if not ns:
            continue
        ts = [table[m][n]["cpu"] * 1e3 for n in ns]
        det = all(table[m][n]["detected"] for n in ns)
        label = m + (" (LossOfAccuracyError: time to detection)" if det else "")
        ax2.loglog(ns, ts, markers[m], label=label)
    ns = np.array(sorted(table["riccati"]), float)
    if ns.size:
        t1000 = table["riccati"][int(ns[-1])]["cpu"] * 1e3
        ax2.loglog(ns, t1000 * ns / ns[-1], "k--", lw=0.8, alpha=0.6, label="O(N)")
    ax2.set_xlabel("bodies N")
    ax2.set_ylabel("one linear solve [ms] (median CPU time)")
    ax2.set_title("Newton system of the riser at the catenary start")
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


# ----------------------------------------------------------------------------- main
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer sizes and repeats (~20 s)")
    ap.add_argument("--repeats", type=int, default=None, help="repeats per timing (N >= 1000)")
    ap.add_argument("--sparse-max", type=int, default=10000,
                    help="largest N for the 'sparse' solver (its assembly is O(N^2))")
    ap.add_argument("--figure", type=Path, default=None,
                    help="chart path (default out/bench_statics.png; with --update the "
                         "committed examples/figures/bench_statics.png)")
    ap.add_argument("--update", action="store_true",
                    help="write over the committed chart")
    args = ap.parse_args(argv)
    if args.figure is None:
        args.figure = FIGURE if args.update else ROOT / "out" / "bench_statics.png"

    scene = load_scene(SCENE)
    if args.quick:
        bodies_list = (25, 50, 100, 200)
        sizes = (10, 30, 100, 300, 1000, 2000)
        repeats = args.repeats or 3
        budget = 1.0
    else:
        bodies_list = (25, 50, 100, 200, 400, 1000)
        sizes = (10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000)
        repeats = args.repeats or 7
        budget = 5.0

    # warm-up: compile every numba kernel once (cache=True makes later runs cheap)
    t0 = time.perf_counter()
    solve_statics(scene, bodies=25)
    small = newton_start_system(scene, 10)
    for m in SOLVERS:
        try:
            solve_chain(small, m)
        except LossOfAccuracyError:
            pass
    print(f"warm-up (JIT) {time.perf_counter() - t0:.2f} s; load average "
          f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs (other load skews timings)\n")

    print("(a) riser statics, scr_1000m")
    print_statics_header()
    statics_rows = bench_statics(scene, bodies_list, repeats_at_100=5)

    print("\n(b) one linear solve, Newton system at the catenary start "
          "(median ms, 'det' = LossOfAccuracyError raised, (k) = repeats)")
    table = bench_linear(scene, sizes, repeats, budget, args.sparse_max)

    print("\nlog-log slope of cost vs N (least squares over N >= 100): of the median wall time, "
          "of the fastest run, and of the median CPU time (not inflated by other load):")
    slopes = {}
    for m in SOLVERS:
        ns = sorted(table[m])
        if sum(n >= 100 for n in ns) >= 2:
            slopes[m] = {k: loglog_slope(ns, [table[m][n][k] for n in ns])
                         for k in ("wall", "min", "cpu")}
            print(f"  {m:8} wall {slopes[m]['wall']:.3f}   min {slopes[m]['min']:.3f}   "
                  f"cpu {slopes[m]['cpu']:.3f}")
    ratio = ratio_cpu = None
    if 1000 in table["riccati"] and 1000 in table["banded"]:
        ratio = table["riccati"][1000]["wall"] / table["banded"][1000]["wall"]
        ratio_cpu = table["riccati"][1000]["cpu"] / table["banded"][1000]["cpu"]
        print(f"riccati / banded at 1000 bodies: {ratio:.3f} (wall), {ratio_cpu:.3f} (cpu)")

    print("\nwhere the time goes at 1000 bodies [ms, median CPU time]:")
    for k, v in riccati_breakdown(scene, 1000, 3 * repeats).items():
        print(f"  riccati  {k:55} {v:8.3f}")
    for k, v in banded_breakdown(scene, 1000, 3 * repeats).items():
        print(f"  banded   {k:55} {v:8.3f}")

    print("\ntargets:")
    r100 = next(r for r in statics_rows if r["bodies"] == 100 and r["start"] == "catenary")
    sr = slopes.get("riccati", {})
    checks = [
        ("Riccati cost slope <= 1.15 (median wall time)", sr.get("wall", np.inf) <= 1.15,
         f"{sr.get('wall', np.nan):.3f}"),
        ("Riccati cost slope <= 1.15 (median CPU time)", sr.get("cpu", np.inf) <= 1.15,
         f"{sr.get('cpu', np.nan):.3f}"),
        ("Riccati at 1000 bodies within 2x of banded or faster",
         ratio is not None and ratio <= 2.0,
         f"ratio {ratio:.3f} wall, {ratio_cpu:.3f} cpu" if ratio else "n/a"),
        ("riser 100 bodies, catenary start: <= 8 Newton iterations",
         r100["ok"] and r100["iterations"] <= 8, f"{r100['iterations']} iterations"),
        ("riser 100 bodies, catenary start: <= 0.5 s after warm-up",
         r100["ok"] and r100["time"] <= 0.5, f"{r100['time']:.3f} s (median of 5)"),
    ]
    for name, ok, value in checks:
        print(f"  [{'PASS' if ok else 'FAIL'}] {name}: {value}")

    draw(statics_rows, table, args.figure)
    print(f"\nfigure: {args.figure}; load average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
