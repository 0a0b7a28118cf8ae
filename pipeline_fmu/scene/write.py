"""Writing scenes: :func:`scene_to_dict` (a scene as the tables of its file) and
:func:`dumps_toml` / :func:`write_scene` (the TOML text, written atomically). The
comment-preserving edit of an existing file is :mod:`pipeline_fmu.tomledit`."""
from __future__ import annotations

import math
import numbers
import re
from pathlib import Path
from typing import Any

from ..grading import DEFAULT_BODIES
from ..linetype import PipeSpec
from ..results import atomic_write_text
from .model import DynamicsSettings, End, Environment, Scene, Section, Waves


# ----------------------------------------------------------------------------------------
# Writing scenes
# ----------------------------------------------------------------------------------------

def _vec(v: tuple[float, ...]) -> list[float]:
    return [float(x) for x in v]


def _pipe_to_dict(p: PipeSpec) -> dict:
    """The geometry-route keys of a section specified as a pipe."""
    out: dict[str, Any] = dict(outer_diameter=p.outer_diameter, wall_thickness=p.wall_thickness,
                               youngs_modulus=p.youngs_modulus, poisson_ratio=p.poisson_ratio,
                               steel_density=p.steel_density,
                               contents_density=p.contents_density)
    if p.internal_pressure:
        out["internal_pressure"] = p.internal_pressure
    for key in ("yield_strength", "hydrodynamic_diameter"):
        if getattr(p, key) is not None:
            out[key] = getattr(p, key)
    if p.coatings:
        out["coatings"] = [{"thickness": c.thickness, "density": c.density} for c in p.coatings]
    if p.buoyancy_modules is not None:
        b = p.buoyancy_modules
        out["buoyancy_modules"] = {"outer_diameter": b.outer_diameter, "length": b.length,
                                   "pitch": b.pitch, "net_buoyancy": b.net_buoyancy}
    return out


def _section_to_dict(s: Section, as_specified: bool = False) -> dict:
    out: dict[str, Any] = {"name": s.name} if s.name else {}
    out["length"] = float(s.length)
    if as_specified and s.pipe is not None:
        out.update(_pipe_to_dict(s.pipe))
    else:
        out.update(EA=float(s.EA), EI=float(s.EI), GJ=float(s.GJ),
                   mass_per_length=float(s.mass_per_length),
                   outer_diameter=float(s.outer_diameter))
        if s.buoyancy_diameter is not None:
            out["buoyancy_diameter"] = float(s.buoyancy_diameter)
    out.update(drag_normal=float(s.drag_normal),
               drag_tangential=float(s.drag_tangential),
               added_mass_normal=float(s.added_mass_normal))
    if s.max_body_length is not None:
        out["max_body_length"] = float(s.max_body_length)
    return out


def _end_to_dict(e: End) -> dict:
    out: dict[str, Any] = {"type": e.type, "position": _vec(e.position)}
    if e.axis is not None:
        out["axis"] = _vec(e.axis)
    if e.type == "flexjoint":
        out["stiffness"] = float(e.stiffness)
    if e.type == "tensioner":
        out["tension"] = float(e.tension)
    return out


def _environment_to_dict(env: Environment) -> dict:
    out: dict[str, Any] = {"gravity": float(env.gravity), "medium": env.medium}
    if env.medium == "air":
        return out
    out.update(water_depth=float(env.water_depth), water_density=float(env.water_density))
    if env.current_depths:
        out["current"] = [{"depth": float(d), "velocity": _vec(v)}
                          for d, v in zip(env.current_depths, env.current_velocities)]
    if env.seabed is not None:
        b = env.seabed
        out["seabed"] = {"stiffness": float(b.stiffness), "damping": float(b.damping),
                         "friction_axial": float(b.friction_axial),
                         "friction_lateral": float(b.friction_lateral)}
    if not env.partial_submergence:
        out["partial_submergence"] = False
    return out


def _degrees(rad: float) -> float:
    """The angle in degrees that reads back (``math.radians``) as exactly ``rad``, when
    there is one within a few ulps of ``math.degrees(rad)`` (always, for angles that were
    read from degrees); otherwise ``math.degrees(rad)``."""
    deg = math.degrees(rad)
    candidates = [deg]
    up = down = deg
    for _ in range(4):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        candidates += [up, down]
    return next((c for c in candidates if math.radians(c) == rad), deg)


