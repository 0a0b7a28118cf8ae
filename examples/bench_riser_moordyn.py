"""The tuned riser against MoorDyn, side by side in one run (issue 11's first target).

Ours: models/scr_1000m_tuned.toml (100 curvature-graded bodies, planar, dt 0.2 s) over
100 s of examples/data/heave_2m_10s.csv through ``simulate`` (the stepping only: statics
and the compile excluded), for each Newton variant ("modified", the default, and "full").
MoorDyn: the same riser (models/scr_1000m.toml) at 150 segments and dtM 1 ms, RK2, its
cheapest run within 1 % of its own converged answer on this scene (issue 11), through
:func:`pipeline_fmu.peer_moordyn.run_moordyn` (the stepping only: its initial condition
excluded), the top point driven by the same heave.

Each timing is the median of ``--repeats`` runs after an untimed warm-up run; wall time
(time.perf_counter; ours: the stepping only, ``SimulationResult.wall_time``) and CPU time
of this process (time.process_time; ours: the whole ``simulate`` call, its set-up
included, so the CPU ratio is slightly against us). On a shared machine the wall time is
inflated by other processes; the CPU time is the code's cost. The ratio
ours / MoorDyn is printed for both; the target is <= 0.10.

Outputs: examples/results/bench_riser_moordyn.csv (``--out`` to change).

Run:  .venv/bin/python examples/bench_riser_moordyn.py [--repeats 3] [--duration 100]
"""
from __future__ import annotations

import argparse
import csv
import os
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
try:
    import pipeline_fmu  # noqa: F401
except ImportError:  # run from a checkout without installing
    sys.path.insert(0, str(ROOT))

from pipeline_fmu.motion import load_motion  # noqa: E402
from pipeline_fmu.peer_moordyn import moordyn_available, run_moordyn  # noqa: E402
from pipeline_fmu.scene import load_scene  # noqa: E402
from pipeline_fmu.simulation import simulate  # noqa: E402
from pipeline_fmu.statics import solve_statics  # noqa: E402

TUNED = ROOT / "models" / "scr_1000m_tuned.toml"
SCENE = ROOT / "models" / "scr_1000m.toml"
MOTION = HERE / "data" / "heave_2m_10s.csv"
TARGET = 0.10


def ours(variant: str, duration: float, repeats: int) -> dict:
    scene = load_scene(TUNED)
    motion = load_motion(MOTION)
    st = solve_statics(scene)
    simulate(scene, motion, 5.0, statics=st, newton=variant)  # warm-up (compiled / loaded)
    wall, cpu, its = [], [], 0
    for _ in range(repeats):
        c0 = time.process_time()
        res = simulate(scene, motion, duration, statics=st, newton=variant)
        c1 = time.process_time()
        wall.append(res.wall_time)
        cpu.append(c1 - c0)  # the whole simulate() call: its set-up (model, ~10 ms) too
        its = int(res.newton_iterations.sum())
    return {"code": "ours", "setting": f"{res.position.shape[1] - 1} bodies, dt "
            f"{res.dt:g} s, newton {variant}", "wall_s": statistics.median(wall),
            "cpu_s": statistics.median(cpu), "steps": res.steps, "newton_iterations": its}


def moordyn(duration: float, repeats: int, segments: int, dtM: float) -> dict:
    scene = load_scene(SCENE)
    motion = load_motion(MOTION)
    run_moordyn(scene, motion, 2.0, segments, dtM)  # warm-up (library loaded)
    wall, cpu = [], []
    for _ in range(repeats):
        out = run_moordyn(scene, motion, duration, segments, dtM)
        if out["status"] != "ok":
            raise SystemExit(f"MoorDyn failed: {out['status']}")
        wall.append(out["wall_time"])
        cpu.append(out["cpu_time"])
    return {"code": "MoorDyn", "setting": f"{segments} segments, dtM {dtM * 1e3:g} ms, RK2",
            "wall_s": statistics.median(wall), "cpu_s": statistics.median(cpu),
            "steps": int(round(duration / dtM)), "newton_iterations": ""}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=100.0)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--segments", type=int, default=150)
    p.add_argument("--dtM", type=float, default=1e-3)
    p.add_argument("--out", type=Path, default=HERE / "results" / "bench_riser_moordyn.csv")
    a = p.parse_args(argv)
    if not moordyn_available():
        print("MoorDyn is not installed (pip install moordyn)", file=sys.stderr)
        return 2
    load = os.getloadavg()
    rows = [ours("modified", a.duration, a.repeats), ours("full", a.duration, a.repeats),
            moordyn(a.duration, a.repeats, a.segments, a.dtM)]
    md = rows[-1]
    print(f"tuned riser, {a.duration:g} s of heave; medians of {a.repeats} "
          f"(load average before: {load[0]:.2f} on {os.cpu_count()} cores)")
    print(f"{'code':8s} {'setting':42s} {'wall s':>8s} {'cpu s':>8s} {'wall ratio':>10s} "
          f"{'cpu ratio':>9s}")
    for r in rows:
        r["wall_ratio"] = r["wall_s"] / md["wall_s"]
        r["cpu_ratio"] = r["cpu_s"] / md["cpu_s"]
        print(f"{r['code']:8s} {r['setting']:42s} {r['wall_s']:8.3f} {r['cpu_s']:8.3f} "
              f"{r['wall_ratio']:10.3f} {r['cpu_ratio']:9.3f}")
    print(f"target ours / MoorDyn <= {TARGET:g}")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    with open(a.out, "w", newline="") as f:
        f.write(f"# examples/bench_riser_moordyn.py --duration {a.duration:g} --repeats "
                f"{a.repeats}; load average {load[0]:.2f} on {os.cpu_count()} cores\n")
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
