"""The search: the cheapest setting whose key outputs all stay within the tolerance of a
refined reference, without the full cross product (see :mod:`pipeline_fmu.tuning`)."""
from __future__ import annotations

import math
from typing import Callable, Iterable, Sequence

import numpy as np

from ..key_outputs import KEYS as DYNAMIC_KEYS
from ..key_outputs import worst_error
from ..scene import GRADINGS, PLANAR_MODES, Scene
from .evaluate import Evaluator, same
from .settings import (BODY_LADDER, CONVERGENCE_FRACTION, DEFAULT_GRADINGS, DEFAULT_MAX_BODIES,
                       DEFAULT_PLANAR, DEFAULT_T_FROM_FRACTION, DEFAULT_TOLERANCE, DT_LADDER,
                       MAX_DEFAULT_DURATION, REFERENCE_PLANAR, STATIC_KEYS, TIMING_TIE,
                       Candidate, Convergence, CostFunction, Setting, TuningError,
                       TuningInputError, TuningResult, choose)


def default_duration(motion) -> float:
    """The motion table's length, capped at :data:`MAX_DEFAULT_DURATION` [s]."""
    return float(min(motion.duration, MAX_DEFAULT_DURATION))


def body_ladder(max_bodies: int, ladder: Iterable[int] = BODY_LADDER) -> tuple[int, ...]:
    """The ladder up to ``max_bodies`` (always including ``max_bodies`` itself)."""
    rungs = sorted({int(b) for b in ladder if 1 <= int(b) <= max_bodies} | {int(max_bodies)})
    return tuple(rungs)


def check_inputs(tolerance: float, dts: Sequence[float] | None, ladder: Sequence[int],
                 gradings: Sequence[str], planars: Sequence[str],
                 rho_infs: Sequence[float]) -> None:
    """:class:`TuningInputError` for a tolerance (a fraction) outside (0, 1), a time step
    that is not positive, a body count < 1, an unknown grading or planar mode, a rho_inf
    outside [0, 1]."""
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


class Search:
    """One tuning run over prepared inputs (``tune`` checks them): the evaluator, the
    reference, the cheapest passing candidate so far (:attr:`best`, for the pruning), the
    key outputs of each finished group (to spot a setting with no effect) and the notes."""

    def __init__(self, ev: Evaluator, reference: Candidate, tolerance: float,
                 keys: tuple[str, ...]):
        self.ev = ev
        self.reference = reference
        self.tolerance = tolerance  # a fraction (0.01 = 1 %)
        self.keys = keys
        self.best: Candidate | None = None
        self.seen: list[tuple[tuple, dict[tuple[int, float | None], dict]]] = []
        self.notes: list[str] = []

    def run(self, s: Setting) -> Candidate:
        c = self.ev.run(s, self.reference, self.tolerance, self.keys)
        self.consider(c)
        return c

    def consider(self, c: Candidate) -> None:
        """Keep ``c`` as the cheapest passing candidate so far (the pruning of
        :meth:`dominated`; the final choice is :func:`choose`)."""
        if c.status == "ok" and (self.best is None or c.wall_time < self.best.wall_time):
            self.best = c

    def dominated(self, s: Setting) -> bool:
        """True when a run of the same group that is no more expensive by construction
        (no more bodies, no shorter dt) passed (then ``s`` cannot be cheaper than it), or
        already took longer than the best passing candidate."""
        for c in self.ev.cache.values():
            o = c.setting
            if (o.grading, o.planar, o.rho_inf) != (s.grading, s.planar, s.rho_inf):
                continue
            if not (o.bodies <= s.bodies and (o.dt is None or o.dt >= s.dt)):
                continue
            if c.status == "ok":
                return True
            if (self.best is not None and np.isfinite(c.wall_time)
                    and c.wall_time > self.best.wall_time * (1.0 + TIMING_TIE)):
                return True
        return False

    def duplicate_of(self, s: Setting, outputs: dict[str, float]) -> tuple | None:
        """The finished group whose run at the same bodies and dt gave the same key
        outputs (a grading or planar mode with no effect on this scene), or None."""
        for other, outs in self.seen:
            if same(outs.get((s.bodies, s.dt)), outputs):
                return other
        return None

    def group(self, grading: str, planar: str, rho: float | None, rungs: tuple[int, ...],
              dts: tuple) -> None:
        """Walk the time steps of one group from coarse to fine; at each, the fewest bodies
        that pass by bisection over the ladder (probing the most bodies first); stop when
        the most bodies fail or the group turns out to duplicate another."""
        mine: dict[tuple[int, float | None], dict] = {}
        duplicate = None
        hi_limit = len(rungs) - 1  # rungs above a pass at a coarser dt: dominated
        for dt in dts:
            if hi_limit < 0 or duplicate is not None:
                break
            lo, hi, found, first = 0, hi_limit, None, True
            while lo <= hi:
                mid = hi if first else (lo + hi) // 2
                first = False
                s = Setting(rungs[mid], grading, planar, dt, rho)
                if s not in self.ev.cache and self.dominated(s):
                    passed = True  # useless either way: look for fewer bodies
                else:
                    c = self.run(s)
                    passed = c.status == "ok"
                    if c.outputs is not None:
                        if not mine:  # a new group's first run: a duplicate?
                            duplicate = self.duplicate_of(s, c.outputs)
                        mine[(s.bodies, dt)] = c.outputs
                        if duplicate is not None:
                            break
                if passed:
                    found, hi = mid, mid - 1
                elif mid == hi_limit:
                    break  # the most bodies fail at this dt: it is too coarse
                else:
                    lo = mid + 1
            if found is not None:
                hi_limit = found - 1
        if duplicate is not None:
            self.notes.append(f"grading {grading}, planar {planar}"
                              f"{'' if rho is None else f', rho_inf {rho:g}'}: identical "
                              f"key outputs to grading {duplicate[0]}, planar "
                              f"{duplicate[1]} (no effect on this scene); group skipped")
        self.seen.append(((grading, planar, rho), mine))


