"""The scene's dataclasses: what a user describes (environment, sections, ends, loads,
discretisation, statics and dynamics settings, waves), in SI units, global frame z up,
z = 0 at mean water level; node 0 is the top (vessel) end, node N the bottom end. No
parsing, no checks: :mod:`pipeline_fmu.scene.parse` builds them from a file."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..linetype import PipeSpec
    from ..waves import WaveField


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
    # body fully submerged wherever it is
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
        from ..waves import irregular_wave, regular_wave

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
        from ..waves import WaveField

        env = self.environment
        if self.waves is None:
            return WaveField.none(depth=env.water_depth, g=env.gravity)
        return self.waves.field(env.water_depth, env.gravity)
