"""What one communication step costs through the FMU, against the same step on the direct
API, in one process and one run.

The tuned riser (models/scr_1000m_tuned.toml, 100 bodies, dt 0.2 s), all nodes exported
(1728 Real outputs), driven by the 2 m / 10 s heave (examples/data/heave_2m_10s.csv) with
a communication step of 0.2 s:

- ``direct``: :class:`pipeline_fmu.simulation.Simulation` stepped with the FMU's own input
  hold (:func:`pipeline_fmu.motion.continuous_hold` on fmpy's interpolation of the table at
  each communication point), reading the top tension after each step ("1 output"), or
  every quantity the FMU exports (positions, velocities, accelerations, interface forces
  and moments, tension and bending moment at every node, the top force, the touchdown:
  "all outputs");
- ``fmpy``: ``fmpy.simulate_fmu`` of the FMU with ``output=["top_tension"]`` or every
  output (fmpy's default), timed from the first to the last ``step_finished`` callback (so
  unpack, instantiate and initialization are not counted; fmpy's input interpolation,
  setReal, doStep, getReal and its recorder are) -- the target;
- ``lean``: the same FMU calls from a lean host, fmpy's ``FMU2Slave`` functions called
  with prebuilt ctypes arrays in a loop (fmi2SetReal of the 12 inputs, fmi2DoStep,
  fmi2GetReal straight into a preallocated array): what the FMU itself costs over the
  direct step, without fmpy's per-step Python (input interpolation, recorder).

The FMU runs in this process on the pipeline_fmu already imported (the same compiled
kernels as the direct run). Each repeat runs the four cases one after another; the table
shows the median over the repeats of the cost per step (wall clock, and CPU time of this
process, which a busy machine inflates less) and the ratios FMU / direct. The first
repeat is a warm-up (numba kernels loaded, caches filled) and is not counted.

Targets (issue 11): FMU / direct <= 1.1 with 1 recorded output, <= 1.3 with all outputs.

Outputs: examples/results/bench_fmu_cost.csv and examples/figures/bench_fmu_cost.png
(``--quick``: fewer repeats, *_quick files).

Run:  .venv/bin/python examples/bench_fmu_cost.py [--quick] [--repeats 5] [--stop-time 60]
"""
from __future__ import annotations

import argparse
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

SCENE = ROOT / "models" / "scr_1000m_tuned.toml"
MOTION = HERE / "data" / "heave_2m_10s.csv"
BUILD = ROOT / "build" / "bench_fmu_cost"
RESULTS = HERE / "results"
FIGURES = HERE / "figures"
MOTION_INPUTS = ("top.x", "top.y", "top.z", "top.roll", "top.pitch", "top.yaw",
                 "top.vx", "top.vy", "top.vz", "top.wx", "top.wy", "top.wz")
TARGETS = {"1 output": 1.1, "all outputs": 1.3}


def _pointer_double():
    from ctypes import POINTER, c_double

    return POINTER(c_double)


POINTER_DOUBLE = _pointer_double()


def log(msg: str = "") -> None:
    print(msg, flush=True)


def ensure_fmu(rebuild: bool = False) -> Path:
    """The tuned riser's FMU under build/bench_fmu_cost, rebuilt when the package or the
    scene changed since it was built."""
    import json
    import zipfile

    from pipeline_fmu.fmu.build import PACKAGE_DIR, build_fmu
    from pipeline_fmu.fmu.resources import package_digest

    path = BUILD / "scr_1000m_tuned.fmu"
    if path.is_file() and not rebuild:
        with zipfile.ZipFile(path) as z:
            config = json.loads(z.read("resources/pipeline_fmu_config.json"))
            scene = z.read(f"resources/{SCENE.name}")
        if (config.get("package_sha256") == package_digest(PACKAGE_DIR)
                and scene == SCENE.read_bytes()):
            return path
    log(f"building {path} (a minute or more) ...")
    build_fmu(SCENE, path, name="scr_1000m_tuned")
    return path


def fmpy_inputs(table, times: np.ndarray) -> np.ndarray:
    """The 12 motion inputs fmpy applies at each communication point (its own linear
    interpolation of the table)."""
    from fmpy.simulation import Input

    signals = np.stack([table[name] for name in MOTION_INPUTS])
    return np.array([np.asarray(Input.interpolate(time=t, t=table["time"], table=signals)[0],
                                dtype=float) for t in times])


