"""What a scene file may hold: the allowed keys of every table, the value rules and the
magnitude bounds, and :class:`Table`, the reader of one TOML table that names the full key
of every error (``line.sections[1].wall_thickness``); also the pipe-geometry formula of
the geometry route."""
from __future__ import annotations

import difflib
import math
import numbers
import re
from typing import NoReturn

from ..errors import MISSING, SceneError, did_you_mean, type_name
from ..limits import MAX_HALVINGS, MAX_ITERATIONS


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


class Table:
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

    def table(self, name: str, schema: str, required: bool = True) -> Table | None:
        value = self.get(name, MISSING if required else None)
        if value is None:
            return None
        if not isinstance(value, dict):
            self.fail(name, value, f"expected a table, got {type_name(value)}")
        sub = Table(value, self.key(name), self.file)
        sub.check_keys(schema)
        return sub

    def tables(self, name: str, schema: str, required: bool = True) -> list[Table]:
        value = self.get(name, MISSING if required else [])
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, dict) for v in value):
            self.fail(name, value, f"expected an array of tables ([[{self.key(name)}]])")
        subs = [Table(v, f"{self.key(name)}[{i}]", self.file) for i, v in enumerate(value)]
        for sub in subs:
            sub.check_keys(schema)
        return subs


ITERATIONS_LIMIT = (MAX_ITERATIONS, "Newton converges in a handful of iterations or not at all")
HALVINGS_LIMIT = (MAX_HALVINGS, f"{MAX_HALVINGS} halvings already take a step down to ~1e-9 of "
             "itself")


def _choice_message(value: str, options: tuple[str, ...], what: str) -> str:
    msg = f"unknown {what}; expected one of {', '.join(options)}"
    close = difflib.get_close_matches(value, list(options), n=1)
    return msg + (f"; did you mean {close[0]!r}?" if close else "")


def _check_number(t: Table, name: str, value: object, rule: str | None) -> float:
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
EXTENT = (1e6, "m", "beyond 1000 km the model's flat seabed and uniform gravity do not hold")
_COEFFICIENT = (100.0, "", "hydrodynamic coefficients are of order 1")
_BOUNDS: dict[str, tuple[float, str, str]] = {
    "environment.gravity": (1e3, "m/s^2", "that is over 100 g (the Sun's surface: 274 m/s^2)"),
    "environment.water_depth": EXTENT,
    "environment.water_density": (1.4e4, "kg/m^3",
                                  "no liquid is denser (mercury: 13,534 kg/m^3)"),
    "environment.current[].depth": EXTENT,
    "environment.current[].velocity": (100.0, "m/s", "ocean currents stay below ~3 m/s"),
    "environment.seabed.stiffness": (1e12, "Pa/m", "seabed stiffness kBot is ~1e4..1e8 Pa/m"),
    "environment.seabed.damping": (1e12, "Pa.s/m", "seabed damping cBot is ~1e3..1e7 Pa.s/m"),
    "environment.seabed.friction_axial": (100.0, "", "Coulomb coefficients are of order 1"),
    "environment.seabed.friction_lateral": (100.0, "", "Coulomb coefficients are of order 1"),
    "line.sections[].length": EXTENT,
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
    "line.sections[].max_body_length": EXTENT,
    "end.position": EXTENT,
    "end.stiffness": (1e15, "N.m/rad", "flexjoints are ~1e4..1e8 N.m/rad; use a clamped end "
                      "for a rigid one"),
    "end.tension": (1e10, "N", "a million tonnes; the largest tensioners hold ~1e7 N"),
    "point_loads[].force": (1e10, "N", "a million tonnes"),
    "point_loads[].moment": (1e12, "N.m", "a million tonnes at 100 m"),
    "discretisation.max_body_length": EXTENT,
    "discretisation.min_body_length": EXTENT,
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
