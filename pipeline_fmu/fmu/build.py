"""Build an FMI 2.0 co-simulation FMU of a scene (``python build_fmu.py`` and
``pipeline-fmu build``).

``build_fmu(scene, output)``:

1. loads the scene (:class:`~pipeline_fmu.scene.SceneError` on any problem, before
   anything is written) and solves its statics once: the static equilibrium is the
   FMU's start state and gives the input start values (top pose, zero velocity, top
   tension); no convergence -> :class:`~pipeline_fmu.statics.StaticsConvergenceError`;
2. stages the FMU resources: the scene file, the runtime part of the ``pipeline_fmu``
   package (:func:`runtime_files`: the modules the slave imports, no tuner, study,
   MoorDyn driver, plotting or command line), the static result, the build
   configuration, a ``requirements.txt`` for ``pythonfmu deploy`` (what those modules
   import, :func:`runtime_requirements`: numpy, scipy, numba, pythonfmu, each ``>=`` the
   installed version), and the slave script generated
   from ``templates/slave_script.py`` with a class and model identifier unique to the scene or
   ``name`` (``PipelineFMU_<name>``), so that FMUs of different scenes load side by side;
3. runs the bundled copy once in a clean subprocess (the real slave class, one
   communication step, a state round trip): this checks that the FMU works without the
   installed package and writes numba's compiled-code cache for the bundled sources,
   which is added to the FMU (``resources/pipeline_fmu/**/__pycache__/*.nbi|nbc``).
   numba keys its cache by a hash of the source text, so it stays valid wherever the FMU
   is unpacked; without it every instantiation would spend minutes compiling;
4. compiles the FMU's Linux binary (:mod:`pipeline_fmu.fmu.native`: our FMI 2.0 layer
   over the slave class, in place of pythonfmu's ``libpythonfmu-export.so``; it needs a C
   compiler), builds the FMU with ``pythonfmu.builder.FmuBuilder`` in a temporary folder,
   puts the binary and ``resources/pipeline_fmu_native.cfg`` in, rewrites
   modelDescription.xml
   (:func:`~pipeline_fmu.fmu.model_description.finish_model_description`, with the GUID
   of :func:`~pipeline_fmu.fmu.resources.fmu_guid`), checks the result with
   ``fmpy.validation.validate_fmu``, and only then writes
   ``<modelName>_OspModelDescription.xml`` and the FMU, each through
   :func:`~pipeline_fmu.results.atomic_write_bytes` (a temporary file renamed into
   place): nothing half-written is left on any failure.

With ``--tune MOTION.csv`` (and ``--tolerance``) the scene is first tuned by
:func:`pipeline_fmu.tuning.run_tune` (the cheapest bodies / grading / planar / time step
within the tolerance), the tuned scene is written next to the FMU as
``<scene stem>_tuned.toml`` and the FMU is built from it; equivalent to
``pipeline-fmu tune SCENE --motion MOTION.csv -o x_tuned.toml && python build_fmu.py
x_tuned.toml -o x.fmu``.

The command line (``python build_fmu.py``, ``pipeline-fmu build``) is
:func:`pipeline_fmu.cli.build_main`; its exit codes: 0 built, 1 the build failed (statics
did not converge, the bundled copy failed, validation problems), 2 bad input (scene file,
arguments).
"""
from __future__ import annotations

import importlib.metadata
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

from ..import_graph import import_graph
from ..results import atomic_write_bytes
from ..scene import load_scene
from . import model_description as md
from . import native
from .resources import (CONFIG_FILE, CONFIG_FORMAT, STATICS_FILE, config_text, fmu_guid,
                        package_digest, statics_to_npz)
from .variables import INPUTS, interface

PACKAGE_DIR = Path(__file__).resolve().parent.parent
IDENTIFIER_PREFIX = "PipelineFMU_"
DEFAULT_STOP_TIME = 120.0
RUNTIME_ENTRY = "pipeline_fmu.fmu.slave"  # what the FMU's slave script imports
# modules that a bundled module imports only on a path the FMU never takes
NOT_BUNDLED = {"pipeline_fmu.progress": "simulate()'s progress bar (tqdm); the FMU asks for "
                                        "none"}
SLAVE_SCRIPT_IMPORTS = ("pythonfmu",)  # the slave script's own (templates/slave_script.py)
NUMBA_CACHE_SUFFIXES = (".nbi", ".nbc")
WARMUP_TIMEOUT = 1800.0  # s; a cold numba compile of the whole package takes minutes


