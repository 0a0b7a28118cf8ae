"""The pythonfmu adapter: FMI 2.0 co-simulation calls onto one
:class:`~pipeline_fmu.simulation.Simulation`. It adds no physics.

One FMU is built per scene (:mod:`pipeline_fmu.fmu.build`). Its resources folder holds
the scene file, a copy of the ``pipeline_fmu`` package, the static equilibrium solved at
build time and the build configuration (:mod:`pipeline_fmu.fmu.resources`); the
generated slave script (a ``pythonfmu.Fmi2Slave`` subclass named after the model
identifier) puts the resources folder first on ``sys.path``, imports this bundled package
and hands every call to a :class:`SlaveCore`.

Interface (SI units, global frame, z up; the full list with descriptions is
:func:`pipeline_fmu.fmu.variables.interface`)
----------------------------------------------------------------------------------------
* inputs (Real, continuous): ``top.x top.y top.z`` [m] absolute position of the top end
  (vessel hang-off point), ``top.roll top.pitch top.yaw`` [rad] vessel attitude (intrinsic
  z-y-x, ``R = Rz(yaw) Ry(pitch) Rx(roll)``), ``top.vx top.vy top.vz`` [m/s],
  ``top.wx top.wy top.wz`` [rad/s] spatial angular velocity, and for tensioner scenes
  only ``tensioner.force`` [N];
* parameters: ``solver.time_step`` (fixed, internal dt [s]), ``solver.rho_inf`` (fixed),
  ``current.speed_scale`` (tunable, multiplies the scene's current profile);
* outputs (Real unless noted): per exported node i ``node[i].x/y/z``, ``.vx/vy/vz``,
  ``.ax/ay/az``, ``.fx/fy/fz``, ``.mx/my/mz`` (the force and moment the line below node i
  exerts on the line above it), ``.tension``, ``.bending_moment``; ``top.fx .. top.mz``
  (force and moment of the pipe on the vessel), ``top_tension``, ``top.stroke`` (tensioner
  scenes), ``touchdown.arc_length`` (-1 without seabed contact), ``waterline.arc_length``
  (-1 when the line does not cross the water surface), ``max_bending_moment``,
  and the Integers ``solver.newton_iterations``, ``solver.substeps``.

Input hold (MoorDyn's coupling, kept continuous)
------------------------------------------------
``doStep(t, h)`` samples the inputs once, at t, and holds the velocities over the
communication step: the top end arrives at ``x + v h``, attitude ``expm(h w~) R(roll,
pitch, yaw)``, at t + h, with velocity v (angular w), along the cubic Hermite path from
the pose and velocity where the previous step left it
(:func:`pipeline_fmu.motion.continuous_hold`). With consistent inputs (x_next = x + v h)
that is MoorDyn's hold, position ``x + v tau``; an inconsistency (a h^2 / 2 for an
accelerating vessel) is taken up within the step instead of as a jump of the prescribed
position, which a stiff steel pipe would answer with an axial shock. The step is split
into internal steps of ``solver.time_step`` (the last one shorter, or up to
:data:`MERGE_FRACTION` of dt longer instead of leaving a sliver), each one a
``Simulation.step`` towards the held pose at its end, so variable communication step
sizes work. The vessel attitude at initialization is the reference: the top end's
orientation (and a tensioner's axis) turn by ``R_vessel(t) R_vessel(0)^T``.

The FMI contract
----------------
*Status.* The FMU's binary (``csrc/fmi2_python.c``, :mod:`~pipeline_fmu.fmu.native`)
maps a method of the slave that returns to fmi2OK, a ``do_step`` that returns False to
fmi2Discard, and a method that raises to fmi2Error: it logs the exception as ``<call>:
<Type>: <message>`` and releases nothing, so the instance stays usable. This adapter
therefore raises :class:`CallRefused` with the reason for every call it refuses, having
changed nothing; ``do_step`` logs why it discards a step (status discard) and returns
False; after it the binary answers ``fmi2GetBooleanStatus(fmi2Terminated)`` with true
until a successful ``doStep``, ``fmi2SetFMUstate`` or ``fmi2Reset`` (a host without
rollback stops; one with rollback may retry from the step's start, with a smaller step).
Warnings are logged with status warning (the call itself returns fmi2OK), other
messages with status OK (the binary passes those on only with debug logging on).

*State machine* (FMI 2.0 co-simulation): instantiated -> (``setupExperiment``) ->
``enterInitializationMode`` -> initialization mode -> ``exitInitializationMode`` ->
stepping -> ``terminate`` -> terminated; ``fmi2Reset`` starts over with a new instance.
``setupExperiment`` and ``enterInitializationMode`` only when instantiated,
``exitInitializationMode`` only in initialization mode, ``doStep`` and ``terminate`` only
when stepping; anything else is fmi2Error. Getters are allowed in every mode (before
initialization they give the start values and the static equilibrium); inputs and the
tunable parameter can be set in every mode but terminated, the fixed parameters only
before ``exitInitializationMode``; outputs never. ``setFMUstate`` restores the mode the
state was saved in. After a discarded ``doStep`` the FMU is back at the step's start t
(it rolls itself back), so it may step again from t, with a smaller step (more lenient
than FMI 2.0's stepFailed, which allows only ``setFMUstate``).

*Parameters* are checked when set (fmi2Error, value unchanged) and again at
``exitInitializationMode`` (fmi2Error, the FMU stays in initialization mode):
``solver.time_step`` in [:data:`MIN_TIME_STEP`, :data:`MAX_TIME_STEP`] s,
``solver.rho_inf`` in [0, 1], ``current.speed_scale`` finite with
|scale| <= :data:`MAX_CURRENT_SCALE`.

*Bounded work per call.* ``doStep`` refuses, at once, with fmi2Discard and the reason:
a step that needs more than :data:`MAX_SUBSTEPS` internal steps; inputs outside their
plausible range (angles: |roll|, |pitch| <= pi, |yaw| <= :data:`MAX_YAW`; speeds
|v| <= :data:`MAX_TOP_SPEED`, |w| <= :data:`MAX_TOP_RATE`; a tensioner force in
[0, :data:`MAX_TENSIONER_FACTOR` x the scene's]); a top end that would move faster than
:data:`MAX_TOP_SPEED` (or turn faster than :data:`MAX_TOP_RATE`) on average over the step,
from where the last step left it; a top end below the seabed. A step still running after
:data:`MAX_CALL_SECONDS` of wall time is abandoned (rolled back, discarded).

*Discards* (those above, non-finite inputs, a step that starts at another time than the
FMU's, a :class:`~pipeline_fmu.integrators.StepFailure`) roll the FMU back to t and say
what the host can do (a smaller communication step, another state).

*Quiet.* While a call runs, Python's ``sys.stdout``, ``sys.stderr`` and warnings are
captured and handed to the FMI logger (status OK), so the FMU prints nothing on the
host's console (nor does the binary: an exception goes to the logger, not to a
traceback on stderr).

State
-----
``getFMUstate`` copies everything the next steps depend on into an
:class:`~pipeline_fmu.fmu.state.FmuState`: a
flat dict of named numpy arrays (``Simulation.get_state()`` under ``sim.``, the adapter's
inputs, parameters, outputs, counters, mode and hold under ``fmu.``), stamped with the
FMU's GUID (:func:`~pipeline_fmu.fmu.resources.fmu_guid`) and a digest of its scene
(:func:`~pipeline_fmu.fmu.resources.scene_digest`). It is
serialised by :mod:`pipeline_fmu.fmu.state` as plain data (no pickle); ``setFMUstate``
and ``deSerializeFMUstate`` reject, with fmi2Error and the reason, a state of another FMU
or scene, a foreign format version, or bytes that are not a well-formed state.
"""
from __future__ import annotations

