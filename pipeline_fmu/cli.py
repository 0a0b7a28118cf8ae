"""pipeline-fmu: statics, dynamics, modes, tuning and FMUs of risers and pipelines.

Subcommands: statics, simulate, modes, tune, build, import-moordyn, fatigue, sweep.

Exit codes: 0 success, 1 the solver failed (e.g. no convergence), 2 bad input (scene file,
motion file, arguments). Input errors are reported as one clear message, never a traceback;
plausibility warnings (values allowed but suspect, such as a diameter in inches) as one
line each on stderr. Text from input files or paths is printed with its control characters
escaped, so that it cannot act on the terminal.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import sys
import warnings
from pathlib import Path

import numpy as np

from .limits import MAX_INCREMENTS, MAX_MODES, PlausibilityWarning, body_count_problem
from .scene import SceneError, load_scene

TRACEBACK_ENV = "PIPELINE_FMU_TRACEBACK"  # set to 1 to see the traceback of an internal error
_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f]")


def safe(text: object) -> str:
    """``str(text)`` with control characters (other than tab and newline) escaped."""
    return _CONTROL.sub(lambda m: repr(m.group())[1:-1], str(text))


def _error(message: object) -> None:
    print(safe(message), file=sys.stderr)


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Plausibility warnings as one line on stderr; others the usual way."""
    if issubclass(category, PlausibilityWarning):
        _error(f"pipeline-fmu: warning: {message}")
    else:
        _error(warnings.formatwarning(message, category, filename, lineno, line).rstrip())


def _print_rows(rows: list[tuple[str, str]]) -> None:
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(safe(f"{k:<{width}}  {v}"))


def _statics(args: argparse.Namespace) -> int:
    from .plotting import plot_statics
    from .statics import StaticsConvergenceError, solve_statics
    from .tmm import LossOfAccuracyError

    scene = load_scene(args.scene)
    try:
        res = solve_statics(scene, bodies=args.bodies, init=args.init,
                            increments=args.increments, solver=args.solver)
    except (StaticsConvergenceError, LossOfAccuracyError) as exc:
        _error(f"pipeline-fmu statics: {scene.path}: {exc}")
        return 1
    if args.plot:
        env = scene.environment
        plot_statics(res, args.plot, seabed_z=-env.water_depth if env.seabed else None)
    if args.json:
        out = res.to_json()
        out["sections"] = _section_rows(scene)
        print(json.dumps(out))
        return 0
    s = res.summary()
    td = s["touchdown_arc_length"]
    rows = [
        ("scene", f"{scene.name} ({res.positions.shape[0] - 1} bodies, {res.start} start, "
                  f"{res.solver} TMM)"),
        ("top tension", f"{s['top_tension'] / 1e3:.2f} kN"),
        ("top angle from vertical", f"{s['top_angle_deg']:.2f} deg"),
        ("touchdown arc length", "no seabed contact" if td is None else f"{td:.1f} m"),
        ("max bending moment", f"{s['max_bending_moment'] / 1e3:.2f} kN.m"),
        ("Newton iterations", f"{s['iterations']} (per increment: "
                              f"{', '.join(map(str, res.iterations_per_increment))})"),
        ("solve time", f"{s['solve_time'] * 1e3:.1f} ms"),
    ]
    if res.note:
        rows.append(("note", res.note))
    if args.plot:
        rows.append(("plot", str(args.plot)))
    rows += _derived_rows(scene)
    _print_rows(rows)
    return 0


def _section_rows(scene) -> list[dict]:
    """Each section's equivalent properties (SI), for the statics JSON."""
    env = scene.environment
    return [{"name": s.name, "length": s.length, "EA": s.EA, "EI": s.EI, "GJ": s.GJ,
             "mass_per_length": s.mass_per_length, "outer_diameter": s.outer_diameter,
             "buoyancy_diameter": s.buoyancy_diameter or s.outer_diameter,
             "submerged_weight": s.submerged_weight(env)} for s in scene.sections]