def run_direct(scene, statics, U: np.ndarray, h: float, everything: bool) -> tuple[float, float]:
    """Per-step (wall, CPU) seconds of the direct API with the FMU's hold."""
    from pipeline_fmu.chain import touchdown_arc_length
    from pipeline_fmu.motion import TopState, continuous_hold
    from pipeline_fmu.rotations import euler_zyx
    from pipeline_fmu.simulation import Simulation

    sim = Simulation(scene, statics=statics)
    commanded = None
    sink = []
    n = len(U) - 1
    w0, c0 = time.perf_counter(), time.process_time()
    for k in range(n):
        u = U[k]
        inp = TopState(position=u[0:3], R=euler_zyx(*u[3:6]), velocity=u[6:9],
                       angular_velocity=u[9:12])
        hold = continuous_hold(commanded, inp, h)
        end = hold(h)
        sim.state.t = k * h
        steps = max(1, math.ceil(h / sim.dt - 1e-3))
        prev = 0.0
        for j in range(1, steps + 1):
            tau = h if j == steps else j * sim.dt
            sim.step(sim.time, tau - prev, end if j == steps else hold(tau))
            prev = tau
        commanded = end
        out = sim.outputs()
        if everything:
            values = np.concatenate([
                sim.top_force, out.tension[:1], [float(np.max(out.bending_moment))],
                [touchdown_arc_length(sim.model, sim.positions) or -1.0],
                np.column_stack([sim.positions, sim.velocities, sim.accelerations,
                                 out.interface_force, out.tension,
                                 out.bending_moment]).ravel()])
            sink.append(values.tolist())
        else:
            sink.append(float(out.tension[0]))
    return (time.perf_counter() - w0) / n, (time.process_time() - c0) / n


def run_fmu(path: Path, table, stop: float, h: float, everything: bool) -> tuple[float, float]:
    """Per-step (wall, CPU) seconds of fmpy.simulate_fmu, between the first and the last
    step_finished callback."""
    from fmpy import simulate_fmu

    marks = []

    def step_finished(t, recorder):
        marks.append((time.perf_counter(), time.process_time()))
        return True

    res = simulate_fmu(str(path), input=table, stop_time=stop, output_interval=h,
                       output=None if everything else ["top_tension"],
                       step_finished=step_finished, validate=False)
    if abs(res["time"][-1] - stop) > 1e-9:
        raise RuntimeError(f"the FMU run stopped at t = {res['time'][-1]} s")
    n = len(marks) - 1
    return (marks[-1][0] - marks[0][0]) / n, (marks[-1][1] - marks[0][1]) / n


