"""``pipeline-fmu tune``: the cheapest discretisation and time step that keep every key
output within a tolerance of a refined reference ("models no larger than a scene needs").

What is tuned (the settings space)
----------------------------------
- ``bodies``: a ladder of body counts (:data:`BODY_LADDER`, capped by ``max_bodies``);
  one body is one floating-frame beam with its 6 static interface modes. **Internal
  (fixed-interface) modes per body are not implemented in this code**, so they are not a
  tuning dimension;
- ``grading``: ``scene.Discretisation.grading`` ("uniform", "curvature");
- ``planar``: ``scene.Discretisation.planar`` ("auto", "off");
- ``dt``: the generalized-alpha time step [s] (:data:`DT_LADDER`);
- ``rho_inf``: generalized-alpha's spectral radius at infinite frequency (default: the
  scene's own only; give a small set to tune it).

Settings are applied with :func:`dataclasses.replace` on the scene's ``discretisation``
and ``dynamics``, so a grading or planar mode that the line model does not (yet)
distinguish simply yields a duplicate candidate: the search notices identical key
outputs and skips the rest of that group (:attr:`TuningResult.notes`).

What "within tolerance" means
-----------------------------
Dynamics (a motion is given): the five key outputs of :mod:`pipeline_fmu.key_outputs`
(peak / minimum top tension, max bending moment, touchdown excursion, RMS of the dynamic
top tension) over the window t >= ``t_from``; a candidate is *ok* when the worst relative
error against the reference is <= ``tolerance``. Statics only (no motion): the static top
tension, the max bending moment and the touchdown arc length (:class:`StaticKeyOutputs`),
over bodies / grading / planar (no dt or rho_inf).

The reference and its convergence check
---------------------------------------
The reference is refined beyond the finest candidate: ``2 x max_bodies`` bodies and
``dt_min / 2``, with curvature grading (on the riser it converges the touchdown excursion
and the peak bending moment several times faster than uniform bodies: at 400 bodies,
dt 0.05 s, uniform is still 1.3 % off the touchdown excursion, graded 200 and 400 agree to
0.03 %) and ``planar = "off"`` (the full 6 degrees of freedom per node, the safest model). Its convergence is checked by the change of each key
output between the two finest refinements: the reference against (``max_bodies``,
``dt_min``); a change above ``tolerance / 10`` is flagged (:attr:`Convergence.ok`): then
the reference is not much better than the candidates it judges.

Search (no full cross product)
------------------------------
For each group (grading, planar, rho_inf), the time steps are walked from coarse to fine;
for each dt the fewest bodies that pass are found by bisection over the body ladder
(assuming accuracy grows with the body count). A setting with at least as many bodies and
a time step no longer than a setting that already passed is never run (it is at least as
expensive), and a setting is skipped when a run that is no more expensive by construction
(no more bodies, no shorter dt) already took longer than the best passing candidate
(dominated in cost). Failed runs (:class:`~pipeline_fmu.integrators.StepFailure`, statics
that do not converge) are recorded as *failed*, never raised.

Cost = the measured wall time [s] of the run's time stepping (statics excluded; statics
only: the statics solve time), measured once per candidate after a warm-up run (numba
compilation); the chosen candidate and the scene as given are re-timed as the median of 3.
Wall times within :data:`TIMING_TIE` of each other are a tie (the noise of one timing on a
shared machine): of tied candidates the more accurate one (smaller worst error) wins.

The tuned scene is named ``<name>_tuned`` (its FMU gets its own model identifier) and is
written as the input file with only the tuned keys changed (:mod:`pipeline_fmu.tomledit`),
so it keeps the sections as given (geometry, coatings, modules) and every comment.

``tune(..., cost=f)`` ranks by ``f(setting, bodies built)`` instead (:data:`CostFunction`):
a cost model, or, in tests, a deterministic cost so that the choice does not depend on
timing noise.
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
import math
import statistics
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np

from .key_outputs import KEYS as DYNAMIC_KEYS
from .key_outputs import KeyOutputs, key_outputs, relative_errors, worst_error
from .scene import GRADINGS, PLANAR_MODES, Scene, dumps_toml, scene_to_dict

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


# ----------------------------------------------------------------------------------------
# Settings and results
# ----------------------------------------------------------------------------------------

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
    worst: float = float("nan")  # %, largest error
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
    return min(tied, key=lambda c: (c.worst, c.wall_time))


# ----------------------------------------------------------------------------------------
# Evaluation
# ----------------------------------------------------------------------------------------

SAME_RTOL = 1e-9  # key outputs this close are "the same run" (a setting with no effect)


def _same(a: dict[str, float] | None, b: dict[str, float]) -> bool:
    """Two runs' key outputs agree to :data:`SAME_RTOL` (nan matching nan)."""
    if a is None or a.keys() != b.keys():
        return False
    return all((math.isnan(a[k]) and math.isnan(b[k]))
               or abs(a[k] - b[k]) <= SAME_RTOL * max(abs(a[k]), abs(b[k]))
               for k in a)