def _derived_rows(scene) -> list[tuple[str, str]]:
    """How sections given with coatings, modules or a hydrodynamic diameter were turned
    into equivalent properties (pipeline_fmu.linetype)."""
    from .linetype import describe

    env = scene.environment
    rows = []
    for i, s in enumerate(scene.sections):
        p = s.pipe
        if p is None or not (p.coatings or p.buoyancy_modules or p.hydrodynamic_diameter):
            continue
        props = {"EA": s.EA, "EI": s.EI, "mass_per_length": s.mass_per_length,
                 "outer_diameter": s.outer_diameter, "buoyancy_diameter": s.buoyancy_diameter}
        for k, text in enumerate(describe(p, props, env.water_density, env.gravity)):
            rows.append((f"section {s.name or i}" if k == 0 else "", text))
    return rows


def _simulate(args: argparse.Namespace) -> int:
    from .integrators import StepFailure
    from .motion import MotionError, load_motion
    from .plotting import plot_simulation
    from .simulation import simulate
    from .statics import StaticsConvergenceError

    from .io.tables import save_result
    from .motion import TopMotion
    from .tmm import LossOfAccuracyError

    scene = load_scene(args.scene)
    if args.out and Path(args.out).suffix not in (".csv", ".npz", ".nc"):
        _error(f"pipeline-fmu: --out {args.out}: must end in .nc, .csv or .npz")
        return 2
    if args.motion is None:
        if not (args.duration is not None and np.isfinite(args.duration)
                and args.duration > 0):
            _error(f"pipeline-fmu: --duration must be a positive number, got {args.duration}")
            return 2
        motion = TopMotion.stationary(scene.top.position, duration=args.duration)
        load_case = "vessel held still"
    else:
        try:
            motion = load_motion(args.motion)
        except MotionError as exc:
            _error(f"pipeline-fmu: {exc}")
            return 2
        load_case = f"motion {Path(args.motion).name}"
    for name in ("duration", "dt"):
        value = getattr(args, name)
        if value is not None and not (np.isfinite(value) and value > 0):
            _error(f"pipeline-fmu: --{name} must be a positive number, got {value}")
            return 2
    if args.duration is not None and not (np.isfinite(args.t_from) and args.t_from
                                          < float(motion.time[0]) + args.duration):
        _error(f"pipeline-fmu: --t-from {args.t_from:g} must lie before the end of the run "
               f"({float(motion.time[0]) + args.duration:g} s)")
        return 2
    if scene.waves is not None:
        w = scene.waves
        load_case += (f", {w.type} waves H {w.height:g} m, T {w.period:g} s"
                      if w.type == "regular" else
                      f", JONSWAP Hs {w.height:g} m, Tp {w.period:g} s")
    if scene.environment.current_depths:
        v = np.linalg.norm(scene.environment.current_velocities[0])
        load_case += f", current {v:g} m/s at the surface"
    try:
        res = simulate(scene, motion, args.duration, dt=args.dt, bodies=args.bodies,
                       integrator=args.integrator, progress=not args.json)
    except (StepFailure, StaticsConvergenceError, LossOfAccuracyError) as exc:
        _error(f"pipeline-fmu simulate: {scene.path}: {exc}")
        partial = getattr(exc, "partial", None)
        if partial is not None and args.out:
            save_result(partial, args.out, scene)
            _error(f"pipeline-fmu simulate: the {partial.steps} steps before the failure are "
                   f"in {args.out}")
        return 1
    except MotionError as exc:  # the table against the scene and the run
        _error(f"pipeline-fmu: {exc}")
        return 2
    except ValueError as exc:
        _error(f"pipeline-fmu simulate: {scene.path}: {exc}")
        return 2
    if args.out:
        save_result(res, args.out, scene)
    if args.plot:
        plot_simulation(res, args.plot, load_case=load_case,
                        waves=scene.wave_field() if scene.waves is not None else None)
    if args.range_graphs:
        from .plotting import plot_range_graphs
        plot_range_graphs(scene, res, args.range_graphs, args.t_from,
                          title=f"{scene.name} under {load_case}: range graphs over "
                                f"t >= {args.t_from:g} s")
    s = res.summary()
    if args.json:
        keys = ("top_tension_max", "top_tension_min", "bending_moment_max", "wall_time",
                "steps", "newton_iterations", "touchdown_excursion", "real_time_factor")
        print(json.dumps({k: s[k] for k in keys}))
        return 0
    td = s["touchdown_excursion"]
    rows = [
        ("scene", f"{scene.name} ({res.position.shape[1] - 1} bodies, {res.integrator}, "
                  f"dt {res.dt:g} s, {res.time[-1] - res.time[0]:g} s)"),
        ("top tension max / min", f"{s['top_tension_max'] / 1e3:.2f} / "
                                  f"{s['top_tension_min'] / 1e3:.2f} kN"),
        ("max bending moment", f"{s['bending_moment_max'] / 1e3:.2f} kN.m"),
        ("touchdown excursion", "no seabed contact" if td is None else f"{td:.2f} m"),
        ("wall time", f"{s['wall_time']:.2f} s (real-time factor "
                      f"{s['real_time_factor']:.1f})"),
        ("steps / Newton iterations", f"{s['steps']} / {s['newton_iterations']}"),
        ("load case", load_case),
    ]
    from .results.summary import run_summary, summary_rows
    rows += summary_rows(run_summary(scene, res, args.t_from))
    if args.out:
        rows.append(("results", str(args.out)))
    if args.plot:
        rows.append(("plot", str(args.plot)))
    if args.range_graphs:
        rows.append(("range graphs", str(args.range_graphs)))
    _print_rows(rows)
    return 0


