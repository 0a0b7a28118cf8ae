"""MoorDyn (v2, MoorDyn-C through its Python wrapper) as the benchmark peer.

Benchmark-only: ``moordyn`` is imported inside the functions, so the package works without
it (``pip install moordyn`` or ``pip install .[peer]``).

The scene is mapped to MoorDyn as one line from a ``Coupled`` point (the vessel end, our
node 0) to a ``Fixed`` point (the anchor, our node N). A line attached to points carries no
end moment in MoorDyn, so both ends are *pinned*; other end types are approximated as
pinned (a warning says so). The line type is the scene's single section.

MoorDyn v2 input format (docs/inputs.rst, "The V2 Input File", FloatingArrayDesign/MoorDyn)
-------------------------------------------------------------------------------------------
Sections are found by header lines of dashes around a key phrase, in the fixed order LINE
TYPES, (ROD TYPES, BODIES, RODS,) POINTS, LINES, OPTIONS, (OUTPUTS); every table has two
header rows (names, units) that MoorDyn skips; ``!``, ``#``, ``%`` start comments.

- LINE TYPES: ``TypeName Diam Mass/m EA BA/-zeta EI Cd Ca CdAx CaAx``. Diam [m] the
  volume-equivalent diameter (buoyancy, drag, added mass, seabed contact all use it);
  Mass/m [kg/m] in air; EA [N]; BA [N.s] internal axial damping, or a negative number =
  the damping ratio -zeta of the segment's axial mode; EI [N.m^2] bending stiffness; Cd
  transverse drag on the frontal area d*l; Ca transverse added mass; CdAx tangential drag on
  the surface area pi*d*l (our ``drag_tangential`` convention); CaAx tangential added mass.
- POINTS: ``ID Attachment X Y Z Mass Volume CdA Ca``; Attachment ``Fixed`` or ``Coupled``
  (the outside program prescribes its motion through ``Step``).
- LINES: ``ID LineType AttachA AttachB UnstrLen NumSegs LineOutputs``; node 0 at AttachA
  (anchor), node NumSegs at AttachB (fairlead).
- OPTIONS: ``value name`` rows. Names used here: ``dtM`` [s] max internal time step,
  ``g`` [m/s^2], ``rho`` [kg/m^3] water density (MoorDyn-C spells it ``rho``/``Rho``/
  ``WtrDnsty``; ``rhoW`` is *not* recognised by MoorDyn-C 2.7 and is ignored with a warning),
  ``WtrDpth`` [m] (seabed at z = -WtrDpth), ``kBot`` [Pa/m], ``cBot`` [Pa.s/m], ``dtIC``,
  ``TmaxIC``, ``CdScaleIC``, ``threshIC``, ``ICgenDynamic``, ``tScheme``,
  ``FrictionCoefficient``, ``writeLog``, ``disableOutput``, ``disableOutTime``. Without a
  ``CFL`` option MoorDyn-C integrates with dtM as given.

Seabed (Line.cpp, ``getStateDeriv``): node contact force = (kBot * penetration - cBot *
vertical velocity) * d * (half the adjacent unstretched segment lengths), i.e. force per
unit length = kBot * D * penetration + cBot * D * rate: the same convention as
:class:`pipeline_fmu.scene.Seabed`. MoorDyn-C has one isotropic seabed friction coefficient
(``FrictionCoefficient``, saturated-damping model with ``FricDamp``); it is off here unless
asked for, as our statics apply no friction.

Python API (``moordyn/moordyn.py`` of the wheel): ``Create(path)`` loads the file;
``Init(system, x, v)`` computes the initial condition for the coupled DOF positions
``x`` / velocities ``v`` (3 per coupled point) and returns 0 or an error code (it does not
raise; -4 = ``MOORDYN_NAN_ERROR``); ``Step(system, x, v, t, dt)`` integrates from t to t + dt
in substeps of at most dtM, the coupled point moving as x + v (tau - t), and returns the force
of the mooring on the coupled DOFs (raises ``RuntimeError`` when MoorDyn fails, e.g. "NaN in
node positions"); ``Step`` with dt = 0 only returns the forces; ``GetLine(system, 1)``,
``GetLineFairTen(line)`` (tension magnitude of the last segment, at the fairlead end),
``GetCFL(system)``; ``Close(system)``.

Initial condition. MoorDyn-C 2.7 offers a "stationary" solver (the default) and the older
dynamic relaxation (``ICgenDynamic 1``): the line is simulated with its drag scaled by
``CdScaleIC`` until the fairlead tension changes by less than ``threshIC`` (relative) over
ten successive ``dtIC`` windows, or ``TmaxIC`` simulated seconds have passed. Defaults here
(dynamic relaxation): ``CdScaleIC = 5``, ``dtIC = 2 s``, ``threshIC = 1e-5``,
``TmaxIC = 300 s``. For scr_1000m (100 segments, dtM = 1 ms) it converges after ~140 s of
simulated time (~4 s wall) to within 0.02 % of the static top tension. The default
``threshIC = 1e-3`` stops after ~25 s with the line still swinging by +-0.7 %; the
stationary solver, at the same TmaxIC, ends with an acceleration residual of 5e-3 m/s^2
and a tension 0.1 % low that then drifts in the hold.
"""
from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any, Callable