class _Evaluator:
    """Runs settings (each once, cached) and keeps the statics per discretisation."""

    def __init__(self, scene: Scene, motion, duration: float | None, t_from: float | None,
                 on_run: Callable[[Candidate], None] | None, cost: CostFunction | None = None):
        self.scene = scene
        self.cost = cost
        self.motion = motion
        self.duration = duration
        self.t_from = t_from
        self.on_run = on_run
        self.cache: dict[Setting, Candidate] = {}
        self._statics: dict[tuple, object] = {}
        self._warm: set[tuple] = set()

    @property
    def dynamic(self) -> bool:
        return self.motion is not None

    def _statics_of(self, sc: Scene):
        from .statics import solve_statics

        key = (sc.discretisation,)
        if key not in self._statics:
            try:
                self._statics[key] = solve_statics(sc)
            except Exception as exc:  # recorded per candidate
                self._statics[key] = exc
        res = self._statics[key]
        if isinstance(res, Exception):
            raise res
        return res

    def outputs(self, setting: Setting) -> tuple[dict[str, float], float, int]:
        """(key outputs, cost [s], bodies built) of one run; raises on failure."""
        out, wall, n = self._measure(setting)
        return out, (wall if self.cost is None else float(self.cost(setting, n))), n

    def _measure(self, setting: Setting) -> tuple[dict[str, float], float, int]:
        from .simulation import simulate
        from .statics import solve_statics

        sc = setting.apply(self.scene)
        if not self.dynamic:
            st = solve_statics(sc)
            td = st.touchdown_arc_length
            out = StaticKeyOutputs(st.top_tension, st.max_bending_moment,
                                   float("nan") if td is None else float(td))
            return out.as_dict(), float(st.solve_time), st.positions.shape[0] - 1
        statics = self._statics_of(sc)
        res = simulate(sc, self.motion, self.duration, statics=statics)
        ko: KeyOutputs = key_outputs(res, self.t_from)
        return ko.as_dict(), float(res.wall_time), res.position.shape[1] - 1

    def warm_up(self, setting: Setting) -> None:
        """One short run per (grading, planar) so that numba's compilation is not timed."""
        key = (setting.grading, setting.planar)
        if key in self._warm or not self.dynamic:
            return
        self._warm.add(key)
        from .simulation import simulate

        sc = setting.apply(self.scene)
        try:
            simulate(sc, self.motion, 3 * sc.dynamics.time_step, statics=self._statics_of(sc))
        except Exception:
            pass  # the real run records the failure

    def run(self, setting: Setting, reference: Candidate | None, tolerance: float,
            keys: Sequence[str], status: str | None = None) -> Candidate:
        if setting in self.cache:
            return self.cache[setting]
        from .integrators import StepFailure
        from .statics import StaticsConvergenceError

        self.warm_up(setting)
        try:
            out, cost, n = self.outputs(setting)
        except (StepFailure, StaticsConvergenceError, FloatingPointError,
                np.linalg.LinAlgError, ArithmeticError) as exc:
            cand = Candidate(setting, setting.bodies, float("nan"), None, status="failed",
                             message=f"{type(exc).__name__}: {exc}".splitlines()[0][:200])
        except ValueError as exc:
            if reference is None:  # the reference itself: the input does not fit
                raise TuningInputError(str(exc)) from None
            cand = Candidate(setting, setting.bodies, float("nan"), None, status="failed",
                             message=f"ValueError: {exc}".splitlines()[0][:200])
        else:
            cand = Candidate(setting, n, cost, out)
            if reference is None:
                cand.status = status or "reference"
            else:
                cand.errors = relative_errors(out, reference.outputs, keys)
                cand.worst = worst_error(cand.errors)
                cand.status = status or ("ok" if cand.worst <= 100.0 * tolerance
                                         else "inaccurate")
        self.cache[setting] = cand
        if self.on_run is not None:
            self.on_run(cand)
        return cand

    def retime(self, setting: Setting, repeats: int = RETIME_REPEATS) -> float:
        """Median cost [s] of ``repeats`` fresh runs."""
        times = []
        for _ in range(repeats):
            try:
                times.append(self.outputs(setting)[1])
            except Exception:
                return float("nan")
        return float(statistics.median(times))


