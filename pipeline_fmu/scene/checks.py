"""Checks of a whole scene, after its tables are read: length, seabed, reach,
discretisation (body counts), point loads, planarity; and the plausibility warnings (a
value allowed but suspect, such as a diameter in inches)."""
from __future__ import annotations

import math
import warnings

from ..errors import SceneError, short_repr
from ..grading import body_counts, body_counts_uniform
from ..limits import PlausibilityWarning, body_count_problem
from ..plane import scene_plane_reason
from .model import Scene
from .schema import EXTENT, REACH_STRETCH, SEABED_TOLERANCE, Table


# Plausible ranges (warnings outside, not errors): what an offshore line is made of and
# lives in. A value outside, which a unit factor brings inside, is named with that unit.
PIPE_MODULUS = (5e10, 5e11)  # Pa
PIPE_DENSITY = (2000.0, 9000.0)  # kg/m^3
WATER_DENSITY = (990.0, 1050.0)  # kg/m^3: fresh 1000, sea water 1020-1030
GRAVITY = (9.7, 9.9)  # m/s^2 on Earth: 9.78 (equator) .. 9.83 (poles)
MAX_PLAUSIBLE_DIAMETER = 2.0  # m: the widest risers, hoses and buoyancy modules
MIN_SLENDERNESS = 50.0  # line length / outer diameter


def suspect(file: str | None, key: str, value: object, message: str) -> None:
    warnings.warn(PlausibilityWarning(f"{file or '<scene>'}: {key} = {short_repr(value)}: "
                                      f"{message}"), stacklevel=4)


def suspect_units(t: Table, name: str, value: float, plausible: tuple[float, float],
                   unit: str, what: str, factors: dict[str, float]) -> None:
    """Warn when ``value`` [unit] is outside ``plausible``; name the units (factors to SI)
    that would bring it inside."""
    lo, hi = plausible
    if lo <= value <= hi:
        return
    guesses = [f"{value:g} {u} = {value * f:.4g} {unit}" for u, f in factors.items()
               if lo <= value * f <= hi]
    hint = f"; in other units? ({', '.join(guesses)})" if guesses else ""
    suspect(t.file, t.key(name), value, f"outside {lo:g}..{hi:g} {unit}, {what}{hint}")


# ----------------------------------------------------------------------------------------
# Whole-scene checks
# ----------------------------------------------------------------------------------------

def check_scene(scene: Scene, file: str | None) -> None:
    _check_length(scene, file)
    _check_seabed(scene, file)
    _check_reach(scene, file)
    _check_discretisation(scene, file)
    _check_point_loads(scene, file)
    _check_planar(scene, file)


def _check_length(scene: Scene, file: str | None) -> None:
    limit, unit, why = EXTENT
    if scene.length > limit:
        raise SceneError(file, "line.sections", f"{len(scene.sections)} sections",
                         f"the line is {scene.length:.6g} m long; at most {limit:g} {unit}: "
                         f"{why}")


def plausibility(scene: Scene, file: str | None) -> None:
    """Warnings for what is allowed but unlikely meant: a diameter against the length (in
    inches or mm?), a bottom end above the top end (a depth given as +z?), a seabed so soft
    that the pipe sinks into it more than its diameter."""
    for i, sec in enumerate(scene.sections):
        d = sec.outer_diameter
        key = f"line.sections[{i}].outer_diameter"
        if d > MAX_PLAUSIBLE_DIAMETER:
            guesses = [f"{d:g} {unit} = {d * f:.4g} m" for unit, f in (("in", 0.0254),
                                                                        ("mm", 1e-3))
                       if 0.02 <= d * f <= MAX_PLAUSIBLE_DIAMETER]
            hint = f"; in other units? ({', '.join(guesses)})" if guesses else ""
            suspect(file, key, d, f"an outer diameter of {d:g} m for a {scene.length:g} m "
                     f"line, wider than any riser or hose (~{MAX_PLAUSIBLE_DIAMETER:g} m)"
                     f"{hint}")
        elif scene.length < MIN_SLENDERNESS * d:
            suspect(file, key, d, f"the line is only {scene.length / d:.3g} diameters long "
                     f"({scene.length:g} m): a beam model of a slender line needs length >> "
                     "diameter")
    top_z, bottom_z = scene.top.position[2], scene.bottom.position[2]
    if bottom_z > top_z:
        suspect(file, "bottom.position", list(scene.bottom.position),
                 f"the bottom end (z = {bottom_z:g} m) is above the top end (z = {top_z:g} m): "
                 "node 0 is the top (vessel) end, z is up and 0 at the mean water level, so a "
                 "depth is a negative z")
    env = scene.environment
    if env.seabed is not None:
        w = max(s.submerged_weight(env) for s in scene.sections)
        d = min(s.outer_diameter for s in scene.sections)
        sink = w / (env.seabed.stiffness * d) if w > 0.0 else 0.0
        if sink > d:
            suspect(file, "environment.seabed.stiffness", env.seabed.stiffness,
                     f"the pipe would sink w / (k D) = {sink:.3g} m into this seabed, more "
                     f"than its diameter ({d:g} m); kBot is typically 1e5..1e7 Pa/m")