import numpy as np

# Initial-condition settings (see the module docstring for why these values).
IC_METHODS = ("dynamic", "stationary")
DEFAULT_TMAX_IC = 300.0  # s, simulated time allowed for the initial condition
DEFAULT_DT_IC = 2.0  # s, convergence window
DEFAULT_CD_SCALE_IC = 5.0  # drag multiplier during dynamic relaxation
DEFAULT_THRESH_IC = 1.0e-5  # relative fairlead-tension change that counts as converged
DEFAULT_AXIAL_DAMPING = -0.8  # MoorDyn BA/-zeta: 80 % of critical on the segment axial mode
DEEP_WATER = 1.0e5  # m, WtrDpth written for a scene without seabed (MoorDyn always has one)

_ERROR_NAMES = {
    -1: "invalid input file", -2: "invalid output file", -3: "invalid input",
    -4: "NaN (the integration blew up)", -5: "memory error", -6: "invalid value",
    -7: "not implemented", -255: "unhandled error",
}


def moordyn_available() -> bool:
    """True if the MoorDyn Python wrapper can be imported."""
    try:
        import moordyn  # noqa: F401
    except Exception:
        return False
    return True


def _num(x: float) -> str:
    return repr(float(x))


def _check_scene(scene) -> None:
    if len(scene.sections) != 1:
        raise ValueError(f"MoorDyn peer: the scene has {len(scene.sections)} sections; only a "
                         "single uniform section is mapped to a MoorDyn line type")
    for which, end in (("top", scene.top), ("bottom", scene.bottom)):
        if end.type != "pinned":
            warnings.warn(f"MoorDyn peer: the {which} end is {end.type!r}; MoorDyn models it "
                          "as a pinned point (no end moment, position prescribed)",
                          stacklevel=3)
    env = scene.environment
    if env.current_depths:
        warnings.warn("MoorDyn peer: the scene's current is not written to MoorDyn "
                      "(still water)", stacklevel=3)
    if scene.point_loads:
        warnings.warn("MoorDyn peer: point loads are not written to MoorDyn", stacklevel=3)


