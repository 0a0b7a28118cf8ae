"""Scene files: the one input a user writes.

A scene is a TOML file (``models/*.toml``). Units are SI throughout. The global frame
has z up and z = 0 at mean water level; the seabed is the plane z = -water_depth.
Node 0 is the top (vessel) end, node N the bottom end.

``load_scene(path)`` parses and validates a file into the frozen dataclasses below.
Every problem is reported as a :class:`SceneError` naming the file, the key (with its
table path), the bad value and what was expected.
"""
from __future__ import annotations

import difflib
import math
import numbers
import re
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np

from .limits import (MAX_HALVINGS, MAX_INCREMENTS, MAX_ITERATIONS, MAX_SCENE_BYTES,
                     MAX_WAVE_COMPONENTS, InputFileError, PlausibilityWarning,
                     body_count_problem, read_regular_file)
from .errors import MISSING, SceneError, did_you_mean, short_repr, type_name
from .grading import DEFAULT_BODIES, body_counts, body_counts_uniform, node_count, resolve_node
from .linetype import BuoyancyModules, Layer, PipeSpec, section_properties
from .plane import scene_plane_reason
from .results import atomic_write_text

if TYPE_CHECKING:
    from .waves import WaveField

END_TYPES = ("clamped", "pinned", "flexjoint", "tensioner", "free")
STARTS = ("catenary", "straight")
WAVE_TYPES = ("regular", "jonswap")
# wave kinematics above the mean water level (pipeline_fmu.stretching, DNV-RP-C205 3.3.3),
# the names: "vertical" = linear extrapolation from z = 0 ("extrapolation" is
# accepted for it, DNV's name; DNV's "vertical stretching" is "none" here)
STRETCHING_METHODS = ("none", "vertical", "wheeler")
STRETCHING_ALIASES = {"extrapolation": "vertical"}
INTEGRATORS = ("generalized-alpha", "explicit")


@dataclass(frozen=True)
class Seabed:
    """Flat seabed at z = -water_depth. MoorDyn's convention: force per unit length
    = stiffness * D * penetration + damping * D * penetration rate."""

    stiffness: float = 3.0e6  # Pa/m  (kBot)
    damping: float = 3.0e5  # Pa.s/m (cBot)
    friction_axial: float = 0.0  # Coulomb coefficient [-]
    friction_lateral: float = 0.0  # Coulomb coefficient [-]


@dataclass(frozen=True)
class Environment:
    gravity: float = 9.81  # m/s^2, acts in -z
    medium: str = "water"  # "water" or "air"
    water_depth: float = np.inf  # m; inf = no seabed
    water_density: float = 1025.0  # kg/m^3 (0 in air)
    # current profile: depths [m, positive down from MWL, increasing] and velocities [m/s, global]
    current_depths: tuple[float, ...] = ()
    current_velocities: tuple[tuple[float, float, float], ...] = ()
    seabed: Seabed | None = None  # None = no seabed contact
    # bodies near the water surface get buoyancy, added mass and hydrodynamic loads on their
    # wetted length only, the dry weight above it (pipeline_fmu.waterline); False = every
    # body fully submerged wherever it is (the model before issue 12)
    partial_submergence: bool = True

    def current_at(self, z: np.ndarray) -> np.ndarray:
        """Current velocity [m/s] at heights z (global, z up), linear in depth, held constant
        beyond the profile ends. Shape (..., 3). Zero where there is no profile or in air."""
        z = np.asarray(z, dtype=float)
        out = np.zeros(z.shape + (3,))
        if not self.current_depths or self.medium == "air":
            return out
        depth = -z
        d = np.asarray(self.current_depths)
        v = np.asarray(self.current_velocities)
        for c in range(3):
            out[..., c] = np.interp(depth, d, v[:, c])
        out[z > 0.0] = 0.0
        return out


@dataclass(frozen=True)
class Section:
    """One uniform stretch of line. Properties per unit length, resolved from either the
    geometry-and-material route or the direct route at load time."""

    length: float  # m (unstretched)
    EA: float  # N
    EI: float  # N.m^2 (same in both bending planes)
    GJ: float  # N.m^2
    mass_per_length: float  # kg/m, structure + contents
    outer_diameter: float  # m, hydrodynamic (drag, added mass, buoyancy)
    drag_normal: float = 1.2  # Cd normal [-]
    drag_tangential: float = 0.008  # Cd tangential [-], MoorDyn convention (on pi*D)
    added_mass_normal: float = 1.0  # Ca normal [-]
    max_body_length: float | None = None  # m, optional per-section refinement
    name: str = ""
    buoyancy_diameter: float | None = None  # m, displaced volume (None: outer_diameter)
    # the pipe as specified (geometry route): for wall tension and stresses; not part of
    # equality (two sections with the same properties model the same line)
    pipe: PipeSpec | None = field(default=None, compare=False)

    def submerged_weight(self, env: Environment) -> float:
        """Weight minus buoyancy per unit length [N/m] (positive = sinks)."""
        rho = env.water_density if env.medium == "water" else 0.0
        d = self.buoyancy_diameter if self.buoyancy_diameter is not None else self.outer_diameter
        return (self.mass_per_length - rho * np.pi * d**2 / 4.0) * env.gravity