import io
import math
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np

from . import state as state_format
from .resources import (CONFIG_FILE, fmu_guid, package_digest, read_config, scene_digest,
                        statics_from_npz)
from .state import FmuState
from .variables import (COUNTERS, CURRENT_SCALE, MAX_CURRENT_SCALE, MAX_SUBSTEPS,
                        MAX_TENSIONER_FACTOR, MAX_TIME_STEP, MAX_TOP_RATE, MAX_TOP_SPEED,
                        MAX_YAW, MIN_TIME_STEP, NODE_FIELDS, PARAMETERS, RHO_INF, TIME_STEP,
                        input_names, interface)

MERGE_FRACTION = 1e-3  # a last internal step shorter than this fraction of dt is merged
MAX_CALL_SECONDS = 60.0  # wall time of one doStep [s]

# FMI 2.0 co-simulation modes
INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED = 0, 1, 2, 3
MODE_NAMES = ("instantiated", "in initialization mode", "stepping", "terminated")


# ----------------------------------------------------------------------------------------
# Nothing on the host's console
# ----------------------------------------------------------------------------------------

class _Capture:
    """Process-wide capture of ``sys.stdout``, ``sys.stderr`` and warnings while any FMU
    call runs (nested and concurrent calls share one capture; the last one out restores
    the streams). The captured text is handed to the FMI logger."""

    lock = threading.Lock()
    depth = 0
    saved: tuple = ()
    pending: list[str] = []

    class _Sink(io.TextIOBase):
        def write(self, text):
            if text and text.strip():
                _Capture.pending.append(str(text).rstrip())
            return len(text)

    @classmethod
    def _show(cls, message, category, filename, lineno, file=None, line=None):
        cls.pending.append(f"{category.__name__}: {message} ({filename}:{lineno})")

    def __enter__(self):
        cls = _Capture
        with cls.lock:
            if cls.depth == 0:
                cls.saved = (sys.stdout, sys.stderr, warnings.showwarning)
                sink = cls._Sink()
                sys.stdout = sys.stderr = sink
                warnings.showwarning = cls._show
            cls.depth += 1
        return self

    def __exit__(self, *exc):
        cls = _Capture
        with cls.lock:
            cls.depth -= 1
            if cls.depth == 0:
                sys.stdout, sys.stderr, warnings.showwarning = cls.saved
                cls.saved = ()
            texts, cls.pending[:] = list(cls.pending), []
        self.texts = texts
        return False


# ----------------------------------------------------------------------------------------
# The adapter
# ----------------------------------------------------------------------------------------

_INPUT, _PARAM, _OUTPUT, _COUNTER = 0, 1, 2, 3
_LINE, _KIN, _TOUCHDOWN = 0, 1, 2  # lazily computed groups of outputs


class CallRefused(Exception):
    """An FMI call this FMU refuses (out of order, a bad argument or value, a state that
    is not its own); the message says why. The FMU's binary logs it and returns
    fmi2Error; nothing was changed."""