# ----------------------------------------------------------------------------------------
# The tuner
# ----------------------------------------------------------------------------------------

def default_duration(motion) -> float:
    """The motion table's length, capped at :data:`MAX_DEFAULT_DURATION` [s]."""
    return float(min(motion.duration, MAX_DEFAULT_DURATION))


def body_ladder(max_bodies: int, ladder: Iterable[int] = BODY_LADDER) -> tuple[int, ...]:
    """The ladder up to ``max_bodies`` (always including ``max_bodies`` itself)."""
    rungs = sorted({int(b) for b in ladder if 1 <= int(b) <= max_bodies} | {int(max_bodies)})
    return tuple(rungs)


def _check_inputs(tolerance: float, dts: Sequence[float] | None, ladder: Sequence[int],
                  gradings: Sequence[str], planars: Sequence[str],
                  rho_infs: Sequence[float]) -> None:
    if not (0.0 < tolerance < 1.0):
        raise TuningInputError(f"tolerance must lie between 0 and 100 % (exclusive), got "
                               f"{tolerance!r}")
    if dts is not None and (not dts or any(not (math.isfinite(d) and d > 0.0) for d in dts)):
        raise TuningInputError(f"time steps must be positive numbers, got {list(dts)}")
    if not ladder or any(b < 1 for b in ladder):
        raise TuningInputError(f"body counts must be >= 1, got {list(ladder)}")
    for g in gradings:
        if g not in GRADINGS:
            raise TuningInputError(f"grading {g!r}: expected one of {', '.join(GRADINGS)}")
    for p in planars:
        if p not in PLANAR_MODES:
            raise TuningInputError(f"planar {p!r}: expected one of {', '.join(PLANAR_MODES)}")
    for r in rho_infs:
        if not 0.0 <= r <= 1.0:
            raise TuningInputError(f"rho_inf {r!r}: must lie in [0, 1]")