def _modes(args: argparse.Namespace) -> int:
    from .modes import natural_modes
    from .statics import StaticsConvergenceError
    from .tmm import LossOfAccuracyError

    from .modes import mode_labels

    scene = load_scene(args.scene)
    try:
        res = natural_modes(scene, count=args.count, bodies=args.bodies)
    except (StaticsConvergenceError, LossOfAccuracyError) as exc:
        _error(f"pipeline-fmu modes: {scene.path}: {exc}")
        return 1
    labels = mode_labels(res, scene)
    if args.plot:
        from .plotting import plot_modes
        plot_modes(res, labels, args.plot)
    if args.json:
        print(json.dumps({
            "frequencies_hz": res.frequencies.tolist(), "periods_s": res.periods.tolist(),
            "arc_length": res.arc_length.tolist(),
            "modes": [{"frequency_hz": float(f), "period_s": float(1.0 / f) if f > 0 else None,
                       "plane": lab,
                       "shape": {"dx": sh[:, 0].tolist(), "dy": sh[:, 1].tolist(),
                                 "dz": sh[:, 2].tolist(), "rx": sh[:, 3].tolist(),
                                 "ry": sh[:, 4].tolist(), "rz": sh[:, 5].tolist()}}
                      for f, lab, sh in zip(res.frequencies, labels, res.shapes)],
            "shape_note": "mass-normalised, global frame, per node (node 0 = top): "
                          "translations dx, dy, dz and rotations rx, ry, rz"}))
        return 0
    print(f"{'mode':>4}  {'frequency [Hz]':>14}  {'period [s]':>10}  plane")
    for i, (f, lab) in enumerate(zip(res.frequencies, labels), 1):
        print(f"{i:>4}  {f:>14.5f}  {1.0 / f if f > 0 else float('inf'):>10.3f}  {lab}")
    if args.plot:
        print(f"plot: {args.plot}")
    return 0


def _tune(args: argparse.Namespace) -> int:
    """``pipeline-fmu tune`` (SceneError is handled by the caller, like every command)."""
    from .motion import MotionError
    from .tuning import TuningError, TuningInputError, run_tune

    try:
        run_tune(args.scene, args.motion, args.output, tolerance=args.tolerance,
                 duration=args.duration, t_from=args.t_from, max_bodies=args.max_bodies,
                 ladder=args.ladder, dts=args.dt, gradings=args.grading,
                 planars=args.planar, rho_infs=args.rho_inf)
    except (MotionError, TuningInputError) as exc:
        print(f"pipeline-fmu: {exc}", file=sys.stderr)
        return 2
    except TuningError as exc:
        print(f"pipeline-fmu tune: {args.scene}: {exc}", file=sys.stderr)
        return 1
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from .sweep.command import run

    return run(args)


def _build(args: argparse.Namespace) -> int:
    return build_command(args, prog="pipeline-fmu build")


