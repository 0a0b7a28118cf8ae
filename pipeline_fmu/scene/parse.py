"""Reading a scene file (TOML) into the dataclasses of :mod:`pipeline_fmu.scene.model`:
:func:`load_scene` and :func:`scene_from_dict`, one reader per table (``_waves`` reads
``[waves]``), each problem a :class:`~pipeline_fmu.errors.SceneError` naming the file, the
key, the value and what was expected; then the whole-scene checks
(:mod:`pipeline_fmu.scene.checks`)."""
from __future__ import annotations

import math
import re
import tomllib
import warnings
from pathlib import Path

from ..errors import MISSING, SceneError
from ..grading import DEFAULT_BODIES
from ..limits import (InputFileError, MAX_INCREMENTS, MAX_SCENE_BYTES, MAX_WAVE_COMPONENTS,
                      PlausibilityWarning, body_count_problem, read_regular_file)
from ..linetype import BuoyancyModules, Layer, PipeSpec, section_properties
from .checks import (GRAVITY, PIPE_DENSITY, PIPE_MODULUS, WATER_DENSITY, check_scene,
                     plausibility, suspect_units)
from .model import (Discretisation, DynamicsSettings, END_TYPES, End, Environment, GRADINGS,
                    INTEGRATORS, PLANAR_MODES, PointLoad, STARTS, Scene, Seabed, Section,
                    StaticsSettings, STRETCHING_ALIASES, STRETCHING_METHODS, WAVE_TYPES,
                    Waves)
from .schema import (AXIS_REQUIRED, DEFAULT_POISSON, DIRECT_KEYS, GAMMA_RANGE, GEOMETRY_KEYS,
                     HALVINGS_LIMIT, ITERATIONS_LIMIT, JONSWAP_WAVE_KEYS, MEDIA,
                     REGULAR_WAVE_KEYS, Table, WATER_ONLY_KEYS)


# ----------------------------------------------------------------------------------------
# Reading the tables
# ----------------------------------------------------------------------------------------

def _environment(t: Table) -> Environment:
    gravity = t.number("gravity", 9.81, "positive")
    suspect_units(t, "gravity", gravity, GRAVITY, "m/s^2", "the Earth's gravity (9.81)",
                   {"ft/s^2": 0.3048, "mm/s^2": 1e-3, "cm/s^2": 1e-2})
    medium = t.choice("medium", MEDIA, "water", what="medium")
    if medium == "air":
        for name in WATER_ONLY_KEYS:
            if t.has(name):
                t.fail(name, t.data[name], "not allowed when medium = 'air' (there is no "
                       "water, current or seabed in air)")
        return Environment(gravity=gravity, medium="air", water_depth=math.inf,
                           water_density=0.0)
    depth = t.number("water_depth", rule="positive", what=" (the seabed is at z = -water_depth)")
    density = t.number("water_density", 1025.0, "positive")
    suspect_units(t, "water_density", density, WATER_DENSITY, "kg/m^3", "water's density "
                   "(fresh 1000 kg/m^3, sea water 1020..1030)",
                   {"t/m^3 or g/cm^3": 1e3, "lb/ft^3": 16.01846})
    depths, velocities = _current(t)
    seabed_table = t.table("seabed", "environment.seabed", required=False)
    seabed = _seabed(seabed_table) if seabed_table is not None else None
    return Environment(gravity=gravity, medium="water", water_depth=depth,
                       water_density=density, current_depths=depths,
                       current_velocities=velocities, seabed=seabed,
                       partial_submergence=t.boolean("partial_submergence", True))


def _current(t: Table) -> tuple[tuple[float, ...], tuple[tuple[float, float, float], ...]]:
    depths: list[float] = []
    velocities = []
    for row in t.tables("current", "environment.current[]", required=False):
        depth = row.number("depth", rule="non_negative")
        if depths and depth <= depths[-1]:
            row.fail("depth", row.data["depth"], "current depths must be strictly increasing "
                     f"(previous depth is {depths[-1]!r} m)")
        depths.append(depth)
        velocities.append(row.vector("velocity"))
    return tuple(depths), tuple(velocities)