@dataclass(frozen=True)
class End:
    """An end of the line. ``axis`` is a unit vector (global) pointing from the end into the
    line for clamped, flexjoint and tensioner ends (the line's tangent direction leaving
    the end); None for pinned and free ends unless given."""

    type: str  # one of END_TYPES
    position: tuple[float, float, float]  # m, global
    axis: tuple[float, float, float] | None = None
    stiffness: float = 0.0  # flexjoint rotational stiffness [N.m/rad]
    tension: float = 0.0  # tensioner force [N] pulling the line end outwards along -axis


@dataclass(frozen=True)
class PointLoad:
    """A dead (fixed-direction) load at a node. ``node`` is an index (negative counts from
    the bottom end, -1 = node N); it is resolved against the discretisation."""

    node: int
    force: tuple[float, float, float] = (0.0, 0.0, 0.0)  # N, global
    moment: tuple[float, float, float] = (0.0, 0.0, 0.0)  # N.m, global


GRADINGS = ("uniform", "curvature")
PLANAR_MODES = ("auto", "on", "off")


@dataclass(frozen=True)
class Discretisation:
    """How the line is cut into bodies, from ``[discretisation]``.

    ``grading``: "uniform" (equal bodies per section) or "curvature" (short bodies where
    the static line bends, long ones in between; see :mod:`pipeline_fmu.grading`), with
    ``min_body_length`` [m] as the shortest body it may make. ``planar``: solve 3 degrees
    of freedom per node instead of 6 when the scene lies in one vertical plane: "auto"
    (when the scene and the motion are planar), "on" (required: a scene or motion that is
    not planar is an error) or "off"."""

    bodies: int | None = None  # total number of bodies, or
    max_body_length: float | None = None  # m
    grading: str = "uniform"  # one of GRADINGS
    min_body_length: float | None = None  # m, curvature grading only
    planar: str = "auto"  # one of PLANAR_MODES


@dataclass(frozen=True)
class StaticsSettings:
    start: str = "catenary"  # one of STARTS
    increments: int = 1
    force_tolerance: float = 1e-6  # relative residual: |r| / |loads|
    displacement_tolerance: float = 1e-8  # relative increment: |dx| / line length
    max_iterations: int = 50  # per increment
    cutbacks: int = 6  # halvings of a load increment that fails, before giving up


@dataclass(frozen=True)
class Waves:
    """Linear (Airy) waves, from the optional ``[waves]`` table (water only). Angles are
    stored in radians (the file gives degrees).

    ``type = "regular"``: one wave of height ``height`` H [m] and period ``period`` T [s]
    with ``phase`` [rad]. ``type = "jonswap"``: a long-crested random-phase sea from the
    JONSWAP spectrum with ``height`` = Hs [m], ``period`` = Tp [s], peak enhancement
    ``gamma``, ``components`` frequencies and random ``seed``. ``direction`` [rad] is the
    propagation direction, from +x towards +y. ``stretching`` continues the kinematics
    above the mean water level (:mod:`pipeline_fmu.stretching`)."""

    type: str  # one of WAVE_TYPES
    height: float  # m: H (regular) or Hs (jonswap)
    period: float  # s: T (regular) or Tp (jonswap)
    direction: float = 0.0  # rad, from +x towards +y
    gamma: float = 3.3  # jonswap only
    components: int = 200  # jonswap only
    seed: int = 0  # jonswap only
    phase: float = 0.0  # rad, regular only
    stretching: str = "none"  # one of STRETCHING_METHODS, kinematics above z = 0

    def field(self, depth: float, g: float = 9.81) -> WaveField:
        """The :class:`pipeline_fmu.waves.WaveField` of these waves in water of ``depth``
        [m] (``inf`` = deep) under gravity ``g`` [m/s^2]."""
        from .waves import irregular_wave, regular_wave

        if self.type == "regular":
            return regular_wave(self.height, self.period, self.direction, depth, g,
                                self.phase)
        if self.type == "jonswap":
            return irregular_wave(self.height, self.period, self.gamma, self.direction, depth,
                                  g, n_components=self.components, seed=self.seed)
        raise ValueError(f"unknown wave type {self.type!r}; expected one of "
                         f"{', '.join(WAVE_TYPES)}")