def _import_moordyn(args: argparse.Namespace) -> int:
    from .io.moordyn_deck import DeckError, import_deck

    try:
        written, notes = import_deck(args.deck, args.out_dir)
    except DeckError as exc:
        _error(f"pipeline-fmu import-moordyn: {exc}")
        return 2
    for note in notes:
        _error(f"note: {note}")
    if not written:
        _error(f"pipeline-fmu import-moordyn: {args.deck}: no line could be imported (see the "
               "notes above)")
        return 2
    for path in written:
        print(f"wrote {path}")
    return 0


def _fatigue(args: argparse.Namespace) -> int:
    from .results.fatigue import cli

    return cli(args)


# ----------------------------------------------------------------------------------------
# pipeline-fmu tune, pipeline-fmu build / python build_fmu.py
# ----------------------------------------------------------------------------------------

def argument_type(fn):
    """An argparse ``type=`` from a parser that raises
    :class:`~pipeline_fmu.tuning.TuningInputError` (argparse then names the option and
    exits with code 2)."""
    from .tuning import TuningInputError

    def wrapped(text):
        try:
            return fn(text)
        except TuningInputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    wrapped.__name__ = getattr(fn, "__name__", "value")
    return wrapped


def add_tune_arguments(p: argparse.ArgumentParser) -> None:
    """The ``pipeline-fmu tune`` arguments."""
    from .tuning import (BODY_LADDER, DEFAULT_MAX_BODIES, DEFAULT_TOLERANCE, DT_LADDER,
                         MAX_DEFAULT_DURATION, parse_list, parse_tolerance)

    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--motion", metavar="FILE.csv",
                   help="top-end motion (dynamics tuning; without it only statics are "
                        "tuned: bodies, grading, planar)")
    p.add_argument("--tolerance", type=argument_type(parse_tolerance), default=DEFAULT_TOLERANCE,
                   metavar="1%|0.01", help="largest error of every key output against the "
                                           "reference (default 1%%)")
    p.add_argument("--duration", type=float, help="simulated time [s] (default: the motion "
                   f"length, at most {MAX_DEFAULT_DURATION:g} s)")
    p.add_argument("--t-from", type=float, dest="t_from",
                   help="key outputs over t >= T_FROM [s] (default 20%% of the duration)")
    p.add_argument("--max-bodies", type=int, default=DEFAULT_MAX_BODIES,
                   help=f"largest body count tried (default {DEFAULT_MAX_BODIES}; the "
                        "reference has twice as many)")
    p.add_argument("--ladder", type=argument_type(lambda t: parse_list(t, int, "--ladder")),
                   metavar="10,20,40", help="body counts to try "
                   f"(default {','.join(map(str, BODY_LADDER))}, up to --max-bodies)")
    p.add_argument("--dt", type=argument_type(lambda t: parse_list(t, float, "--dt")),
                   metavar="0.2,0.1,...", help="time steps [s] to try "
                   f"(default {','.join(f'{d:g}' for d in DT_LADDER)}; the reference uses "
                   "half the smallest)")
    p.add_argument("--grading", type=argument_type(lambda t: parse_list(t, str, "--grading")),
                   metavar="uniform,curvature", help="gradings to try (default both)")
    p.add_argument("--planar", type=argument_type(lambda t: parse_list(t, str, "--planar")),
                   metavar="auto,off", help="planar modes to try (default auto,off)")
    p.add_argument("--rho-inf", type=argument_type(lambda t: parse_list(t, float, "--rho-inf")),
                   dest="rho_inf", metavar="0.8,0.6",
                   help="generalized-alpha rho_inf values to try (default: the scene's)")
    p.add_argument("-o", "--output", metavar="FILE.toml",
                   help="tuned scene to write (default <scene stem>_tuned.toml next to "
                        "the scene; never the scene itself)")



