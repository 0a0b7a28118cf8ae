"""The FMI 2.0 co-simulation FMU (pipeline_fmu.fmu): build, validation, fmpy runs against
the direct Simulation, FMU state, failures, and the bundled copy of the package.

FMUs are built once per session (session fixtures); the heave comparisons use a copy of
scr_1000m with 50 bodies, the real default scene (100 bodies) is built once for
validation and the timing report.
"""
from __future__ import annotations

import ast
import json
import math
import os
import subprocess
import sys
import textwrap
import time
import xml.etree.ElementTree as ET
import zipfile
from importlib.metadata import version
from pathlib import Path

import numpy as np
import pytest


from fmpy import calloc, extract, free, read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE,  # noqa: E402
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE, fmi2Discard, fmi2Error,
                       fmi2LastSuccessfulTime, fmi2Terminated)
from fmpy.simulation import Input  # noqa: E402
from fmpy.util import read_csv  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from pipeline_fmu.fmu.build import BuildError, BuildInputError, build_fmu, model_identifier, \
    parse_nodes  # noqa: E402
from pipeline_fmu.fmu.model_description import OSP_NAMESPACE, UNITS  # noqa: E402
from pipeline_fmu.fmu import state as state_format  # noqa: E402
from pipeline_fmu.fmu.resources import fmu_guid  # noqa: E402
from pipeline_fmu.fmu.slave import MERGE_FRACTION  # noqa: E402
from pipeline_fmu.fmu.variables import (INPUTS, MAX_SUBSTEPS, MAX_TOP_RATE,  # noqa: E402
                                        MAX_TOP_SPEED, MOTION_INPUTS, NODE_FIELDS)
from pipeline_fmu.motion import TopState, continuous_hold  # noqa: E402
from pipeline_fmu.rotations import euler_zyx  # noqa: E402
from pipeline_fmu.scene import load_scene  # noqa: E402
from pipeline_fmu.simulation import Simulation  # noqa: E402
from pipeline_fmu.statics import solve_statics  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"
HEAVE = ROOT / "examples" / "data" / "heave_2m_10s.csv"
STOP, INTERVAL = 20.0, 0.1
RTOL = 1e-9


# ----------------------------------------------------------------------------------------
# Fixtures and helpers
# ----------------------------------------------------------------------------------------

@pytest.fixture(scope="session")
def build_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("fmus")


def _scene_copy(folder: Path, name: str, bodies: int, extra: str = "") -> Path:
    text = (MODELS / "scr_1000m.toml").read_text(encoding="utf-8")
    text = text.replace('name = "scr_1000m"', f'name = "{name}"')
    text = text.replace("bodies = 100", f"bodies = {bodies}")
    # an internal step of 0.05 s, so that a 0.1 s communication step has substeps
    text = text.replace("time_step = 0.1", "time_step = 0.05")
    path = folder / f"{name}.toml"
    path.write_text(text + extra, encoding="utf-8")
    return path


@pytest.fixture(scope="session")
def small_scene(build_dir):
    """scr_1000m with 50 bodies and an internal step of 0.05 s."""
    return _scene_copy(build_dir, "scr_small", 50)


@pytest.fixture(scope="session")
def small_fmu(small_scene, build_dir):
    return build_fmu(small_scene, build_dir / "scr_small.fmu")


@pytest.fixture(scope="session")
def scr_fmu(build_dir):
    """The real default scene, every node."""
    return build_fmu(MODELS / "scr_1000m.toml", build_dir / "scr_1000m.fmu")


@pytest.fixture(scope="session")
def paper_fmu(build_dir):
    return build_fmu(MODELS / "paper_example.toml", build_dir / "paper_example.fmu",
                     nodes="every:10")


@pytest.fixture(scope="session")
def heave():
    return read_csv(str(HEAVE))


def _vrs(fmu_path) -> dict[str, int]:
    md = read_model_description(str(fmu_path))
    return {v.name: v.valueReference for v in md.modelVariables}


def fmpy_input(table, t: float) -> np.ndarray:
    """The 12 motion inputs fmpy applies at t (its own linear interpolation)."""
    signals = np.stack([table[name] for name in MOTION_INPUTS])
    values, _ = Input.interpolate(time=t, t=table["time"], table=signals)
    return np.asarray(values, dtype=float)


def fmpy_step_starts(stop=STOP, interval=INTERVAL):
    """fmpy's communication points: t_k = k * interval (as it computes them)."""
    times = [0.0]
    n = 0
    while not (times[-1] > stop or math.isclose(times[-1], stop)):
        n += 1
        times.append(n * interval)
    return times


def direct_run(scene_path, table, stop=STOP, interval=INTERVAL, statics=None):
    """The heave run on Simulation directly, with the FMU's effective input: at each
    communication step from t the inputs x, v (fmpy's interpolation at t) are held
    and the top end moves continuously from where the last step left it to x + v h
    (motion.continuous_hold), internal steps of dt (the last one ending at the
    communication point)."""
    scene = load_scene(scene_path)
    sim = Simulation(scene, statics=statics)
    times = fmpy_step_starts(stop, interval)
    tension = [sim.outputs().tension[0]]
    wall = 0.0
    commanded = None
    for t0, t1 in zip(times[:-1], times[1:]):
        u = fmpy_input(table, t0)
        inp = TopState(position=u[0:3], R=euler_zyx(*u[3:6]), velocity=u[6:9],
                       angular_velocity=u[9:12])
        h = t1 - t0
        top = continuous_hold(commanded, inp, h)
        n = max(1, math.ceil(h / sim.dt - MERGE_FRACTION))
        taus = [k * sim.dt for k in range(1, n)] + [h]
        start = time.perf_counter()
        sim.state.t = t0
        prev = 0.0
        for tau in taus:
            sim.step(sim.time, tau - prev, top(tau))
            prev = tau
        commanded = top(h)
        out = sim.outputs()
        wall += time.perf_counter() - start
        tension.append(out.tension[0])
    return np.array(times), np.array(tension), wall, sim