def tune(scene: Scene, motion=None, *, tolerance: float = DEFAULT_TOLERANCE,
         duration: float | None = None, t_from: float | None = None,
         max_bodies: int = DEFAULT_MAX_BODIES, ladder: Sequence[int] = BODY_LADDER,
         dts: Sequence[float] = DT_LADDER, gradings: Sequence[str] = DEFAULT_GRADINGS,
         planars: Sequence[str] = DEFAULT_PLANAR, rho_infs: Sequence[float] | None = None,
         on_run: Callable[[Candidate], None] | None = None,
         cost: CostFunction | None = None) -> TuningResult:
    """Find the cheapest setting whose key outputs are all within ``tolerance`` (a
    fraction: 0.01 = 1 %) of the refined reference; see the module docstring.

    ``motion``: a :class:`~pipeline_fmu.motion.TopMotion` (dynamics) or None (statics
    only). ``duration`` [s] (default :func:`default_duration`), ``t_from`` [s, absolute
    motion time] start of the evaluation window (default motion start + 20 % of the
    duration). ``on_run`` hears about every finished run (the progress bar). ``cost``
    replaces the measured wall time as the ranking cost (see :data:`CostFunction`).
    Raises :class:`TuningInputError` for bad input, :class:`TuningError` when the
    reference fails.
    """
    dynamic = motion is not None
    rungs = body_ladder(max_bodies, ladder)
    dts = tuple(sorted({float(d) for d in dts}, reverse=True)) if dynamic else (None,)
    rhos: tuple = ((tuple(dict.fromkeys(float(r) for r in rho_infs)) if rho_infs
                    else (float(scene.dynamics.rho_inf),)) if dynamic else (None,))
    gradings = tuple(dict.fromkeys(gradings))
    planars = tuple(dict.fromkeys(planars))
    _check_inputs(tolerance, list(dts) if dynamic else None, rungs, gradings, planars,
                  [r for r in rhos if r is not None])
    if max_bodies < 1:
        raise TuningInputError(f"max_bodies must be >= 1, got {max_bodies}")
    if dynamic:
        if scene.dynamics.integrator != "generalized-alpha":
            raise TuningInputError(f"the scene's integrator is {scene.dynamics.integrator!r}: "
                                   "tuning covers the generalized-alpha integrator only")
        duration = default_duration(motion) if duration is None else float(duration)
        if not (math.isfinite(duration) and duration > 0.0):
            raise TuningInputError(f"duration must be a positive number, got {duration}")
        if duration > motion.duration + 1e-9:
            raise TuningInputError(f"duration {duration:g} s runs past the end of the motion "
                                   f"table ({motion.duration:g} s)")
        t0 = float(motion.time[0])
        t_from = t0 + DEFAULT_T_FROM_FRACTION * duration if t_from is None else float(t_from)
        if not (t0 <= t_from < t0 + duration):
            raise TuningInputError(f"t_from {t_from:g} s must lie in the simulated window "
                                   f"[{t0:g}, {t0 + duration:g}) s")
        keys: tuple[str, ...] = DYNAMIC_KEYS
    else:
        duration = t_from = None
        keys = STATIC_KEYS

    ev = _Evaluator(scene, motion, duration, t_from, on_run, cost)
    ref_grading = "curvature"
    ref_rho = float(scene.dynamics.rho_inf) if dynamic else None
    dt_min = dts[-1]
    ref_setting = Setting(2 * rungs[-1], ref_grading, REFERENCE_PLANAR,
                          None if dt_min is None else dt_min / 2.0, ref_rho)
    reference = ev.run(ref_setting, None, tolerance, keys)
    if reference.status == "failed":
        raise TuningError(f"the reference ({ref_setting.label()}) failed: "
                          f"{reference.message}")

    # convergence check: the reference against one refinement coarser
    coarser_setting = Setting(rungs[-1], ref_grading, REFERENCE_PLANAR, dt_min, ref_rho)
    coarser = ev.run(coarser_setting, reference, tolerance, keys)
    limit = 100.0 * tolerance * CONVERGENCE_FRACTION
    changes = dict(coarser.errors) if coarser.outputs is not None else \
        {k: float("inf") for k in keys}
    conv = Convergence(coarser_setting, changes, limit, worst_error(changes) <= limit)

    notes: list[str] = []
    best: Candidate | None = None

    def consider(c: Candidate) -> None:
        nonlocal best
        if c.status == "ok" and (best is None or c.wall_time < best.wall_time):
            best = c  # the cheapest so far (the pruning below); the choice: choose()

    consider(coarser)

    # the scene as given (for the comparison; also a candidate)
    from .line import build_line

    disc = scene.discretisation
    scene_setting = Setting(build_line(scene).n_bodies, disc.grading, disc.planar,
                            float(scene.dynamics.time_step) if dynamic else None, ref_rho)
    scene_cand = ev.run(scene_setting, reference, tolerance, keys)
    consider(scene_cand)

    def dominated(s: Setting) -> bool:
        """True when a run of the same group that is no more expensive by construction
        (no more bodies, no shorter dt) passed (then ``s`` cannot be cheaper than it), or
        already took longer than the best passing candidate."""
        for c in ev.cache.values():
            o = c.setting
            if (o.grading, o.planar, o.rho_inf) != (s.grading, s.planar, s.rho_inf):
                continue
            if not (o.bodies <= s.bodies and (o.dt is None or o.dt >= s.dt)):
                continue
            if c.status == "ok":
                return True
            if (best is not None and np.isfinite(c.wall_time)
                    and c.wall_time > best.wall_time * (1.0 + TIMING_TIE)):
                return True
        return False

    seen: list[tuple[tuple, dict[tuple[int, float | None], dict]]] = []
    for grading in gradings:
        for planar in planars:
            for rho in rhos:
                group = (grading, planar, rho)
                mine: dict[tuple[int, float | None], dict] = {}
                duplicate_of = None
                hi_limit = len(rungs) - 1  # rungs above a pass at a coarser dt: dominated
                for dt in dts:
                    if hi_limit < 0 or duplicate_of is not None:
                        break
                    lo, hi, found, first = 0, hi_limit, None, True
                    while lo <= hi:
                        mid = hi if first else (lo + hi) // 2  # probe the most bodies first
                        first = False
                        s = Setting(rungs[mid], grading, planar, dt, rho)
                        if s not in ev.cache and dominated(s):
                            passed = True  # useless either way: look for fewer bodies
                        else:
                            c = ev.run(s, reference, tolerance, keys)
                            consider(c)
                            passed = c.status == "ok"
                            if c.outputs is not None:
                                if not mine:  # a new group's first run: a duplicate?
                                    for other, outs in seen:
                                        if _same(outs.get((s.bodies, dt)), c.outputs):
                                            duplicate_of = other
                                            break
                                mine[(s.bodies, dt)] = c.outputs
                                if duplicate_of is not None:
                                    break
                        if passed:
                            found, hi = mid, mid - 1
                        elif mid == hi_limit:
                            break  # the most bodies fail at this dt: it is too coarse
                        else:
                            lo = mid + 1
                    if found is not None:
                        hi_limit = found - 1
                if duplicate_of is not None:
                    notes.append(f"grading {grading}, planar {planar}"
                                 f"{'' if rho is None else f', rho_inf {rho:g}'}: identical "
                                 f"key outputs to grading {duplicate_of[0]}, planar "
                                 f"{duplicate_of[1]} (no effect on this scene); group skipped")
                seen.append((group, mine))

    candidates = [c for s, c in ev.cache.items() if s != ref_setting]
    best = choose(candidates)
    chosen_wall = float("nan")
    if best is not None:
        best.role = "chosen"
        chosen_wall = ev.retime(best.setting)
    scene_wall = float("nan")
    if scene_cand is not None and scene_cand.outputs is not None:
        scene_cand.role = "scene" if scene_cand is not best else "chosen, scene"
        scene_wall = (chosen_wall if scene_cand is best else ev.retime(scene_cand.setting))
    if not conv.ok:
        notes.append(f"the reference is not converged to {limit:.3g} %: the key outputs "
                     f"change by up to {worst_error(changes):.3g} % between "
                     f"{coarser_setting.label()} and the reference; refine with "
                     f"--max-bodies / --dt")
    return TuningResult(mode="dynamics" if dynamic else "statics", tolerance=tolerance,
                        duration=duration, t_from=t_from, keys=keys, reference=reference,
                        convergence=conv, candidates=candidates, chosen=best,
                        chosen_wall_time=chosen_wall, scene_candidate=scene_cand,
                        scene_wall_time=scene_wall, notes=notes)