def _check_planar(scene: Scene, file: str | None) -> None:
    """planar = "on" needs a planar scene (pipeline_fmu.plane.scene_plane)."""
    if scene.discretisation.planar == "on":
        normal, why = scene_plane_reason(scene)
        if normal is None:
            raise SceneError(file, "discretisation.planar", "on",
                             f"the scene is not planar: {why}")


def _check_seabed(scene: Scene, file: str | None) -> None:
    env = scene.environment
    if env.medium != "water":
        return
    for which, end in (("top", scene.top), ("bottom", scene.bottom)):
        if end.position[2] < -env.water_depth - SEABED_TOLERANCE:
            raise SceneError(file, f"{which}.position", list(end.position),
                             f"the {which} end is below the seabed (z = {end.position[2]!r} m "
                             f"< -water_depth = {-env.water_depth!r} m)")


def _check_reach(scene: Scene, file: str | None) -> None:
    if "free" in (scene.top.type, scene.bottom.type):
        return  # a free end's position is only a starting estimate
    distance = math.dist(scene.top.position, scene.bottom.position)
    limit = scene.length * (1.0 + REACH_STRETCH)
    if distance > limit:
        raise SceneError(file, "bottom.position", list(scene.bottom.position),
                         f"the ends are {distance:.6g} m apart but the line is only "
                         f"{scene.length:.6g} m long; it can stretch at most 1 % elastically "
                         f"(limit {limit:.6g} m)")


def _check_discretisation(scene: Scene, file: str | None) -> None:
    disc = scene.discretisation
    bodies = disc.bodies
    if bodies is not None and bodies < len(scene.sections):
        raise SceneError(file, "discretisation.bodies", bodies,
                         f"must be at least the number of sections ({len(scene.sections)}): "
                         "every section needs one body")
    # the uniform count first: it is arithmetic, while a grading allocates its bodies
    sources = _count_sources(scene)
    if sources:
        n = sum(body_counts_uniform(scene))
        problem = body_count_problem(n)
        if problem:
            raise SceneError(file, *sources[0], f"makes {n} bodies; {problem}")
    if disc.grading == "curvature":
        n = sum(body_counts(scene))
        problem = body_count_problem(n)
        if problem:
            key, value = (sources or [("discretisation.grading", "curvature")])[0]
            raise SceneError(file, key, value, f"the curvature grading makes {n} bodies; "
                             f"{problem}")


def _count_sources(scene: Scene) -> list[tuple[str, object]]:
    """The keys that set the body count (for a message about it)."""
    out: list[tuple[str, object]] = []
    if scene.discretisation.max_body_length is not None:
        out.append(("discretisation.max_body_length", scene.discretisation.max_body_length))
    out += [(f"line.sections[{i}].max_body_length", s.max_body_length)
            for i, s in enumerate(scene.sections) if s.max_body_length is not None]
    return out[:1]


def _check_point_loads(scene: Scene, file: str | None) -> None:
    n = sum(body_counts(scene))
    for i, load in enumerate(scene.point_loads):
        if not -(n + 1) <= load.node <= n:
            raise SceneError(file, f"point_loads[{i}].node", load.node,
                             f"node index out of range: the line has {n} bodies, so nodes are "
                             f"0..{n} (or -{n + 1}..-1 counted from the bottom)")