class Slave:
    """An FMU2Slave instance with a logger that keeps the messages."""

    def __init__(self, fmu_path, unzipdir, name="instance"):
        self.md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages: list[tuple[int, str, str]] = []

        def logger(env, instance, status, category, message):
            # the FMU passes no format arguments: the message is the format, '%' doubled
            self.messages.append((int(status), (category or b"").decode(),
                                  (message or b"").decode().replace("%%", "%")))

        # no fmpy.logging.addLoggerProxy: it keeps one logger per process (the last one
        # registered), which would hand this instance's messages to another's list
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=str(unzipdir),
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(callbacks=callbacks, loggingOn=True)

    def init(self, t0=0.0):
        self.fmu.setupExperiment(startTime=t0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        return self

    def set(self, **values):
        names = [n.replace("__", ".") for n in values]
        self.fmu.setReal([self.vr[n] for n in names], [float(v) for v in values.values()])

    def set_inputs(self, u):
        self.fmu.setReal([self.vr[n] for n in MOTION_INPUTS], [float(x) for x in u])

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def refused(slave: Slave, status: int, call, *args, **kwargs) -> list[str]:
    """``call`` must raise FMICallException with ``status``; the messages it logged with
    that status."""
    n = len(slave.messages)
    with pytest.raises(FMICallException) as err:
        call(*args, **kwargs)
    assert err.value.status == status, slave.messages[n:]
    msgs = [m for st, _, m in slave.messages[n:] if st == status]
    assert msgs, slave.messages[n:]
    return msgs


def drive(slave: Slave, table, times):
    """Step a slave through the heave inputs; top tension after each step."""
    out = [slave.get("top_tension")[0]]
    for t0, t1 in zip(times[:-1], times[1:]):
        slave.set_inputs(fmpy_input(table, t0))
        slave.fmu.doStep(t0, t1 - t0)
        out.append(slave.get("top_tension")[0])
    return np.array(out)


@pytest.fixture(scope="session")
def api_run(small_fmu, heave):
    """The heave run through fmpy's Python API (simulate_fmu, structured input)."""
    res = simulate_fmu(str(small_fmu.path), input=heave, output_interval=INTERVAL,
                       stop_time=STOP, output=["top_tension", "solver.substeps"])
    return res


@pytest.fixture(scope="session")
def direct(small_scene, heave):
    return direct_run(small_scene, heave)


def _clean_env():
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env["PYTHONNOUSERSITE"] = "1"
    return env


# ----------------------------------------------------------------------------------------
# Build arguments
# ----------------------------------------------------------------------------------------

def test_parse_nodes():
    assert parse_nodes("all", 4) == (0, 1, 2, 3, 4)
    assert parse_nodes("every:10", 100) == tuple(range(0, 101, 10))
    assert parse_nodes("every:10", 25) == (0, 10, 20, 25)  # the last node always
    assert parse_nodes("20, 0,10,10,-1", 50) == (0, 10, 20, 50)
    for bad in ("every:0", "every:x", "0,a", "0,51", "-52", ""):
        with pytest.raises(BuildInputError):
            parse_nodes(bad, 50)


def test_model_identifier():
    assert model_identifier("scr_1000m") == "PipelineFMU_scr_1000m"
    assert model_identifier("lazy wave-2") == "PipelineFMU_lazy_wave_2"
    assert model_identifier("PipelineFMU_x") == "PipelineFMU_x"
    with pytest.raises(BuildInputError):
        model_identifier(" - ")


# ----------------------------------------------------------------------------------------
# The built files
# ----------------------------------------------------------------------------------------

def test_fmu_contents(small_fmu, small_scene):
    assert small_fmu.model_identifier == "PipelineFMU_scr_small"
    assert small_fmu.osp_path == small_fmu.path.with_name(
        "PipelineFMU_scr_small_OspModelDescription.xml")
    assert small_fmu.osp_path.is_file()
    with zipfile.ZipFile(small_fmu.path) as z:
        names = set(z.namelist())
        req = z.read("resources/requirements.txt").decode()
        config = json.loads(z.read("resources/pipeline_fmu_config.json"))
    ident = small_fmu.model_identifier
    for name in (f"resources/{ident}.py", "resources/slavemodule.txt",
                 f"resources/{small_scene.name}", "resources/pipeline_fmu/__init__.py",
                 "resources/pipeline_fmu/simulation.py", "resources/pipeline_fmu/fmu/slave.py",
                 "resources/pipeline_fmu_statics.npz", f"binaries/linux64/{ident}.so",
                 "resources/pipeline_fmu_native.cfg", "resources/pipeline_fmu/fmu/state.py"):
        assert name in names, name
    # one Linux library: ours (tests/test_fmu_hosts.py checks what it is)
    assert [n for n in names if n.startswith("binaries/linux64/")] == [
        f"binaries/linux64/{ident}.so"]
    # the package without byte code; numba's cache for the bundled sources is added
    assert not [n for n in names if n.endswith((".pyc", ".pyo"))]
    assert [n for n in names if n.endswith(".nbi")]
    assert all("/__pycache__/" in n for n in names if n.endswith((".nbi", ".nbc")))
    # only what the runtime imports (the FMU runs: every test below drives this one)
    assert [line for line in req.splitlines() if not line.startswith("#")] == [
        f"{pkg}>={version(pkg)}" for pkg in ("numba", "numpy", "pythonfmu", "scipy")]
    assert config["n_bodies"] == 50 and config["nodes"] == list(range(51))
    assert (small_fmu.path.stat().st_mode & 0o777) == (0o666 & ~_umask())


def test_fmu_bundles_only_the_runtime(small_fmu):
    """No tuner, study, MoorDyn driver, plotting or command line in the FMU, and no
    bundled source imports matplotlib, tqdm or moordyn (not even inside a function)."""
    with zipfile.ZipFile(small_fmu.path) as z:
        sources = {n: z.read(n).decode() for n in z.namelist()
                   if n.startswith("resources/") and n.endswith(".py")}
    package = {n[len("resources/pipeline_fmu/"):] for n in sources
               if n.startswith("resources/pipeline_fmu/")}
    assert {"scene.py", "simulation.py", "statics.py", "fmu/slave.py", "fmu/variables.py",
            "tmm/riccati.py", "integrators/generalized_alpha.py"} <= package
    for left_out in ("tuning.py", "cli.py", "plotting.py", "peer_moordyn.py", "progress.py",
                     "fmu/build.py", "sweep/study.py", "io/moordyn_deck.py"):
        assert left_out not in package, left_out
    assert not [n for n in package if n.startswith("fmu/templates/")]
    for name, text in sources.items():
        for node in ast.walk(ast.parse(text, name)):
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                mods = [node.module or ""]
            else:
                continue
            for mod in mods:
                assert mod.split(".")[0] not in ("matplotlib", "tqdm", "moordyn"), (name, mod)


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _check_model_description(path, n_bodies, nodes, tensioner, statics, scene):
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path), validate=True)
    cs = md.coSimulation
    assert cs.canHandleVariableCommunicationStepSize and cs.canGetAndSetFMUstate
    assert cs.canSerializeFMUstate and not cs.needsExecutionTool
    # DefaultExperiment stepSize = the scene's internal time step
    expected_dt = load_scene(scene).dynamics.time_step
    assert float(md.defaultExperiment.stepSize) == expected_dt
    assert float(md.defaultExperiment.stopTime) > 0
    assert {u.name for u in md.unitDefinitions} <= set(UNITS)
    by_name = {v.name: v for v in md.modelVariables}
    inputs = INPUTS if tensioner else MOTION_INPUTS
    expected = (list(inputs) + ["solver.time_step", "solver.rho_inf", "current.speed_scale"]
                + [f"top.{c}" for c in ("fx", "fy", "fz", "mx", "my", "mz")]
                + ["top_tension"] + (["top.stroke"] if tensioner else [])
                + ["touchdown.arc_length", "waterline.arc_length", "max_bending_moment"]
                + [f"node[{i}].{f}" for i in nodes for f in NODE_FIELDS]
                + ["solver.newton_iterations", "solver.substeps"])
    assert [v.name for v in md.modelVariables] == expected
    for v in md.modelVariables:
        assert v.description, v.name
        if v.causality == "input":
            assert v.variability == "continuous" and v.start is not None and v.type == "Real"
        elif v.causality == "parameter":
            assert v.initial == "exact" and v.start is not None
        else:
            assert v.causality == "output" and v.initial == "calculated" and v.start is None
    assert by_name["top.x"].unit == "m" and by_name["top.wz"].unit == "rad/s"
    assert by_name["node[0].az"].unit == "m/s2" and by_name["top.mx"].unit == "N.m"
    assert by_name["solver.time_step"].variability == "fixed"
    assert by_name["current.speed_scale"].variability == "tunable"
    assert by_name["solver.substeps"].type == "Integer"
    assert "held" in by_name["top.vx"].description
    inner = [i for i in nodes if 0 < i < n_bodies]
    for i in inner[:1]:
        assert f"below node {i}" in by_name[f"node[{i}].fx"].description
    assert "on the vessel" in by_name["node[0].fx"].description
    # start values: static top pose, zero velocity, static tension
    p0 = statics.positions[0]
    for c, x in zip("xyz", p0):
        assert float(by_name[f"top.{c}"].start) == pytest.approx(x, abs=1e-12)
    for name in INPUTS[3:12]:
        assert float(by_name[name].start) == 0.0
    # a tensioner input only where there is a tensioner (no "missing input" from hosts)
    assert ("tensioner.force" in by_name) == tensioner
    # the GUID is the one the FMU computes from its configuration and scene
    with zipfile.ZipFile(path) as z:
        config_bytes = z.read("resources/pipeline_fmu_config.json")
        scene_bytes = z.read(f"resources/{Path(scene).name}")
    assert md.guid == fmu_guid(config_bytes, scene_bytes)
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert [u.variable for u in md.outputs] == outputs
    assert [u.variable for u in md.initialUnknowns] == outputs
    assert all(u.dependencies == [] for u in md.outputs + md.initialUnknowns)
    assert len(md.modelVariables) == len(expected)


def test_default_scene_validates(scr_fmu):
    scene = load_scene(MODELS / "scr_1000m.toml")
    _check_model_description(scr_fmu.path, 100, list(range(101)), False,
                             solve_statics(scene), MODELS / "scr_1000m.toml")
    assert scr_fmu.model_identifier == "PipelineFMU_scr_1000m"


@pytest.mark.parametrize("name", ["paper_example", "lazy_wave", "jlay_500m",
                                  "splash_zone_hose", "jlay_500m_tower_top"])