def add_build_arguments(p: argparse.ArgumentParser) -> None:
    """The ``pipeline-fmu build`` / ``python build_fmu.py`` arguments."""
    from .fmu.build import DEFAULT_STOP_TIME
    from .tuning import DEFAULT_TOLERANCE, parse_tolerance

    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("-o", "--output", required=True, metavar="FILE.fmu",
                   help="the FMU to write (its OspModelDescription.xml goes next to it)")
    p.add_argument("--nodes", default="all", metavar="all|every:K|0,10,20",
                   help="nodes with outputs (default all; every:K includes the last node)")
    p.add_argument("--name", help="model name: the model identifier is PipelineFMU_NAME "
                                  "(default: the scene's name)")
    p.add_argument("--bodies", type=int, help="number of bodies (overrides the scene)")
    p.add_argument("--stop-time", type=float, default=DEFAULT_STOP_TIME,
                   help=f"DefaultExperiment stop time [s] (default {DEFAULT_STOP_TIME:g})")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.add_argument("--tune", metavar="MOTION.csv",
                   help="tune the scene first (pipeline-fmu tune with this motion) and "
                        "build from the tuned scene, written next to the FMU as "
                        "<scene stem>_tuned.toml")
    p.add_argument("--tolerance", type=argument_type(parse_tolerance), default=DEFAULT_TOLERANCE,
                   metavar="1%|0.01", help="with --tune: the tolerance (default 1%%)")


def build_command(args: argparse.Namespace, prog: str = "build_fmu.py") -> int:
    """Build from parsed arguments; prints one clear message on failure."""
    from .fmu.build import BuildError, BuildInputError, build_fmu
    from .statics import StaticsConvergenceError

    say = None if args.quiet else (lambda msg: print(f"{prog}: {msg}", flush=True))
    scene = args.scene
    if getattr(args, "tune", None):
        from .motion import MotionError
        from .tuning import TuningError, TuningInputError, run_tune

        if Path(args.output).suffix != ".fmu":
            print(f"{prog}: -o {args.output}: the FMU file name must end in .fmu",
                  file=sys.stderr)
            return 2
        tuned = Path(args.output).with_name(f"{Path(args.scene).stem}_tuned.toml")
        try:
            _, scene = run_tune(args.scene, args.tune, tuned, tolerance=args.tolerance,
                                progress=not args.quiet,
                                echo=None if args.quiet else print)
        except (SceneError, MotionError, TuningInputError) as exc:
            print(f"{prog}: {exc}", file=sys.stderr)
            return 2
        except TuningError as exc:
            print(f"{prog}: {args.scene}: the tuning failed, no FMU written: {exc}",
                  file=sys.stderr)
            return 1
    try:
        res = build_fmu(scene, args.output, nodes=args.nodes, name=args.name,
                        bodies=args.bodies, stop_time=args.stop_time, progress=say)
    except (SceneError, BuildInputError) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    except StaticsConvergenceError as exc:
        print(f"{prog}: {args.scene}: the statics did not converge, no FMU written: {exc}",
              file=sys.stderr)
        return 1
    except BuildError as exc:
        print(f"{prog}: {args.scene}: no FMU written: {exc}", file=sys.stderr)
        return 1
    if not args.quiet:
        rows = [("FMU", str(res.path)), ("OSP model description", str(res.osp_path)),
                ("model identifier", res.model_identifier),
                ("bodies / exported nodes", f"{res.n_bodies} / {len(res.nodes)}"),
                ("variables", str(res.variables)),
                ("static top tension", f"{res.top_tension / 1e3:.2f} kN")]
        width = max(len(k) for k, _ in rows)
        for k, v in rows:
            print(f"{k:<{width}}  {v}")
    return 0


def build_main(argv: list[str] | None = None, prog: str = "build_fmu.py") -> int:
    """``python build_fmu.py``: build an FMU from the command line; the exit code."""
    p = argparse.ArgumentParser(prog=prog, description="Build an FMI 2.0 co-simulation "
                                                       "FMU of a scene.")
    add_build_arguments(p)
    try:
        args = p.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its message
        return int(exc.code or 0)
    return build_command(args, prog)


