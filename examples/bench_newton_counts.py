"""Newton iterations, residual evaluations and factorisations per time step (issue 11's
"fewer Newton iterations per step"), and the CPU time per step, for each Newton variant.

Scenes: the tuned riser (models/scr_1000m_tuned.toml, its own bodies and dt) under 100 s
of examples/data/heave_2m_10s.csv, and the J-lay (models/jlay_500m.toml, its own bodies and
dt) under the first 60 s of the barge hang-off motion examples/data/barge_jonswap_hs3_tp9.csv.
Stepped one step at a time through ``Simulation.step`` (so that each step's counters can be
read: ``integrator.nw.info``); the CPU time per step includes that Python loop (~0.1 ms a
step), unlike ``simulate``'s compiled loop.

Run:  .venv/bin/python examples/bench_newton_counts.py
"""
from __future__ import annotations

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

from pipeline_fmu.integrators.generalized_alpha import (I_EVALUATIONS,  # noqa: E402
                                                        I_FACTORISATIONS, I_ITERATIONS)
from pipeline_fmu.motion import load_motion  # noqa: E402
from pipeline_fmu.scene import load_scene  # noqa: E402
from pipeline_fmu.simulation import Simulation  # noqa: E402
from pipeline_fmu.statics import solve_statics  # noqa: E402

CASES = (("tuned riser, heave", ROOT / "models" / "scr_1000m_tuned.toml",
          HERE / "data" / "heave_2m_10s.csv", 100.0),
         ("J-lay, barge", ROOT / "models" / "jlay_500m.toml",
          HERE / "data" / "barge_jonswap_hs3_tp9.csv", 60.0))


def run(scene, motion, statics, duration: float, newton: str) -> dict:
    sim = Simulation(scene, statics=statics, newton=newton)
    dt = sim.dt
    t, n = 0.0, 0
    tot = np.zeros(3)
    c0 = time.process_time()
    while t < duration - 1e-9:
        info = sim.step(t, dt, motion.at(t + dt))
        nw = sim.integrator.nw.info
        # a halved step: its iterations are StepInfo's; evaluations and factorisations of
        # the last substep only (counted as they are)
        tot += [info.newton_iterations, nw[I_EVALUATIONS], nw[I_FACTORISATIONS]]
        n += 1
        t += dt
    cpu = time.process_time() - c0
    return dict(steps=n, dt=dt, bodies=sim.model.n_bodies, iterations=tot[0] / n,
                evaluations=tot[1] / n, factorisations=tot[2] / n, ms_per_step=1e3 * cpu / n)


def main() -> int:
    print(f"{'case':<20} {'newton':<9} {'bodies':>6} {'dt':>5} {'steps':>5} {'iter/step':>9} "
          f"{'eval/step':>9} {'fact/step':>9} {'CPU ms/step':>11}")
    for name, scene_path, motion_path, duration in CASES:
        scene = load_scene(scene_path)
        motion = load_motion(motion_path)
        st = solve_statics(scene)
        for newton in ("modified", "full"):
            r = run(scene, motion, st, duration, newton)
            print(f"{name:<20} {newton:<9} {r['bodies']:>6d} {r['dt']:>5g} {r['steps']:>5d} "
                  f"{r['iterations']:>9.3f} {r['evaluations']:>9.3f} {r['factorisations']:>9.3f} "
                  f"{r['ms_per_step']:>11.3f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