def _seabed(t: Table) -> Seabed:
    d = Seabed()
    stiffness = t.number("stiffness", d.stiffness, "non_negative")
    if stiffness == 0.0:
        t.fail("stiffness", t.data["stiffness"], "must be positive: a seabed of zero stiffness "
               "carries nothing, so the line falls through it while a touchdown is still "
               "reported; for no seabed contact leave out the [environment.seabed] table")
    return Seabed(stiffness=stiffness,
                  damping=t.number("damping", d.damping, "non_negative"),
                  friction_axial=t.number("friction_axial", d.friction_axial, "non_negative"),
                  friction_lateral=t.number("friction_lateral", d.friction_lateral,
                                            "non_negative"))


def _section_route(t: Table) -> str:
    """'geometry' or 'direct'; mixing keys of both routes is an error."""
    route = None
    for name in t.data:
        this = "geometry" if name in GEOMETRY_KEYS else "direct" if name in DIRECT_KEYS else None
        if this is None:
            continue
        if route is None:
            route = this
        elif this != route:
            t.fail(name, t.data[name], "cannot mix the geometry route (" + ", ".join(GEOMETRY_KEYS)
                   + ") with the direct route (" + ", ".join(DIRECT_KEYS) + ") in one section")
    return route or "direct"


def _geometry_properties(t: Table, env: Environment) -> dict:
    what = " (geometry route)"
    d = t.number("outer_diameter", rule="positive", what=what)
    wall = t.number("wall_thickness", rule="positive", what=what)
    if wall >= d / 2.0:
        t.fail("wall_thickness", t.data["wall_thickness"],
               f"must be less than half the outer diameter ({d / 2.0!r} m)")
    e = t.number("youngs_modulus", rule="positive", what=what)
    suspect_units(t, "youngs_modulus", e, PIPE_MODULUS, "Pa", "a metal pipe's modulus (steel "
                   "207e9 Pa, titanium 1.1e11, aluminium 7e10)",
                   {"MPa": 1e6, "GPa": 1e9, "psi": 6894.757, "ksi": 6.894757e6})
    nu = t.number("poisson_ratio", DEFAULT_POISSON)
    if not -1.0 < nu < 0.5:
        t.fail("poisson_ratio", t.data["poisson_ratio"], "must be in the open interval (-1, 0.5)")
    rho_s = t.number("steel_density", rule="positive", what=what)
    suspect_units(t, "steel_density", rho_s, PIPE_DENSITY, "kg/m^3", "a metal pipe's density "
                   "(steel 7850 kg/m^3, titanium 4500, aluminium 2700)",
                   {"t/m^3 or g/cm^3": 1e3, "lb/ft^3": 16.01846})
    rho_c = t.number("contents_density", 0.0, "non_negative")
    return _line_type(t, env, PipeSpec(d, wall, e, nu, rho_s, rho_c))


def _line_type(t: Table, env: Environment, pipe: PipeSpec) -> dict:
    """Coatings, pressure, hydrodynamic diameter and buoyancy modules on a geometry-route
    section (:mod:`pipeline_fmu.linetype`)."""
    import dataclasses

    coatings = tuple(Layer(c.number("thickness", rule="positive"),
                           c.number("density", rule="non_negative"))
                     for c in t.tables("coatings", "line.sections[].coatings[]", required=False))
    m = t.table("buoyancy_modules", "line.sections[].buoyancy_modules", required=False)
    mods = None
    if m is not None:
        if env.medium != "water":
            m.fail("net_buoyancy", m.data.get("net_buoyancy", MISSING), "buoyancy modules "
                   "need water (medium = 'air')")
        mods = BuoyancyModules(*(m.number(k, rule="positive") for k in
                                 ("outer_diameter", "length", "pitch")),
                               m.number("net_buoyancy"))
        if mods.length > mods.pitch:
            m.fail("length", mods.length, f"modules longer than their pitch ({mods.pitch!r} m)")
        if mods.outer_diameter <= pipe.coated_diameter + 2 * sum(c.thickness for c in coatings):
            m.fail("outer_diameter", mods.outer_diameter, "must exceed the diameter over the "
                   "pipe and its coatings")
    pipe = dataclasses.replace(
        pipe, coatings=coatings, buoyancy_modules=mods,
        internal_pressure=t.number("internal_pressure", 0.0),
        yield_strength=t.number("yield_strength", None, "positive"),
        hydrodynamic_diameter=t.number("hydrodynamic_diameter", None, "positive"))
    return {**section_properties(pipe, env.water_density or 1025.0, env.gravity), "pipe": pipe}