def add_sweep_arguments(p: argparse.ArgumentParser) -> None:
    """The ``pipeline-fmu sweep`` arguments (run by :func:`pipeline_fmu.sweep.command.run`)."""
    p.add_argument("study", nargs="?", help="study file (TOML); see pipeline_fmu.sweep.study")
    p.add_argument("--scheduler", metavar="ADDRESS|local|synchronous",
                   help="where the cases run: 'local' (a LocalCluster, one worker process "
                        "per core; the default), 'synchronous' (in this process), or the "
                        "address of a Dask scheduler (tcp://host:8786; default "
                        "$DASK_SCHEDULER_ADDRESS when set)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes of the local cluster (default: the cores)")
    p.add_argument("--resume", action="store_true",
                   help="skip the cases already in RESULTS_DIR (same inputs, by content "
                        "hash) and run the others")
    p.add_argument("-o", "--out", metavar="RESULTS_DIR",
                   help="results folder (default out/<study file stem>)")
    p.add_argument("--retries", type=int, default=3, metavar="N",
                   help="times a case whose worker died is sent again before it is "
                        "recorded as lost-worker (default 3)")
    p.add_argument("--timeseries", action="store_true",
                   help="also keep each case's time series (RESULTS_DIR/timeseries.zarr)")
    p.add_argument("--via", choices=("direct", "fmu"), default="direct",
                   help="run each case through the direct API (default) or through the "
                        "case scene's FMU with fmpy")
    p.add_argument("--report", metavar="RESULTS_DIR",
                   help="redraw the charts and the summary of RESULTS_DIR from its table "
                        "(no study file needed)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="pipeline-fmu", description=__doc__.splitlines()[0])
    from importlib.metadata import PackageNotFoundError, version

    try:
        v = version("pipeline_fmu")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        v = "unknown"
    p.add_argument("--version", action="version", version=f"pipeline-fmu {v}")
    sub = p.add_subparsers(dest="command", required=True)
    st = sub.add_parser("statics", help="static equilibrium of a scene")
    st.add_argument("scene", help="scene file (TOML)")
    st.add_argument("--bodies", type=int, help="number of bodies (overrides the scene)")
    st.add_argument("--init", choices=("catenary", "straight"), help="start configuration")
    st.add_argument("--increments", type=int, help="number of load increments (>= 1)")
    st.add_argument("--solver", default="riccati",
                    choices=("riccati", "classic", "banded", "sparse"),
                    help="linear solver for each Newton step (default riccati)")
    st.add_argument("--json", action="store_true", help="print one JSON object")
    st.add_argument("--plot", metavar="FILE.png", help="write a PNG of the configuration")
    st.set_defaults(func=_statics)
    sm = sub.add_parser("simulate", help="transient response to a top-end motion table (or a "
                                         "vessel held still)")
    sm.add_argument("scene", help="scene file (TOML)")
    sm.add_argument("--motion", metavar="FILE.csv",
                    help="top-end motion: time, top.x, top.y, top.z, top.roll, top.pitch, "
                         "top.yaw [, top.vx .. top.wz, tensioner.force]; without it the "
                         "vessel is held still at the scene's top position (waves and "
                         "current still act)")
    sm.add_argument("--duration", type=float, required=True, help="simulated time [s]")
    sm.add_argument("--dt", type=float, help="time step [s] (default: the scene's)")
    sm.add_argument("--bodies", type=int, help="number of bodies (overrides the scene)")
    sm.add_argument("--integrator", choices=("generalized-alpha", "explicit"),
                    help="time integrator (default: the scene's [dynamics] integrator, "
                         "generalized-alpha): implicit generalized-alpha, or explicit RK4 "
                         "(stable only below its own step estimate)")
    sm.add_argument("--out", metavar="FILE.nc|.csv|.npz",
                    help="write the time series: NetCDF (time x node, arc length, units), "
                         "CSV (units and arc length in # lines) or numpy .npz")
    sm.add_argument("--range-graphs", metavar="FILE.png",
                    help="write range graphs along the arc length (tension, bending, "
                         "stress, utilisation, touchdown zoom, plan view)")
    sm.add_argument("--t-from", type=float, default=0.0, metavar="T0",
                    help="range graphs and summary over t >= T0 [s] (default 0)")
    sm.add_argument("--plot", metavar="FILE.png", help="write a PNG of the response")
    sm.add_argument("--json", action="store_true", help="print one JSON object")
    sm.set_defaults(func=_simulate)
    md = sub.add_parser("modes", help="natural frequencies about the static equilibrium")
    md.add_argument("scene", help="scene file (TOML)")
    md.add_argument("--count", type=int, default=10, help="number of modes (default 10)")
    md.add_argument("--bodies", type=int, help="number of bodies (overrides the scene)")
    md.add_argument("--json", action="store_true",
                    help="print one JSON object (frequencies, labels and mode shapes)")
    md.add_argument("--plot", metavar="FILE.png",
                    help="plot the mode shapes (side and plan view)")
    md.set_defaults(func=_modes)
    tn = sub.add_parser("tune", help="the cheapest bodies / grading / planar / time step "
                                     "that keep the key outputs within a tolerance")
    add_tune_arguments(tn)
    tn.set_defaults(func=_tune)
    bd = sub.add_parser("build", help="build the FMI 2.0 co-simulation FMU of a scene")
    add_build_arguments(bd)
    bd.set_defaults(func=_build)
    im = sub.add_parser("import-moordyn", help="MoorDyn input file -> one scene per line")
    im.add_argument("deck", help="MoorDyn v1 or v2 input file")
    im.add_argument("-o", "--out-dir", metavar="DIR",
                    help="folder for the scene files (default: the deck's folder)")
    im.set_defaults(func=_import_moordyn)
    ft = sub.add_parser("fatigue", help="rainflow fatigue damage and life along the line from "
                                        "a simulation's NetCDF results")
    ft.add_argument("results", help="results file of `pipeline-fmu simulate --out FILE.nc`")
    ft.add_argument("--sn-curve", default="DNV-D-seawater-CP",
                    help="S-N curve of DNV-RP-C203, e.g. DNV-D-air, DNV-F1-seawater-CP, "
                         "DNV-E-free-corrosion (default DNV-D-seawater-CP)")
    ft.add_argument("--scf", type=float, default=1.0,
                    help="stress concentration factor on the nominal stress (default 1)")
    ft.add_argument("--exposure", default="1y",
                    help="exposure time the window stands for: 1y, 6mo, 30d, 12h, 600s "
                         "(default 1y)")
    ft.add_argument("--points", type=int, default=8, choices=(4, 8, 16),
                    help="points around the circumference (default 8)")
    ft.add_argument("--t-from", type=float, default=0.0, metavar="T0",
                    help="count cycles over t >= T0 [s] (default 0)")
    ft.add_argument("--scene", help="scene file (default: the one named in the results)")
    ft.add_argument("--plot", metavar="FILE.png", help="damage and life along the line")
    ft.add_argument("--json", action="store_true", help="print one JSON object")
    ft.set_defaults(func=_fatigue)
    sw = sub.add_parser("sweep", help="an operability study: a load-case matrix on Dask, "
                                      "or --report RESULTS_DIR")
    add_sweep_arguments(sw)
    sw.set_defaults(func=_sweep)
    return p


def _count_problem(name: str, value: int) -> str | None:
    """Why a count given on the command line cannot be run, or None."""
    if value < 1:
        return "must be >= 1"
    if name == "bodies":
        return body_count_problem(value)
    limit = {"increments": MAX_INCREMENTS, "count": MAX_MODES}[name]
    return f"must be at most {limit}" if value > limit else None


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its message
        return int(exc.code or 0)
    for name in ("bodies", "increments", "count"):
        value = getattr(args, name, None)
        problem = None if value is None else _count_problem(name, value)
        if problem:
            _error(f"pipeline-fmu: --{name} {value}: {problem}")
            return 2
    with warnings.catch_warnings():
        warnings.simplefilter("always", PlausibilityWarning)
        warnings.showwarning = _show_warning
        try:
            return args.func(args)
        except SceneError as exc:
            _error(f"pipeline-fmu: {exc}")
            return 2
        except KeyboardInterrupt:
            _error("pipeline-fmu: interrupted")
            return 130
        except Exception as exc:  # a bug, or an input no check caught: one line, exit 1
            if os.environ.get(TRACEBACK_ENV):
                raise
            _error(f"pipeline-fmu: internal error: {type(exc).__name__}: {exc} (set "
                   f"{TRACEBACK_ENV}=1 for the traceback, and please report it with the "
                   "input that caused it)")
            return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
