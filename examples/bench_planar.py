"""Speed of the planar reduction (3 unknowns per node) against the 3-D solve (6 per node)
on the default riser, models/scr_1000m.toml, at 50, 100 and 400 bodies.

Columns (median of repeats after a JIT warm-up, the 3-D and planar runs alternating;
wall times on a shared 2-core machine; ``*_rel_diff``: planar vs 3-D answer):

* ``linear_3d_us`` / ``linear_planar_us``: one linear solve of the first Newton system of
  the statics (catenary start; RiccatiTMM vs PlanarTMM, including the planar solver's reduction of
  the end conditions and the lift back to 6 DOF), microseconds;
* ``statics_3d_ms`` / ``statics_planar_ms``: ``solve_statics`` from the catenary, ms;
* ``step_3d_ms`` / ``step_planar_ms``: one generalized-alpha step of 0.1 s under the
  2 m / 10 s heave (examples/data/heave_2m_10s.csv), ms per step over the first steps.

The force evaluation (internal forces, loads, inertia) is 3-D in both modes; only the
linear solve is reduced, so the statics and dynamics factors are bounded by the share of
the linear solve in a Newton iteration.

    python examples/bench_planar.py [--bodies 50 100 400] [--out examples/results/bench_planar.csv]
"""
from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np

from pipeline_fmu import load_scene, solve_statics
from pipeline_fmu.chain import newton_system, static_terms
from pipeline_fmu.line import build_line
from pipeline_fmu.motion import load_motion
from pipeline_fmu.plane import scene_plane
from pipeline_fmu.simulation import Simulation
from pipeline_fmu.start import start_configuration
from pipeline_fmu.tmm import PlanarTMM, RiccatiTMM

ROOT = Path(__file__).resolve().parents[1]


def paired_medians(fa, fb, repeats: int) -> tuple[float, float]:
    """Median wall times [s] of ``fa()`` and ``fb()``, called alternately ``repeats``
    times each after one warm-up call of each, so that a drifting machine load (other
    processes on the 2 shared cores) hits both alike."""
    fa()
    fb()
    ta, tb = [], []
    for _ in range(repeats):
        for f, ts in ((fa, ta), (fb, tb)):
            t0 = time.perf_counter()
            f()
            ts.append(time.perf_counter() - t0)
    return float(np.median(ta)), float(np.median(tb))


def bench(bodies: int, scene, motion, steps: int) -> dict:
    normal = scene_plane(scene)
    model = build_line(scene, bodies)
    # the first Newton system of the statics (from the catenary start, towards the ends)
    start = start_configuration(model, "catenary")
    cfg = start.cfg
    (pt, Rt), (pb, Rb) = start.targets(1.0)
    terms = static_terms(model, cfg, *start.load_path(model, 1.0))
    system = newton_system(model, terms, model.top.increments(cfg.r[0], cfg.R[0], pt, Rt),
                           model.bottom.increments(cfg.r[-1], cfg.R[-1], pb, Rb), cfg)
    full, planar = RiccatiTMM(), PlanarTMM(normal)
    x3, xp = full.solve(system).x, planar.solve(system).x
    row = {"bodies": bodies}
    row["linear_3d_us"], row["linear_planar_us"] = (1e6 * t for t in paired_medians(
        lambda: full.solve(system), lambda: planar.solve(system), 300))
    row["linear_rel_diff"] = float(np.max(np.abs(x3 - xp)) / np.max(np.abs(x3)))
    reps = 7 if bodies <= 100 else 3
    row["statics_3d_ms"], row["statics_planar_ms"] = (1e3 * t for t in paired_medians(
        lambda: solve_statics(scene, bodies=bodies, planar="off"),
        lambda: solve_statics(scene, bodies=bodies, planar="on"), reps))
    st = solve_statics(scene, bodies=bodies, planar="off")
    for run in range(2):  # the first run also warms up the step's JIT code
        sims = {m: Simulation(scene, bodies=bodies, statics=st, planar=m) for m in ("off", "on")}
        assert sims["on"].planar and not sims["off"].planar
        ts = {"off": [], "on": []}
        t = float(motion.time[0])
        for _ in range(steps):  # the two simulations step alternately
            target = motion.at(t + sims["off"].dt)
            for m, sim in sims.items():
                t0 = time.perf_counter()
                sim.step(t, sim.dt, target)
                ts[m].append(time.perf_counter() - t0)
            t += sims["off"].dt
    row["step_3d_ms"] = 1e3 * float(np.median(ts["off"]))
    row["step_planar_ms"] = 1e3 * float(np.median(ts["on"]))
    row["step_rel_diff"] = float(np.max(np.abs(sims["on"].positions - sims["off"].positions))
                                 / np.max(np.abs(sims["off"].positions)))
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bodies", type=int, nargs="+", default=[50, 100, 400])
    ap.add_argument("--steps", type=int, default=20, help="dynamic steps per run")
    ap.add_argument("--out", default=str(ROOT / "examples" / "results" / "bench_planar.csv"))
    args = ap.parse_args()
    scene = load_scene(ROOT / "models" / "scr_1000m.toml")
    motion = load_motion(ROOT / "examples" / "data" / "heave_2m_10s.csv")
    rows = [bench(n, scene, motion, args.steps) for n in args.bodies]
    head = (f"{'bodies':>6} | {'linear 3-D':>10} {'planar':>8} {'x':>5} | {'statics 3-D':>11} "
            f"{'planar':>8} {'x':>5} | {'step 3-D':>9} {'planar':>8} {'x':>5}")
    print(head)
    print(f"{'':>6} | {'us':>10} {'us':>8} {'':>5} | {'ms':>11} {'ms':>8} {'':>5} | "
          f"{'ms':>9} {'ms':>8} {'':>5}")
    for r in rows:
        r["linear_factor"] = r["linear_3d_us"] / r["linear_planar_us"]
        r["statics_factor"] = r["statics_3d_ms"] / r["statics_planar_ms"]
        r["step_factor"] = r["step_3d_ms"] / r["step_planar_ms"]
        print(f"{r['bodies']:>6} | {r['linear_3d_us']:>10.0f} {r['linear_planar_us']:>8.0f} "
              f"{r['linear_factor']:>5.2f} | {r['statics_3d_ms']:>11.1f} "
              f"{r['statics_planar_ms']:>8.1f} {r['statics_factor']:>5.2f} | "
              f"{r['step_3d_ms']:>9.1f} {r['step_planar_ms']:>8.1f} {r['step_factor']:>5.2f}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