@dataclass(frozen=True)
class DynamicsSettings:
    """Time integration settings, from the optional ``[dynamics]`` table."""

    integrator: str = "generalized-alpha"  # one of INTEGRATORS
    time_step: float = 0.05  # s
    rho_inf: float = 0.8  # generalized-alpha spectral radius at infinite frequency, [0, 1]
    rayleigh_mass: float = 0.0  # 1/s: structural damping C = a M + b K, a
    rayleigh_stiffness: float = 0.0  # s: b
    quadratic_velocity_terms: bool = True  # keep gyroscopic/centrifugal/Coriolis inertia
    max_newton_iterations: int = 20  # per time step
    newton_tolerance: float = 1e-6  # out-of-balance force relative to the total weight
    max_halvings: int = 4  # step halvings when Newton fails, before giving up


@dataclass(frozen=True)
class Scene:
    name: str
    environment: Environment
    sections: tuple[Section, ...]
    top: End
    bottom: End
    point_loads: tuple[PointLoad, ...] = ()
    discretisation: Discretisation = field(default_factory=Discretisation)
    statics: StaticsSettings = field(default_factory=StaticsSettings)
    path: str | None = None
    description: str = ""
    waves: Waves | None = None  # None = still water
    dynamics: DynamicsSettings = field(default_factory=DynamicsSettings)

    @property
    def length(self) -> float:
        return float(sum(s.length for s in self.sections))

    def wave_field(self) -> WaveField:
        """The scene's waves as a :class:`pipeline_fmu.waves.WaveField` for its water
        depth and gravity; the empty field if there are no waves."""
        from .waves import WaveField

        env = self.environment
        if self.waves is None:
            return WaveField.none(depth=env.water_depth, g=env.gravity)
        return self.waves.field(env.water_depth, env.gravity)


# ----------------------------------------------------------------------------------------
# Schema: the allowed keys of every table. Table paths use "[]" for array-of-tables items.
# ----------------------------------------------------------------------------------------

MEDIA = ("water", "air")
AXIS_REQUIRED = ("clamped", "flexjoint", "tensioner")
REACH_STRETCH = 0.01  # ends may be at most 1 % further apart than the unstretched length
SEABED_TOLERANCE = 1e-9  # m, an end may sit this far below the seabed plane
DEFAULT_POISSON = 0.3

SECTION_COMMON_KEYS = ("name", "length", "outer_diameter", "drag_normal", "drag_tangential",
                       "added_mass_normal", "max_body_length")
GEOMETRY_KEYS = ("wall_thickness", "youngs_modulus", "poisson_ratio", "steel_density",
                 "contents_density", "internal_pressure", "yield_strength", "coatings",
                 "hydrodynamic_diameter", "buoyancy_modules")  # see pipeline_fmu.linetype
DIRECT_KEYS = ("EA", "EI", "GJ", "mass_per_length", "buoyancy_diameter")
WATER_ONLY_KEYS = ("water_depth", "water_density", "current", "seabed", "partial_submergence")
REGULAR_WAVE_KEYS = ("height", "period", "phase")
JONSWAP_WAVE_KEYS = ("significant_height", "peak_period", "gamma", "components", "seed")
GAMMA_RANGE = (1.0, 7.0)  # DNV-RP-C205 range, where 1 - 0.287 ln(gamma) normalises well

ALLOWED_KEYS: dict[str, tuple[str, ...]] = {
    "": ("scene", "environment", "line", "top", "bottom", "point_loads", "discretisation",
         "statics", "waves", "dynamics"),
    "scene": ("name", "description"),
    "environment": ("gravity", "medium") + WATER_ONLY_KEYS,
    "environment.current[]": ("depth", "velocity"),
    "environment.seabed": ("stiffness", "damping", "friction_axial", "friction_lateral"),
    "line": ("sections",),
    "line.sections[]": SECTION_COMMON_KEYS + GEOMETRY_KEYS + DIRECT_KEYS,
    "line.sections[].coatings[]": ("thickness", "density"),
    "line.sections[].buoyancy_modules": ("outer_diameter", "length", "pitch", "net_buoyancy"),
    "end": ("type", "position", "axis", "stiffness", "tension"),
    "point_loads[]": ("node", "force", "moment"),
    "discretisation": ("bodies", "max_body_length", "grading", "min_body_length", "planar"),
    "statics": ("start", "increments", "force_tolerance", "displacement_tolerance",
                "max_iterations", "cutbacks"),
    "waves": ("type",) + REGULAR_WAVE_KEYS + JONSWAP_WAVE_KEYS + ("direction", "stretching"),
    "dynamics": ("integrator", "time_step", "rho_inf", "rayleigh_mass", "rayleigh_stiffness",
                 "quadratic_velocity_terms", "max_newton_iterations", "newton_tolerance",
                 "max_halvings"),
}

