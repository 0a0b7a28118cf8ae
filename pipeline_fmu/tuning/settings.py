"""The tuner's vocabulary: its defaults, its errors, one point of the settings space
(:class:`Setting`), an evaluated point (:class:`Candidate`) and the result
(:class:`TuningResult`), with the rule that picks the winner (:func:`choose`)."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Callable, Iterable

import numpy as np

from ..scene import Scene

BODY_LADDER: tuple[int, ...] = (10, 15, 20, 30, 40, 60, 80, 100, 150, 200, 300, 400, 600,
                                800, 1000)
DT_LADDER: tuple[float, ...] = (0.2, 0.1, 0.05, 0.02, 0.01)  # s
DEFAULT_GRADINGS: tuple[str, ...] = ("uniform", "curvature")
DEFAULT_PLANAR: tuple[str, ...] = ("auto", "off")
DEFAULT_MAX_BODIES = 200
DEFAULT_TOLERANCE = 0.01  # 1 %
MAX_DEFAULT_DURATION = 100.0  # s, the default duration is the motion length capped here
DEFAULT_T_FROM_FRACTION = 0.2  # of the duration
CONVERGENCE_FRACTION = 0.1  # the reference should agree with its coarser refinement to tol/10
RETIME_REPEATS = 3
TIMING_TIE = 0.10  # wall times within 10 % of each other are a tie (timing noise)
REFERENCE_PLANAR = "off"

STATIC_KEYS = ("top_tension", "bending_moment_max", "touchdown_arc_length")
KEY_LABELS = {"top_tension_max": "Tmax", "top_tension_min": "Tmin",
              "bending_moment_max": "Mmax", "touchdown_excursion": "TDx",
              "top_tension_rms": "Trms", "top_tension": "T0",
              "touchdown_arc_length": "TDP"}
NO_INTERNAL_MODES = ("internal modes per body: not implemented (each body carries its 6 "
                     "static interface modes only)")


class TuningInputError(ValueError):
    """Bad tuning input (arguments, a motion that does not fit the scene); exit code 2."""


class TuningError(RuntimeError):
    """The tuning could not finish (the reference failed, nothing passed); exit code 1."""


@dataclass(frozen=True, order=True)
class Setting:
    """One point of the settings space. ``dt`` [s] and ``rho_inf`` [-] are None when only
    statics are tuned."""

    bodies: int
    grading: str = "uniform"
    planar: str = "auto"
    dt: float | None = None
    rho_inf: float | None = None

    def label(self) -> str:
        text = f"{self.bodies} bodies, {self.grading}, planar {self.planar}"
        if self.dt is not None:
            text += f", dt {self.dt:g} s"
        if self.rho_inf is not None:
            text += f", rho_inf {self.rho_inf:g}"
        return text

    def apply(self, scene: Scene) -> Scene:
        """``scene`` with these settings in [discretisation] and [dynamics]."""
        disc = scene.discretisation
        min_len = disc.min_body_length if self.grading == "curvature" else None
        new_disc = dataclasses.replace(disc, bodies=int(self.bodies), max_body_length=None,
                                       grading=self.grading, min_body_length=min_len,
                                       planar=self.planar)
        dyn = scene.dynamics
        if self.dt is not None:
            dyn = dataclasses.replace(dyn, time_step=float(self.dt))
        if self.rho_inf is not None:
            dyn = dataclasses.replace(dyn, rho_inf=float(self.rho_inf))
        return dataclasses.replace(scene, discretisation=new_disc, dynamics=dyn)


CostFunction = Callable[[Setting, int], float]
"""(setting, bodies actually built) -> the cost [s] that ranks candidates, in place of the
measured wall time."""


@dataclass(frozen=True)
class StaticKeyOutputs:
    """The statics key outputs: static top tension [N], largest bending moment [N.m] and
    touchdown arc length from the top [m] (nan without seabed contact)."""

    top_tension: float
    bending_moment_max: float
    touchdown_arc_length: float

    def as_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


@dataclass
class Candidate:
    """One evaluated setting. ``wall_time`` [s]: stepping (statics-only tuning: the statics
    solve), nan when failed; ``errors`` in % of the reference per key output (nan where the
    reference has nothing to compare, inf where the run lost it); ``status`` one of "ok",
    "inaccurate", "failed", "reference", "refinement" (the convergence partner when it is
    not a search candidate)."""

    setting: Setting
    n_bodies: int  # bodies actually built (section max_body_length may raise the count)
    wall_time: float  # s
    outputs: dict[str, float] | None
    errors: dict[str, float] = field(default_factory=dict)
    worst_percent: float = float("nan")  # largest error [%] (tolerance is a fraction)
    status: str = "failed"
    message: str = ""
    role: str = ""  # "scene" for the scene as given, "chosen", "" otherwise


@dataclass(frozen=True)
class Convergence:
    """Change [%] of each key output between the two finest refinements (the reference and
    the setting one refinement coarser) and whether all are <= ``limit`` [%]."""

    coarser: Setting
    changes: dict[str, float]
    limit: float  # %, tolerance / 10
    ok: bool


@dataclass
class TuningResult:
    """Everything the tuner did. ``tolerance`` is a fraction (0.01 = 1 %); times [s]."""

    mode: str  # "dynamics" or "statics"
    tolerance: float
    duration: float | None
    t_from: float | None
    keys: tuple[str, ...]
    reference: Candidate
    convergence: Convergence
    candidates: list[Candidate]  # search order; the scene as given is one of them
    chosen: Candidate | None
    chosen_wall_time: float  # s, median of RETIME_REPEATS runs (nan if none chosen)
    scene_candidate: Candidate | None
    scene_wall_time: float  # s, median of RETIME_REPEATS runs of the scene as given
    notes: list[str] = field(default_factory=list)

    def tuned_scene(self, scene: Scene) -> Scene:
        """``scene`` with the chosen settings, named :func:`tuned_name`."""
        if self.chosen is None:
            raise TuningError("no candidate is within the tolerance")
        return dataclasses.replace(self.chosen.setting.apply(scene),
                                   name=tuned_name(scene.name))


def tuned_name(name: str) -> str:
    """``<name>_tuned`` (a name that already ends so is kept)."""
    return name if name.endswith("_tuned") else f"{name}_tuned"


def choose(candidates: Iterable["Candidate"], tie: float = TIMING_TIE) -> "Candidate | None":
    """The tuner's choice among passing candidates: of those whose wall time is within
    ``tie`` (a fraction) of the cheapest one, a tie in cost, the most accurate (smallest
    worst error; on equal errors the cheaper)."""
    ok = [c for c in candidates if c.status == "ok" and np.isfinite(c.wall_time)]
    if not ok:
        return None
    fastest = min(c.wall_time for c in ok)
    tied = [c for c in ok if c.wall_time <= fastest * (1.0 + tie)]
    return min(tied, key=lambda c: (c.worst_percent, c.wall_time))


def parse_tolerance(text: str) -> float:
    """``"1%"`` or ``"0.01"`` -> 0.01 (a fraction in (0, 1))."""
    raw = str(text).strip()
    try:
        value = float(raw[:-1]) / 100.0 if raw.endswith("%") else float(raw)
    except ValueError:
        raise TuningInputError(f"tolerance {text!r}: expected a fraction like 0.01 or a "
                               f"percentage like 1%") from None
    if not (math.isfinite(value) and 0.0 < value < 1.0):
        raise TuningInputError(f"tolerance {text!r}: must lie between 0 and 100 % "
                               f"(exclusive)")
    return value


def parse_list(text: str, kind, what: str) -> list:
    """A comma list of ``kind`` values (``what`` names the option in the message)."""
    try:
        items = [kind(p) for p in str(text).split(",") if p.strip()]
    except ValueError:
        raise TuningInputError(f"{what} {text!r}: expected a comma list") from None
    if not items:
        raise TuningInputError(f"{what} {text!r}: expected at least one value")
    return items