# ----------------------------------------------------------------------------------------
# Writing the tuned scene
# ----------------------------------------------------------------------------------------

def provenance_header(result: TuningResult, source: str | Path | None,
                      motion_source: str | None) -> str:
    """TOML comment lines recording how the scene was tuned (the schema stays as is)."""
    ch = result.chosen
    assert ch is not None
    lines = [f"Tuned by pipeline-fmu tune on {_dt.datetime.now().isoformat(timespec='seconds')}",
             f"from scene {source}" if source else "from an in-memory scene",
             f"mode {result.mode}; tolerance {100 * result.tolerance:g} % on every key "
             f"output ({', '.join(result.keys)})"]
    if result.mode == "dynamics":
        lines.append(f"motion {motion_source}, duration {result.duration:g} s, window "
                     f"t >= {result.t_from:g} s")
    lines += [f"reference: {result.reference.setting.label()}",
              f"convergence check ({result.convergence.coarser.label()} vs the reference): "
              + ", ".join(f"{k} {v:.3g} %" for k, v in result.convergence.changes.items())
              + (" (ok)" if result.convergence.ok
                 else f" (above {result.convergence.limit:.3g} %: not converged)"),
              f"chosen: {ch.setting.label()} ({ch.n_bodies} bodies built)",
              "errors vs the reference: " + ", ".join(f"{k} {v:.3g} %"
                                                      for k, v in ch.errors.items()),
              f"wall time {result.chosen_wall_time:.3g} s (median of {RETIME_REPEATS}"
              + ("; statics solve" if result.mode == "statics" else "; time stepping")
              + (f"), scene as given {result.scene_wall_time:.3g} s"
                 if np.isfinite(result.scene_wall_time) else ")"),
              NO_INTERNAL_MODES]
    return "".join(f"# {line}\n" for line in lines)