# Value rules: (test, phrase used in the error message).
_RULES = {
    "positive": (lambda x: x > 0.0, "must be positive (> 0)"),
    "non_negative": (lambda x: x >= 0.0, "must not be negative (>= 0)"),
    None: (lambda x: True, ""),
}


def _is_number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


class _Table:
    """A TOML table being read: knows its file and its key path, so that every error
    names the full key (e.g. ``line.sections[1].wall_thickness``). :meth:`fail` is the one
    place errors are raised from."""

    def __init__(self, data: dict, path: str, file: str | None):
        self.data = data
        self.path = path
        self.file = file

    # -- helpers ------------------------------------------------------------------------
    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def fail(self, name: str, value: object, expected: str) -> NoReturn:
        raise SceneError(self.file, self.key(name), value, expected)

    def has(self, name: str) -> bool:
        return name in self.data

    def get(self, name: str, default: object = MISSING, what: str = "") -> object:
        if name in self.data:
            return self.data[name]
        if default is MISSING:
            self.fail(name, MISSING, f"missing required key{what}")
        return default

    def check_keys(self, schema: str) -> None:
        allowed = ALLOWED_KEYS[schema]
        for name in self.data:
            if name not in allowed:
                self.fail(name, self.data[name], "unknown key" + did_you_mean(name, allowed))

    # -- typed readers ------------------------------------------------------------------
    def number(self, name: str, default: object = MISSING, rule: str | None = None,
               what: str = "") -> float:
        value = self.get(name, default, what)
        if value is None and default is None:
            return None  # type: ignore[return-value]
        return _check_number(self, name, value, rule)

    def integer(self, name: str, default: object = MISSING, minimum: int | None = None,
                maximum: tuple[int, str] | None = None) -> int:
        """An integer key; ``maximum`` = (largest allowed, why)."""
        value = self.get(name, default)
        if not isinstance(value, numbers.Integral) or isinstance(value, bool):
            self.fail(name, value, f"expected an integer, got {type_name(value)}")
        if minimum is not None and value < minimum:
            self.fail(name, value, f"must be at least {minimum}")
        if maximum is not None and value > maximum[0]:
            self.fail(name, value, f"must be at most {maximum[0]}: {maximum[1]}")
        return int(value)

    def boolean(self, name: str, default: object = MISSING) -> bool:
        value = self.get(name, default)
        if not isinstance(value, bool):
            self.fail(name, value, f"expected a boolean (true or false), got {type_name(value)}")
        return value

    def string(self, name: str, default: object = MISSING) -> str:
        value = self.get(name, default)
        if not isinstance(value, str):
            self.fail(name, value, f"expected a string, got {type_name(value)}")
        return value

    def choice(self, name: str, options: tuple[str, ...], default: object = MISSING,
               what: str = "value") -> str:
        value = self.string(name, default)
        if value not in options:
            self.fail(name, value, _choice_message(value, options, what))
        return value

    def vector(self, name: str, default: object = MISSING,
               what: str = "") -> tuple[float, float, float] | None:
        value = self.get(name, default, what)
        if value is None and default is None:
            return None
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            self.fail(name, value, "expected a 3-vector [x, y, z] of numbers")
        return tuple(_check_number(self, f"{name}[{i}]", v, None)
                     for i, v in enumerate(value))  # type: ignore[return-value]

    def table(self, name: str, schema: str, required: bool = True) -> _Table | None:
        value = self.get(name, MISSING if required else None)
        if value is None:
            return None
        if not isinstance(value, dict):
            self.fail(name, value, f"expected a table, got {type_name(value)}")
        sub = _Table(value, self.key(name), self.file)
        sub.check_keys(schema)
        return sub

    def tables(self, name: str, schema: str, required: bool = True) -> list[_Table]:
        value = self.get(name, MISSING if required else [])
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, dict) for v in value):
            self.fail(name, value, f"expected an array of tables ([[{self.key(name)}]])")
        subs = [_Table(v, f"{self.key(name)}[{i}]", self.file) for i, v in enumerate(value)]
        for sub in subs:
            sub.check_keys(schema)
        return subs