def tune(scene: Scene, motion=None, *, tolerance: float = DEFAULT_TOLERANCE,
         duration: float | None = None, t_from: float | None = None,
         max_bodies: int = DEFAULT_MAX_BODIES, ladder: Sequence[int] = BODY_LADDER,
         dts: Sequence[float] = DT_LADDER, gradings: Sequence[str] = DEFAULT_GRADINGS,
         planars: Sequence[str] = DEFAULT_PLANAR, rho_infs: Sequence[float] | None = None,
         on_run: Callable[[Candidate], None] | None = None,
         cost: CostFunction | None = None) -> TuningResult:
    """Find the cheapest setting whose key outputs are all within ``tolerance`` (a
    fraction: 0.01 = 1 %) of the refined reference; see :mod:`pipeline_fmu.tuning`.

    ``motion``: a :class:`~pipeline_fmu.motion.TopMotion` (dynamics) or None (statics
    only). ``duration`` [s] (default :func:`default_duration`), ``t_from`` [s, absolute
    motion time] start of the evaluation window (default motion start + 20 % of the
    duration). ``on_run`` hears about every finished run (the progress bar). ``cost``
    replaces the measured wall time as the ranking cost (see
    :data:`~pipeline_fmu.tuning.settings.CostFunction`). Raises :class:`TuningInputError`
    for bad input, :class:`TuningError` when the reference fails.
    """
    dynamic = motion is not None
    rungs = body_ladder(max_bodies, ladder)
    dts = tuple(sorted({float(d) for d in dts}, reverse=True)) if dynamic else (None,)
    rhos: tuple = ((tuple(dict.fromkeys(float(r) for r in rho_infs)) if rho_infs
                    else (float(scene.dynamics.rho_inf),)) if dynamic else (None,))
    gradings = tuple(dict.fromkeys(gradings))
    planars = tuple(dict.fromkeys(planars))
    check_inputs(tolerance, list(dts) if dynamic else None, rungs, gradings, planars,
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

    ev = Evaluator(scene, motion, duration, t_from, on_run, cost)
    ref_grading = "curvature"
    ref_rho = float(scene.dynamics.rho_inf) if dynamic else None
    dt_min = dts[-1]
    ref_setting = Setting(2 * rungs[-1], ref_grading, REFERENCE_PLANAR,
                          None if dt_min is None else dt_min / 2.0, ref_rho)
    reference = ev.run(ref_setting, None, tolerance, keys)
    if reference.status == "failed":
        raise TuningError(f"the reference ({ref_setting.label()}) failed: "
                          f"{reference.message}")
    search = Search(ev, reference, tolerance, keys)

    # convergence check: the reference against one refinement coarser
    coarser_setting = Setting(rungs[-1], ref_grading, REFERENCE_PLANAR, dt_min, ref_rho)
    coarser = search.run(coarser_setting)
    limit = 100.0 * tolerance * CONVERGENCE_FRACTION
    changes = dict(coarser.errors) if coarser.outputs is not None else \
        {k: float("inf") for k in keys}
    conv = Convergence(coarser_setting, changes, limit, worst_error(changes) <= limit)

    # the scene as given (for the comparison; also a candidate)
    from ..line import build_line

    disc = scene.discretisation
    scene_setting = Setting(build_line(scene).n_bodies, disc.grading, disc.planar,
                            float(scene.dynamics.time_step) if dynamic else None, ref_rho)
    scene_cand = search.run(scene_setting)

    for grading in gradings:
        for planar in planars:
            for rho in rhos:
                search.group(grading, planar, rho, rungs, dts)

    notes = search.notes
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