class BuildError(RuntimeError):
    """The FMU could not be built (the message says why); exit code 1."""


class BuildInputError(ValueError):
    """Bad build arguments (node list, name, output path); exit code 2."""


@dataclass(frozen=True)
class BuildResult:
    path: Path  # the FMU
    osp_path: Path  # its OspModelDescription.xml
    model_identifier: str
    n_bodies: int
    nodes: tuple[int, ...]
    top_tension: float  # static, N
    variables: int
    bundled_cache_files: int


# ----------------------------------------------------------------------------------------
# Arguments
# ----------------------------------------------------------------------------------------

def parse_nodes(spec: str, n_bodies: int) -> tuple[int, ...]:
    """Nodes whose outputs the FMU exports, from ``all``, ``every:K`` (0, K, 2K, ... and
    always the last node N) or a comma list ``0,10,20`` (negative indices count from the
    bottom: -1 is node N). Sorted, without repeats."""
    n = int(n_bodies)
    text = str(spec).strip()
    if text == "all":
        return tuple(range(n + 1))
    if text.startswith("every:"):
        try:
            k = int(text[len("every:"):])
        except ValueError:
            k = 0
        if k < 1:
            raise BuildInputError(f"--nodes {spec!r}: every:K needs a whole number K >= 1")
        return tuple(sorted(set(range(0, n + 1, k)) | {n}))
    nodes = set()
    for part in text.split(","):
        try:
            i = int(part)
        except ValueError:
            raise BuildInputError(f"--nodes {spec!r}: {part.strip()!r} is not a node index; "
                                  f"use all, every:K or a comma list like 0,10,20") from None
        if not -(n + 1) <= i <= n:
            raise BuildInputError(f"--nodes {spec!r}: node {i} does not exist (the line "
                                  f"has nodes 0..{n})")
        nodes.add(i % (n + 1))
    return tuple(sorted(nodes))


def model_identifier(name: str) -> str:
    """``PipelineFMU_<name>`` with every character that is not a letter, digit or
    underscore replaced by ``_`` (a C and Python identifier: the class, the module and
    the shared library of the FMU are named by it)."""
    text = re.sub(r"[^0-9A-Za-z_]", "_", str(name).strip())
    if not text.strip("_"):
        raise BuildInputError(f"--name {name!r}: needs at least one letter or digit")
    if text.startswith(IDENTIFIER_PREFIX):
        return text
    return IDENTIFIER_PREFIX + text


# ----------------------------------------------------------------------------------------
# The generated slave script
# ----------------------------------------------------------------------------------------

TEMPLATES = Path(__file__).resolve().parent / "templates"
SLAVE_SCRIPT = TEMPLATES / "slave_script.py"  # the FMU's slave script, with __FIELD__ marks
BUILD_CHECK = TEMPLATES / "build_check.py"  # run by _warm_up in a clean interpreter
_FIELD = re.compile(r"__(IDENTIFIER|VERSION_REPR|VERSION|SCENE|DOC|DESCRIPTION)__")


def render_slave(identifier: str, scene_name: str, description: str, version: str) -> str:
    """The slave script of one FMU (templates/slave_script.py filled in)."""
    doc = description.replace("\\", "\\\\").replace('"""', "'''")
    fields = {"IDENTIFIER": identifier, "VERSION": version, "DOC": doc,
              "SCENE": repr(scene_name), "DESCRIPTION": repr(description),
              "VERSION_REPR": repr(version)}
    return _FIELD.sub(lambda m: fields[m.group(1)], SLAVE_SCRIPT.read_text(encoding="utf-8"))


def _clean_env() -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env["PYTHONNOUSERSITE"] = "1"
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env["NUMBA_DEBUG_CACHE"] = "1"  # numba reports each cache file it loads or saves
    env.pop("NUMBA_CACHE_DIR", None)
    env.pop("NUMBA_DISABLE_JIT", None)
    return env


def runtime_files() -> list[Path]:
    """The package's source files the FMU bundles, relative to the package folder: the
    modules :data:`RUNTIME_ENTRY` imports, directly or not
    (:mod:`pipeline_fmu.import_graph`), without :data:`NOT_BUNDLED`; no tuner, study,
    MoorDyn driver, plotting or command line."""
    graph = import_graph(PACKAGE_DIR)
    modules = graph.closure(RUNTIME_ENTRY) - set(NOT_BUNDLED)
    return sorted(graph.paths[m].relative_to(PACKAGE_DIR) for m in modules)