_ITERATIONS = (MAX_ITERATIONS, "Newton converges in a handful of iterations or not at all")
_HALVINGS = (MAX_HALVINGS, f"{MAX_HALVINGS} halvings already take a step down to ~1e-9 of "
             "itself")


def _choice_message(value: str, options: tuple[str, ...], what: str) -> str:
    msg = f"unknown {what}; expected one of {', '.join(options)}"
    close = difflib.get_close_matches(value, list(options), n=1)
    return msg + (f"; did you mean {close[0]!r}?" if close else "")


def _check_number(t: _Table, name: str, value: object, rule: str | None) -> float:
    if not _is_number(value):
        t.fail(name, value, f"expected a number, got {type_name(value)}")
    try:
        x = float(value)  # type: ignore[arg-type]
    except OverflowError:  # a TOML integer beyond the float range
        x = math.inf
    if not math.isfinite(x):
        t.fail(name, value, "must be a finite number (not nan or inf)")
    test, phrase = _RULES[rule]
    if not test(x):
        t.fail(name, value, phrase)
    bound = _bound(t.key(name))
    if bound is not None and abs(x) > bound[0]:
        limit, unit, why = bound
        t.fail(name, value, f"must be at most {limit:g} {unit} in magnitude: {why}")
    return x


# Magnitudes beyond which a value is not physics any more (or overflows the arithmetic):
# key (table path without indices, top/bottom as "end") -> (limit, unit, reason).
_EXTENT = (1e6, "m", "beyond 1000 km the model's flat seabed and uniform gravity do not hold")
_COEFFICIENT = (100.0, "", "hydrodynamic coefficients are of order 1")
_BOUNDS: dict[str, tuple[float, str, str]] = {
    "environment.gravity": (1e3, "m/s^2", "that is over 100 g (the Sun's surface: 274 m/s^2)"),
    "environment.water_depth": _EXTENT,
    "environment.water_density": (1.4e4, "kg/m^3",
                                  "no liquid is denser (mercury: 13,534 kg/m^3)"),
    "environment.current[].depth": _EXTENT,
    "environment.current[].velocity": (100.0, "m/s", "ocean currents stay below ~3 m/s"),
    "environment.seabed.stiffness": (1e12, "Pa/m", "seabed stiffness kBot is ~1e4..1e8 Pa/m"),
    "environment.seabed.damping": (1e12, "Pa.s/m", "seabed damping cBot is ~1e3..1e7 Pa.s/m"),
    "environment.seabed.friction_axial": (100.0, "", "Coulomb coefficients are of order 1"),
    "environment.seabed.friction_lateral": (100.0, "", "Coulomb coefficients are of order 1"),
    "line.sections[].length": _EXTENT,
    "line.sections[].outer_diameter": (1e4, "m", "a line 10 km wide is no line"),
    "line.sections[].wall_thickness": (5e3, "m", "half the largest diameter allowed"),
    "line.sections[].youngs_modulus": (1.2e12, "Pa", "no material is stiffer (diamond: "
                                       "1.05e12 Pa)"),
    "line.sections[].steel_density": (2.3e4, "kg/m^3", "no material is denser (osmium: "
                                      "22,590 kg/m^3)"),
    "line.sections[].contents_density": (2.3e4, "kg/m^3", "no material is denser (osmium: "
                                         "22,590 kg/m^3)"),
    "line.sections[].EA": (1e14, "N", "stiffer than a solid 10 m diamond bar (8e13 N)"),
    "line.sections[].EI": (1e15, "N.m^2", "stiffer than a solid 10 m diamond bar (5e14 N.m^2)"),
    "line.sections[].GJ": (1e15, "N.m^2", "stiffer than a solid 10 m diamond bar (4e14 N.m^2)"),
    "line.sections[].mass_per_length": (1e6, "kg/m", "a solid steel bar 10 m across is "
                                        "6.2e5 kg/m"),
    "line.sections[].drag_normal": _COEFFICIENT,
    "line.sections[].drag_tangential": _COEFFICIENT,
    "line.sections[].added_mass_normal": _COEFFICIENT,
    "line.sections[].max_body_length": _EXTENT,
    "end.position": _EXTENT,
    "end.stiffness": (1e15, "N.m/rad", "flexjoints are ~1e4..1e8 N.m/rad; use a clamped end "
                      "for a rigid one"),
    "end.tension": (1e10, "N", "a million tonnes; the largest tensioners hold ~1e7 N"),
    "point_loads[].force": (1e10, "N", "a million tonnes"),
    "point_loads[].moment": (1e12, "N.m", "a million tonnes at 100 m"),
    "discretisation.max_body_length": _EXTENT,
    "discretisation.min_body_length": _EXTENT,
    "statics.force_tolerance": (0.1, "", "a relative tolerance that large accepts anything"),
    "statics.displacement_tolerance": (0.1, "", "a relative tolerance that large accepts "
                                       "anything"),
    "waves.height": (100.0, "m", "the highest waves measured are ~30 m"),
    "waves.significant_height": (100.0, "m", "the highest seas measured have Hs ~20 m"),
    "waves.period": (1e4, "s", "ocean waves have periods of 1..30 s"),
    "waves.peak_period": (1e4, "s", "ocean waves have periods of 1..30 s"),
    "waves.direction": (1e6, "deg", "directions are angles in degrees"),
    "waves.phase": (1e6, "deg", "phases are angles in degrees"),
    "dynamics.time_step": (1e4, "s", "a time step of hours resolves no dynamics"),
    "dynamics.rayleigh_mass": (1e3, "1/s", "that damps every motion within a millisecond"),
    "dynamics.rayleigh_stiffness": (1e3, "s", "that damps every elastic motion completely"),
    "dynamics.newton_tolerance": (0.1, "", "a relative tolerance that large accepts anything"),
}