def test_shipped_scenes_validate_and_run(name, build_dir, request):
    if name == "paper_example":
        res = request.getfixturevalue("paper_fmu")
    else:
        res = build_fmu(MODELS / f"{name}.toml", build_dir / f"{name}.fmu", nodes="every:10")
    scene = load_scene(MODELS / f"{name}.toml")
    statics = solve_statics(scene)
    n = statics.positions.shape[0] - 1
    nodes = parse_nodes("every:10", n)
    tensioner = scene.top.type == "tensioner"
    _check_model_description(res.path, n, nodes, tensioner, statics,
                             MODELS / f"{name}.toml")
    if tensioner:
        md = read_model_description(str(res.path))
        start = {v.name: float(v.start) for v in md.modelVariables if v.start is not None}
        assert start["tensioner.force"] == scene.top.tension
    # two still steps from the static equilibrium
    s = Slave(res.path, extract(str(res.path)), name).init()
    for k in range(2):
        s.fmu.doStep(0.1 * k, 0.1)
    td = s.get("touchdown.arc_length")[0]
    wl = s.get("waterline.arc_length")[0]
    if statics.waterline_arc_length is None:
        assert wl == -1.0
    elif scene.waves is None:  # calm water: the static waterline, to the first steps
        assert wl == pytest.approx(statics.waterline_arc_length, abs=0.05)
    else:  # at t = 0.2 s the splash-zone wave's crest (eta = 5 m) is at the hang-off
        assert 8.0 < wl < statics.waterline_arc_length
    if scene.environment.seabed is None:
        assert td == -1.0
    else:
        assert td == pytest.approx(statics.touchdown_arc_length, abs=2 * scene.length / n)
    z = s.get(*[f"node[{i}].z" for i in nodes])
    assert np.allclose(z, statics.positions[list(nodes), 2], atol=1e-3 * scene.length)
    if tensioner:
        assert abs(s.get("top.stroke")[0]) < 1e-3
    s.close()


def test_osp_model_description(small_fmu):
    root = ET.parse(small_fmu.osp_path).getroot()
    ns = {"osp": OSP_NAMESPACE}
    assert root.tag == f"{{{OSP_NAMESPACE}}}OspModelDescription" and root.get("version") == "1.0"
    units = {u.get("name") for u in root.find("osp:UnitDefinitions", ns)}
    md = read_model_description(str(small_fmu.path))
    causality = {v.name: v.causality for v in md.modelVariables}
    unit_of = {v.name: v.unit for v in md.modelVariables}
    groups = root.find("osp:VariableGroups", ns)
    # schema order of the group kinds
    assert [g.tag.split("}")[1] for g in groups] == [
        "LinearMechanicalPort", "AngularMechanicalPort", "LinearMechanicalQuasiPort"]
    port = groups.find("osp:LinearMechanicalPort", ns)
    assert port.get("name") == "top"
    force, vel = list(port)
    assert force.tag.endswith("Force") and vel.tag.endswith("LinearVelocity")
    names = [g.get("name") for g in root.iter() if g.get("name") and g.tag.split("}")[1]
             not in ("Unit", "OspModelDescription")]
    assert len(names) == len(set(names))  # group names are unique
    for group, refs, caus in ((force, ["top.fx", "top.fy", "top.fz"], "output"),
                              (vel, ["top.vx", "top.vy", "top.vz"], "input")):
        vars_ = list(group)
        assert [v.get("ref") for v in vars_] == refs
        for v in vars_:
            assert causality[v.get("ref")] == caus
            assert v.get("unit") in units and v.get("unit") == unit_of[v.get("ref")]
    quasi = groups.find("osp:LinearMechanicalQuasiPort", ns)
    assert [v.get("ref") for v in quasi[1]] == ["top.x", "top.y", "top.z"]


# ----------------------------------------------------------------------------------------
# The heave run three ways
# ----------------------------------------------------------------------------------------