def tuned_scene_text(scene: Scene, tuned: Scene) -> str:
    """The TOML text of ``tuned``: the input file's text with only the tuned keys changed
    (name, [discretisation], [dynamics] time_step / rho_inf), when the file can be edited
    so and reads back as ``tuned``; else the whole scene written anew (sections as
    specified)."""
    import tomllib

    from .scene import scene_from_dict
    from .tomledit import TomlEditError, set_keys

    if scene.path is not None:
        try:
            original = Path(scene.path).read_text(encoding="utf-8")
            d, dyn = tuned.discretisation, tuned.dynamics
            text = set_keys(original, {
                "scene": {"name": tuned.name},
                "discretisation": {"bodies": d.bodies, "max_body_length": None,
                                   "grading": d.grading, "min_body_length": d.min_body_length,
                                   "planar": d.planar},
                "dynamics": {"time_step": dyn.time_step, "rho_inf": dyn.rho_inf},
            })
            if scene_from_dict(tomllib.loads(text), scene.path) == tuned:
                return text
        except (OSError, TomlEditError, tomllib.TOMLDecodeError, ValueError):
            pass
    return ("# Scene written by pipeline_fmu.scene (SI units, z up, z = 0 at MWL)\n"
            + dumps_toml(scene_to_dict(tuned, as_specified=True)))


def write_tuned_scene(scene: Scene, result: TuningResult, path: str | Path,
                      motion_source: str | None = None) -> Path:
    """Write the tuned scene (:func:`tuned_scene_text`) behind the provenance comment
    header, atomically."""
    from .results import atomic_write_text

    tuned = result.tuned_scene(scene)
    path = Path(path)
    text = provenance_header(result, scene.path, motion_source) + tuned_scene_text(scene, tuned)
    atomic_write_text(path, text)
    return path


def default_output(scene_path: str | Path) -> Path:
    """``<scene stem>_tuned.toml`` next to the input scene."""
    p = Path(scene_path)
    return p.with_name(f"{p.stem}_tuned.toml")


def check_output(scene_path: str | Path, output: str | Path) -> Path:
    """The output path, refusing the input scene itself."""
    out = Path(output)
    if out.suffix != ".toml":
        raise TuningInputError(f"-o {out}: the tuned scene must end in .toml")
    try:
        same = out.exists() and out.resolve() == Path(scene_path).resolve()
    except OSError:
        same = False
    if same or (not out.exists() and out.absolute() == Path(scene_path).absolute()):
        raise TuningInputError(f"-o {out}: that is the input scene; the tuner does not "
                               f"overwrite it, give another file name")
    return out


# ----------------------------------------------------------------------------------------
# Command line (pipeline-fmu tune, build_fmu.py --tune)
# ----------------------------------------------------------------------------------------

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


def _parse_list(text: str, kind, what: str) -> list:
    try:
        items = [kind(p) for p in str(text).split(",") if p.strip()]
    except ValueError:
        raise TuningInputError(f"{what} {text!r}: expected a comma list") from None
    if not items:
        raise TuningInputError(f"{what} {text!r}: expected at least one value")
    return items


def argument_type(fn):
    """An argparse ``type=`` from a parser that raises :class:`TuningInputError` (argparse
    then names the option and exits with code 2)."""
    import argparse

    def wrapped(text):
        try:
            return fn(text)
        except TuningInputError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    wrapped.__name__ = getattr(fn, "__name__", "value")
    return wrapped