class SlaveCore:
    """Everything the generated ``Fmi2Slave`` subclass does, on its ``owner`` (the
    pythonfmu instance: ``register_variable``, ``log``, ``resources``). Each public
    method is one FMI call: it raises :class:`CallRefused` for what it refuses, and
    ``do_step`` returns False (after logging why) for a discarded step (see the module
    docstring)."""

    def __init__(self, owner):
        capture = _Capture()
        try:
            with capture:
                self._init(owner)
        finally:
            for text in getattr(capture, "texts", ()):
                owner.log(f"fmi2Instantiate (captured output): {text}")

    def _init(self, owner) -> None:
        from ..rotations import euler_zyx
        from ..scene import load_scene

        self.owner = owner
        self.resources = Path(owner.resources)
        config_bytes = (self.resources / CONFIG_FILE).read_bytes()
        self.config = cfg = read_config(self.resources)
        scene_bytes = (self.resources / cfg["scene_file"]).read_bytes()
        self.guid = fmu_guid(config_bytes, scene_bytes)
        self.scene_digest = scene_digest(scene_bytes, cfg["n_bodies"])
        self.scene = load_scene(self.resources / cfg["scene_file"])
        self.statics = statics_from_npz(self.resources / cfg["statics_file"])
        self.variables = interface(cfg)
        self.input_names = input_names(cfg)
        self.nodes = np.asarray(cfg["nodes"], dtype=int)
        self.tensioner = cfg["top_type"] == "tensioner"
        self.scene_tension = float(self.scene.top.tension) if self.tensioner else 0.0
        depth = self.scene.environment.water_depth
        self.seabed_z = -float(depth) if math.isfinite(depth) else -math.inf
        self.rest_top = np.array(self.statics.positions[0], dtype=float)
        self._euler = euler_zyx
        self._layout()
        self.values[:len(self.input_names)] = [float(cfg["start"][n]) for n in
                                               self.input_names]
        self.values[self.vr[TIME_STEP]] = float(cfg["time_step"])
        self.values[self.vr[RHO_INF]] = float(cfg["rho_inf"])
        self.values[self.vr[CURRENT_SCALE]] = 1.0
        self.counters = [0, 0]  # newton iterations, substeps of the last step
        self.mode = INSTANTIATED
        self.start_time = 0.0
        self.sim = None
        self.sim_key = None  # (dt, rho_inf, vessel attitude at initialization)
        self.commanded = None  # where the last step left the top end (continuous hold)
        self._fill_static_outputs()
        self._register()
        self._log_origin()

    # -- layout -------------------------------------------------------------------------
    def _layout(self) -> None:
        """Value references: the Real values of every variable in one array ``values``
        (index = value reference), the kind of each, and the value references of the
        output groups."""
        vars_ = self.variables
        n = len(vars_)
        self.n_vars = n
        self.vr = {v.name: k for k, v in enumerate(vars_)}
        self.kind = np.empty(n, dtype=np.int8)
        for k, v in enumerate(vars_):
            self.kind[k] = {"input": _INPUT, "parameter": _PARAM}.get(
                v.causality, _COUNTER if v.type == "Integer" else _OUTPUT)
        self.values = np.zeros(n)
        self.counter_vr = np.array([self.vr[c] for c in COUNTERS])
        vr = self.vr
        self.top_force_vr = np.array([vr[f"top.{c}"] for c in ("fx", "fy", "fz", "mx",
                                                               "my", "mz")])
        node = {f: np.array([vr[f"node[{i}].{f}"] for i in self.nodes]) for f in NODE_FIELDS}
        self.node_vr = node
        self.pos_vr = np.column_stack([node["x"], node["y"], node["z"]])
        self.vel_vr = np.column_stack([node["vx"], node["vy"], node["vz"]])
        self.acc_vr = np.column_stack([node["ax"], node["ay"], node["az"]])
        self.force_vr = np.column_stack([node[f] for f in ("fx", "fy", "fz", "mx", "my",
                                                           "mz")])
        self.group = np.full(n, -1, dtype=np.int8)
        line = [self.top_force_vr, [vr["top_tension"], vr["max_bending_moment"]],
                self.force_vr.ravel(), node["tension"], node["bending_moment"]]
        kin = [self.pos_vr.ravel(), self.vel_vr.ravel(), self.acc_vr.ravel()]
        if self.tensioner:
            kin.append([vr["top.stroke"]])
        self.group[np.concatenate(line).astype(int)] = _LINE
        self.group[np.concatenate(kin).astype(int)] = _KIN
        self.group[vr["touchdown.arc_length"]] = _TOUCHDOWN
        self.group[vr["waterline.arc_length"]] = _TOUCHDOWN
        if not np.array_equal(self.group >= 0, self.kind == _OUTPUT):
            raise RuntimeError("every Real output must belong to one output group")
        self.output_vr = np.flatnonzero(self.kind == _OUTPUT)
        self.fresh = [True, True, True]  # groups up to date with the simulation
        self._last_get = (None, None, None)  # the last getReal list, checked
        self._last_inputs = (None, None)  # the last setReal list of inputs only, checked

    def _register(self) -> None:
        from pythonfmu.enums import Fmi2Causality, Fmi2Initial, Fmi2Variability
        from pythonfmu.variables import Integer, Real

        for k, var in enumerate(self.variables):
            kwargs = dict(causality=Fmi2Causality[var.causality],
                          variability=Fmi2Variability[var.variability],
                          description=var.description)
            if var.initial is not None:
                kwargs["initial"] = Fmi2Initial[var.initial]
            cls = Real if var.type == "Real" else Integer
            # get_real/set_real below serve every variable at once; the accessors are
            # what pythonfmu's own base class would use
            self.owner.register_variable(cls(var.name, getter=self._getter(k),
                                             setter=None, **kwargs), nested=False)

    def _getter(self, k):
        if self.kind[k] == _COUNTER:
            j = int(np.flatnonzero(self.counter_vr == k)[0])
            return lambda: self.counters[j]
        return lambda: self.get_real([k])[0]

    def _log_origin(self) -> None:
        import pipeline_fmu

        where = Path(pipeline_fmu.__file__).resolve().parent
        bundled = self.resources.resolve() in where.parents
        kind = "bundled copy" if bundled else "copy already imported in this process"
        self.info(f"{self.config['model_identifier']}: pipeline_fmu "
                  f"{pipeline_fmu.__version__} ({kind}) from {where}")
        if not bundled and package_digest(where) != self.config.get("package_sha256"):
            self.warn(f"the pipeline_fmu imported in this process ({where}) is not the "
                      f"code this FMU was built with; it runs with the imported one")

    # -- logging ------------------------------------------------------------------------
    def _log(self, msg: str, status: str) -> None:
        from pythonfmu.enums import Fmi2Status

        # plain text: the FMU's binary escapes '%' for the logger (a printf format)
        self.owner.log(msg, status=Fmi2Status[status])

    def info(self, msg: str) -> None:
        self._log(msg, "ok")

    def warn(self, msg: str) -> None:
        self._log(msg, "warning")

    def discard(self, msg: str) -> bool:
        self._log(f"doStep discarded: {msg}", "discard")
        return False

    def _call(self, name: str, fn, *args):
        """Run one FMI call with Python's output and warnings captured (logged, status
        OK, before any exception of the call reaches the binary)."""
        capture = _Capture()
        try:
            with capture:
                return fn(*args)
        finally:
            for text in getattr(capture, "texts", ()):
                self.info(f"{name} (captured output): {text}")

    # -- life cycle -----------------------------------------------------------------------
    def _require(self, *modes: int) -> None:
        if self.mode not in modes:
            allowed = " or ".join(MODE_NAMES[m].replace("in ", "") for m in modes)
            raise CallRefused(f"not allowed while the FMU is {MODE_NAMES[self.mode]}"
                              f" (only {allowed}; FMI 2.0 co-simulation state "
                              f"machine){self._where()}")

    def _where(self) -> str:
        if self.sim is None:
            return ""
        return f"; the FMU is at t = {self.sim.time!r} s"

    def setup_experiment(self, start_time, stop_time=None, tolerance=None) -> None:
        def run():
            self._require(INSTANTIATED)
            t0 = float(start_time)
            if not math.isfinite(t0):
                raise CallRefused(f"startTime = {t0!r} must be finite")
            self.start_time = t0
        self._call("fmi2SetupExperiment", run)

    def enter_initialization_mode(self) -> None:
        def run():
            self._require(INSTANTIATED)
            self.mode = INITIALIZATION
        self._call("fmi2EnterInitializationMode", run)

    def exit_initialization_mode(self) -> None:
        def run():
            self._require(INITIALIZATION)
            problems = [p for p in (self._check_parameter(name, self._param(name))
                                    for name in PARAMETERS) if p]
            attitude = tuple(float(a) for a in self._inputs()[3:6])
            if not all(map(math.isfinite, attitude)):
                problems.append(f"the initial vessel attitude {attitude} must be finite")
            if problems:
                raise CallRefused("; ".join(problems) + " (the FMU stays in "
                                  "initialization mode: set valid values and call "
                                  "fmi2ExitInitializationMode again)")
            self.commanded = None
            self._build_simulation((self._param(TIME_STEP), self._param(RHO_INF),
                                    attitude))
            self.sim.state.t = self.start_time
            try:
                self.sim.check_start(self._top_state())
            except ValueError as exc:
                self.warn(f"{exc}; the top end will move there in the first step")
            self._stale()
            self.counters = [0, 0]
            self.mode = STEPPING
        self._call("fmi2ExitInitializationMode", run)

    def terminate(self) -> None:
        def run():
            self._require(STEPPING)
            self.mode = TERMINATED
        self._call("fmi2Terminate", run)

    def _build_simulation(self, key) -> None:
        from ..simulation import Simulation

        dt, rho, attitude = key
        self.sim = Simulation(self.scene, bodies=self.config["bodies"], dt=dt, rho_inf=rho,
                              statics=self.statics, vessel_attitude=tuple(attitude))
        self.sim_key = (float(dt), float(rho), tuple(float(a) for a in attitude))
        self._apply_current_scale()

    def _apply_current_scale(self) -> None:
        """``current.speed_scale`` multiplies the scene's current profile."""
        self.sim.dyn.current_scale = self._param(CURRENT_SCALE)

    # -- values ---------------------------------------------------------------------------
    def _param(self, name: str) -> float:
        return float(self.values[self.vr[name]])

    def _inputs(self) -> np.ndarray:
        return self.values[:len(self.input_names)]

    def _check_parameter(self, name: str, value: float) -> str | None:
        if name == TIME_STEP:
            if not (math.isfinite(value) and MIN_TIME_STEP <= value <= MAX_TIME_STEP):
                return (f"{TIME_STEP} = {value!r} must lie in [{MIN_TIME_STEP:g}, "
                        f"{MAX_TIME_STEP:g}] s (a doStep runs at most {MAX_SUBSTEPS} "
                        f"internal steps)")
        elif name == RHO_INF:
            if not (math.isfinite(value) and 0.0 <= value <= 1.0):
                return f"{RHO_INF} = {value!r} must lie in [0, 1]"
        elif not (math.isfinite(value) and abs(value) <= MAX_CURRENT_SCALE):
            return (f"{CURRENT_SCALE} = {value!r} must be finite with |scale| <= "
                    f"{MAX_CURRENT_SCALE:g}")
        return None

    def _refs(self, vrs) -> np.ndarray:
        refs = np.asarray(list(vrs), dtype=np.int64).ravel()
        bad = (refs < 0) | (refs >= self.n_vars)
        if bad.any():
            shown = ", ".join(str(int(r) & 0xFFFFFFFF) for r in refs[bad][:5])
            raise CallRefused(f"unknown value reference {shown} (this FMU has value "
                              f"references 0..{self.n_vars - 1})")
        return refs

    def _name(self, vr: int) -> str:
        return f"{self.variables[vr].name} (value reference {vr})"

    def get_real(self, vrs) -> list[float]:
        def run():
            # hosts read the same list at every step: its checked indices are kept
            if vrs == self._last_get[0]:
                refs, groups = self._last_get[1], self._last_get[2]
            else:
                refs = self._refs(vrs)
                kinds = self.kind[refs]
                if (kinds == _COUNTER).any():
                    vr = int(refs[kinds == _COUNTER][0])
                    raise CallRefused(f"{self._name(vr)} is an Integer: use "
                                      f"fmi2GetInteger")
                groups = set(self.group[refs[kinds == _OUTPUT]].tolist())
                self._last_get = (list(vrs), refs, groups)
            if groups and not all(self.fresh):
                self._refresh(groups)
            return self.values[refs].tolist()
        return self._call("fmi2GetReal", run)

    def set_real(self, vrs, values) -> None:
        def run():
            if vrs == self._last_inputs[0] and self.mode != TERMINATED \
                    and len(values) == len(vrs):
                # the host's list of inputs again (checked the first time): only inputs,
                # which take any value here (doStep checks them)
                self.values[self._last_inputs[1]] = values
                return
            refs = self._refs(vrs)
            vals = [float(x) for x in values]
            if len(vals) != len(refs):
                raise CallRefused(f"{len(refs)} value references but {len(vals)} "
                                  f"values")
            for vr, x in zip(refs.tolist(), vals):
                var = self.variables[vr]
                kind = self.kind[vr]
                if kind in (_OUTPUT, _COUNTER):
                    raise CallRefused(f"{self._name(vr)} is an output: it cannot be "
                                      f"set")
                if var.type != "Real":
                    raise CallRefused(f"{self._name(vr)} is not a Real")
                if self.mode == TERMINATED:
                    raise CallRefused(f"{self._name(vr)}: the FMU is terminated")
                if kind == _PARAM:
                    if var.variability == "fixed" and self.mode == STEPPING and \
                            x != self.values[vr]:
                        raise CallRefused(f"{self._name(vr)} is a fixed parameter: "
                                          f"it can only be set before "
                                          f"fmi2ExitInitializationMode; {x!r} "
                                          f"refused (it stays "
                                          f"{float(self.values[vr])!r})")
                    problem = self._check_parameter(var.name, x)
                    if problem:
                        raise CallRefused(f"{problem}; {x!r} refused (it stays "
                                          f"{float(self.values[vr])!r})")
            self.values[refs] = vals
            if (self.kind[refs] == _INPUT).all():
                self._last_inputs = (list(vrs), refs)
        self._call("fmi2SetReal", run)

    def get_integer(self, vrs) -> list[int]:
        def run():
            refs = self._refs(vrs)
            out = []
            for vr in refs.tolist():
                if self.kind[vr] != _COUNTER:
                    raise CallRefused(f"{self._name(vr)} is a Real: use fmi2GetReal")
                out.append(self.counters[int(np.flatnonzero(self.counter_vr == vr)[0])])
            return out
        return self._call("fmi2GetInteger", run)

    def set_integer(self, vrs, values) -> None:
        def run():
            refs = self._refs(vrs)
            if len(refs):
                raise CallRefused(f"{self._name(int(refs[0]))}: this FMU has no "
                                  f"Integer variable that can be set")
        self._call("fmi2SetInteger", run)

    def _no_such_type(self, call: str, type_name: str, vrs, default):
        def run():
            refs = self._refs(vrs)
            if len(refs):
                raise CallRefused(f"{self._name(int(refs[0]))} is not a {type_name}: "
                                  f"this FMU has no {type_name} variables")
            return default
        return self._call(call, run)

    def get_boolean(self, vrs) -> list[bool]:
        return self._no_such_type("fmi2GetBoolean", "Boolean", vrs, [False] * len(vrs))

    def set_boolean(self, vrs, values) -> None:
        self._no_such_type("fmi2SetBoolean", "Boolean", vrs, None)

    def get_string(self, vrs) -> list[str]:
        return self._no_such_type("fmi2GetString", "String", vrs, [""] * len(vrs))

    def set_string(self, vrs, values) -> None:
        self._no_such_type("fmi2SetString", "String", vrs, None)

    # -- stepping -----------------------------------------------------------------------
    def _top_state(self):
        from ..motion import TopState

        u = self._inputs()
        return TopState(position=u[0:3], R=self._euler(u[3], u[4], u[5]), velocity=u[6:9],
                        angular_velocity=u[9:12])

    def do_step(self, current_time: float, step_size: float) -> bool:
        def run():
            self._require(STEPPING)
            return self._do_step(float(current_time), float(step_size))
        return bool(self._call("fmi2DoStep", run))

    def _check(self, t: float, h: float) -> str | None:
        """Why the step cannot be tried (None: it can); nothing here takes long."""
        if not (math.isfinite(t) and math.isfinite(h) and h > 0.0):
            return f"the communication step must start at a finite time and have a " \
                   f"positive finite size, got t = {t!r}, h = {h!r}"
        now = self.sim.time
        if abs(t - now) > 1e-9 * max(1.0, abs(now)):
            return f"the step starts at t = {t!r} s but the FMU is at t = {now!r} s " \
                   f"(step from t = {now!r} s, or restore a state with setFMUstate to " \
                   f"step from another time)"
        n = self._substep_count(h)
        if n > MAX_SUBSTEPS:
            return (f"h = {h!r} s needs {n:.4g} internal steps of {self.sim.dt!r} s, more "
                    f"than the {MAX_SUBSTEPS} allowed per doStep: use communication steps "
                    f"of at most {MAX_SUBSTEPS * self.sim.dt:.6g} s")
        inputs = self._inputs()
        if np.isfinite(inputs).all() and self._plausible(inputs) and \
                min(inputs[2], inputs[2] + inputs[8] * h) >= self.seabed_z:
            return None
        u = [float(x) for x in inputs]
        bad = [f"{name} = {value!r}" for name, value in zip(self.input_names, u)
               if not math.isfinite(value)]
        if bad:
            return f"non-finite input at t = {t!r} s: {', '.join(bad)}"
        absurd = []
        for name, value, bound, unit in (
                ("top.roll", u[3], math.pi, "rad"), ("top.pitch", u[4], math.pi, "rad"),
                ("top.yaw", u[5], MAX_YAW, "rad")):
            if abs(value) > bound:
                absurd.append(f"{name} = {value!r} {unit} (|{name}| <= {bound:.6g})")
        v, w = float(np.linalg.norm(u[6:9])), float(np.linalg.norm(u[9:12]))
        if v > MAX_TOP_SPEED:
            absurd.append(f"|top.v| = {v:.6g} m/s (at most {MAX_TOP_SPEED:g} m/s)")
        if w > MAX_TOP_RATE:
            absurd.append(f"|top.w| = {w:.6g} rad/s (at most {MAX_TOP_RATE:g} rad/s)")
        if self.tensioner:
            f, limit = u[12], MAX_TENSIONER_FACTOR * self.scene_tension
            if not 0.0 <= f <= limit:
                absurd.append(f"tensioner.force = {f!r} N (in [0, {limit:.6g}] N, "
                              f"{MAX_TENSIONER_FACTOR:g} x the scene's tension)")
        if absurd:
            return f"implausible input at t = {t!r} s: {'; '.join(absurd)}"
        z0 = u[2]
        z1 = z0 + u[8] * h
        if min(z0, z1) < self.seabed_z:
            return (f"the top end would be below the seabed at t = {t!r} s: top.z = "
                    f"{z0!r} m, top.z + top.vz * h = {z1!r} m, seabed at z = "
                    f"{self.seabed_z!r} m (water depth {-self.seabed_z!r} m)")
        return None

    def _plausible(self, u: np.ndarray) -> bool:
        """The inputs within the bounds of :meth:`_check` (fast path)."""
        ok = (abs(u[3]) <= math.pi and abs(u[4]) <= math.pi and abs(u[5]) <= MAX_YAW
              and u[6] * u[6] + u[7] * u[7] + u[8] * u[8] <= MAX_TOP_SPEED**2
              and u[9] * u[9] + u[10] * u[10] + u[11] * u[11] <= MAX_TOP_RATE**2)
        if ok and self.tensioner:
            ok = 0.0 <= u[12] <= MAX_TENSIONER_FACTOR * self.scene_tension
        return bool(ok)

    def _check_path(self, t: float, h: float, end) -> str | None:
        """The top end's mean speed and rate of turn over the step, from where the last
        step left it to where the held input puts it."""
        from ..rotations import log

        if self.commanded is None:
            p0, R0 = self.rest_top, self._euler(*self.sim_key[2])
        else:
            p0, R0 = self.commanded.position, self.commanded.R
        dist = float(np.linalg.norm(end.position - p0))
        turn = float(np.linalg.norm(log(np.ascontiguousarray(end.R @ R0.T))))
        problems = []
        if dist > MAX_TOP_SPEED * h:
            problems.append(f"the top end would move {dist:.6g} m in {h!r} s "
                            f"({dist / h:.4g} m/s, at most {MAX_TOP_SPEED:g} m/s), from "
                            f"{np.round(p0, 6).tolist()} to "
                            f"{np.round(end.position, 6).tolist()}")
        if turn > MAX_TOP_RATE * h:
            problems.append(f"the vessel attitude would turn {turn:.6g} rad in {h!r} s "
                            f"({turn / h:.4g} rad/s, at most {MAX_TOP_RATE:g} rad/s)")
        if problems:
            return (f"implausible motion at t = {t!r} s: {'; '.join(problems)} (top.x/y/z "
                    f"and the attitude are absolute, and continue from where the last "
                    f"step left them)")
        return None

    def _substep_count(self, h: float) -> float:
        ratio = h / self.sim.dt - MERGE_FRACTION
        return max(1.0, math.ceil(ratio)) if ratio < 1e15 else math.inf

    def substep_ends(self, h: float) -> list[float]:
        """Times tau (from the step start) at which the internal steps of a communication
        step of size h end: multiples of dt, the last one exactly h."""
        dt = self.sim.dt
        n = int(self._substep_count(h))
        taus = [k * dt for k in range(1, n)]
        taus.append(h)
        return taus

    def _do_step(self, t: float, h: float) -> bool:
        problem = self._check(t, h)
        if problem is not None:
            return self.discard(problem)
        from ..integrators import StepFailure
        from ..motion import continuous_hold

        hold = continuous_hold(self.commanded, self._top_state(), h)
        end = hold(h)
        problem = self._check_path(t, h, end)
        if problem is not None:
            return self.discard(problem)
        sim = self.sim
        saved = sim.get_state()
        self._apply_current_scale()
        force = float(self._inputs()[12]) if self.tensioner else None
        sim.state.t = t
        iterations = substeps = 0
        prev = 0.0
        deadline = time.monotonic() + MAX_CALL_SECONDS
        try:
            for tau in self.substep_ends(h):
                info = sim.step(sim.time, tau - prev, end if tau == h else hold(tau), force)
                iterations += info.newton_iterations
                substeps += info.substeps
                prev = tau
                if time.monotonic() > deadline and tau < h:
                    sim.set_state(saved)
                    return self.discard(
                        f"the step from t = {t!r} s (h = {h!r} s) was still running after "
                        f"{MAX_CALL_SECONDS:g} s of wall time (at t + {tau!r} s); the FMU "
                        f"stays at t = {t!r} s: use smaller communication steps")
        except StepFailure as exc:
            sim.set_state(saved)
            return self.discard(f"the solver failed in the step from t = {t!r} s "
                                f"(h = {h!r} s); the FMU stays at t = {t!r} s: retry from "
                                f"there with a smaller communication step (h / 4 = "
                                f"{h / 4:.6g} s), or restore an earlier state: {exc}")
        except BaseException:
            sim.set_state(saved)
            raise
        sim.state.t = t + h
        self.commanded = end
        self._stale()
        self.counters = [iterations, substeps]
        return True

    # -- outputs ------------------------------------------------------------------------
    def _stale(self) -> None:
        self.fresh = [False, False, False]

    def _refresh(self, groups) -> None:
        """Compute the output groups read after a step (the others wait)."""
        sim = self.sim
        v = self.values
        if _LINE in groups and not self.fresh[_LINE]:
            out = sim.outputs()
            self._fill_line(-out.reaction_top, out.interface_force, out.tension,
                            out.bending_moment)
        if _KIN in groups and not self.fresh[_KIN]:
            self._fill_kinematics(sim.positions, sim.velocities, sim.accelerations,
                                  sim.stroke)
        if _TOUCHDOWN in groups and not self.fresh[_TOUCHDOWN]:
            td = sim.touchdown  # the Hermite root, as simulate's and the statics'
            v[self.vr["touchdown.arc_length"]] = -1.0 if td is None else float(td)
            v[self.vr["waterline.arc_length"]] = float(sim.waterline()[0])
            self.fresh[_TOUCHDOWN] = True

    def _fill_line(self, top_force, interface_force, tension, bending) -> None:
        v, i = self.values, self.nodes
        v[self.top_force_vr] = top_force
        v[self.vr["top_tension"]] = tension[0]
        v[self.vr["max_bending_moment"]] = np.max(bending)
        v[self.force_vr] = interface_force[i]
        v[self.node_vr["tension"]] = tension[i]
        v[self.node_vr["bending_moment"]] = bending[i]
        self.fresh[_LINE] = True

    def _fill_kinematics(self, positions, velocities, accelerations, stroke) -> None:
        v, i = self.values, self.nodes
        v[self.pos_vr] = positions[i]
        v[self.vel_vr] = velocities[i]
        v[self.acc_vr] = accelerations[i]
        if self.tensioner:
            v[self.vr["top.stroke"]] = stroke
        self.fresh[_KIN] = True

    def _fill_static_outputs(self) -> None:
        """Before initialization the outputs are the static equilibrium."""
        st = self.statics
        zeros = np.zeros_like(st.positions)
        self._fill_line(-st.reaction_top, st.interface_force, st.tension,
                        st.bending_moment)
        self._fill_kinematics(st.positions, zeros, zeros, 0.0)
        td = st.touchdown_arc_length
        self.values[self.vr["touchdown.arc_length"]] = -1.0 if td is None else float(td)
        wl = st.waterline_arc_length
        self.values[self.vr["waterline.arc_length"]] = -1.0 if wl is None else float(wl)
        self.fresh = [True, True, True]

    # -- FMU state ----------------------------------------------------------------------
    def get_state(self) -> FmuState:
        def run():
            if not all(self.fresh):
                self._refresh({_LINE, _KIN, _TOUCHDOWN})
            arrays = {
                "fmu.mode": np.array(float(self.mode)),
                "fmu.start_time": np.array(self.start_time),
                "fmu.values": self.values.copy(),
                "fmu.counters": np.array(self.counters, dtype=np.int64),
                "fmu.has_sim": np.array(0.0 if self.sim is None else 1.0),
                "fmu.sim_key": (np.full(5, np.nan) if self.sim_key is None else
                                np.array([self.sim_key[0], self.sim_key[1],
                                          *self.sim_key[2]])),
                "fmu.has_commanded": np.array(0.0 if self.commanded is None else 1.0),
            }
            c = self.commanded
            arrays["fmu.commanded"] = (np.full(18, np.nan) if c is None else np.concatenate(
                [c.position, np.asarray(c.R).ravel(), c.velocity, c.angular_velocity]))
            if self.sim is not None:
                for key, value in self.sim.get_state().items():
                    arrays[f"sim.{key}"] = np.array(value, dtype=float)
            return FmuState(arrays, self.guid, self.scene_digest)
        return self._call("fmi2GetFMUstate", run)

    def state_to_bytes(self, state) -> bytes:
        """``_fmu_state_to_bytes``: the serialized state (:mod:`pipeline_fmu.fmu.state`)."""
        def run():
            to_bytes = getattr(state, "to_bytes", None)
            data = to_bytes() if callable(to_bytes) else None
            if not isinstance(data, bytes):
                raise CallRefused(f"not a state of a pipeline_fmu FMU "
                                  f"({type(state).__name__})")
            return data
        return self._call("fmi2SerializeFMUstate", run)

    def state_from_bytes(self, data) -> FmuState:
        """``_fmu_state_from_bytes``: the state in ``data``, read as plain data (no code
        runs). The header (magic, version, sizes, this FMU's GUID and scene digest, the
        CRC of the body) is checked before any array is read;
        :class:`~pipeline_fmu.fmu.state.StateFormatError` says what is wrong."""
        def run():
            decoded = state_format.decode(data, guid=self.guid,
                                          scene_digest=self.scene_digest)
            return FmuState(decoded.arrays, decoded.guid, decoded.scene_digest)
        return self._call("fmi2DeSerializeFMUstate", run)

    def set_state(self, state) -> None:
        self._call("fmi2SetFMUstate", self._set_state, state)

    def _set_state(self, state) -> None:
        arrays = getattr(state, "arrays", None)
        guid = getattr(state, "guid", None)
        digest = getattr(state, "scene_digest", None)
        if not isinstance(arrays, dict) or not isinstance(guid, str):
            raise CallRefused(f"not a state of a pipeline_fmu FMU "
                              f"({type(state).__name__})")
        if guid != self.guid:
            raise CallRefused(f"the state was saved by another FMU (GUID {guid}, "
                              f"this FMU is {self.guid})")
        if digest != self.scene_digest:
            raise CallRefused("the state was saved for another scene (its scene "
                              "digest differs from this FMU's)")
        fmu_keys = {"fmu.mode": (), "fmu.start_time": (), "fmu.values": (self.n_vars,),
                    "fmu.counters": (2,), "fmu.has_sim": (), "fmu.sim_key": (5,),
                    "fmu.has_commanded": (), "fmu.commanded": (18,)}
        for key, shape in fmu_keys.items():
            a = arrays.get(key)
            if not isinstance(a, np.ndarray) or a.shape != shape:
                raise CallRefused(f"the state's {key!r} is missing or has the wrong "
                                  f"shape")
        mode = float(arrays["fmu.mode"])
        if mode not in (INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED):
            raise CallRefused(f"the state's mode {mode!r} is not valid")
        values = np.array(arrays["fmu.values"], dtype=float)
        has_sim = float(arrays["fmu.has_sim"]) == 1.0
        sim_state = {k[4:]: v for k, v in arrays.items() if k.startswith("sim.")}
        # everything checked on a new simulation before anything of this instance changes
        sim, key = None, None
        if has_sim:
            k = np.array(arrays["fmu.sim_key"], dtype=float)
            if not np.all(np.isfinite(k)) or self._check_parameter(TIME_STEP, k[0]) or \
                    self._check_parameter(RHO_INF, k[1]):
                raise CallRefused("the state's solver settings are not valid")
            key = (float(k[0]), float(k[1]), (float(k[2]), float(k[3]), float(k[4])))
            sim = self.sim
            if sim is None or self.sim_key != key:
                from ..simulation import Simulation

                sim = Simulation(self.scene, bodies=self.config["bodies"], dt=key[0],
                                 rho_inf=key[1], statics=self.statics,
                                 vessel_attitude=key[2])
            before = sim.get_state()
            try:
                sim.set_state(sim_state)
            except ValueError as exc:
                sim.set_state(before)
                raise CallRefused(f"the state does not fit this FMU's solver: "
                                  f"{exc}") from None
        elif sim_state:
            raise CallRefused("the state has solver entries but no solver")
        from ..motion import TopState

        commanded = None
        if float(arrays["fmu.has_commanded"]) == 1.0:
            c = np.array(arrays["fmu.commanded"], dtype=float)
            commanded = TopState(position=c[0:3], R=c[3:12].reshape(3, 3), velocity=c[12:15],
                                 angular_velocity=c[15:18])
        self.mode = int(mode)
        self.start_time = float(arrays["fmu.start_time"])
        self.values = values
        self.counters = [int(x) for x in arrays["fmu.counters"]]
        self.commanded = commanded
        self.sim, self.sim_key = sim, key
        if sim is not None:
            self._apply_current_scale()
        self.fresh = [True, True, True]


__all__ = ["CallRefused", "SlaveCore"]