def _waves_to_dict(w: Waves) -> dict:
    out: dict[str, Any] = {"type": w.type}
    if w.type == "regular":
        out.update(height=float(w.height), period=float(w.period),
                   direction=_degrees(w.direction), phase=_degrees(w.phase))
    else:
        out.update(significant_height=float(w.height), peak_period=float(w.period),
                   gamma=float(w.gamma), direction=_degrees(w.direction),
                   components=int(w.components), seed=int(w.seed))
    if w.stretching != "none":
        out["stretching"] = w.stretching
    return out


def _dynamics_to_dict(d: DynamicsSettings) -> dict:
    return {"integrator": d.integrator, "time_step": float(d.time_step),
            "rho_inf": float(d.rho_inf), "rayleigh_mass": float(d.rayleigh_mass),
            "rayleigh_stiffness": float(d.rayleigh_stiffness),
            "quadratic_velocity_terms": bool(d.quadratic_velocity_terms),
            "max_newton_iterations": int(d.max_newton_iterations),
            "newton_tolerance": float(d.newton_tolerance),
            "max_halvings": int(d.max_halvings)}


def scene_to_dict(scene: Scene, as_specified: bool = False) -> dict:
    """A TOML-able dict of ``scene`` (sections by the direct route; with ``as_specified``
    a pipe section keeps its geometry route, coatings and modules) such that
    ``scene_from_dict(scene_to_dict(s), s.path) == s`` for every loaded scene."""
    disc = scene.discretisation
    st = scene.statics
    out: dict[str, Any] = {"scene": {"name": scene.name}}
    if scene.description:
        out["scene"]["description"] = scene.description
    out["environment"] = _environment_to_dict(scene.environment)
    out["line"] = {"sections": [_section_to_dict(s, as_specified) for s in scene.sections]}
    out["top"] = _end_to_dict(scene.top)
    out["bottom"] = _end_to_dict(scene.bottom)
    if scene.point_loads:
        out["point_loads"] = [{"node": int(p.node), "force": _vec(p.force),
                               "moment": _vec(p.moment)} for p in scene.point_loads]
    out["discretisation"] = ({"max_body_length": float(disc.max_body_length)}
                             if disc.max_body_length is not None
                             else {"bodies": int(disc.bodies if disc.bodies is not None
                                                 else DEFAULT_BODIES)})
    if disc.grading != "uniform":
        out["discretisation"]["grading"] = disc.grading
    if disc.min_body_length is not None:
        out["discretisation"]["min_body_length"] = float(disc.min_body_length)
    if disc.planar != "auto":
        out["discretisation"]["planar"] = disc.planar
    out["statics"] = {"start": st.start, "increments": int(st.increments),
                      "force_tolerance": float(st.force_tolerance),
                      "displacement_tolerance": float(st.displacement_tolerance),
                      "max_iterations": int(st.max_iterations),
                      "cutbacks": int(st.cutbacks)}
    if scene.waves is not None:
        out["waves"] = _waves_to_dict(scene.waves)
    out["dynamics"] = _dynamics_to_dict(scene.dynamics)
    return out


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _toml_string(text: str) -> str:
    out = []
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _toml_string(key)


def _toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        x = float(value)
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return repr(x)  # shortest repr round-trips exactly; valid TOML float syntax
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}"
                                for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def _is_table_array(value: object) -> bool:
    return isinstance(value, (list, tuple)) and bool(value) and all(
        isinstance(v, dict) for v in value)


def _emit_table(lines: list[str], path: list[str], table: dict, header: str | None) -> None:
    simple = [(k, v) for k, v in table.items()
              if not isinstance(v, dict) and not _is_table_array(v)]
    nested = len(simple) < len(table)
    if header is not None and (simple or not nested or header.startswith("[[")):
        lines += ["", header]
    lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in simple]
    for k, v in table.items():
        sub = path + [_toml_key(k)]
        if isinstance(v, dict):
            _emit_table(lines, sub, v, f"[{'.'.join(sub)}]")
        elif _is_table_array(v):
            for item in v:
                _emit_table(lines, sub, item, f"[[{'.'.join(sub)}]]")


def dumps_toml(data: dict) -> str:
    """TOML text for a dict of tables, arrays of tables and scalar/array values (the small
    subset the scene schema needs)."""
    lines: list[str] = []
    _emit_table(lines, [], data, None)
    return "\n".join(lines).lstrip("\n") + "\n"


def write_scene(scene: Scene, path: str | Path) -> Path:
    """Write ``scene`` as a TOML scene file (direct route), atomically: a temporary file in
    the same folder is written, flushed and moved over ``path`` with ``os.replace``."""
    path = Path(path)
    text = "# Scene written by pipeline_fmu.scene.write_scene (SI units, z up, z = 0 at MWL)\n"
    text += dumps_toml(scene_to_dict(scene))
    atomic_write_text(path, text)
    return path