def add_tune_arguments(p) -> None:
    """The ``pipeline-fmu tune`` arguments."""
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--motion", metavar="FILE.csv",
                   help="top-end motion (dynamics tuning; without it only statics are "
                        "tuned: bodies, grading, planar)")
    p.add_argument("--tolerance", type=argument_type(parse_tolerance), default=DEFAULT_TOLERANCE,
                   metavar="1%|0.01", help="largest error of every key output against the "
                                           "reference (default 1%%)")
    p.add_argument("--duration", type=float, help="simulated time [s] (default: the motion "
                   f"length, at most {MAX_DEFAULT_DURATION:g} s)")
    p.add_argument("--t-from", type=float, dest="t_from",
                   help="key outputs over t >= T_FROM [s] (default 20%% of the duration)")
    p.add_argument("--max-bodies", type=int, default=DEFAULT_MAX_BODIES,
                   help=f"largest body count tried (default {DEFAULT_MAX_BODIES}; the "
                        "reference has twice as many)")
    p.add_argument("--ladder", type=argument_type(lambda t: _parse_list(t, int, "--ladder")),
                   metavar="10,20,40", help="body counts to try "
                   f"(default {','.join(map(str, BODY_LADDER))}, up to --max-bodies)")
    p.add_argument("--dt", type=argument_type(lambda t: _parse_list(t, float, "--dt")),
                   metavar="0.2,0.1,...", help="time steps [s] to try "
                   f"(default {','.join(f'{d:g}' for d in DT_LADDER)}; the reference uses "
                   "half the smallest)")
    p.add_argument("--grading", type=argument_type(lambda t: _parse_list(t, str, "--grading")),
                   metavar="uniform,curvature", help="gradings to try (default both)")
    p.add_argument("--planar", type=argument_type(lambda t: _parse_list(t, str, "--planar")),
                   metavar="auto,off", help="planar modes to try (default auto,off)")
    p.add_argument("--rho-inf", type=argument_type(lambda t: _parse_list(t, float, "--rho-inf")),
                   dest="rho_inf", metavar="0.8,0.6",
                   help="generalized-alpha rho_inf values to try (default: the scene's)")
    p.add_argument("-o", "--output", metavar="FILE.toml",
                   help="tuned scene to write (default <scene stem>_tuned.toml next to "
                        "the scene; never the scene itself)")


def _fmt_err(e: float) -> str:
    if np.isnan(e):
        return "-"
    if np.isinf(e):
        return "lost"
    return f"{e:.2f}"


def format_table(result: TuningResult) -> str:
    """The candidates, cheapest passing marked, as fixed-width text."""
    keys = result.keys
    head = ["bodies", "grading", "planar"]
    if result.mode == "dynamics":
        head += ["dt [s]", "rho_inf"]
    head += ["wall [s]"] + [f"{KEY_LABELS.get(k, k)} %" for k in keys] + ["worst %",
                                                                          "status"]
    rows = []
    order = sorted(result.candidates,
                   key=lambda c: (c.status != "ok", c.wall_time if np.isfinite(c.wall_time)
                                  else math.inf))
    for c in order:
        s = c.setting
        row = [f"{c.n_bodies}", s.grading, s.planar]
        if result.mode == "dynamics":
            row += [f"{s.dt:g}", f"{s.rho_inf:g}"]
        row += [f"{c.wall_time:.3f}" if np.isfinite(c.wall_time) else "-"]
        row += [_fmt_err(c.errors.get(k, float("nan"))) if c.outputs is not None else "-"
                for k in keys]
        row += [_fmt_err(c.worst) if c.outputs is not None else "-",
                c.status + (f" ({c.role})" if c.role else "")]
        rows.append(row)
    ref = result.reference.setting
    refrow = [f"{result.reference.n_bodies}", ref.grading, ref.planar]
    if result.mode == "dynamics":
        refrow += [f"{ref.dt:g}", f"{ref.rho_inf:g}"]
    refrow += [f"{result.reference.wall_time:.3f}"] + ["0"] * len(keys) + ["0", "reference"]
    rows.append(refrow)
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(head)]
    lines = ["  ".join(h.rjust(w) for h, w in zip(head, widths))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(v.rjust(w) for v, w in zip(r, widths)) for r in rows]
    return "\n".join(lines)