def _direct_properties(t: Table) -> dict[str, float]:
    what = (" (direct route: EA, EI, mass_per_length, outer_diameter; or give wall_thickness, "
            "youngs_modulus, steel_density for the geometry route)")
    ea = t.number("EA", rule="positive", what=what)
    ei = t.number("EI", rule="positive", what=what)
    gj = t.number("GJ", ei / (1.0 + DEFAULT_POISSON), "positive")
    mass = t.number("mass_per_length", rule="positive", what=what)
    d = t.number("outer_diameter", rule="positive", what=what)
    return {"EA": ea, "EI": ei, "GJ": gj, "mass_per_length": mass, "outer_diameter": d,
            "buoyancy_diameter": t.number("buoyancy_diameter", None, "positive")}


def _section(t: Table, env: Environment) -> Section:
    length = t.number("length", rule="positive")
    props = (_geometry_properties(t, env) if _section_route(t) == "geometry"
             else _direct_properties(t))
    d = Section
    return Section(
        length=length, **props,
        drag_normal=t.number("drag_normal", d.drag_normal, "non_negative"),
        drag_tangential=t.number("drag_tangential", d.drag_tangential, "non_negative"),
        added_mass_normal=t.number("added_mass_normal", d.added_mass_normal, "non_negative"),
        max_body_length=t.number("max_body_length", None, "positive"),
        name=_plain_text(t, "name", "", MAX_NAME, ""),
    )


def _unit(t: Table, name: str, v: tuple[float, float, float]) -> tuple[float, float, float]:
    norm = math.hypot(*v)
    if norm == 0.0:
        t.fail(name, list(v), "axis must have non-zero length")
    if abs(norm - 1.0) <= 1e-14:  # already unit: keep bits (normalising is not idempotent)
        return v
    return (v[0] / norm, v[1] / norm, v[2] / norm)


def _end(t: Table) -> End:
    kind = t.choice("type", END_TYPES, what="end type")
    position = t.vector("position")
    axis = t.vector("axis", MISSING if kind in AXIS_REQUIRED else None,
                    what=f" (a {kind} end needs the unit direction pointing into the line)")
    if axis is not None:
        axis = _unit(t, "axis", axis)
    stiffness = _end_only(t, kind, "flexjoint", "stiffness", "N.m/rad rotational stiffness")
    tension = _end_only(t, kind, "tensioner", "tension", "N tensioner force")
    return End(type=kind, position=position, axis=axis, stiffness=stiffness, tension=tension)


def _end_only(t: Table, kind: str, owner: str, name: str, what: str) -> float:
    """A key that only one end type uses: required and positive there, forbidden elsewhere."""
    if kind == owner:
        return t.number(name, rule="positive", what=f" (a {owner} end needs its {what})")
    if t.has(name):
        t.fail(name, t.data[name], f"only used by {owner} ends (this end is {kind})")
    return 0.0


def _point_load(t: Table) -> PointLoad:
    zero = (0.0, 0.0, 0.0)
    return PointLoad(node=t.integer("node"), force=t.vector("force", zero),
                     moment=t.vector("moment", zero))


def _discretisation(t: Table | None) -> Discretisation:
    if t is None:
        return Discretisation(bodies=DEFAULT_BODIES)
    if t.has("bodies") and t.has("max_body_length"):
        t.fail("max_body_length", t.data["max_body_length"],
               "give exactly one of bodies or max_body_length, not both")
    grading = t.choice("grading", GRADINGS, default="uniform")
    min_len = t.number("min_body_length", rule="positive") if t.has("min_body_length") \
        else None
    if min_len is not None and grading != "curvature":
        t.fail("min_body_length", min_len, "only allowed with grading = 'curvature'")
    planar_value = t.get("planar", "auto")
    if isinstance(planar_value, bool):  # planar = true / false reads as on / off
        planar = "on" if planar_value else "off"
    else:
        planar = t.choice("planar", PLANAR_MODES, default="auto")
    extra = dict(grading=grading, min_body_length=min_len, planar=planar)
    if t.has("bodies"):
        bodies = t.integer("bodies", minimum=1)
        problem = body_count_problem(bodies)
        if problem:
            t.fail("bodies", bodies, problem)
        return Discretisation(bodies=bodies, **extra)
    if t.has("max_body_length"):
        return Discretisation(max_body_length=t.number("max_body_length", rule="positive"),
                              **extra)
    raise SceneError(t.file, t.path, t.data, "give exactly one of bodies or max_body_length")