def moordyn_input_text(scene, segments: int, dtM: float, tmax_ic: float = DEFAULT_TMAX_IC,
                       thresh_ic: float = DEFAULT_THRESH_IC,
                       cd_scale_ic: float = DEFAULT_CD_SCALE_IC, dt_ic: float = DEFAULT_DT_IC,
                       ic_method: str = "dynamic", axial_damping: float = DEFAULT_AXIAL_DAMPING,
                       friction: float = 0.0, time_scheme: str = "RK2",
                       write_log: int = 0) -> str:
    """The MoorDyn v2 input file for ``scene`` (see :func:`write_moordyn_input`)."""
    if int(segments) < 1:
        raise ValueError(f"segments must be >= 1, got {segments!r}")
    if not (dtM > 0.0 and math.isfinite(dtM)):
        raise ValueError(f"dtM must be a positive time step [s], got {dtM!r}")
    if ic_method not in IC_METHODS:
        raise ValueError(f"ic_method must be one of {IC_METHODS}, got {ic_method!r}")
    _check_scene(scene)
    sec = scene.sections[0]
    env = scene.environment
    water = env.medium == "water"
    rho = env.water_density if water else 0.0
    depth = env.water_depth if water and math.isfinite(env.water_depth) else DEEP_WATER
    bed = env.seabed if water else None
    kbot, cbot = (bed.stiffness, bed.damping) if bed is not None else (0.0, 0.0)
    top, bot = scene.top.position, scene.bottom.position
    rows = [
        "--------------------- MoorDyn Input File ------------------------------------",
        f"{scene.name}: written by pipeline_fmu.peer_moordyn (SI units, z up, z = 0 at MWL)",
        "---------------------- LINE TYPES ----------------------------------------------",
        "TypeName  Diam  Mass/m  EA  BA/-zeta  EI  Cd  Ca  CdAx  CaAx",
        "(name)  (m)  (kg/m)  (N)  (N-s/-)  (N-m^2)  (-)  (-)  (-)  (-)",
        "  ".join(["pipe", _num(sec.outer_diameter), _num(sec.mass_per_length), _num(sec.EA),
                   _num(axial_damping), _num(sec.EI), _num(sec.drag_normal),
                   _num(sec.added_mass_normal), _num(sec.drag_tangential), "0.0"]),
        "---------------------- POINTS --------------------------------------------------",
        "ID  Attachment  X  Y  Z  Mass  Volume  CdA  Ca",
        "(#)  (word/ID)  (m)  (m)  (m)  (kg)  (m^3)  (m^2)  (-)",
        "  ".join(["1", "Fixed", *map(_num, bot), "0", "0", "0", "0"]),
        "  ".join(["2", "Coupled", *map(_num, top), "0", "0", "0", "0"]),
        "---------------------- LINES ---------------------------------------------------",
        "ID  LineType  AttachA  AttachB  UnstrLen  NumSegs  LineOutputs",
        "(#)  (name)  (ID)  (ID)  (m)  (-)  (-)",
        "  ".join(["1", "pipe", "1", "2", _num(scene.length), str(int(segments)), "-"]),
        "---------------------- OPTIONS -------------------------------------------------",
        f"{int(write_log)}  writeLog",
        f"{_num(dtM)}  dtM",
        f"{time_scheme}  tScheme",
        f"{_num(env.gravity)}  g",
        f"{_num(rho)}  rho",
        f"{_num(depth)}  WtrDpth",
        f"{_num(kbot)}  kBot",
        f"{_num(cbot)}  cBot",
        f"{_num(friction)}  FrictionCoefficient",
        f"{1 if ic_method == 'dynamic' else 0}  ICgenDynamic",
        f"{_num(dt_ic)}  dtIC",
        f"{_num(tmax_ic)}  TmaxIC",
        f"{_num(cd_scale_ic)}  CdScaleIC",
        f"{_num(thresh_ic)}  threshIC",
        "1  disableOutput",
        "1  disableOutTime",
        "------------------------- need this line --------------------------------------",
    ]
    return "\n".join(rows) + "\n"


