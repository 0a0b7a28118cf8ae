"""A load case through the scene's FMU (``pipeline-fmu sweep --via fmu``): the very unit a
co-simulation uses, driven by fmpy.

The case's scene (its sea, offset, current and overrides applied) is written as a scene
file and built into an FMU by :func:`pipeline_fmu.fmu.build.build_fmu` (all nodes
exported), once per distinct scene: FMUs are kept in a folder keyed by the sha256 of the
scene text (``$PIPELINE_FMU_SWEEP_FMU_DIR``, default ``<tmp>/pipeline_fmu_sweep_fmus``), so
the cases of one scene share one build. ``fmpy.simulate_fmu`` then runs it with the
hang-off motion as inputs (``top.x .. top.wz`` sampled at every communication step, the
communication step = the case's time step) and the per-node tension and bending moment,
the touchdown point and the top force as outputs. The FMU holds its inputs over each
communication step (its documented input hold), so its results differ from the direct API
by that coupling (the step-end pose is ``x + v h``, not the motion's own): see
``tests/test_sweep.py`` for the measured difference.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np

from ..scene import Scene, dumps_toml, scene_to_dict

FMU_DIR_ENV = "PIPELINE_FMU_SWEEP_FMU_DIR"
INPUT_NAMES = ("top.x", "top.y", "top.z", "top.roll", "top.pitch", "top.yaw",
               "top.vx", "top.vy", "top.vz", "top.wx", "top.wy", "top.wz")


def fmu_folder() -> Path:
    return Path(os.environ.get(FMU_DIR_ENV)
                or Path(tempfile.gettempdir()) / "pipeline_fmu_sweep_fmus")


def case_fmu(scene: Scene) -> Path:
    """The FMU of ``scene`` (built unless the folder has it)."""
    from ..fmu.build import build_fmu

    text = dumps_toml(scene_to_dict(scene))
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]
    folder = fmu_folder() / digest
    fmu = folder / f"{scene.name}.fmu"
    if fmu.is_file():
        return fmu
    folder.mkdir(parents=True, exist_ok=True)
    scene_file = folder / f"{scene.name}.toml"
    tmp = folder / f".{scene.name}.{os.getpid()}.toml"
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, scene_file)
    build_fmu(scene_file, fmu, nodes="all")  # written atomically by the builder
    return fmu


def run_fmu(scene: Scene, payload: dict, motion) -> dict:
    """The case's series through its FMU (see the module docstring)."""
    from fmpy import simulate_fmu

    from ..line import build_line

    sim = payload["simulation"]
    dt, duration = float(sim["time_step"]), float(sim["duration"])
    fmu = case_fmu(scene)
    n_nodes = build_line(scene).n_bodies + 1
    values = np.hstack([motion.position, motion.attitude, motion.velocity,
                        motion.angular_velocity])
    signals = np.zeros(motion.time.size, dtype=[("time", float)]
                       + [(n, float) for n in INPUT_NAMES])
    signals["time"] = motion.time
    for k, name in enumerate(INPUT_NAMES):
        signals[name] = values[:, k]
    tension = [f"node[{i}].tension" for i in range(n_nodes)]
    bending = [f"node[{i}].bending_moment" for i in range(n_nodes)]
    top = [f"top.{c}" for c in ("fx", "fy", "fz", "mx", "my", "mz")]
    names = tension + bending + top + ["touchdown.arc_length"]
    if scene.top.type == "tensioner":
        names.append("top.stroke")
    res = simulate_fmu(str(fmu), start_time=0.0, stop_time=duration, step_size=dt,
                       output_interval=dt, input=signals, output=names, validate=False,
                       fmi_type="CoSimulation")
    td = np.asarray(res["touchdown.arc_length"], float)
    return {"time": np.asarray(res["time"], float),
            "arc_length": build_line(scene).s.copy(),
            "tension": np.column_stack([res[n] for n in tension]),
            "bending_moment": np.column_stack([res[n] for n in bending]),
            "touchdown": np.where(td < 0.0, np.nan, td),
            "stroke": np.asarray(res["top.stroke"], float)
            if scene.top.type == "tensioner" else None,
            "top_force": np.column_stack([res[n] for n in top])}
