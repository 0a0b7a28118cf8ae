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

The package: :mod:`~pipeline_fmu.tuning.settings` (defaults, errors, settings, candidates,
the result, the choice), :mod:`~pipeline_fmu.tuning.evaluate` (one run per setting, its
key outputs, cost and errors), :mod:`~pipeline_fmu.tuning.search` (:func:`tune`),
:mod:`~pipeline_fmu.tuning.report` (the report, the tuned scene, :func:`run_tune`). The
command line (``pipeline-fmu tune``) is in :mod:`pipeline_fmu.cli`.
"""
from __future__ import annotations

from .evaluate import Evaluator
from .report import (check_output, default_output, format_table, provenance_header, report,
                     run_tune, tuned_scene_text, write_tuned_scene)
from .search import body_ladder, default_duration, tune
from .settings import (BODY_LADDER, DEFAULT_GRADINGS, DEFAULT_MAX_BODIES, DEFAULT_PLANAR,
                       DEFAULT_TOLERANCE, DT_LADDER, MAX_DEFAULT_DURATION, TIMING_TIE,
                       Candidate, Convergence, CostFunction, Setting, StaticKeyOutputs,
                       TuningError, TuningInputError, TuningResult, choose, parse_list,
                       parse_tolerance, tuned_name)

__all__ = ["BODY_LADDER", "DEFAULT_GRADINGS", "DEFAULT_MAX_BODIES", "DEFAULT_PLANAR",
           "DEFAULT_TOLERANCE", "DT_LADDER", "MAX_DEFAULT_DURATION", "TIMING_TIE", "Candidate",
           "Convergence", "CostFunction", "Evaluator", "Setting", "StaticKeyOutputs",
           "TuningError", "TuningInputError", "TuningResult", "body_ladder", "check_output",
           "choose", "default_duration", "default_output", "format_table", "parse_list",
           "parse_tolerance", "provenance_header", "report", "run_tune", "tune", "tuned_name",
           "tuned_scene_text", "write_tuned_scene"]
