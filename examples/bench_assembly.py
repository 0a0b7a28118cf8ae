"""Where a residual evaluation and an iteration-matrix assembly spend their time: one
``assemble`` call (pipeline_fmu.assembly) per body, with the model's terms switched off one
at a time (the switches are run-time flags: the same compiled code runs).

State: the riser models/scr_1000m.toml at ``--bodies`` uniform bodies in 3-D after 5 steps
of the heave (examples/bench_iteration.py's state). Each figure is the median CPU time of
15 calls after one untimed call, divided by the number of bodies.

Run:  .venv/bin/python examples/bench_assembly.py [--bodies 1000]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
try:
    import pipeline_fmu  # noqa: F401
except ImportError:  # run from a checkout without installing
    sys.path.insert(0, str(HERE.parent))

from bench_iteration import moving_state  # noqa: E402

from pipeline_fmu.assembly import (F_DRAG, F_QV, F_SEABED, assemble,  # noqa: E402
                                   coefficient_array, mode_array)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bodies", type=int, default=1000)
    a = ap.parse_args(argv)
    n = a.bodies
    _sim, args = moving_state(n)
    la, ends, tg, r, R, vel, acc, _ga, t, _h, _st, ws, _nw = args
    T = np.zeros((6, 3))
    coef = coefficient_array(1.0, 10.0, 100.0)

    def per_body(mode, lai) -> float:
        assemble(lai, ends, tg, r, R, vel, acc, t, mode, coef, lai.w_sub, T, ws)
        ts = []
        for _ in range(15):
            c0 = time.process_time()
            assemble(lai, ends, tg, r, R, vel, acc, t, mode, coef, lai.w_sub, T, ws)
            ts.append(time.process_time() - c0)
        return 1e6 * statistics.median(ts) / n

    print(f"assemble at {n} bodies, 3-D, CPU us per body (median of 15)")
    print(f"{'terms':<34} {'residual':>9} {'with matrix':>12}")
    for name, off in (("all", ()), ("without quadratic velocity terms", (F_QV,)),
                      ("without drag", (F_DRAG,)), ("without seabed", (F_SEABED,)),
                      ("without all three", (F_QV, F_DRAG, F_SEABED))):
        flags = la.flags.copy()
        flags[list(off)] = 0
        lai = la._replace(flags=flags)
        print(f"{name:<34} {per_body(mode_array(False), lai):>9.3f} "
              f"{per_body(mode_array(True), lai):>12.3f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