def test_heave_cli_api_direct_agree(small_fmu, api_run, direct, tmp_path):
    times, tension, _, _ = direct
    out = tmp_path / "out.csv"
    proc = subprocess.run(
        [sys.executable, "-m", "fmpy.cli", "simulate", str(small_fmu.path),
         "--input-file", str(HEAVE), "--output-interval", str(INTERVAL),
         "--stop-time", str(STOP), "--output-file", str(out), "--debug-logging"],
        cwd=tmp_path, env=_clean_env(), capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    # the CLI process imported the FMU's own copy of pipeline_fmu
    assert "(bundled copy)" in proc.stdout, proc.stdout[-2000:]
    cli = read_csv(str(out))
    assert np.allclose(cli["time"], times, rtol=0, atol=1e-12)
    assert np.allclose(api_run["time"], times, rtol=0, atol=1e-12)
    np.testing.assert_allclose(api_run["top_tension"], tension, rtol=RTOL)
    np.testing.assert_allclose(cli["top_tension"], tension, rtol=RTOL)
    np.testing.assert_allclose(cli["top_tension"], api_run["top_tension"], rtol=RTOL)
    # 0.1 s in two internal steps of 0.05 s (more where Newton halved a step)
    assert min(api_run["solver.substeps"][1:]) == 2
    # the heave does load the riser
    assert np.ptp(tension) > 0.05 * tension[0]


def test_fmu2slave_steps_match_simulate_fmu(small_fmu, api_run, heave):
    s = Slave(small_fmu.path, extract(str(small_fmu.path))).init()
    tension = drive(s, heave, fmpy_step_starts())
    s.close()
    np.testing.assert_allclose(tension, api_run["top_tension"], rtol=1e-12)


def test_variable_step_sizes(small_fmu, small_scene):
    """Steps of 0.03, 0.12 and 0.1 s: internal steps of dt, the last one shorter."""
    s = Slave(small_fmu.path, extract(str(small_fmu.path))).init()
    sim = Simulation(load_scene(small_scene))
    top = TopState(sim.positions[0], np.eye(3), [0.0, 0.0, 0.2], np.zeros(3))
    t = 0.0
    for h, n in ((0.03, 1), (0.12, 3), (0.1, 2), (0.05000001, 1)):
        s.set(top__z=top.position[2], top__vz=0.2)
        s.fmu.doStep(t, h)
        assert s.fmu.getInteger([s.vr["solver.substeps"]])[0] == n
        taus = [0.05 * k for k in range(1, n)] + [h]
        prev = 0.0
        for tau in taus:
            sim.step(sim.time, tau - prev, top.held(tau))
            prev = tau
        t += h
        sim.state.t = t
        top = TopState(top.held(h).position, np.eye(3), [0.0, 0.0, 0.2], np.zeros(3))
        np.testing.assert_allclose(s.get("top_tension", "node[25].z"),
                                   [sim.outputs().tension[0], sim.positions[25, 2]],
                                   rtol=RTOL)
    s.close()


def test_fixed_parameters_only_before_initialization(small_fmu):
    s = Slave(small_fmu.path, extract(str(small_fmu.path)))
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set(solver__time_step=0.025)
    s.fmu.exitInitializationMode()
    s.fmu.doStep(0.0, 0.1)
    assert s.fmu.getInteger([s.vr["solver.substeps"]])[0] >= 4  # 0.1 s in steps of 0.025
    msgs = refused(s, fmi2Error, s.set, solver__time_step=0.05)
    assert any("fixed parameter" in m and "0.05 refused" in m for m in msgs), msgs
    assert s.get("solver.time_step") == [0.025]
    s.close()


# ----------------------------------------------------------------------------------------
# Instances, FMUs side by side, state
# ----------------------------------------------------------------------------------------

def test_two_instances_independent(small_fmu, api_run, heave):
    d = extract(str(small_fmu.path))
    a, b = Slave(small_fmu.path, d, "a").init(), Slave(small_fmu.path, d, "b").init()
    times = fmpy_step_starts()
    ta, tb = [a.get("top_tension")[0]], [b.get("top_tension")[0]]
    still = fmpy_input(heave, 0.0)
    for t0, t1 in zip(times[:-1], times[1:]):
        a.set_inputs(fmpy_input(heave, t0))
        b.set_inputs(still)
        a.fmu.doStep(t0, t1 - t0)
        b.fmu.doStep(t0, t1 - t0)
        ta.append(a.get("top_tension")[0])
        tb.append(b.get("top_tension")[0])
    a.close()
    b.close()
    np.testing.assert_allclose(ta, api_run["top_tension"], rtol=1e-12)
    assert np.ptp(tb) < 1e-4 * tb[0]  # the still one stays at its static tension


def test_two_fmus_of_different_scenes(small_fmu, paper_fmu, api_run, heave):
    assert small_fmu.model_identifier != paper_fmu.model_identifier
    paper_alone = Slave(paper_fmu.path, extract(str(paper_fmu.path))).init()
    times = fmpy_step_starts(2.0)
    ref = []
    for t0, t1 in zip(times[:-1], times[1:]):
        paper_alone.set(top__z=0.01 * (1 - math.cos(t0)), top__vz=0.01 * math.sin(t0))
        paper_alone.fmu.doStep(t0, t1 - t0)
        ref.append(paper_alone.get("node[10].z")[0])
    paper_alone.close()
    s = Slave(small_fmu.path, extract(str(small_fmu.path)), "riser").init()
    p = Slave(paper_fmu.path, extract(str(paper_fmu.path)), "cantilever").init()
    got, tension = [], []
    for t0, t1 in zip(times[:-1], times[1:]):
        s.set_inputs(fmpy_input(heave, t0))
        p.set(top__z=0.01 * (1 - math.cos(t0)), top__vz=0.01 * math.sin(t0))
        s.fmu.doStep(t0, t1 - t0)
        p.fmu.doStep(t0, t1 - t0)
        got.append(p.get("node[10].z")[0])
        tension.append(s.get("top_tension")[0])
    s.close()
    p.close()
    np.testing.assert_allclose(got, ref, rtol=1e-12)
    np.testing.assert_allclose(tension, api_run["top_tension"][1:len(times)], rtol=1e-12)


OUTPUTS = ("top_tension", "top.fx", "top.mz", "node[25].x", "node[25].vz", "node[25].az",
           "node[25].fx", "node[40].bending_moment", "touchdown.arc_length",
           "max_bending_moment")


def test_state_get_set_and_serialize(small_fmu, heave):
    """getFMUstate at t1 = 1.6 s, run on, setFMUstate: the outputs are again those read at
    t1 (not those at the end of the run) and the run repeats bit for bit; the same
    through a serialized state, into this instance and into a fresh one."""
    d = extract(str(small_fmu.path))
    s = Slave(small_fmu.path, d).init()
    times = fmpy_step_starts(3.0)
    for t0, t1 in zip(times[:16], times[1:17]):  # to t1 = 1.6 s
        s.set_inputs(fmpy_input(heave, t0))
        s.fmu.doStep(t0, t1 - t0)
    t1 = times[16]
    counters = [s.vr["solver.newton_iterations"], s.vr["solver.substeps"]]
    at_save = s.get(*OUTPUTS)
    counters_at_save = s.fmu.getInteger(counters)
    state = s.fmu.getFMUstate()
    blob = s.fmu.serializeFMUstate(state)

    def run_on(slave):
        out = []
        for t0, t2 in zip(times[16:], times[17:]):
            slave.set_inputs(fmpy_input(heave, t0))
            slave.fmu.doStep(t0, t2 - t0)
            out.append(slave.get(*OUTPUTS))
        its = slave.fmu.getInteger([slave.vr["solver.newton_iterations"]])
        return np.array(out), its

    first, its1 = run_on(s)
    assert first[-1][0] != at_save[0] and first[-1][3] != at_save[3]  # the run moved on
    s.fmu.setFMUstate(state)
    assert s.get(*OUTPUTS) == at_save
    assert s.fmu.getInteger(counters) == counters_at_save
    again, its2 = run_on(s)
    np.testing.assert_array_equal(again, first)
    assert its1 == its2
    # serialized state into the same instance and into a fresh one
    restored = s.fmu.deSerializeFMUstate(blob)
    s.fmu.setFMUstate(restored)
    assert s.get(*OUTPUTS) == at_save
    np.testing.assert_array_equal(run_on(s)[0], first)
    s.fmu.freeFMUstate(state)
    s.fmu.freeFMUstate(restored)
    s.close()
    fresh = Slave(small_fmu.path, d, "fresh").init()
    st = fresh.fmu.deSerializeFMUstate(blob)
    fresh.fmu.setFMUstate(st)
    assert fresh.get(*OUTPUTS) == at_save
    # the fresh instance is at t1: a step from 0 is refused, one from t1 runs
    msgs = refused(fresh, fmi2Discard, fresh.fmu.doStep, 0.0, 0.1)
    assert any(f"but the FMU is at t = {t1!r} s" in m for m in msgs), msgs
    np.testing.assert_array_equal(run_on(fresh)[0], first)
    fresh.fmu.freeFMUstate(st)
    fresh.close()


# case -> (what the host does before doStep(start, h) at t0 with the heave input u,
#          a fragment of the discard message)
DISCARDS = {
    "nan": (lambda s, u: s.set(top__vz=math.nan), "top.vz = nan"),
    "inf": (lambda s, u: s.set(top__pitch=math.inf), "top.pitch = inf"),
    "below_seabed": (lambda s, u: s.set(top__z=-1000.5), "below the seabed"),
    "time": (lambda s, u: {"start": 0.5}, "but the FMU is at"),
    "h_zero": (lambda s, u: {"h": 0.0}, "positive finite size"),
    "h_negative": (lambda s, u: {"h": -0.1}, "positive finite size"),
    "h_nan": (lambda s, u: {"h": math.nan}, "positive finite size"),
    "h_inf": (lambda s, u: {"h": math.inf}, "positive finite size"),
    "h_1e7": (lambda s, u: {"h": 1e7}, f"more than the {MAX_SUBSTEPS} allowed per doStep"),
    "h_1e300": (lambda s, u: {"h": 1e300}, f"more than the {MAX_SUBSTEPS} allowed"),
    "roll_1e300": (lambda s, u: s.set(top__roll=1e300), "implausible input at t = "),
    "speed": (lambda s, u: s.set(top__vx=1.25 * MAX_TOP_SPEED), "|top.v| = 25"),
    "rate": (lambda s, u: s.set(top__wz=1.5 * MAX_TOP_RATE), "|top.w| = 3 rad/s"),
    "jump_150m": (lambda s, u: s.set(top__x=u[0] + 150.0), "the top end would move 1"),
    "turn": (lambda s, u: s.set(top__yaw=u[5] + 0.5), "the vessel attitude would turn"),
    # with solver.time_step = 10 s (set at initialization): 150 m in one 10 s step
    "solver": (lambda s, u: s.set(top__vx=15.0) or {"h": 10.0}, "solver failed"),
}


@pytest.mark.parametrize("case", list(DISCARDS))
def test_discard_logs_and_recovers(case, request, heave):
    """Each way a doStep is discarded: the reason in the log (status discard), at once
    (before any internal step: the substep counter is that of the step before), the FMU
    rolled back to t0 (the same outputs), and it steps on from t0, reproducibly."""
    fmu = request.getfixturevalue("small_fmu")
    s = Slave(fmu.path, extract(str(fmu.path)))
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    if case == "solver":
        s.set(solver__time_step=10.0)
    s.fmu.exitInitializationMode()
    outputs = ("top_tension", "top.fx", "top.mz", "node[10].x", "node[10].vz",
               "touchdown.arc_length", "max_bending_moment")
    times = fmpy_step_starts(1.0)
    warm = 0 if case == "solver" else 5  # the solver case fails its first step, from rest
    for t0, t1 in zip(times[:warm], times[1:warm + 1]):
        s.set_inputs(fmpy_input(heave, t0))
        s.fmu.doStep(t0, t1 - t0)
    t0, t1 = times[warm], times[warm + 1]
    good = s.fmu.getFMUstate()
    before = s.get(*outputs)
    substeps = s.fmu.getInteger([s.vr["solver.substeps"]])
    u = fmpy_input(heave, t0)
    s.set_inputs(u)
    action, expect = DISCARDS[case]
    step = action(s, u) or {}
    start, h = t0 + step.get("start", 0.0), step.get("h", t1 - t0)
    msgs = refused(s, fmi2Discard, s.fmu.doStep, start, h)
    assert any(expect in m for m in msgs), msgs
    if case == "solver":
        assert any("smaller communication step" in m for m in msgs), msgs
    else:
        assert s.fmu.getInteger([s.vr["solver.substeps"]]) == substeps
    # fmi2Terminated after a discard (a host without rollback stops), the time stays t0
    assert s.fmu.getBooleanStatus(fmi2Terminated) is True
    if case != "time":  # (a doStep from the wrong time: the binary reports that time)
        assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == t0
    # rolled back: the outputs are those of t0, and the instance still steps, from t0
    assert s.get(*outputs) == before
    s.set_inputs(u)
    s.fmu.doStep(t0, t1 - t0)
    assert s.fmu.getBooleanStatus(fmi2Terminated) is False
    after = s.get(*outputs)
    s.fmu.setFMUstate(good)
    s.set_inputs(u)
    s.fmu.doStep(t0, t1 - t0)
    assert s.get(*outputs) == after
    s.fmu.freeFMUstate(good)
    s.close()


# ----------------------------------------------------------------------------------------
# The FMI contract: refused calls are fmi2Error, logged, and change nothing
# ----------------------------------------------------------------------------------------

def _goto(s: Slave, mode: str) -> None:
    """Bring a fresh slave into ``mode``: instantiated, setup, init, stepping (one step of
    0.1 s from rest), terminated."""
    if mode == "instantiated":
        return
    s.fmu.setupExperiment(startTime=0.0)
    if mode == "setup":
        return
    s.fmu.enterInitializationMode()
    if mode == "init":
        return
    s.fmu.exitInitializationMode()
    s.fmu.doStep(0.0, 0.1)
    if mode == "terminated":
        s.fmu.terminate()


# case -> (mode to start from, the call, what the message says)
OUT_OF_ORDER = {
    "doStep before setupExperiment": ("instantiated", lambda s: s.fmu.doStep(0.0, 0.1),
                                      "is instantiated"),
    "doStep after setupExperiment": ("setup", lambda s: s.fmu.doStep(0.0, 0.1),
                                     "is instantiated"),
    "doStep in initialization mode": ("init", lambda s: s.fmu.doStep(0.0, 0.1),
                                      "is in initialization mode"),
    "doStep after terminate": ("terminated", lambda s: s.fmu.doStep(0.1, 0.1),
                               "is terminated"),
    "exitInitializationMode before enter": ("setup",
                                            lambda s: s.fmu.exitInitializationMode(),
                                            "only initialization mode"),
    "enterInitializationMode twice": ("init", lambda s: s.fmu.enterInitializationMode(),
                                      "is in initialization mode"),
    "setupExperiment while stepping": ("stepping",
                                       lambda s: s.fmu.setupExperiment(startTime=0.0),
                                       "is stepping"),
    "enterInitializationMode while stepping": ("stepping",
                                               lambda s: s.fmu.enterInitializationMode(),
                                               "is stepping"),
    "exitInitializationMode while stepping": ("stepping",
                                              lambda s: s.fmu.exitInitializationMode(),
                                              "is stepping"),
    "terminate before initialization": ("setup", lambda s: s.fmu.terminate(),
                                        "is instantiated"),
    "terminate twice": ("terminated", lambda s: s.fmu.terminate(), "is terminated"),
    "setReal after terminate": ("terminated", lambda s: s.set(top__vz=0.1),
                                "the FMU is terminated"),
}


@pytest.mark.parametrize("case", list(OUT_OF_ORDER))
def test_calls_out_of_order_are_refused(case, paper_fmu):
    """The FMI 2.0 co-simulation state machine: a call out of order is fmi2Error with a
    message and changes nothing (a stepping FMU stays at its time and steps on; one that
    was not initialized can still be initialized and stepped)."""
    mode, call, expect = OUT_OF_ORDER[case]
    s = Slave(paper_fmu.path, extract(str(paper_fmu.path)))
    _goto(s, mode)
    msgs = refused(s, fmi2Error, call, s)
    assert any(expect in m for m in msgs), msgs
    if mode == "stepping":
        # still at t = 0.1 s (a second setupExperiment did not reset the time)
        assert any("the FMU is at t = 0.1 s" in m for m in msgs), msgs
        s.fmu.doStep(0.1, 0.1)
    elif mode in ("instantiated", "setup", "init"):
        _rest = {"instantiated": ["setup", "enter"], "setup": ["enter"], "init": []}[mode]
        for step in _rest:
            (s.fmu.setupExperiment if step == "setup" else s.fmu.enterInitializationMode)()
        s.fmu.exitInitializationMode()
        s.fmu.doStep(0.0, 0.1)
    assert all(map(math.isfinite, s.get("node[10].z", "top_tension")))
    if mode == "terminated":
        s.fmu.freeInstance()
    else:
        s.close()


def test_reset_starts_over(paper_fmu):
    """fmi2Reset is the way back to t = 0: after it the FMU initializes and steps from 0
    as a new instance does (what a second setupExperiment is refused for)."""
    s = Slave(paper_fmu.path, extract(str(paper_fmu.path))).init()
    s.set(top__vz=0.01)
    s.fmu.doStep(0.0, 0.1)
    first = s.get("node[10].z")
    s.fmu.doStep(0.1, 0.1)
    s.fmu.reset()
    s.init()
    s.set(top__vz=0.01)
    s.fmu.doStep(0.0, 0.1)
    assert s.get("node[10].z") == first
    s.close()


# parameter -> value -> fragment of the message
BAD_PARAMETERS = [
    ("current.speed_scale", math.nan, "must be finite"),
    ("current.speed_scale", math.inf, "must be finite"),
    ("current.speed_scale", -math.inf, "must be finite"),
    ("current.speed_scale", 11.0, "|scale| <= 10"),
    ("solver.time_step", 1e-9, "must lie in [1e-05, 10] s"),
    ("solver.time_step", 0.0, "must lie in [1e-05, 10] s"),
    ("solver.time_step", -0.05, "must lie in [1e-05, 10] s"),
    ("solver.time_step", math.nan, "must lie in [1e-05, 10] s"),
    ("solver.time_step", 1e3, "must lie in [1e-05, 10] s"),
    ("solver.rho_inf", 2.0, "must lie in [0, 1]"),
    ("solver.rho_inf", -0.1, "must lie in [0, 1]"),
    ("solver.rho_inf", math.nan, "must lie in [0, 1]"),
]


@pytest.mark.parametrize("name, value, expect", BAD_PARAMETERS,
                         ids=[f"{n}={v}" for n, v, _ in BAD_PARAMETERS])
def test_bad_parameters_refused_at_initialization(name, value, expect, paper_fmu):
    """A bad parameter value is refused when set (fmi2Error, the message names it and the
    bound, the value stays); exitInitializationMode then runs with the valid value."""
    s = Slave(paper_fmu.path, extract(str(paper_fmu.path)))
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    old = s.get(name)
    msgs = refused(s, fmi2Error, s.set, **{name.replace(".", "__"): value})
    assert any(name in m and expect in m and "refused" in m for m in msgs), msgs
    assert s.get(name) == old
    s.fmu.exitInitializationMode()
    s.fmu.doStep(0.0, 0.1)
    assert math.isfinite(s.get("top_tension")[0])
    s.close()


def _another_fmus_state(fmu):
    other = Slave(fmu.path, extract(str(fmu.path)), "other").init()
    return other, other.fmu.getFMUstate()


# case -> a call that must be refused with fmi2Error, and a fragment of its message
ARGUMENT_ERRORS = {
    "getReal unknown 99999": (lambda s, o: s.fmu.getReal([99999]),
                              "unknown value reference 99999"),
    "getReal unknown 2^32-1": (lambda s, o: s.fmu.getReal([2**32 - 1]),
                               "unknown value reference 4294967295"),
    "getReal mixed good and unknown": (lambda s, o: s.fmu.getReal([s.vr["top_tension"],
                                                                   99999]),
                                       "unknown value reference 99999"),
    "setReal unknown": (lambda s, o: s.fmu.setReal([99999], [1.0]),
                        "unknown value reference 99999"),
    "setReal on an output": (lambda s, o: s.fmu.setReal([s.vr["top_tension"]], [1.0]),
                             "top_tension (value reference"),
    "getReal on an Integer": (lambda s, o: s.fmu.getReal([s.vr["solver.substeps"]]),
                              "is an Integer: use fmi2GetInteger"),
    "getInteger on a Real": (lambda s, o: s.fmu.getInteger([s.vr["top_tension"]]),
                             "is a Real: use fmi2GetReal"),
    "setInteger": (lambda s, o: s.fmu.setInteger([s.vr["solver.substeps"]], [3]),
                   "no Integer variable that can be set"),
    "getBoolean": (lambda s, o: s.fmu.getBoolean([0]), "no Boolean variables"),
    "getString": (lambda s, o: s.fmu.getString([0]), "no String variables"),
    "setFMUstate of another scene's FMU": (lambda s, o: s.fmu.setFMUstate(o[1]),
                                           "saved by another FMU"),
}


def test_argument_errors_are_errors_and_the_instance_stays_usable(small_fmu, paper_fmu,
                                                                   heave):
    """Each bad call twice, with a doStep and a setFMUstate between the rounds: fmi2Error
    with the reason every time (never fatal, no crash), and the run is bit for bit the
    run without them."""
    d = extract(str(small_fmu.path))
    ref = Slave(small_fmu.path, d, "reference").init()
    s = Slave(small_fmu.path, d, "probed").init()
    other = _another_fmus_state(paper_fmu)
    times = fmpy_step_starts(0.6)
    expected = drive(ref, heave, times)
    got = [s.get("top_tension")[0]]
    for k, (t0, t1) in enumerate(zip(times[:-1], times[1:])):
        if k in (1, 3):
            for case, (call, expect) in ARGUMENT_ERRORS.items():
                msgs = refused(s, fmi2Error, call, s, other)
                assert any(expect in m for m in msgs), (case, msgs)
            state = s.fmu.getFMUstate()
            s.fmu.setFMUstate(state)
            s.fmu.freeFMUstate(state)
        s.set_inputs(fmpy_input(heave, t0))
        s.fmu.doStep(t0, t1 - t0)
        got.append(s.get("top_tension")[0])
    np.testing.assert_array_equal(got, expected)
    assert not [m for st, _, m in s.messages if st == 4]  # nothing fatal
    other[0].close()
    ref.close()
    s.close()


def _crafted_pickle(marker: Path) -> bytes:
    import pickle

    class Evil:
        def __reduce__(self):
            return (os.system, (f"touch {marker}",))
    return pickle.dumps(Evil())


def _with_header(body: bytes, good: bytes) -> bytes:
    """``body`` behind a header that passes every check (magic, version, sizes, CRC, and
    the GUID and scene digest of ``good``, a state of this FMU): the manifest reader must
    refuse it."""
    import struct
    import zlib

    total = state_format.HEADER_SIZE + len(body)
    head = struct.pack("<8sIIQII40s32s24s", state_format.MAGIC, state_format.FORMAT_VERSION,
                       state_format.HEADER_SIZE, total, zlib.crc32(body), len(body),
                       good[32:72], good[72:104], b"\0" * 24)
    return head + body


def _other_scene_digest(blob: bytes) -> bytes:
    """``blob`` (a state of this FMU) with another scene's digest in its header (the CRC
    covers the body only, so the header is otherwise valid)."""
    b = bytearray(blob)
    b[72:104] = bytes(32)
    return bytes(b)


def _foreign_version(blob: bytes) -> bytes:
    b = bytearray(blob)
    b[8:12] = (state_format.FORMAT_VERSION + 1).to_bytes(4, "little")
    return bytes(b)


def _flipped(blob: bytes) -> bytes:
    b = bytearray(blob)
    b[-3] ^= 0x55
    return bytes(b)


# case -> (make the bytes from (good blob, another scene's blob, marker), fragment of
#          the error)
BAD_BLOBS = {
    "random bytes": (lambda g, o, m: np.random.default_rng(5).bytes(4096),
                     "not a pipeline_fmu state"),
    "empty": (lambda g, o, m: b"", "empty"),
    "truncated": (lambda g, o, m: g[:len(g) // 2], "truncated"),
    "header only": (lambda g, o, m: g[:state_format.HEADER_SIZE], "truncated"),
    "oversized": (lambda g, o, m: g + b"\0" * 64, "oversized"),
    "foreign version": (lambda g, o, m: _foreign_version(g), "format version 2"),
    "one byte flipped": (lambda g, o, m: _flipped(g), "checksum mismatch"),
    "another scene's state": (lambda g, o, m: o, "saved by another FMU"),
    "this GUID, another scene digest": (lambda g, o, m: _other_scene_digest(g),
                                        "saved for another scene"),
    "crafted pickle": (lambda g, o, m: _crafted_pickle(m), "shorter than the"),
    "pickle behind a valid header": (lambda g, o, m: _with_header(_crafted_pickle(m), g),
                                     "not valid"),
}


@pytest.mark.parametrize("case", list(BAD_BLOBS))
def test_serialized_states_that_are_not_ours_are_refused(case, small_fmu, paper_fmu,
                                                         tmp_path):
    """deSerializeFMUstate refuses with fmi2Error and the reason (the slave's
    _fmu_state_from_bytes checks the header, GUID and scene digest included, before it
    reads any array); no byte runs as code; the instance steps on as before."""
    d = extract(str(small_fmu.path))
    s = Slave(small_fmu.path, d).init()
    other, other_state = _another_fmus_state(paper_fmu)
    good = s.fmu.serializeFMUstate(s.fmu.getFMUstate())
    other_blob = other.fmu.serializeFMUstate(other_state)
    marker = tmp_path / "ran"
    make, expect = BAD_BLOBS[case]
    data = make(bytes(good), bytes(other_blob), marker)
    msgs = refused(s, fmi2Error, s.fmu.deSerializeFMUstate, data)
    assert any("fmi2DeSerializeFMUstate: StateFormatError: " in m and expect in m
               for m in msgs), msgs
    assert not marker.exists()
    s.fmu.doStep(0.0, 0.1)
    assert math.isfinite(s.get("top_tension")[0])
    other.close()
    s.close()


def _tampered(blob: bytes, edit) -> bytes:
    """``blob`` with its body changed by ``edit`` (bytearray -> None) and the header's
    sizes and CRC made consistent again."""
    import zlib

    b = bytearray(blob)
    body = bytearray(b[state_format.HEADER_SIZE:])
    mlen = int.from_bytes(b[28:32], "little")
    manifest = bytearray(body[:mlen])
    rest = bytearray(body[mlen:])
    manifest, rest = edit(manifest, rest)
    body = bytes(manifest) + bytes(rest)
    b = b[:state_format.HEADER_SIZE] + body
    b[16:24] = len(b).to_bytes(8, "little")
    b[24:28] = (zlib.crc32(body) & 0xFFFFFFFF).to_bytes(4, "little")
    b[28:32] = len(manifest).to_bytes(4, "little")
    return bytes(b)


def _manifest(edit):
    def apply(manifest, rest):
        data = json.loads(bytes(manifest))
        edit(data)
        return bytearray(json.dumps(data).encode()), rest
    return apply


_GOOD = {"a": np.arange(6.0).reshape(2, 3), "n": np.array([1, 2], dtype=np.int64),
         "t": np.array(1.5)}

# case -> (tamper the blob of _GOOD, fragment of the StateFormatError)
BAD_BODIES = {
    "manifest not JSON": (lambda m, r: (bytearray(b"{" * len(m)), r), "not valid"),
    "object dtype": (_manifest(lambda d: d["arrays"][0].__setitem__(1, "|O")), "bad manifest"),
    "negative shape": (_manifest(lambda d: d["arrays"][0].__setitem__(2, [-2, 3])),
                       "bad manifest"),
    "huge shape": (_manifest(lambda d: d["arrays"][0].__setitem__(2, [2**30, 2**30])),
                   "runs past the end"),
    "shape too large for the body": (_manifest(lambda d: d["arrays"][0].__setitem__(
        2, [200, 3])), "runs past the end"),
    "name twice": (_manifest(lambda d: d["arrays"].append(d["arrays"][0])), "twice"),
    "bytes after the last array": (lambda m, r: (m, r + b"\0" * 8), "after the last array"),
    "not a list": (_manifest(lambda d: d.__setitem__("arrays", {"a": 1})), "not valid"),
}


@pytest.mark.parametrize("case", list(BAD_BODIES))
def test_state_reader_refuses_malformed_bodies(case):
    """pipeline_fmu.fmu.state.decode (the Python side, behind a valid header and CRC)."""
    blob = state_format.encode(_GOOD, "guid", b"\1" * 32)
    back = state_format.decode(blob)
    assert back.guid == "guid" and back.scene_digest == b"\1" * 32
    for k, v in _GOOD.items():
        assert back.arrays[k].dtype == v.dtype and back.arrays[k].shape == v.shape
        np.testing.assert_array_equal(back.arrays[k], v)
    assert state_format.decode(blob, guid="guid", scene_digest=b"\1" * 32).guid == "guid"
    with pytest.raises(state_format.StateFormatError, match="saved by another FMU"):
        state_format.decode(blob, guid="other")
    with pytest.raises(state_format.StateFormatError, match="saved for another scene"):
        state_format.decode(blob, scene_digest=b"\2" * 32)
    edit, expect = BAD_BODIES[case]
    with pytest.raises(state_format.StateFormatError, match=None) as err:
        state_format.decode(_tampered(blob, edit))
    assert expect in str(err.value), str(err.value)


QUIET_SCRIPT = r"""
import json, sys
from fmpy import simulate_fmu
import numpy as np
names = ["top.x", "top.y", "top.z", "top.roll", "top.pitch", "top.yaw", "top.vx", "top.vy",
         "top.vz", "top.wx", "top.wy", "top.wz"]
sig = np.zeros(3, dtype=[("time", float)] + [(n, float) for n in names])
sig["time"] = [0.0, 0.2, 0.4]
sig["top.wx"] = 1e-3  # out of the plane: the 3-D path
log = []
res = simulate_fmu(sys.argv[1], input=sig, stop_time=0.4, output_interval=0.1,
                   output=["top_tension"], debug_logging=True,
                   logger=lambda *a: log.append(a[4].decode()))
sys.__stdout__.write(json.dumps({"rows": len(res), "log": log}) + "\n")
"""


def test_the_fmu_prints_nothing_on_the_host_console(small_fmu, tmp_path):
    """With NUMBA_DEBUG_CACHE=1 numba prints a line for every cache file it loads, inside
    the FMU's calls: the host's stdout and stderr stay empty, the lines arrive through the
    FMI logger."""
    script = tmp_path / "quiet.py"
    script.write_text(QUIET_SCRIPT, encoding="utf-8")
    env = _clean_env()
    env["NUMBA_DEBUG_CACHE"] = "1"
    proc = subprocess.run([sys.executable, str(script), str(small_fmu.path)], cwd=tmp_path,
                          env=env, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1, proc.stdout[-3000:]
    assert proc.stderr == "", proc.stderr[-3000:]
    report = json.loads(lines[0])
    assert report["rows"] == 5
    assert any("(captured output): [cache]" in m for m in report["log"])


@pytest.fixture(scope="session")
def jlay_small(build_dir):
    """The J-lay scene (tensioner top: its axis turns with the vessel) with 20 bodies."""
    text = (MODELS / "jlay_500m.toml").read_text(encoding="utf-8")
    text = text.replace("max_body_length = 5.0", "bodies = 20")
    text = text.replace('name = "jlay_500m"', 'name = "jlay_small"')
    path = build_dir / "jlay_small.toml"
    path.write_text(text, encoding="utf-8")
    return path, build_fmu(path, build_dir / "jlay_small.fmu", nodes="0,10,20")


def _attitude_table(stop: float, top) -> np.ndarray:
    """A vessel pitching, rolling and yawing (and heaving) about the top end's static
    position, sampled every 0.05 s, with consistent velocities."""
    from pipeline_fmu.motion import angular_velocity_from_euler_rates

    t = np.arange(0.0, stop + 1e-9, 0.05)
    amp = np.array([0.03, 0.05, 0.02])  # roll, pitch, yaw [rad]
    om = 2 * np.pi / np.array([7.0, 9.0, 13.0])
    att = amp * np.sin(om * t[:, None])
    rates = amp * om * np.cos(om * t[:, None])
    w = angular_velocity_from_euler_rates(att, rates)
    z = 0.4 * np.sin(2 * np.pi * t / 8.0)
    vz = 0.4 * 2 * np.pi / 8.0 * np.cos(2 * np.pi * t / 8.0)
    table = np.zeros(len(t), dtype=[("time", float)] + [(n, float) for n in MOTION_INPUTS])
    table["time"] = t
    table["top.x"], table["top.y"], table["top.z"] = top[0], top[1], top[2] + z
    table["top.roll"], table["top.pitch"], table["top.yaw"] = att.T
    table["top.vz"] = vz
    table["top.wx"], table["top.wy"], table["top.wz"] = w.T
    return table


def test_rotational_inputs_match_the_direct_simulation(jlay_small):
    """roll, pitch and yaw through the FMU against a direct Simulation with the same hold:
    the tensioner axis turns with the vessel, so the stroke, the top force and the
    out-of-plane motion all depend on the attitude."""
    scene_path, fmu = jlay_small
    statics = solve_statics(load_scene(scene_path))
    table = _attitude_table(2.0, statics.positions[0])
    times, tension, _, sim = direct_run(scene_path, table, stop=2.0, statics=statics)
    s = Slave(fmu.path, extract(str(fmu.path))).init()
    got = drive(s, table, times)
    np.testing.assert_allclose(got, tension, rtol=RTOL)
    names = ("top.stroke", "top.fx", "top.fy", "top.fz", "node[10].y", "node[20].fy")
    want = [sim.stroke, *sim.top_force[:3], sim.positions[10, 1],
            sim.outputs().interface_force[20, 1]]
    np.testing.assert_allclose(s.get(*names), want, rtol=RTOL, atol=1e-9)
    assert abs(s.get("node[10].y")[0]) > 1e-4  # the roll did move the line out of plane
    s.close()


def test_fmpys_default_logger_still_works_after_a_test_slave_is_gone(small_fmu, capfd):
    """The segfault of main's full run in tests/test_vessel_fmu.py (gdb: ctypes'
    closure_fcn with userdata 0x100, called by fmpy's native logMessage proxy, called by
    emit() in fmi2_python.c for the vessel's "past the end of the motion table" error):
    this file's Slave helper registered each instance's logger with
    fmpy.logging.addLoggerProxy, which keeps ONE process-wide Python callback behind
    fmpy's default logger. Once that instance was garbage-collected the callback was
    freed memory, and the next FMU message logged through fmpy's defaults (simulate_fmu
    without logger=) crashed the process. Here: a Slave made, closed and collected, then a
    discarded step through simulate_fmu's default logger (with the helper of before, this
    test segfaults); the discard also ends the run at once (fmi2Terminated)."""
    import gc

    s = Slave(small_fmu.path, extract(str(small_fmu.path))).init()
    s.close()
    del s
    gc.collect()
    res = simulate_fmu(str(small_fmu.path), stop_time=2e7, step_size=1e7,
                       output_interval=1e7, output=["top_tension"])
    assert res["time"][-1] == 0.0  # the step from 0 was discarded; fmpy stopped there
    out = capfd.readouterr().out
    assert f"more than the {MAX_SUBSTEPS} allowed per doStep" in out, out[-2000:]


def test_a_step_past_the_wall_time_limit_is_discarded(small_fmu, monkeypatch):
    """The limit on the wall time of one doStep (MAX_CALL_SECONDS, set to 0 here: the
    FMU in this process runs the imported pipeline_fmu): a 0.1 s step of two internal
    steps stops after the first, rolls back and says why."""
    import pipeline_fmu.fmu.slave as slave_module

    s = Slave(small_fmu.path, extract(str(small_fmu.path))).init()
    before = s.get("top_tension", "node[25].z")
    monkeypatch.setattr(slave_module, "MAX_CALL_SECONDS", 0.0)
    s.set(top__vz=0.1)
    msgs = refused(s, fmi2Discard, s.fmu.doStep, 0.0, 0.1)
    assert any("still running after 0 s of wall time" in m for m in msgs), msgs
    assert s.get("top_tension", "node[25].z") == before
    monkeypatch.setattr(slave_module, "MAX_CALL_SECONDS", 60.0)
    s.fmu.doStep(0.0, 0.1)
    assert s.fmu.getInteger([s.vr["solver.substeps"]]) == [2]
    s.close()


def test_current_speed_scale(build_dir):
    """current.speed_scale multiplies the scene's current from the next step; the start
    state stays the static equilibrium with the scene's current."""
    current = textwrap.dedent("""
        [[environment.current]]
        depth = 0.0
        velocity = [0.6, 0.0, 0.0]

        [[environment.current]]
        depth = 1000.0
        velocity = [0.1, 0.0, 0.0]
        """)
    text = (MODELS / "scr_1000m.toml").read_text(encoding="utf-8")
    text = text.replace('name = "scr_1000m"', 'name = "scr_current"')
    text = text.replace("bodies = 100", "bodies = 20")
    text = text.replace("time_step = 0.1", "time_step = 0.05")
    text = text.replace("[environment.seabed]", current + "\n[environment.seabed]")
    path = build_dir / "scr_current.toml"
    path.write_text(text, encoding="utf-8")
    res = build_fmu(path, build_dir / "scr_current.fmu", nodes="0,10,20")
    md = read_model_description(str(res.path))
    assert "no effect" not in {v.name: v for v in md.modelVariables}[
        "current.speed_scale"].description
    scene = load_scene(path)
    statics = solve_statics(scene)
    doubled = load_scene(path.with_name("scr_current.toml"))
    import dataclasses
    env = doubled.environment
    doubled = dataclasses.replace(doubled, environment=dataclasses.replace(
        env, current_velocities=tuple(tuple(2 * c for c in v)
                                      for v in env.current_velocities)))
    for scale, ref_scene in ((1.0, scene), (2.0, doubled)):
        s = Slave(res.path, extract(str(res.path))).init()
        s.set(current__speed_scale=scale)
        sim = Simulation(ref_scene, statics=statics)
        top = TopState(sim.positions[0], np.eye(3), np.zeros(3), np.zeros(3))
        for k in range(5):
            s.fmu.doStep(0.1 * k, 0.1)
            for tau in (0.05, 0.1):
                sim.step(sim.time, 0.05, top.held(tau))
            sim.state.t = 0.1 * (k + 1)
        np.testing.assert_allclose(s.get("node[10].x", "top_tension"),
                                   [sim.positions[10, 0], sim.outputs().tension[0]],
                                   rtol=RTOL)
        s.close()


# ----------------------------------------------------------------------------------------
# Build failures
# ----------------------------------------------------------------------------------------

def _build_cli(*args, cwd=None):
    return subprocess.run([sys.executable, str(ROOT / "build_fmu.py"), *map(str, args)],
                          capture_output=True, text=True, cwd=cwd or ROOT, timeout=900)


def test_bad_scene_exit_2_no_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[scene]\nname = "bad"\nbogus = 1\n', encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    proc = _build_cli(bad, "-o", out / "bad.fmu")
    assert proc.returncode == 2
    assert "scene.bogus" in proc.stderr and "unknown key" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert list(out.iterdir()) == []
    # the same through pipeline-fmu build
    from pipeline_fmu.cli import main
    assert main(["build", str(bad), "-o", str(out / "bad.fmu")]) == 2
    assert main(["build", str(MODELS / "scr_1000m.toml"), "-o", str(out / "x.fmu"),
                 "--nodes", "0,500"]) == 2
    assert main(["build", str(MODELS / "scr_1000m.toml"), "-o", str(out / "x.zip")]) == 2
    assert list(out.iterdir()) == []


def test_statics_failure_exit_1_no_files(tmp_path):
    text = (MODELS / "scr_1000m.toml").read_text(encoding="utf-8")
    text = text.replace("increments = 1", "increments = 1\nmax_iterations = 1\ncutbacks = 0")
    scene = tmp_path / "stiff.toml"
    scene.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    proc = _build_cli(scene, "-o", out / "stiff.fmu")
    assert proc.returncode == 1
    assert "statics did not converge" in proc.stderr
    assert not out.exists() or list(out.iterdir()) == []


def test_failure_after_staging_leaves_nothing(tmp_path, small_scene, monkeypatch):
    """A failure in the last stage (validation) leaves no FMU and no temporary file."""
    def fail(path):
        return ["injected problem"]
    import fmpy.validation
    monkeypatch.setattr(fmpy.validation, "validate_fmu", fail)
    with pytest.raises(BuildError, match="injected problem"):
        build_fmu(small_scene, tmp_path / "x.fmu", nodes="0")
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------------------
# The FMU runs on its bundled copy of pipeline_fmu
# ----------------------------------------------------------------------------------------

RUN_SCRIPT = r'''
import importlib.util, json, os, sys
assert importlib.util.find_spec("pipeline_fmu") is None, "pipeline_fmu is importable"
from fmpy import simulate_fmu
runs = []
# the same FMU twice (fmpy deletes the first unpacked copy), then another scene's FMU
for path in sys.argv[1:] + sys.argv[1:2]:
    seen = []

    def step_finished(time, recorder):
        import pipeline_fmu  # the copy the running FMU uses, while it is unpacked
        seen.append((pipeline_fmu.__file__, os.path.isfile(pipeline_fmu.__file__)))
        return True

    res = simulate_fmu(path, stop_time=0.3, output_interval=0.1, output=["top_tension"],
                       step_finished=step_finished)
    runs.append({"package": seen[-1][0], "exists": all(e for _, e in seen),
                 "tension": [float(x) for x in res["top_tension"]]})
print(json.dumps(runs))
'''


def _site_packages():
    import numpy
    return Path(numpy.__file__).resolve().parents[1]


def test_runs_without_installed_package(small_fmu, paper_fmu, tmp_path):
    """A fresh venv that sees the third-party packages (numpy, numba, pythonfmu, fmpy,
    ...) but not pipeline_fmu: the FMUs import their own copy (two scenes, and one FMU
    unpacked twice, in one process)."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True,
                   timeout=300)
    site = next((venv / "lib").glob("python3*/site-packages"))
    # a plain path entry: .pth files there (the editable install's finder) are not run
    (site / "third_party.pth").write_text(str(_site_packages()) + "\n", encoding="utf-8")
    script = tmp_path / "run.py"
    script.write_text(RUN_SCRIPT, encoding="utf-8")
    work = tmp_path / "work"
    work.mkdir()
    proc = subprocess.run([str(venv / "bin" / "python"), str(script), str(small_fmu.path),
                           str(paper_fmu.path)],
                          cwd=work, env=_clean_env(), capture_output=True, text=True,
                          timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    runs = json.loads(proc.stdout.strip().splitlines()[-1])
    assert len(runs) == 3
    for run in runs:
        assert "/resources/pipeline_fmu/" in run["package"] and run["exists"]
        assert not run["package"].startswith(str(ROOT))
        assert len(run["tension"]) == 4 and all(map(math.isfinite, run["tension"]))
    # still at the static equilibrium: the FMU's start state
    assert runs[0]["tension"][0] == pytest.approx(small_fmu.top_tension, rel=1e-6)
    assert runs[2]["tension"] == runs[0]["tension"]


@pytest.mark.slow
def test_runs_in_fresh_venv_from_requirements(small_fmu, tmp_path):
    """pip installs the FMU's requirements.txt (and fmpy as the master) into a new venv."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    py = str(venv / "bin" / "python")
    with zipfile.ZipFile(small_fmu.path) as z:
        (tmp_path / "requirements.txt").write_bytes(z.read("resources/requirements.txt"))
    subprocess.run([py, "-m", "pip", "install", "--quiet", "-r",
                    str(tmp_path / "requirements.txt"), f"fmpy=={version('fmpy')}"],
                   check=True, timeout=3600)
    script = tmp_path / "run.py"
    script.write_text(RUN_SCRIPT, encoding="utf-8")
    proc = subprocess.run([py, str(script), str(small_fmu.path)], cwd=tmp_path,
                          env=_clean_env(), capture_output=True, text=True, timeout=3600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    runs = json.loads(proc.stdout.strip().splitlines()[-1])
    assert all("/resources/pipeline_fmu/" in run["package"] for run in runs)


# ----------------------------------------------------------------------------------------
# Long irregular seas
# ----------------------------------------------------------------------------------------

def _examples_module(name: str):
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault(name, module)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_three_hour_irregular_sea_through_the_fmu():
    """examples/fmu_soak.py: 3 h of barge motion through fmpy.simulate_fmu (before the
    pinned-twist fix the 30 min record already stopped at 1773.6 s): it completes, no
    output is non-finite, no message of status warning or worse, and no 30 min window's
    peak kinetic energy or top tension runs away from the first window's (measured:
    1.35 and 1.07, Newton iterations per step at most 27)."""
    soak = _examples_module("fmu_soak")
    result = soak.run(soak.DURATION)
    assert result["completed"], (result["end"], result["messages"][-3:])
    assert result["non_finite"] == 0
    assert not [m for status, m in result["messages"] if status >= 1]
    rows = soak.windows(result)
    assert len(rows) == 6
    first = rows[0]
    ke = max(r["kinetic_energy_max_kJ"] for r in rows) / first["kinetic_energy_max_kJ"]
    tension = max(r["tension_max_kN"] for r in rows) / first["tension_max_kN"]
    # one sea state all along: a window peak 3x the first one's would be a runaway
    assert ke < 3.0
    assert tension < 1.5
    assert max(r["newton_iterations_max"] for r in rows) < 100


# ----------------------------------------------------------------------------------------
# Cost (printed, not asserted)
# ----------------------------------------------------------------------------------------

def test_report_cost(scr_fmu, heave, capsys):
    """Wall time of the fmpy-driven heave run against the direct API (same scene, same
    steps), and the cost of one doStep at 100 bodies with a 0.1 s communication step."""
    stop = 10.0
    d = extract(str(scr_fmu.path))
    times = fmpy_step_starts(stop)
    _, tension, direct_wall, _ = direct_run(MODELS / "scr_1000m.toml", heave, stop=stop)
    start = time.perf_counter()
    s = Slave(scr_fmu.path, d).init()
    setup = time.perf_counter() - start
    per_step = []
    for t0, t1 in zip(times[:-1], times[1:]):
        s.set_inputs(fmpy_input(heave, t0))
        a = time.perf_counter()
        s.fmu.doStep(t0, t1 - t0)
        per_step.append(time.perf_counter() - a)
    s.close()
    start = time.perf_counter()
    res = simulate_fmu(str(scr_fmu.path), input=heave, output_interval=INTERVAL,
                       stop_time=stop, fmi_type="CoSimulation", validate=False)
    api_wall = time.perf_counter() - start
    np.testing.assert_allclose(res["top_tension"], tension, rtol=RTOL)
    steps = sum(per_step)
    with capsys.disabled():
        print(f"\n[fmu cost] scr_1000m, 100 bodies, {len(times) - 1} communication steps "
              f"of {INTERVAL} s (2 internal steps each): simulate_fmu {api_wall:.2f} s "
              f"(unpack, instantiate, initialize, all {len(res.dtype.names) - 1} outputs "
              f"recorded) vs direct {direct_wall:.2f} s: ratio {api_wall / direct_wall:.2f}; "
              f"doStep loop alone {steps:.2f} s: ratio {steps / direct_wall:.2f}; doStep "
              f"median {1e3 * np.median(per_step):.1f} ms, mean {1e3 * np.mean(per_step):.1f} "
              f"ms; instantiate + initialize {setup:.2f} s")