def run_slave(path: Path, U: np.ndarray, h: float, everything: bool) -> tuple[float, float]:
    """Per-step (wall, CPU) seconds of a lean host: fmpy's FMU2Slave with the same calls
    as simulate_fmu (setReal of the 12 inputs, doStep, getReal of the recorded outputs),
    the values kept in a preallocated array, without fmpy's input interpolation and
    recorder."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = ([v.valueReference for v in md.modelVariables
                if v.causality == "output" and v.type == "Real"] if everything
               else [vr["top_tension"]])
    inputs = [vr[n] for n in MOTION_INPUTS]
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="lean")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    from ctypes import c_double, c_uint32

    n = len(U) - 1
    rows = np.zeros((n, len(outputs)))
    in_vr = (c_uint32 * len(inputs))(*inputs)
    out_vr = (c_uint32 * len(outputs))(*outputs)
    in_val = (c_double * len(inputs))()
    in_view = np.ctypeslib.as_array(in_val)
    w0, c0 = time.perf_counter(), time.process_time()
    for k in range(n):
        in_view[:] = U[k]
        slave.fmi2SetReal(slave.component, in_vr, len(inputs), in_val)
        slave.fmi2DoStep(slave.component, k * h, h, 1)
        # straight into the row (the C call writes the doubles)
        slave.fmi2GetReal(slave.component, out_vr, len(outputs),
                          rows[k].ctypes.data_as(POINTER_DOUBLE))
    cost = (time.perf_counter() - w0) / n, (time.process_time() - c0) / n
    slave.terminate()
    slave.freeInstance()
    return cost


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="3 repeats of 20 s")
    p.add_argument("--repeats", type=int, default=None, help="counted repeats (default 5)")
    p.add_argument("--stop-time", type=float, default=None, help="simulated s (default 60)")
    p.add_argument("--rebuild", action="store_true", help="rebuild the FMU")
    p.add_argument("--no-plot", action="store_true")
    args = p.parse_args(argv)
    repeats = args.repeats or (3 if args.quick else 5)
    stop = args.stop_time or (20.0 if args.quick else 60.0)
    suffix = "_quick" if args.quick else ""

    from fmpy.util import read_csv

    from pipeline_fmu.scene import load_scene
    from pipeline_fmu.statics import solve_statics

    path = ensure_fmu(args.rebuild)
    scene = load_scene(SCENE)
    statics = solve_statics(scene)
    h = float(scene.dynamics.time_step)
    table = read_csv(str(MOTION))
    n = int(round(stop / h))
    U = fmpy_inputs(table, h * np.arange(n + 1))
    cases = [("direct", "1 output"), ("fmu", "1 output"), ("lean", "1 output"),
             ("direct", "all outputs"), ("fmu", "all outputs"), ("lean", "all outputs")]
    samples = {c: [] for c in cases}
    log(f"{SCENE.name}: {statics.positions.shape[0] - 1} bodies, communication step "
        f"{h:g} s = dt, {n} steps per run, {repeats} counted repeats + 1 warm-up")
    for r in range(repeats + 1):
        for kind, what in cases:
            every = what == "all outputs"
            if kind == "direct":
                cost = run_direct(scene, statics, U, h, every)
            elif kind == "lean":
                cost = run_slave(path, U, h, every)
            else:
                cost = run_fmu(path, table, stop, h, every)
            if r > 0:
                samples[(kind, what)].append(cost)
        if r == 0:
            log("warm-up done")
        else:
            log(f"repeat {r}/{repeats}: " + ", ".join(
                f"{k} {w} {1e3 * samples[(k, w)][-1][0]:.2f} ms" for k, w in cases))

    rows = []
    for what in TARGETS:
        d = samples[("direct", what)]
        row = {"outputs": what, "steps": n, "repeats": repeats, "target": TARGETS[what]}
        row["direct_wall_ms"] = 1e3 * statistics.median(x[0] for x in d)
        row["direct_cpu_ms"] = 1e3 * statistics.median(x[1] for x in d)
        for host in ("fmu", "lean"):
            f = samples[(host, what)]
            row[f"{host}_wall_ms"] = 1e3 * statistics.median(x[0] for x in f)
            row[f"{host}_cpu_ms"] = 1e3 * statistics.median(x[1] for x in f)
            # the ratio within each repeat (measured under the same load), then the median
            row[f"{host}_ratio_wall"] = statistics.median(b[0] / a[0] for a, b in zip(d, f))
            row[f"{host}_ratio_cpu"] = statistics.median(b[1] / a[1] for a, b in zip(d, f))
        rows.append(row)
    log("")
    log("ms per 0.2 s step; ratio to the direct API within each repeat, median (CPU time in "
        "brackets); fmpy = simulate_fmu, lean = FMU2Slave loop")
    log(f"{'recorded':<12} {'direct':>8} {'fmpy':>8} {'fmpy/direct':>19} {'lean':>8} "
        f"{'lean/direct':>19} {'target':>7}")
    for r in rows:
        log(f"{r['outputs']:<12} {r['direct_wall_ms']:>8.2f} {r['fmu_wall_ms']:>8.2f} "
            f"{r['fmu_ratio_wall']:>10.3f} ({r['fmu_ratio_cpu']:.3f}) {r['lean_wall_ms']:>8.2f} "
            f"{r['lean_ratio_wall']:>10.3f} ({r['lean_ratio_cpu']:.3f}) {r['target']:>7.2f}")
    RESULTS.mkdir(parents=True, exist_ok=True)
    from pipeline_fmu.results import atomic_write_text

    fields = list(rows[0])
    lines = [",".join(fields)] + [",".join(f"{r[k]:.6g}" if isinstance(r[k], float)
                                           else str(r[k]) for k in fields) for r in rows]
    out = RESULTS / f"bench_fmu_cost{suffix}.csv"
    atomic_write_text(out, "\n".join(lines) + "\n")
    log(f"wrote {out}")
    if not args.no_plot:
        from pipeline_fmu.plotting import plt, save_figure

        fig, ax = plt.subplots(figsize=(6.4, 3.6))
        x = np.arange(len(rows))
        for dx, host, label in ((-0.18, "fmu", "FMU, fmpy.simulate_fmu"),
                                (0.18, "lean", "FMU, lean FMU2Slave loop")):
            ratios = [r[f"{host}_ratio_wall"] for r in rows]
            ax.bar(x + dx, ratios, 0.36, label=label)
            for i, v in enumerate(ratios):
                ax.annotate(f"{v:.2f}", (i + dx, v), ha="center", va="bottom", fontsize=8)
        for i, r in enumerate(rows):
            ax.hlines(r["target"], i - 0.4, i + 0.4, colors="k", linestyles="--", lw=1)
            ax.annotate(f"target {r['target']:.1f}", (i + 0.4, r["target"]), ha="right",
                        va="bottom", fontsize=7)
        ax.axhline(1.0, color="0.5", lw=0.8)
        ax.set_xticks(x, [r["outputs"] + " recorded" for r in rows])
        ax.set_ylabel("cost per step / direct API")
        ax.set_ylim(0.0, max(1.6, 1.1 * max(r["fmu_ratio_wall"] for r in rows)))
        ax.set_title("tuned riser (100 bodies): the FMU against the direct API")
        ax.legend(loc="lower right", fontsize=8)
        png = FIGURES / f"bench_fmu_cost{suffix}.png"
        save_figure(fig, png)
        log(f"wrote {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