def _waves(t: Table | None, env: Environment) -> Waves | None:
    if t is None:
        return None
    if env.medium != "water":
        raise SceneError(t.file, t.path, t.data, "not allowed when medium = 'air' (waves need "
                         "water)")
    kind = t.choice("type", WAVE_TYPES, what="wave type")
    own, other = ((REGULAR_WAVE_KEYS, JONSWAP_WAVE_KEYS) if kind == "regular"
                  else (JONSWAP_WAVE_KEYS, REGULAR_WAVE_KEYS))
    for name in t.data:
        if name in other:
            t.fail(name, t.data[name], f"not used by {kind} waves (their keys are "
                   f"{', '.join(own + ('direction',))})")
    direction = math.radians(t.number("direction", 0.0))
    if t.data.get("stretching") in STRETCHING_ALIASES:
        t.data = {**t.data, "stretching": STRETCHING_ALIASES[t.data["stretching"]]}
    stretching = t.choice("stretching", STRETCHING_METHODS, "none", what="stretching")
    if kind == "regular":
        what = " (regular waves need their height H and period T)"
        return Waves(type=kind, height=t.number("height", rule="positive", what=what),
                     period=t.number("period", rule="positive", what=what),
                     direction=direction, phase=math.radians(t.number("phase", 0.0)),
                     stretching=stretching)
    d = Waves(type=kind, height=0.0, period=0.0)
    what = " (jonswap waves need their significant_height Hs and peak_period Tp)"
    gamma = t.number("gamma", d.gamma)
    if not GAMMA_RANGE[0] <= gamma <= GAMMA_RANGE[1]:
        t.fail("gamma", t.data["gamma"], "must be in the closed interval [1, 7] (the range of "
               "the DNV-RP-C205 JONSWAP normalisation)")
    return Waves(type=kind, height=t.number("significant_height", rule="positive", what=what),
                 period=t.number("peak_period", rule="positive", what=what),
                 direction=direction, gamma=gamma,
                 components=t.integer("components", d.components, minimum=1,
                                       maximum=(MAX_WAVE_COMPONENTS, "the wave kinematics cost "
                                                "one evaluation per component, body and step; "
                                                "200 resolve a JONSWAP spectrum")),
                 seed=t.integer("seed", d.seed, minimum=0,
                                maximum=(2**64 - 1, "seeds are 64-bit")),
                 stretching=stretching)


def _dynamics(t: Table | None) -> DynamicsSettings:
    d = DynamicsSettings()
    if t is None:
        return d
    rho_inf = t.number("rho_inf", d.rho_inf)
    if not 0.0 <= rho_inf <= 1.0:
        t.fail("rho_inf", t.data["rho_inf"], "must be in the closed interval [0, 1]")
    return DynamicsSettings(
        integrator=t.choice("integrator", INTEGRATORS, d.integrator, what="integrator"),
        time_step=t.number("time_step", d.time_step, "positive"),
        rho_inf=rho_inf,
        rayleigh_mass=t.number("rayleigh_mass", d.rayleigh_mass, "non_negative"),
        rayleigh_stiffness=t.number("rayleigh_stiffness", d.rayleigh_stiffness, "non_negative"),
        quadratic_velocity_terms=t.boolean("quadratic_velocity_terms",
                                           d.quadratic_velocity_terms),
        max_newton_iterations=t.integer("max_newton_iterations", d.max_newton_iterations,
                                        minimum=1, maximum=ITERATIONS_LIMIT),
        newton_tolerance=t.number("newton_tolerance", d.newton_tolerance, "positive"),
        max_halvings=t.integer("max_halvings", d.max_halvings, minimum=0,
                               maximum=HALVINGS_LIMIT),
    )


def _statics(t: Table | None) -> StaticsSettings:
    d = StaticsSettings()
    if t is None:
        return d
    return StaticsSettings(
        start=t.choice("start", STARTS, d.start, what="start"),
        increments=t.integer("increments", d.increments, minimum=1,
                             maximum=(MAX_INCREMENTS, "each increment is a full Newton solve "
                                      "(~5 iterations of ~45 us per body each); more than "
                                      f"{MAX_INCREMENTS} equal increments never help where "
                                      "cutbacks do not")),
        force_tolerance=t.number("force_tolerance", d.force_tolerance, "positive"),
        displacement_tolerance=t.number("displacement_tolerance", d.displacement_tolerance,
                                        "positive"),
        max_iterations=t.integer("max_iterations", d.max_iterations, minimum=1,
                                 maximum=ITERATIONS_LIMIT),
        cutbacks=t.integer("cutbacks", d.cutbacks, minimum=0, maximum=HALVINGS_LIMIT),
    )


