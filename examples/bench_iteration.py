"""One Newton iteration of the time step against its flop-bound time (issue 11).

The unit: one full Newton iteration of a generalized-alpha step, 3-D (6 unknowns per node),
Riccati solve, as :func:`pipeline_fmu.integrators.generalized_alpha.newton_iterations_at`
runs it: assemble the residual and the iteration matrix c_K K + c_C C + c_M M of every
body and node (internal forces and tangent, weight, Morison drag, seabed, inertia with the
quadratic velocity terms, end conditions), factor it (Riccati sweep), solve, update the
configuration on SO(3), then the generalized-alpha kinematics and the residual at the
trial configuration. Scene: the riser models/scr_1000m.toml (uniform bodies, planar off)
after 5 steps of dt 0.1 s under examples/data/heave_2m_10s.csv, so that velocities,
accelerations, drag and the seabed contact are all live.

How the flops are counted: the same Python source, run uncompiled (a child process with
NUMBA_DISABLE_JIT=1) on arrays whose every float is a counting number: each executed +,
-, *, / (and their in-place forms), ** (as one) and each sqrt, sin, cos, arctan2, arccos
counts one flop; negation, abs, comparisons and min/max count none. It counts what the
code executes at this state (branches taken, multiplications by a stored zero included),
not an estimate. Count / body is printed.

The machine's flop rate, measured in the same run (median of repeats, compiled first):
- ``small``: a numba kernel doing 12x12 by 12x12 matrix products in scalar loops over
  contiguous arrays (the shape and style of the body kernels), the achievable rate for
  this kind of code; the flop-bound time is flops / this rate, and the target is
  time / flop-bound <= 3;
- ``dgemm``: numpy's 1000x1000 matrix product (BLAS; vectorised and blocked), the
  machine's peak for one core, printed for scale.

Timing: median of ``--repeats`` calls, each running ``--inner`` iterations in one
compiled call (numba's argument unboxing is paid once per call), warmed up first;
CPU time of this process (time.process_time) and wall time.

Output: examples/results/bench_iteration.csv (``--out``).

Run:  .venv/bin/python examples/bench_iteration.py [--bodies 20 100 1000] [--repeats 7]
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import os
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

SCENE = ROOT / "models" / "scr_1000m.toml"
MOTION = HERE / "data" / "heave_2m_10s.csv"
TARGET = 3.0
DT = 0.1
SETTLE_STEPS = 5


# ----------------------------------------------------------------------------------------
# the scene at a moving state
# ----------------------------------------------------------------------------------------

def moving_state(n: int):
    """A Simulation of the riser at n bodies (3-D) after SETTLE_STEPS steps of heave, and
    the arguments of newton_iterations_at for its next step (without the repeat count)."""
    from pipeline_fmu.motion import load_motion
    from pipeline_fmu.scene import load_scene
    from pipeline_fmu.simulation import Simulation
    from pipeline_fmu.statics import solve_statics

    sc = load_scene(SCENE)
    sc = dataclasses.replace(
        sc, discretisation=dataclasses.replace(sc.discretisation, planar="off",
                                               max_body_length=None))
    motion = load_motion(MOTION)
    st = solve_statics(sc, bodies=n)
    sim = Simulation(sc, bodies=n, dt=DT, statics=st, planar="off")
    t = 0.0
    for _ in range(SETTLE_STEPS):
        sim.step(t, DT, motion.at(t + DT))
        t += DT
    integ = sim.integrator
    target = sim.top_target(motion.at(t + DT))
    tg = integ.set_targets(target, sim.bottom_target())
    s = sim.state
    ga = s.ga_acc if s.ga_acc is not None else s.acc
    args = (integ.dyn.arrays, integ.dyn.ends, tg, s.cfg.r, s.cfg.R, s.vel, s.acc, ga,
            float(s.t), DT, integ.settings(), integ.ws, integ.nw)
    return sim, args


# ----------------------------------------------------------------------------------------
# flop count (child process, kernels uncompiled)
# ----------------------------------------------------------------------------------------

class Flops:
    """A float that counts the arithmetic done with it (see the module docstring)."""

    __slots__ = ("v",)
    count = 0

    def __init__(self, v):
        self.v = float(v)

    @staticmethod
    def _v(o):
        return o.v if isinstance(o, Flops) else o

    def _op(self, r):
        Flops.count += 1
        return Flops(r)

    def __add__(self, o): return self._op(self.v + Flops._v(o))
    def __radd__(self, o): return self._op(Flops._v(o) + self.v)
    def __sub__(self, o): return self._op(self.v - Flops._v(o))
    def __rsub__(self, o): return self._op(Flops._v(o) - self.v)
    def __mul__(self, o): return self._op(self.v * Flops._v(o))
    def __rmul__(self, o): return self._op(Flops._v(o) * self.v)
    def __truediv__(self, o): return self._op(self.v / Flops._v(o))
    def __rtruediv__(self, o): return self._op(Flops._v(o) / self.v)
    def __pow__(self, o): return self._op(self.v ** Flops._v(o))
    def __rpow__(self, o): return self._op(Flops._v(o) ** self.v)
    def __neg__(self): return Flops(-self.v)
    def __pos__(self): return self
    def __abs__(self): return Flops(abs(self.v))
    def __lt__(self, o): return self.v < Flops._v(o)
    def __le__(self, o): return self.v <= Flops._v(o)
    def __gt__(self, o): return self.v > Flops._v(o)
    def __ge__(self, o): return self.v >= Flops._v(o)
    def __eq__(self, o): return self.v == Flops._v(o)
    def __ne__(self, o): return self.v != Flops._v(o)
    def __hash__(self): return hash(self.v)
    def __bool__(self): return self.v != 0.0
    def __float__(self): return self.v
    def __int__(self): return int(self.v)
    def __repr__(self): return f"Flops({self.v!r})"
    def sqrt(self): return self._op(np.sqrt(self.v))
    def sin(self): return self._op(np.sin(self.v))
    def cos(self): return self._op(np.cos(self.v))
    def arccos(self): return self._op(np.arccos(self.v))
    def arctan2(self, o): return self._op(np.arctan2(self.v, Flops._v(o)))
    def isfinite(self): return bool(np.isfinite(self.v))
    def sign(self): return Flops(np.sign(self.v))


def _counting(obj):
    """obj with every float64 array and float made of Flops (NamedTuples recursively)."""
    if isinstance(obj, np.ndarray):
        if obj.dtype == np.float64:
            out = np.empty(obj.shape, dtype=object)
            flat = out.reshape(-1)
            for i, v in enumerate(obj.reshape(-1)):
                flat[i] = Flops(v)
            return out
        return obj
    if isinstance(obj, tuple) and hasattr(obj, "_fields"):
        return type(obj)(*(_counting(x) for x in obj))
    if isinstance(obj, float) and not isinstance(obj, bool):
        return Flops(obj)
    return obj


def count_child(path: Path) -> None:
    """(NUMBA_DISABLE_JIT=1) print the flops of one iteration as JSON, for the arguments
    pickled at ``path`` by :func:`count_flops`."""
    import pickle

    from pipeline_fmu.integrators.generalized_alpha import newton_iterations_at
    args = pickle.loads(path.read_bytes())
    st = args[10]  # NewtonSettings: its int fields stay ints
    cargs = tuple(_counting(x) for x in args[:10]) \
        + (type(st)(*(Flops(v) if isinstance(v, float) else v for v in st)),) \
        + tuple(_counting(x) for x in args[11:])
    Flops.count = 0
    newton_iterations_at(*cargs, 1)
    one = Flops.count
    Flops.count = 0
    newton_iterations_at(*cargs, 2)
    two = Flops.count
    # the predictor and the first kinematics are paid once per call: one iteration is the
    # difference of two repeats and one
    print(json.dumps({"flops": two - one, "setup": 2 * one - two}))


def count_flops(n: int) -> dict:
    """Flops of one iteration at n bodies: the state made here (compiled), counted in a
    child process that runs the kernels' Python source (NUMBA_DISABLE_JIT=1)."""
    import pickle
    import tempfile

    _sim, args = moving_state(n)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "args.pkl"
        path.write_bytes(pickle.dumps(args))
        env = dict(os.environ, NUMBA_DISABLE_JIT="1")
        out = subprocess.run([sys.executable, __file__, "--count-child", str(path)], env=env,
                             capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise RuntimeError(f"flop count at {n} bodies failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


# ----------------------------------------------------------------------------------------
# the machine's flop rate
# ----------------------------------------------------------------------------------------

def small_rate(repeats: int) -> float:
    """flop/s of 12x12 matrix products in scalar numba loops (2 * 12^3 flops each)."""
    from numba import njit

    @njit(cache=False)
    def products(A, B, C, m):
        for r in range(m):
            for i in range(12):
                for j in range(12):
                    acc = 0.0
                    for k in range(12):
                        acc += A[r, i, k] * B[r, k, j]
                    C[r, i, j] = acc

    m = 2000  # 2000 pairs of blocks (2.3 MB each way): streams through the caches as the
    #           body loop does
    rng = np.random.default_rng(1)
    A, B = rng.standard_normal((m, 12, 12)), rng.standard_normal((m, 12, 12))
    C = np.empty_like(A)
    products(A, B, C, 1)
    times = []
    for _ in range(repeats):
        c0 = time.process_time()
        for _ in range(10):
            products(A, B, C, m)
        times.append(time.process_time() - c0)
    return 10 * m * 2 * 12**3 / statistics.median(times)


def dgemm_rate(repeats: int) -> float:
    rng = np.random.default_rng(2)
    A, B = rng.standard_normal((1000, 1000)), rng.standard_normal((1000, 1000))
    A @ B
    times = []
    for _ in range(repeats):
        c0 = time.process_time()
        A @ B
        times.append(time.process_time() - c0)
    # process_time counts the CPU of every BLAS thread: the rate per core
    return 2 * 1000**3 / statistics.median(times)


# ----------------------------------------------------------------------------------------
# timing
# ----------------------------------------------------------------------------------------

def time_iteration(n: int, repeats: int) -> dict:
    from pipeline_fmu.integrators.generalized_alpha import newton_iterations_at
    _sim, args = moving_state(n)
    inner = max(1, int(4000 / n))
    newton_iterations_at(*args, inner)  # warm-up (loaded from numba's cache)
    walls, cpus = [], []
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        norm = newton_iterations_at(*args, inner)
        walls.append((time.perf_counter() - w0) / inner)
        cpus.append((time.process_time() - c0) / inner)
    if not np.isfinite(norm):
        raise RuntimeError(f"the iteration at {n} bodies gave a non-finite residual")
    return {"bodies": n, "inner": inner, "cpu_s": statistics.median(cpus),
            "wall_s": statistics.median(walls)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bodies", type=int, nargs="+", default=[20, 100, 1000])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--out", type=Path, default=HERE / "results" / "bench_iteration.csv")
    ap.add_argument("--count-child", type=Path, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.count_child:
        count_child(a.count_child)
        return 0
    from pipeline_fmu.warmup import ensure_compiled
    ensure_compiled()
    print(f"machine: {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.1f}", flush=True)
    counts = {}
    for n in a.bodies:
        t0 = time.perf_counter()
        counts[n] = count_flops(n)
        c = counts[n]
        print(f"flops of one iteration at {n} bodies: {c['flops']} ({c['flops'] / n:.0f} per "
              f"body; counted uncompiled in {time.perf_counter() - t0:.0f} s)", flush=True)
    r_small = small_rate(a.repeats)
    r_dgemm = dgemm_rate(a.repeats)
    print(f"flop rate: 12x12 products in scalar numba loops {r_small / 1e9:.2f} GFlop/s; "
          f"numpy dgemm 1000x1000 {r_dgemm / 1e9:.2f} GFlop/s (per core)", flush=True)
    rows = []
    print(f"{'bodies':>7} {'flops/body':>10} {'cpu us':>10} {'wall us':>10} "
          f"{'bound us':>9} {'ratio':>6} {'vs dgemm':>8} {'GF/s':>6}")
    for n in a.bodies:
        t = time_iteration(n, a.repeats)
        f = counts[n]["flops"]
        bound = f / r_small
        row = dict(bodies=n, flops=f, flops_per_body=f / n, cpu_us=1e6 * t["cpu_s"],
                   wall_us=1e6 * t["wall_s"], bound_small_us=1e6 * bound,
                   ratio_small=t["cpu_s"] / bound, ratio_dgemm=t["cpu_s"] / (f / r_dgemm),
                   gflops=f / t["cpu_s"] / 1e9, rate_small_gflops=r_small / 1e9,
                   rate_dgemm_gflops=r_dgemm / 1e9, inner=t["inner"], repeats=a.repeats)
        rows.append(row)
        print(f"{n:>7d} {f / n:>10.0f} {row['cpu_us']:>10.1f} {row['wall_us']:>10.1f} "
              f"{row['bound_small_us']:>9.1f} {row['ratio_small']:>6.2f} "
              f"{row['ratio_dgemm']:>8.1f} {row['gflops']:>6.2f}", flush=True)
    worst = max(r["ratio_small"] for r in rows)
    print(f"time / flop-bound time (12x12 numba rate): worst {worst:.2f}; target <= {TARGET:g}: "
          f"{'met' if worst <= TARGET else 'missed'}")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = a.out.with_suffix(".tmp")
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    tmp.replace(a.out)
    print(f"wrote {a.out.relative_to(ROOT) if a.out.is_relative_to(ROOT) else a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