def write_moordyn_input(scene, path, segments: int, dtM: float,
                        tmax_ic: float = DEFAULT_TMAX_IC, thresh_ic: float = DEFAULT_THRESH_IC,
                        cd_scale_ic: float = DEFAULT_CD_SCALE_IC, dt_ic: float = DEFAULT_DT_IC,
                        ic_method: str = "dynamic", axial_damping: float = DEFAULT_AXIAL_DAMPING,
                        friction: float = 0.0, time_scheme: str = "RK2",
                        write_log: int = 0) -> Path:
    """Write ``scene`` as a MoorDyn v2 input file and return its path.

    One line of ``segments`` segments from point 1 (``Fixed``, at the scene's bottom end) to
    point 2 (``Coupled``, at the top end); line type from the single section: Diam =
    outer_diameter, Mass/m, EA, BA/-zeta = ``axial_damping`` (negative: fraction of critical
    damping of the segment axial mode), EI, Cd = drag_normal, Ca = added_mass_normal, CdAx =
    drag_tangential, CaAx = 0. Options: dtM, g, rho, WtrDpth, kBot/cBot from the scene seabed
    (0 without one), ``friction`` as MoorDyn's FrictionCoefficient (default 0 = off), the
    initial-condition settings (``ic_method`` 'dynamic' = dynamic relaxation, ICgenDynamic 1,
    or 'stationary' = MoorDyn-C's stationary solver; TmaxIC, dtIC, CdScaleIC, threshIC; see
    the module docstring for the defaults), RK2 time integration, console output off.
    """
    path = Path(path)
    path.write_text(moordyn_input_text(scene, segments, dtM, tmax_ic, thresh_ic, cd_scale_ic,
                                       dt_ic, ic_method, axial_damping, friction, time_scheme,
                                       write_log), encoding="utf-8")
    return path


def _motion_function(scene, motion) -> Callable[[float], tuple[np.ndarray, np.ndarray]]:
    """t -> (position, velocity) of the coupled point from ``motion``: None (hold the scene's
    top position), an object with ``.at(t)`` returning ``.position``/``.velocity``, or a
    callable t -> (position, velocity)."""
    if motion is None:
        p0 = np.asarray(scene.top.position, float)
        return lambda t: (p0, np.zeros(3))
    if hasattr(motion, "at"):
        def f(t):
            s = motion.at(t)
            return np.asarray(s.position, float), np.asarray(s.velocity, float)
        return f
    if callable(motion):
        def g(t):
            p, v = motion(t)
            return np.asarray(p, float), np.asarray(v, float)
        return g
    raise TypeError("motion must be None, an object with .at(t) or a callable t -> (position, "
                    f"velocity), got {type(motion).__name__}")