def runtime_requirements() -> tuple[str, ...]:
    """The distributions the bundled sources import (and the slave script's pythonfmu),
    sorted."""
    graph = import_graph(PACKAGE_DIR)
    modules = graph.closure(RUNTIME_ENTRY) - set(NOT_BUNDLED)
    names = set(SLAVE_SCRIPT_IMPORTS).union(*(graph.external[m] for m in modules))
    dists = importlib.metadata.packages_distributions()
    return tuple(sorted({(dists.get(n) or [n])[0] for n in names}, key=str.lower))


def _seed_numba_cache(stage_pkg: Path, files: list[Path]) -> None:
    """Copy numba's cache files of the installed package's bundled modules into the
    staged copy: numba checks them against a hash of the source, so valid ones are reused
    (no compile)."""
    for rel in files:
        src = PACKAGE_DIR / rel.parent / "__pycache__"
        if not src.is_dir():
            continue
        dst = stage_pkg / rel.parent / "__pycache__"
        for f in src.iterdir():
            if (f.suffix in NUMBA_CACHE_SUFFIXES and f.is_file()
                    and f.name.startswith(rel.stem + ".")):
                dst.mkdir(parents=True, exist_ok=True)
                shutil.copy2(f, dst / f.name)


def _warm_up(stage: Path, identifier: str) -> tuple[dict, list[Path]]:
    """Run the staged slave in a clean subprocess; returns its report and the numba
    cache files it used (loaded or written)."""
    proc = subprocess.run([sys.executable, "-c", BUILD_CHECK.read_text(encoding="utf-8"),
                           str(stage), identifier],
                          cwd=stage, env=_clean_env(), capture_output=True, text=True,
                          timeout=WARMUP_TIMEOUT)
    report = None
    used: list[Path] = []
    pattern = re.compile(r"\[cache\] (?:index|data) (?:loaded from|saved to) '(.+)'")
    for line in proc.stdout.splitlines():
        if line.startswith("{"):
            try:
                report = json.loads(line)
                continue
            except ValueError:
                pass
        m = pattern.search(line)
        if m:
            used.append(Path(m.group(1)))
    # numba's cache report printed during an FMU call is captured into the FMU's log
    for msg in (report or {}).get("log", []):
        m = pattern.search(msg)
        if m:
            used.append(Path(m.group(1)))
    if proc.returncode != 0 or report is None or not report.get("ok"):
        tail = "\n".join((proc.stderr or proc.stdout).strip().splitlines()[-15:])
        log = "; ".join(report.get("log", [])) if report else ""
        raise BuildError(f"the FMU's bundled pipeline_fmu does not run on its own "
                         f"(exit {proc.returncode}){': ' + log if log else ''}\n{tail}")
    if Path(stage).resolve() not in Path(report["package"]).resolve().parents:
        raise BuildError(f"the build check imported pipeline_fmu from "
                         f"{report['package']}, not from the FMU's copy")
    return report, used


def _requirements() -> str:
    lines = ["# Python packages the FMU needs at run time (pythonfmu deploy -f FMU.fmu)"]
    for name in runtime_requirements():
        try:
            lines.append(f"{name}>={importlib.metadata.version(name)}")
        except importlib.metadata.PackageNotFoundError:
            lines.append(name)
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------------------
# Build
# ----------------------------------------------------------------------------------------