# ----------------------------------------------------------------------------------------
# Public entry points
# ----------------------------------------------------------------------------------------

def scene_from_dict(data: dict, file: str | Path | None = None) -> Scene:
    """Validate a parsed scene (the dict ``tomllib`` gives for a scene file) into a
    :class:`Scene`. ``file`` is used in error messages, as the default name (its stem) and
    is stored as ``Scene.path``. All quantities SI (m, N, kg, Pa, s), z up, z = 0 at MWL.
    Raises :class:`SceneError` on any problem; issues a :class:`PlausibilityWarning` for
    each value that is allowed but suspect (only when the scene is valid)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PlausibilityWarning)
        scene = _scene_from_dict(data, file)
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return scene


def _scene_from_dict(data: dict, file: str | Path | None) -> Scene:
    file = str(file) if file is not None else None
    if not isinstance(data, dict):
        raise SceneError(file, "<file>", data, "expected a table of scene tables")
    root = Table(data, "", file)
    root.check_keys("")
    header = root.table("scene", "scene", required=False) or Table({}, "scene", file)
    env = root.table("environment", "environment", required=False) or \
        Table({}, "environment", file)
    line = root.table("line", "line")
    environment = _environment(env)
    default_name = _CONTROL.sub("_", Path(file).stem) if file else "scene"
    scene = Scene(
        name=_plain_text(header, "name", default_name, MAX_NAME, ""),
        description=_plain_text(header, "description", "", MAX_DESCRIPTION, "\t\n\r"),
        environment=environment,
        sections=tuple(_section(s, environment) for s in _nonempty(line.tables("sections", "line.sections[]"),
                                                      line, "sections")),
        top=_end(root.table("top", "end")),
        bottom=_end(root.table("bottom", "end")),
        point_loads=tuple(_point_load(p) for p in
                          root.tables("point_loads", "point_loads[]", required=False)),
        discretisation=_discretisation(root.table("discretisation", "discretisation",
                                                  required=False)),
        statics=_statics(root.table("statics", "statics", required=False)),
        path=file,
        waves=_waves(root.table("waves", "waves", required=False), environment),
        dynamics=_dynamics(root.table("dynamics", "dynamics", required=False)),
    )
    check_scene(scene, file)
    plausibility(scene, file)
    return scene


MAX_NAME = 200  # characters of a scene name (it becomes the FMU's model identifier)
MAX_DESCRIPTION = 10_000
_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f]")


def _plain_text(t: Table, name: str, default: str, max_length: int, allowed: str) -> str:
    """A string key without control characters (other than ``allowed``): a scene's name
    and description reach the terminal, file names and the FMU's model description, where
    an escape sequence would act instead of being shown."""
    value = t.string(name, default)
    bad = next((c for c in _CONTROL.findall(value) if c not in allowed), None)
    if bad is not None:
        t.fail(name, value, f"must not contain control characters (found {bad!r} at "
                            f"position {value.index(bad)})")
    if len(value) > max_length:
        t.fail(name, value, f"at most {max_length} characters, got {len(value)}")
    return value


def _nonempty(items: list[Table], t: Table, name: str) -> list[Table]:
    if not items:
        t.fail(name, [], "at least one section is required")
    return items


def load_scene(path: str | Path) -> Scene:
    """Read and validate a TOML scene file (SI units, z up, z = 0 at mean water level).
    Raises :class:`SceneError` (key ``"<file>"``) if the file is missing or not TOML, and
    for every content problem (see :func:`scene_from_dict`)."""
    path = Path(path)
    try:
        raw = read_regular_file(path, MAX_SCENE_BYTES, "scene file")
        data = tomllib.loads(raw.decode("utf-8"))
    except FileNotFoundError:
        raise SceneError(path, "<file>", str(path), "file not found") from None
    except InputFileError as exc:
        raise SceneError(path, "<file>", str(path), str(exc)) from None
    except OSError as exc:
        raise SceneError(path, "<file>", str(path), f"cannot read file: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(path, "<file>", str(path), f"not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise SceneError(path, "<file>", str(path), f"not valid UTF-8 text: {exc}") from None
    except RecursionError:
        raise SceneError(path, "<file>", str(path), "not a scene: arrays or tables nested "
                         "deeper than the TOML reader can follow (a scene nests at most 3 "
                         "levels)") from None
    return scene_from_dict(data, path)