@contextlib.contextmanager
def _console_to(path: Path):
    """Send the process's stdout/stderr file descriptors (where MoorDyn-C writes) to ``path``
    for the duration of the block."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    fh = open(path, "ab")
    saved = [os.dup(1), os.dup(2)]
    try:
        os.dup2(fh.fileno(), 1)
        os.dup2(fh.fileno(), 2)
        yield
    finally:
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        os.close(saved[0])
        os.close(saved[1])
        fh.close()


def _tail(path: Path, lines: int = 3) -> str:
    try:
        text = path.read_text(errors="replace")
    except OSError:
        return ""
    keep = [ln.strip() for ln in text.splitlines() if ln.strip().startswith(("ERR", "WRN"))]
    return " | ".join(keep[-lines:])


class _MotionError(Exception):
    """Wraps an exception raised by the motion, so it is not reported as a MoorDyn failure."""


def _guarded(move):
    def f(t: float):
        try:
            return move(t)
        except Exception as exc:
            raise _MotionError() from exc
    return f


def _simulate(moordyn, path: Path, move, n_out: int, dt_out: float, duration: float,
              out: dict, times: list, forces: list, fair: list, node_every: int = 0,
              nodes: dict | None = None) -> str:
    """Create, Init and Step MoorDyn, appending the samples; returns the status.

    With ``node_every`` > 0 the node positions and curvatures are sampled at t = 0 and
    after every ``node_every``-th interval into ``nodes`` (lists ``time``, ``position``,
    ``curvature``); the time that sampling takes is measured and left out of
    ``out["wall_time"]`` (reported as ``out["sample_time"]``)."""
    system = None
    sample_time = sample_cpu = 0.0
    move = _guarded(move)
    try:
        t0 = time.perf_counter()
        system = moordyn.Create(str(path))
        if system is None:
            raise RuntimeError("Create returned no system (bad input file?)")
        x, v = move(0.0)
        # The initial condition is a static one (the line at rest): Init gets zero velocity.
        # (Init with the motion's velocity would move the point during the IC and start
        # with a damping spike; a motion starting with a velocity still gives an impulsive
        # start at the first Step, as it physically would.)
        code = moordyn.Init(system, list(x), [0.0, 0.0, 0.0])
        out["init_time"] = time.perf_counter() - t0
        if code != 0:
            raise RuntimeError(f"Init returned {code} ({_ERROR_NAMES.get(code, 'unknown error')})")
        line = moordyn.GetLine(system, 1)
        with contextlib.suppress(Exception):
            # moordyn.GetCFL (2.7.2) drops the value (no return); ask the C extension
            import cmoordyn
            out["cfl"] = float(cmoordyn.get_cfl(system))

        n_nodes = int(moordyn.GetLineN(line)) + 1 if node_every > 0 else 0

        def record_nodes(t: float) -> tuple[float, float]:
            a, ac = time.perf_counter(), time.process_time()
            import cmoordyn as cm  # noqa: F811
            # MoorDyn's node 0 is the anchor (AttachA): reversed, so index 0 is our top
            pos = [cm.line_get_node_pos(line, i) for i in range(n_nodes - 1, -1, -1)]
            cur = [cm.line_get_node_curv(line, i) for i in range(n_nodes - 1, -1, -1)]
            nodes["time"].append(t)
            nodes["position"].append(np.asarray(pos, float))
            nodes["curvature"].append(np.asarray(cur, float))
            return time.perf_counter() - a, time.process_time() - ac

        def record(t: float, f) -> None:
            f = np.asarray(f, float)
            ft = float(moordyn.GetLineFairTen(line))
            if not (f.shape == (3,) and np.all(np.isfinite(f)) and math.isfinite(ft)):
                raise FloatingPointError(f"non-finite force at t = {t:.6g} s")
            times.append(t)
            forces.append(f)
            fair.append(ft)

        record(0.0, moordyn.Step(system, list(x), [0.0, 0.0, 0.0], 0.0, 0.0))  # dt = 0: forces
        if n_nodes:
            record_nodes(0.0)
        t1 = time.perf_counter()
        c1 = time.process_time()
        t = 0.0
        try:
            for k in range(1, n_out + 1):
                t_next = min(k * dt_out, duration)
                x, _ = move(t)
                # the secant velocity, so the point ends the interval where the motion is
                # (the start-of-interval velocity leaves it a h^2/2 off, then jumps back)
                v = (move(t_next)[0] - x) / (t_next - t)
                f = moordyn.Step(system, list(x), list(v), t, t_next - t)
                t = t_next
                record(t, f)
                if n_nodes and k % node_every == 0:
                    dw, dc = record_nodes(t)
                    sample_time += dw
                    sample_cpu += dc
        finally:
            out["wall_time"] = time.perf_counter() - t1 - sample_time
            out["cpu_time"] = time.process_time() - c1 - sample_cpu
            out["sample_time"] = sample_time
    except _MotionError as exc:
        raise exc.__cause__ from None  # a bad motion is the caller's error, not MoorDyn's
    except Exception as exc:  # MoorDyn raises RuntimeError; anything else is a failure too
        return f"failed: {exc}"
    finally:
        if system is not None:
            with contextlib.suppress(Exception):
                moordyn.Close(system)
    return "ok"


def run_moordyn(scene, motion, duration: float, segments: int, dtM: float,
                dt_out: float = 0.05, workdir=None, quiet: bool = True, node_every: int = 0,
                **input_options: Any) -> dict:
    """Simulate ``scene`` in MoorDyn for ``duration`` seconds with the top (coupled) point
    driven by ``motion`` (None = held at the scene's top position; an object with ``.at(t)``
    returning ``.position`` (3,) and ``.velocity`` (3,), e.g. a
    :class:`pipeline_fmu.motion.TopMotion`; or a callable t -> (position, velocity); attitude
    is ignored, the point is pinned).

    MoorDyn computes its (static, line at rest) initial condition at the motion's t = 0
    position (see the module docstring), then ``Step`` advances it in intervals of
    ``dt_out`` (substeps of at most ``dtM`` inside), the coupled point moving with the
    secant velocity of each interval (so that it ends the interval on the motion). Recorded at t = 0 and after every
    interval:

    - ``top_tension`` [N]: magnitude of the force ``Step`` returns on the coupled point (the
      force of the line on the vessel; it includes the top node's half-segment weight, like
      our support reaction at node 0);
    - ``line_top_tension`` [N]: ``GetLineFairTen``, the tension of the last segment.

    Returns ``{"time", "top_tension", "line_top_tension", "top_force" (n, 3), "wall_time"
    (s, stepping only), "cpu_time" (s, this process's CPU time of the stepping,
    time.process_time), "init_time" (s, Create + Init), "status" ("ok" or "failed:
    <reason>"), "cfl", "segments", "dtM", "dt_out", "input"}``. MoorDyn errors, non-zero
    Init codes and non-finite forces give status "failed: ..." with the samples up to the
    failure, never an exception. Files go to ``workdir`` (a temporary directory by
    default); with ``quiet`` MoorDyn's console output goes to ``moordyn_console.txt`` there.
    ``input_options`` are passed to :func:`write_moordyn_input`.

    The coupling interval biases the top tension: the point's velocity jumps by a dt_out
    (a the top's acceleration) at every call, and each jump launches an axial wave of
    sqrt(EA m) a dt_out. On the riser's heave (400 segments, dtM 0.2 ms) the sampled
    range shrinks linearly in ``dt_out``, by ~490 kN per second of it: -7.9 % at the default
    0.05 s, -1.5 % at 0.01 s, -0.3 % at 0.002 s against h -> 0 (docs/peer_touchdown.md). Use a
    ``dt_out`` of a few ms when MoorDyn is the reference on a stiff line.

    ``node_every`` > 0 also samples the line's nodes at t = 0 and after every
    ``node_every``-th interval: ``node_time`` (m,) [s], ``node_position`` (m, N+1, 3) [m]
    and ``node_curvature`` (m, N+1) [1/m], node 0 = the top (coupled) end, as ours; the
    sampling time is excluded from ``wall_time`` (``sample_time`` [s]). See
    :func:`moordyn_series` for bending moment and touchdown from them.
    """
    if not (duration >= 0.0 and dt_out > 0.0):
        raise ValueError(f"need duration >= 0 and dt_out > 0, got {duration!r}, {dt_out!r}")
    import moordyn

    move = _motion_function(scene, motion)
    n_out = int(round(duration / dt_out))
    if abs(n_out * dt_out - duration) > 1e-9 * max(1.0, duration):
        n_out = int(math.ceil(duration / dt_out - 1e-9))
    with contextlib.ExitStack() as stack:
        if workdir is None:
            workdir = stack.enter_context(tempfile.TemporaryDirectory(prefix="moordyn_"))
        workdir = Path(workdir)
        workdir.mkdir(parents=True, exist_ok=True)
        path = write_moordyn_input(scene, workdir / "moordyn_line.txt", segments, dtM,
                                   **input_options)
        console = workdir / "moordyn_console.txt"
        out: dict[str, Any] = {"segments": int(segments), "dtM": float(dtM),
                               "dt_out": float(dt_out), "input": path.read_text(),
                               "cfl": float("nan"), "init_time": float("nan"),
                               "wall_time": float("nan"), "cpu_time": float("nan")}
        times: list[float] = []
        forces: list[np.ndarray] = []
        fair: list[float] = []
        nodes: dict[str, list] = {"time": [], "position": [], "curvature": []}
        out["sample_time"] = 0.0
        with _console_to(console) if quiet else contextlib.nullcontext():
            status = _simulate(moordyn, path, move, n_out, dt_out, duration, out, times,
                               forces, fair, int(node_every), nodes)
        if status != "ok" and console.exists():
            detail = _tail(console)
            if detail:
                status += f" [{detail}]"
    f = np.array(forces).reshape(-1, 3)
    out.update(time=np.array(times), top_force=f, top_tension=np.linalg.norm(f, axis=1),
               line_top_tension=np.array(fair), status=status)
    if node_every > 0:
        m = len(nodes["time"])
        k = nodes["position"][0].shape[0] if m else 0
        out.update(node_time=np.array(nodes["time"]),
                   node_position=np.array(nodes["position"]).reshape(m, k, 3),
                   node_curvature=np.array(nodes["curvature"]).reshape(m, k))
    return out


def secant_driver(motion, h: float, duration: float, t0: float = 0.0):
    """The coupled-point driver for :func:`run_moordyn`: t -> (x(t), (x(t + h) - x(t)) / h)
    from a table precomputed at the coupling times t0 + k h [s] (no interpolation cost
    inside the timed loop; call :func:`run_moordyn` with ``dt_out = h``).

    ``motion``: an object with ``.sample(times).position`` (a
    :class:`pipeline_fmu.motion.TopMotion`) or a callable times (m,) -> positions (m, 3)
    [m]. MoorDyn's Step moves the point as x + v (tau - t) over [t, t + h]; with the secant
    velocity it lands exactly on x(t + h). With the motion's own velocity the point ends
    each Step 0.5 a h^2 off and jumps back at the next: ~1 mm at h = 0.05 s, against a
    top-segment stiffness EA / l ~ 1.8e8 N/m, and the sampled top tension of the riser
    loses ~5 % of its dynamic range (peak -2..-3 %; measured on the riser's heave)."""
    n = int(math.ceil(duration / h - 1e-9)) + 1
    times = t0 + h * np.arange(n + 1)
    if hasattr(motion, "sample"):
        times = np.minimum(times, motion.time[-1])
        x = np.asarray(motion.sample(times).position, float)
    else:
        x = np.asarray(motion(times), float)
    v = np.diff(x, axis=0) / h
    v = np.vstack([v, v[-1:]])

    def f(t: float):
        k = min(int(round((t - t0) / h)), n)
        return x[k], v[k]
    return f


def moordyn_series(out: dict, scene, tension_axis=None) -> dict:
    """Our key-output series from a :func:`run_moordyn` result (run with ``node_every``).

    Returns ``time`` (n,) [s] and ``top_tension`` (n,) [N] at every coupling step:
    |force on the coupled point|, or, with ``tension_axis`` (a callable times (n,) ->
    unit axes (n, 3)), the force's component along that axis (a tensioner's axial pull,
    our definition for a tensioner top); and at the node samples ``node_time`` (m,) [s],
    ``bending_moment`` (m, N+1) [N.m] = EI x MoorDyn's node curvature (MoorDyn's bending is
    the angle between neighbouring segments; zero at the line's ends), ``touchdown`` (m,)
    [m] arc length from the top along the unstretched line where the line first reaches
    the seabed plane, between the last node above and the first node below it, linearly
    interpolated (our :func:`pipeline_fmu.chain.touchdown_arc_length` without node
    orientations, which MoorDyn does not have; nan without contact)."""
    from types import SimpleNamespace

    from .chain import touchdown_arc_length

    t = np.asarray(out["time"], float)
    f = np.asarray(out["top_force"], float).reshape(-1, 3)
    if tension_axis is None:
        T = np.linalg.norm(f, axis=1)
    else:
        T = np.einsum("ij,ij->i", f, np.asarray(tension_axis(t), float).reshape(-1, 3))
    res = {"time": t, "top_tension": T}
    if "node_time" not in out:
        return res
    pos = np.asarray(out["node_position"], float)
    n_nodes = pos.shape[1] if pos.ndim == 3 else 0
    env = scene.environment
    zb = -env.water_depth if (env.medium == "water" and env.seabed is not None
                              and math.isfinite(env.water_depth)) else -math.inf
    model = SimpleNamespace(s=np.linspace(0.0, scene.length, max(n_nodes, 1)), seabed_z=zb)
    td = np.array([np.nan if (v := touchdown_arc_length(model, r)) is None else v
                   for r in pos]) if n_nodes else np.zeros(0)
    res.update(node_time=np.asarray(out["node_time"], float),
               bending_moment=scene.sections[0].EI * np.asarray(out["node_curvature"], float),
               touchdown=td)
    return res


_IC_OPTIONS = {"fileic", "icfile", "writelog", "tmaxic", "ictmax", "threshic", "icthresh",
               "dtic", "icdt", "cdscaleic", "icdfac", "icgendynamic", "gendynamicic",
               "disableoutput", "disableouttime"}


def deck_initial_condition(path, workdir=None, tmax_ic: float = DEFAULT_TMAX_IC,
                           thresh_ic: float = DEFAULT_THRESH_IC, quiet: bool = True) -> dict:
    """MoorDyn's own initial condition (its static solution) of the deck at ``path``.

    The deck is copied with its initial-condition options replaced by this module's
    (dynamic relaxation, CdScaleIC 5, dtIC 2 s, ``thresh_ic``, ``tmax_ic``; no IC file, no
    log, no output), created and initialised with every coupled point at its deck
    position. Returns ``{line id: {"position": (n+1, 3) [m], "tension": (n+1,) [N]}}`` in
    MoorDyn's node order (node 0 at AttachA; the end tensions are those of the end
    segments, ``GetLineNodeTen``), plus ``"init_code"`` (0 on success)."""
    import moordyn

    from .io.moordyn_deck import read_deck

    path = Path(path)
    deck = read_deck(path)
    out_rows, in_options = [], False
    for row in path.read_text(encoding="utf-8", errors="replace").splitlines():
        if "---" in row and "OPTIONS" in row.upper():
            in_options = True
            out_rows += [row, "1 ICgenDynamic", f"{_num(tmax_ic)} TmaxIC",
                         f"{_num(thresh_ic)} threshIC", f"{_num(DEFAULT_DT_IC)} dtIC",
                         f"{_num(DEFAULT_CD_SCALE_IC)} CdScaleIC", "1 disableOutput",
                         "1 disableOutTime", "0 writeLog"]
            continue
        if in_options and "---" in row:
            in_options = False
        words = row.split()
        if in_options and len(words) >= 2 and words[1].lower() in _IC_OPTIONS:
            continue
        out_rows.append(row)
    x = [c for pid in sorted(deck.points) if deck.points[pid].kind == "coupled"
         for c in deck.points[pid].position]
    result: dict = {}
    with contextlib.ExitStack() as stack:
        if workdir is None:
            workdir = stack.enter_context(tempfile.TemporaryDirectory(prefix="moordyn_ic_"))
        workdir = Path(workdir)
        copy = workdir / path.name
        copy.write_text("\n".join(out_rows) + "\n", encoding="utf-8")
        with _console_to(workdir / "moordyn_console.txt") if quiet else contextlib.nullcontext():
            system = moordyn.Create(str(copy))
            try:
                result["init_code"] = int(moordyn.Init(system, x, [0.0] * len(x)))
                for i in range(1, moordyn.GetNumberLines(system) + 1):
                    line = moordyn.GetLine(system, i)
                    n = moordyn.GetLineN(line)
                    result[i] = {
                        "position": np.array([moordyn.GetLineNodePos(line, k)
                                              for k in range(n + 1)], float),
                        "tension": np.array([np.linalg.norm(moordyn.GetLineNodeTen(line, k))
                                             for k in range(n + 1)], float)}
            finally:
                moordyn.Close(system)
    return result