def _bound(key: str) -> tuple[float, str, str] | None:
    """The magnitude bound of a full key such as ``top.position[2]`` or
    ``line.sections[1].length``, or None."""
    norm = re.sub(r"\[\d+\]", "[]", key)
    norm = re.sub(r"^(top|bottom)\.", "end.", norm)
    norm = re.sub(r"\[\]$", "", norm)  # a vector component: the vector's bound
    return _BOUNDS.get(norm)


# ----------------------------------------------------------------------------------------
# Pipe geometry
# ----------------------------------------------------------------------------------------

def pipe_properties(outer_diameter: float, wall_thickness: float, youngs_modulus: float,
                    poisson_ratio: float = DEFAULT_POISSON, steel_density: float = 0.0,
                    contents_density: float = 0.0) -> dict[str, float]:
    """Section properties of a circular tube.

    Inputs in m, m, Pa, -, kg/m^3, kg/m^3. Returns ``EA`` [N], ``EI`` [N.m^2], ``GJ``
    [N.m^2], ``mass_per_length`` [kg/m] (steel + contents) and ``outer_diameter`` [m]:
    A = pi/4 (D^2 - Di^2), Di = D - 2t, EA = E A, EI = E pi/64 (D^4 - Di^4),
    GJ = E / (2 (1 + nu)) * pi/32 (D^4 - Di^4), m = rho_s A + rho_c pi/4 Di^2.
    """
    d, di = outer_diameter, outer_diameter - 2.0 * wall_thickness
    area = math.pi / 4.0 * (d**2 - di**2)
    quartic = d**4 - di**4
    return {
        "EA": youngs_modulus * area,
        "EI": youngs_modulus * math.pi / 64.0 * quartic,
        "GJ": youngs_modulus / (2.0 * (1.0 + poisson_ratio)) * math.pi / 32.0 * quartic,
        "mass_per_length": steel_density * area + contents_density * math.pi / 4.0 * di**2,
        "outer_diameter": d,
    }


# ----------------------------------------------------------------------------------------
# Reading the tables
# ----------------------------------------------------------------------------------------