def report(result: TuningResult) -> str:
    """The printed summary: header, table, convergence check, the choice."""
    out = []
    what = ("dynamics: " + ", ".join(result.keys) + f" over t >= {result.t_from:g} s of "
            f"{result.duration:g} s") if result.mode == "dynamics" else \
        "statics: " + ", ".join(result.keys)
    out.append(f"tolerance {100 * result.tolerance:g} % on every key output ({what})")
    out.append(f"cost: {'wall time of the time stepping' if result.mode == 'dynamics' else 'statics solve time'} "
               f"[s], one run per candidate; {NO_INTERNAL_MODES}")
    out.append(f"reference: {result.reference.setting.label()}")
    out.append("")
    out.append(format_table(result))
    out.append("")
    conv = result.convergence
    out.append(f"convergence check ({conv.coarser.label()} vs the reference): "
               + ", ".join(f"{KEY_LABELS.get(k, k)} {_fmt_err(v)} %"
                           for k, v in conv.changes.items())
               + (f"  ok (<= {conv.limit:.3g} %)" if conv.ok
                  else f"  WARNING: above {conv.limit:.3g} % (tolerance / 10)"))
    for n in result.notes:
        out.append(f"note: {n}")
    ch = result.chosen
    if ch is None:
        out.append("no candidate is within the tolerance")
    else:
        out.append(f"chosen: {ch.setting.label()} ({ch.n_bodies} bodies built), worst "
                   f"error {ch.worst:.3g} %, wall time {result.chosen_wall_time:.3g} s "
                   f"(median of {RETIME_REPEATS})")
        if np.isfinite(result.scene_wall_time) and result.scene_candidate is not None:
            sc = result.scene_candidate
            out.append(f"scene as given: {sc.setting.label()}, worst error "
                       f"{_fmt_err(sc.worst)} %, wall time {result.scene_wall_time:.3g} s "
                       f"(median of {RETIME_REPEATS})")
    return "\n".join(out)


def run_tune(scene_path: str | Path, motion_path: str | Path | None, output: str | Path | None,
             *, tolerance: float = DEFAULT_TOLERANCE, duration: float | None = None,
             t_from: float | None = None, max_bodies: int = DEFAULT_MAX_BODIES,
             ladder: Sequence[int] | None = None, dts: Sequence[float] | None = None,
             gradings: Sequence[str] | None = None, planars: Sequence[str] | None = None,
             rho_infs: Sequence[float] | None = None, progress: bool = True,
             echo: Callable[[str], None] | None = print) -> tuple[TuningResult, Path | None]:
    """Load, tune, print and write (the CLI's and ``build --tune``'s shared path). Raises
    SceneError / MotionError / TuningInputError (exit 2) and TuningError (exit 1)."""
    from .motion import load_motion
    from .scene import load_scene

    scene = load_scene(scene_path)
    out = check_output(scene_path, output if output is not None else
                       default_output(scene_path))
    motion = load_motion(motion_path) if motion_path is not None else None
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(unit="run", desc="tune", disable=None, leave=False)

    def on_run(c: Candidate) -> None:
        if bar is not None:
            bar.set_postfix_str(f"{c.setting.label()}: {c.status}", refresh=False)
            bar.update(1)

    try:
        result = tune(scene, motion, tolerance=tolerance, duration=duration, t_from=t_from,
                      max_bodies=max_bodies, ladder=ladder or BODY_LADDER,
                      dts=dts or DT_LADDER, gradings=gradings or DEFAULT_GRADINGS,
                      planars=planars or DEFAULT_PLANAR, rho_infs=rho_infs, on_run=on_run)
    finally:
        if bar is not None:
            bar.close()
    if echo is not None:
        echo(report(result))
    if result.chosen is None:
        raise TuningError("no candidate is within the tolerance of the reference; no scene "
                          "written (raise --max-bodies, add finer --dt, or loosen "
                          "--tolerance)")
    write_tuned_scene(scene, result, out, None if motion is None else str(motion_path))
    if echo is not None:
        echo(f"tuned scene: {out}")
    return result, out


def cli(args) -> int:
    """``pipeline-fmu tune`` (SceneError is handled by the caller, like every command)."""
    import sys

    from .motion import MotionError

    try:
        run_tune(args.scene, args.motion, args.output, tolerance=args.tolerance,
                 duration=args.duration, t_from=args.t_from, max_bodies=args.max_bodies,
                 ladder=args.ladder, dts=args.dt, gradings=args.grading,
                 planars=args.planar, rho_infs=args.rho_inf)
    except (MotionError, TuningInputError) as exc:
        print(f"pipeline-fmu: {exc}", file=sys.stderr)
        return 2
    except TuningError as exc:
        print(f"pipeline-fmu tune: {args.scene}: {exc}", file=sys.stderr)
        return 1
    return 0
