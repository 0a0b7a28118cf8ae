"""Running one setting: its key outputs (:mod:`pipeline_fmu.key_outputs` in dynamics,
:class:`~pipeline_fmu.tuning.settings.StaticKeyOutputs` in statics), its cost and its
errors against the reference, each setting once (:class:`Evaluator` caches them)."""
from __future__ import annotations

import math
import statistics
from typing import Callable, Sequence

import numpy as np

from ..key_outputs import KeyOutputs, key_outputs, relative_errors, worst_error
from ..scene import Scene
from .settings import (RETIME_REPEATS, Candidate, CostFunction, Setting, StaticKeyOutputs,
                       TuningInputError)


SAME_RTOL = 1e-9  # key outputs this close are "the same run" (a setting with no effect)


def same(a: dict[str, float] | None, b: dict[str, float]) -> bool:
    """Two runs' key outputs agree to :data:`SAME_RTOL` (nan matching nan)."""
    if a is None or a.keys() != b.keys():
        return False
    return all((math.isnan(a[k]) and math.isnan(b[k]))
               or abs(a[k] - b[k]) <= SAME_RTOL * max(abs(a[k]), abs(b[k]))
               for k in a)


class Evaluator:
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
        from ..statics import solve_statics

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
        from ..simulation import simulate
        from ..statics import solve_statics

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
        from ..simulation import simulate

        sc = setting.apply(self.scene)
        try:
            simulate(sc, self.motion, 3 * sc.dynamics.time_step, statics=self._statics_of(sc))
        except Exception:
            pass  # the real run records the failure

    def run(self, setting: Setting, reference: Candidate | None, tolerance: float,
            keys: Sequence[str], status: str | None = None) -> Candidate:
        if setting in self.cache:
            return self.cache[setting]
        from ..integrators import StepFailure
        from ..statics import StaticsConvergenceError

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
                cand.worst_percent = worst_error(cand.errors)
                cand.status = status or ("ok" if cand.worst_percent <= 100.0 * tolerance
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