def _environment(t: _Table) -> Environment:
    gravity = t.number("gravity", 9.81, "positive")
    _suspect_units(t, "gravity", gravity, GRAVITY, "m/s^2", "the Earth's gravity (9.81)",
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
    _suspect_units(t, "water_density", density, WATER_DENSITY, "kg/m^3", "water's density "
                   "(fresh 1000 kg/m^3, sea water 1020..1030)",
                   {"t/m^3 or g/cm^3": 1e3, "lb/ft^3": 16.01846})
    depths, velocities = _current(t)
    seabed_table = t.table("seabed", "environment.seabed", required=False)
    seabed = _seabed(seabed_table) if seabed_table is not None else None
    return Environment(gravity=gravity, medium="water", water_depth=depth,
                       water_density=density, current_depths=depths,
                       current_velocities=velocities, seabed=seabed,
                       partial_submergence=t.boolean("partial_submergence", True))


def _current(t: _Table) -> tuple[tuple[float, ...], tuple[tuple[float, float, float], ...]]:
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


def _seabed(t: _Table) -> Seabed:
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


def _section_route(t: _Table) -> str:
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


def _geometry_properties(t: _Table, env: Environment) -> dict:
    what = " (geometry route)"
    d = t.number("outer_diameter", rule="positive", what=what)
    wall = t.number("wall_thickness", rule="positive", what=what)
    if wall >= d / 2.0:
        t.fail("wall_thickness", t.data["wall_thickness"],
               f"must be less than half the outer diameter ({d / 2.0!r} m)")
    e = t.number("youngs_modulus", rule="positive", what=what)
    _suspect_units(t, "youngs_modulus", e, PIPE_MODULUS, "Pa", "a metal pipe's modulus (steel "
                   "207e9 Pa, titanium 1.1e11, aluminium 7e10)",
                   {"MPa": 1e6, "GPa": 1e9, "psi": 6894.757, "ksi": 6.894757e6})
    nu = t.number("poisson_ratio", DEFAULT_POISSON)
    if not -1.0 < nu < 0.5:
        t.fail("poisson_ratio", t.data["poisson_ratio"], "must be in the open interval (-1, 0.5)")
    rho_s = t.number("steel_density", rule="positive", what=what)
    _suspect_units(t, "steel_density", rho_s, PIPE_DENSITY, "kg/m^3", "a metal pipe's density "
                   "(steel 7850 kg/m^3, titanium 4500, aluminium 2700)",
                   {"t/m^3 or g/cm^3": 1e3, "lb/ft^3": 16.01846})
    rho_c = t.number("contents_density", 0.0, "non_negative")
    return _line_type(t, env, PipeSpec(d, wall, e, nu, rho_s, rho_c))


def _line_type(t: _Table, env: Environment, pipe: PipeSpec) -> dict:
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


# Plausible ranges (warnings outside, not errors): what an offshore line is made of and
# lives in. A value outside, which a unit factor brings inside, is named with that unit.
PIPE_MODULUS = (5e10, 5e11)  # Pa
PIPE_DENSITY = (2000.0, 9000.0)  # kg/m^3
WATER_DENSITY = (990.0, 1050.0)  # kg/m^3: fresh 1000, sea water 1020-1030
GRAVITY = (9.7, 9.9)  # m/s^2 on Earth: 9.78 (equator) .. 9.83 (poles)
MAX_PLAUSIBLE_DIAMETER = 2.0  # m: the widest risers, hoses and buoyancy modules
MIN_SLENDERNESS = 50.0  # line length / outer diameter


def _suspect(file: str | None, key: str, value: object, message: str) -> None:
    warnings.warn(PlausibilityWarning(f"{file or '<scene>'}: {key} = {short_repr(value)}: "
                                      f"{message}"), stacklevel=4)


def _suspect_units(t: _Table, name: str, value: float, plausible: tuple[float, float],
                   unit: str, what: str, factors: dict[str, float]) -> None:
    """Warn when ``value`` [unit] is outside ``plausible``; name the units (factors to SI)
    that would bring it inside."""
    lo, hi = plausible
    if lo <= value <= hi:
        return
    guesses = [f"{value:g} {u} = {value * f:.4g} {unit}" for u, f in factors.items()
               if lo <= value * f <= hi]
    hint = f"; in other units? ({', '.join(guesses)})" if guesses else ""
    _suspect(t.file, t.key(name), value, f"outside {lo:g}..{hi:g} {unit}, {what}{hint}")


def _direct_properties(t: _Table) -> dict[str, float]:
    what = (" (direct route: EA, EI, mass_per_length, outer_diameter; or give wall_thickness, "
            "youngs_modulus, steel_density for the geometry route)")
    ea = t.number("EA", rule="positive", what=what)
    ei = t.number("EI", rule="positive", what=what)
    gj = t.number("GJ", ei / (1.0 + DEFAULT_POISSON), "positive")
    mass = t.number("mass_per_length", rule="positive", what=what)
    d = t.number("outer_diameter", rule="positive", what=what)
    return {"EA": ea, "EI": ei, "GJ": gj, "mass_per_length": mass, "outer_diameter": d,
            "buoyancy_diameter": t.number("buoyancy_diameter", None, "positive")}


def _section(t: _Table, env: Environment) -> Section:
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


def _unit(t: _Table, name: str, v: tuple[float, float, float]) -> tuple[float, float, float]:
    norm = math.hypot(*v)
    if norm == 0.0:
        t.fail(name, list(v), "axis must have non-zero length")
    if abs(norm - 1.0) <= 1e-14:  # already unit: keep bits (normalising is not idempotent)
        return v
    return (v[0] / norm, v[1] / norm, v[2] / norm)


def _end(t: _Table) -> End:
    kind = t.choice("type", END_TYPES, what="end type")
    position = t.vector("position")
    axis = t.vector("axis", MISSING if kind in AXIS_REQUIRED else None,
                    what=f" (a {kind} end needs the unit direction pointing into the line)")
    if axis is not None:
        axis = _unit(t, "axis", axis)
    stiffness = _end_only(t, kind, "flexjoint", "stiffness", "N.m/rad rotational stiffness")
    tension = _end_only(t, kind, "tensioner", "tension", "N tensioner force")
    return End(type=kind, position=position, axis=axis, stiffness=stiffness, tension=tension)


def _end_only(t: _Table, kind: str, owner: str, name: str, what: str) -> float:
    """A key that only one end type uses: required and positive there, forbidden elsewhere."""
    if kind == owner:
        return t.number(name, rule="positive", what=f" (a {owner} end needs its {what})")
    if t.has(name):
        t.fail(name, t.data[name], f"only used by {owner} ends (this end is {kind})")
    return 0.0


def _point_load(t: _Table) -> PointLoad:
    zero = (0.0, 0.0, 0.0)
    return PointLoad(node=t.integer("node"), force=t.vector("force", zero),
                     moment=t.vector("moment", zero))


def _discretisation(t: _Table | None) -> Discretisation:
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


def _waves(t: _Table | None, env: Environment) -> Waves | None:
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


def _dynamics(t: _Table | None) -> DynamicsSettings:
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
                                        minimum=1, maximum=_ITERATIONS),
        newton_tolerance=t.number("newton_tolerance", d.newton_tolerance, "positive"),
        max_halvings=t.integer("max_halvings", d.max_halvings, minimum=0,
                               maximum=_HALVINGS),
    )