def build_fmu(scene: str | Path, output: str | Path, nodes: str = "all",
              name: str | None = None, bodies: int | None = None,
              stop_time: float = DEFAULT_STOP_TIME, progress=None) -> BuildResult:
    """Build the FMU of ``scene`` at ``output`` (must end in .fmu) and its
    ``<modelName>_OspModelDescription.xml``; see the module docstring. ``progress`` (a
    callable taking a string) hears about the stages."""
    import pipeline_fmu
    from pythonfmu.builder import FmuBuilder

    from ..line import build_line
    from ..statics import StaticsConvergenceError, solve_statics

    say = progress or (lambda msg: None)
    scene_path = Path(scene)
    output = Path(output)
    if output.suffix != ".fmu":
        raise BuildInputError(f"-o {output}: the FMU file name must end in .fmu")
    if bodies is not None and int(bodies) < 1:
        raise BuildInputError(f"--bodies must be >= 1, got {bodies}")
    if not (stop_time > 0.0 and stop_time < float("inf")):
        raise BuildInputError(f"--stop-time must be a positive number, got {stop_time}")
    sc = load_scene(scene_path)
    identifier = model_identifier(name if name is not None else sc.name)
    n_bodies = build_line(sc, bodies).n_bodies
    node_list = parse_nodes(nodes, n_bodies)
    say(f"statics of {sc.name}")
    statics = solve_statics(sc, bodies=bodies)
    if not statics.converged:
        raise StaticsConvergenceError(f"{scene_path}: the statics did not converge")
    if statics.positions.shape[0] != n_bodies + 1:
        raise BuildError("the static result does not match the discretisation")
    dyn = sc.dynamics
    top_tension = float(statics.top_tension)
    start = dict(zip(INPUTS, [float(x) for x in statics.positions[0]] + [0.0] * 9
                     + [float(sc.top.tension) if sc.top.type == "tensioner"
                        else top_tension]))
    env = sc.environment
    config = {
        "format": CONFIG_FORMAT,
        "model_identifier": identifier,
        "scene_name": sc.name,
        "scene_file": scene_path.name,
        "statics_file": STATICS_FILE,
        "bodies": None if bodies is None else int(bodies),
        "n_bodies": n_bodies,
        "nodes": list(node_list),
        "arc_length": [float(s) for s in statics.arc_length],
        "top_type": sc.top.type,
        "integrator": dyn.integrator,
        "time_step": float(dyn.time_step),
        "rho_inf": float(dyn.rho_inf),
        "has_current": bool(env.current_depths) and env.medium == "water",
        "stop_time": float(stop_time),
        "start": start,
        "package_version": pipeline_fmu.__version__,
        "package_sha256": package_digest(PACKAGE_DIR),
    }
    variables = interface(config)
    description = (f"{sc.description or sc.name}. pipeline_fmu {pipeline_fmu.__version__}: "
                   f"flexible multibody riser/pipeline, {n_bodies} bodies, "
                   f"{dyn.integrator} integrator (dt {dyn.time_step:g} s); the top-end "
                   f"inputs are held over each communication step (MoorDyn's coupling, kept "
                   f"continuous): the top end arrives at x + v h with velocity v, attitude "
                   f"expm(h [w]x) R(roll, pitch, yaw), along a C1 path from where the last "
                   f"step left it")
    _exercise_installed(sc, statics, bodies)

    # libcosim looks for <modelName>_OspModelDescription.xml next to the FMU
    osp_path = output.with_name(f"{config['model_identifier']}_OspModelDescription.xml")
    with tempfile.TemporaryDirectory(prefix="pipeline_fmu_build_") as tmp:
        tmp = Path(tmp)
        stage = tmp / "stage"
        stage.mkdir()
        shutil.copy2(scene_path, stage / scene_path.name)
        stage_pkg = stage / "pipeline_fmu"
        bundled = runtime_files()
        for rel in bundled:
            (stage_pkg / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(PACKAGE_DIR / rel, stage_pkg / rel)
        (stage / "requirements.txt").write_text(_requirements(), encoding="utf-8")
        (stage / CONFIG_FILE).write_text(config_text(config), encoding="utf-8")
        guid = fmu_guid((stage / CONFIG_FILE).read_bytes(), scene_path.read_bytes())
        (stage / STATICS_FILE).write_bytes(statics_to_npz(statics))
        script = stage / f"{identifier}.py"
        script.write_text(render_slave(identifier, sc.name, description,
                                       pipeline_fmu.__version__), encoding="utf-8")
        say("checking the bundled copy in a clean interpreter")
        _seed_numba_cache(stage_pkg, bundled)
        report, used = _warm_up(stage, identifier)
        cache_files = sorted({p.resolve() for p in used
                              if p.suffix in NUMBA_CACHE_SUFFIXES and p.is_file()
                              and stage_pkg.resolve() in p.resolve().parents})
        say("compiling the FMU's binary")
        try:
            native_files = native.fmu_files(identifier, tmp / "native")
        except native.NativeBuildError as exc:
            raise BuildError(str(exc)) from exc
        say("building with pythonfmu")
        raw = tmp / "raw" / f"{identifier}.fmu"
        raw.parent.mkdir()
        project = [stage / scene_path.name, stage_pkg, stage / "requirements.txt",
                   stage / CONFIG_FILE, stage / STATICS_FILE]
        _pythonfmu_build(FmuBuilder, script, raw, project, identifier)

        final = tmp / "final" / output.name
        final.parent.mkdir()
        _finish_fmu(raw, final, variables, description, config, cache_files, stage, guid,
                    native_files)
        say("validating")
        from fmpy.validation import validate_fmu

        problems = validate_fmu(str(final))
        if problems:
            raise BuildError("fmpy validation of the FMU failed:\n  " + "\n  ".join(problems))
        # written last, each by a temporary file renamed into place
        atomic_write_bytes(osp_path, md.osp_model_description(variables))
        atomic_write_bytes(output, final.read_bytes())
    return BuildResult(path=output, osp_path=osp_path, model_identifier=identifier,
                       n_bodies=n_bodies, nodes=node_list, top_tension=top_tension,
                       variables=len(variables), bundled_cache_files=len(cache_files))


def _exercise_installed(scene, statics, bodies) -> None:
    """Two steps of the installed package, the second one out of the plane (fills its
    numba cache with the planar and the 3-D kernels, which seeds the FMU's)."""
    import numpy as np

    from ..motion import TopState
    from ..simulation import Simulation

    sim = Simulation(scene, bodies=bodies, statics=statics)
    force = scene.top.tension if scene.top.type == "tensioner" else None
    top = TopState(statics.positions[0], np.eye(3), np.array([0.0, 0.0, 0.05]), np.zeros(3))
    sim.step(0.0, sim.dt, top.held(sim.dt), force)
    sim.outputs()
    top = TopState(top.held(sim.dt).position, np.eye(3), np.array([0.0, 0.0, 0.05]),
                   np.array([1e-4, 0.0, 0.0]))
    sim.step(sim.time, sim.dt, top.held(sim.dt), force)
    sim.outputs()


def _pythonfmu_build(builder, script: Path, dest: Path, project: list[Path],
                     identifier: str) -> None:
    path_before = list(sys.path)
    try:
        builder.build_FMU(script, dest=dest, project_files=project,
                          needsExecutionTool=False, canGetAndSetFMUstate=True,
                          canSerializeFMUstate=True,
                          canHandleVariableCommunicationStepSize=True)
    except Exception as exc:
        raise BuildError(f"pythonfmu could not build the FMU: {type(exc).__name__}: "
                         f"{exc}") from exc
    finally:
        # the builder imports the script from the staging folder and leaves it loaded
        sys.path[:] = path_before
        sys.modules.pop(identifier, None)


def _finish_fmu(raw: Path, dest: Path, variables, description: str, config: dict,
                cache_files: list[Path], stage: Path, guid: str,
                native_files: dict[str, bytes]) -> None:
    """Copy pythonfmu's FMU to ``dest`` with the final modelDescription.xml (and the
    FMU's GUID), numba's cache for the bundled sources and our binary in place of
    pythonfmu's Linux library (``native_files``,
    :func:`pipeline_fmu.fmu.native.fmu_files`)."""
    ident = config["model_identifier"]
    with zipfile.ZipFile(raw) as zin, zipfile.ZipFile(dest, "w",
                                                       zipfile.ZIP_DEFLATED) as zout:
        names = zin.namelist()
        if f"resources/{ident}.py" not in names:
            raise BuildError("pythonfmu's FMU lacks the slave script")
        for name in native_files:
            if name.startswith("binaries/") and name not in names:
                raise BuildError(f"pythonfmu's FMU has no {name} to replace")
        for info in zin.infolist():
            data = native_files.get(info.filename) or zin.read(info.filename)
            if info.filename == "modelDescription.xml":
                data = md.finish_model_description(
                    data, variables, description=description,
                    stop_time=config["stop_time"], step_size=config["time_step"],
                    guid=guid)
            zout.writestr(info, data, compress_type=zipfile.ZIP_DEFLATED)
        for name, data in native_files.items():
            if name not in names:
                zout.writestr(name, data, compress_type=zipfile.ZIP_DEFLATED)
        for f in cache_files:
            arc = "resources/" + f.relative_to(stage.resolve()).as_posix()
            if arc not in names:
                zout.write(f, arc)