def _statics(t: _Table | None) -> StaticsSettings:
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
                                 maximum=_ITERATIONS),
        cutbacks=t.integer("cutbacks", d.cutbacks, minimum=0, maximum=_HALVINGS),
    )


# ----------------------------------------------------------------------------------------
# Whole-scene checks
# ----------------------------------------------------------------------------------------

def _check_scene(scene: Scene, file: str | None) -> None:
    _check_length(scene, file)
    _check_seabed(scene, file)
    _check_reach(scene, file)
    _check_discretisation(scene, file)
    _check_point_loads(scene, file)
    _check_planar(scene, file)


def _check_length(scene: Scene, file: str | None) -> None:
    limit, unit, why = _EXTENT
    if scene.length > limit:
        raise SceneError(file, "line.sections", f"{len(scene.sections)} sections",
                         f"the line is {scene.length:.6g} m long; at most {limit:g} {unit}: "
                         f"{why}")


def _plausibility(scene: Scene, file: str | None) -> None:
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
            _suspect(file, key, d, f"an outer diameter of {d:g} m for a {scene.length:g} m "
                     f"line, wider than any riser or hose (~{MAX_PLAUSIBLE_DIAMETER:g} m)"
                     f"{hint}")
        elif scene.length < MIN_SLENDERNESS * d:
            _suspect(file, key, d, f"the line is only {scene.length / d:.3g} diameters long "
                     f"({scene.length:g} m): a beam model of a slender line needs length >> "
                     "diameter")
    top_z, bottom_z = scene.top.position[2], scene.bottom.position[2]
    if bottom_z > top_z:
        _suspect(file, "bottom.position", list(scene.bottom.position),
                 f"the bottom end (z = {bottom_z:g} m) is above the top end (z = {top_z:g} m): "
                 "node 0 is the top (vessel) end, z is up and 0 at the mean water level, so a "
                 "depth is a negative z")
    env = scene.environment
    if env.seabed is not None:
        w = max(s.submerged_weight(env) for s in scene.sections)
        d = min(s.outer_diameter for s in scene.sections)
        sink = w / (env.seabed.stiffness * d) if w > 0.0 else 0.0
        if sink > d:
            _suspect(file, "environment.seabed.stiffness", env.seabed.stiffness,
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
    root = _Table(data, "", file)
    root.check_keys("")
    header = root.table("scene", "scene", required=False) or _Table({}, "scene", file)
    env = root.table("environment", "environment", required=False) or \
        _Table({}, "environment", file)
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
    _check_scene(scene, file)
    _plausibility(scene, file)
    return scene


MAX_NAME = 200  # characters of a scene name (it becomes the FMU's model identifier)
MAX_DESCRIPTION = 10_000
_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f]")


def _plain_text(t: _Table, name: str, default: str, max_length: int, allowed: str) -> str:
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


def _nonempty(items: list[_Table], t: _Table, name: str) -> list[_Table]:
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
