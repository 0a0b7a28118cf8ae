"""Graded body lengths: short bodies where the static line bends, long ones in between.

Used when the scene says ``[discretisation] grading = "curvature"`` (``grading =
"uniform"`` keeps equal bodies per section and never comes here).

Units and frames
----------------
SI throughout. ``s`` [m] is the unstretched arc length from the top end (node 0), as in
:mod:`pipeline_fmu.catenary` and ``LineModel.s``; curvatures are [1/m] per unstretched
metre. Section boundaries are at the cumulative section lengths; body lengths are
computed per section, section-local, and always sum to the section length.

Curvature estimate kappa(s) [1/m] and its error density E(s) [1/m^3]
--------------------------------------------------------------------
1. The scene's elastic catenary, exactly the one the statics start uses
   (:func:`pipeline_fmu.start.catenary_start`: mean submerged weight ``w`` and mean EA
   over the line, the seabed touchdown when the bottom end rests on the seabed). Its
   curvature per unstretched metre is ``kappa_cat = |w(s)| H / T(s)^2`` (``tan theta = V/H``
   with ``dV/ds = -w``, so ``dtheta/ds = w H / T^2``; the stretch only rescales the
   arc length, not the angle), with the local section weight ``w(s)``, and its second
   derivative, analytic, ``|d2 kappa/ds2| = |w(s)| 2 w^2 H |3 V^2 - H^2| / T^6`` (used as its
   bound with ``3 V^2 + H^2``, which does not vanish at V = H/sqrt(3)). Both are
   zero on the grounded part (straight; the seabed reaction is distributed over the bodies
   consistently, so a body resting on a flat seabed does not bend either).
2. Bending boundary layers, which the catenary (no EI) misses. A beam of bending
   stiffness EI under tension T smooths a jump of curvature, or an imposed end angle,
   over the length ``lambda = sqrt(EI / T)`` (about 12 m for the default riser at the
   touchdown). Each layer adds ``kappa_jump * exp(-|s - s0| / lambda)`` to kappa, and its
   second derivative ``kappa_jump / lambda^2 * exp(-|s - s0| / lambda)``:

   - touchdown ``s0 = s_td``: the catenary curvature jumps from ``w/H`` to 0, lambda =
     sqrt(EI/H);
   - section joints: the weight jump gives a curvature jump ``|w_a - w_b| H / T^2``;
   - stiff ends (clamped, tensioner, flexjoint): the end axis differs from the catenary
     tangent by ``dtheta``; the beam turns by it within lambda = sqrt(EI/T_end) with an end
     moment ``dtheta sqrt(EI T)`` (clamped), or ``dtheta / (1/k + 1/sqrt(EI T))`` through a
     flexjoint of stiffness k; the layer's peak curvature is that moment / EI. Pinned and
     free ends impose no moment and add nothing.

``E(s) = |d2 kappa/ds2| / 12`` is the curvature error density: a body of length h
represents a curvature field that varies along it to within about ``h^2 E`` (the
interpolation error of a smooth field between two nodes).

Monitor function and equidistribution
-------------------------------------
``M(s) = 1 + GRADING_WEIGHT * sqrt(E(s)) / mean(sqrt(E))`` (dimensionless, >= 1, the mean
over the whole line). Equidistributing the error ``h^2 E`` gives ``h ~ E^(-1/2)``: that is
the second term. The uniform ``1`` keeps the nearly straight stretches (upper catenary,
seabed) resolved. With ``GRADING_WEIGHT = 1`` half of the bodies are spread uniformly and
half follow the curvature error. Measured on the default riser (statics, 10-200 bodies,
against 1600 uniform bodies; ``examples/grading_study.py``, table in
``examples/results/grading_study.csv``): this monitor beat uniform bodies at every count,
by 6-700x (mostly 10-100x) on the peak bending moment and 8-400x on the touchdown point.
While choosing it (with the exact ``|3 V^2 - H^2|``, before the bound): weights 0.5-2
were close to each other, 3 worse; the monitor ``1 + c kappa / mean(kappa)`` (equal
turning angle per body) was 3-20x worse than this one, because the catenary turns slowly
(12 degrees in all) and the error lives where the curvature *changes*: the touchdown
boundary layer.

The monitor is equidistributed: every body of a section carries the same integral of M.

- ``bodies = N``: the N bodies go to the sections in proportion to their integral of M
  (at least one each, largest remainder, sum exactly N; a section's own
  ``max_body_length`` then raises its count, as with uniform bodies).
- ``max_body_length = h``: a section gets ``ceil(integral of M / h)`` bodies. Because
  M >= 1 every body is then at most h long, and bodies in the straight parts are about h.
- ``min_body_length = h_min`` bounds the shortest body. The monitor is clipped to
  ``[F / (n h_max), F / (n h_min)]`` per section, where F is the integral of the clipped
  monitor itself (a scalar fixed point, solved by bracketing); on a piecewise-constant
  monitor this bounds every body exactly: ``h_min <= length <= h_max``.

Degraded cases (uniform bodies, with the reason in :attr:`Grading.note`): a free end (the
catenary through the scene positions is no estimate of a hanging free end), a mean
submerged weight <= 0 (no catenary), a catenary that cannot be solved (its message is
given), and a line that is straight (vertical, no boundary layers): then kappa = 0 and
the monitor is uniform. Scene problems (``min_body_length`` that cannot fit the bodies,
``min_body_length`` > ``max_body_length``) raise :class:`~pipeline_fmu.scene.SceneError`
with the file and key.

Grading moves where node indices fall: a point load's ``node`` index refers to the graded
nodes (see :func:`pipeline_fmu.line.build_line`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import brentq

from .catenary import solve_catenary
from .errors import SceneError

if TYPE_CHECKING:
    from .scene import Scene

#: Bodies of a scene that gives neither ``bodies`` nor ``max_body_length``.
DEFAULT_BODIES = 100

__all__ = ["DEFAULT_BODIES", "GRADING_WEIGHT", "CurvatureEstimate", "Grading", "body_counts",
           "body_counts_uniform", "ceil_count", "curvature_estimate", "distribute", "grade",
           "node_count", "resolve_node", "section_body_lengths"]

GRADING_WEIGHT = 1.0  # share of the bodies placed by the curvature error, over the uniform share [-]
_CELLS_MIN = 2000  # monitor cells per section, at least ...
_CELLS_PER_LAMBDA = 10  # ... and this many per boundary-layer length
_CELLS_MAX = 200_000
_SEABED_ON = 1e-3  # m: the bottom end rests on the seabed (as start.catenary_start)


@dataclass(frozen=True)
class CurvatureEstimate:
    """kappa(s) [1/m] of the static line sampled at arc lengths ``s`` [m from the top]:
    ``catenary`` (the catenary's own curvature) plus ``boundary_layer`` (bending layers at
    touchdown, section joints and stiff ends). ``note`` says why it is zero, if it is."""

    s: np.ndarray
    catenary: np.ndarray
    boundary_layer: np.ndarray
    error_density: np.ndarray  # E(s) [1/m^3]: a body of length h errs by h^2 E in curvature
    note: str = ""

    @property
    def kappa(self) -> np.ndarray:
        return self.catenary + self.boundary_layer


@dataclass(frozen=True)
class Grading:
    """Body lengths per section [m] (top section first) and why they are what they are."""

    lengths: tuple[np.ndarray, ...]
    kind: str  # "uniform" or "curvature"
    note: str = ""  # reason for a degraded (uniform) grading, "" otherwise

    @property
    def counts(self) -> list[int]:
        return [len(x) for x in self.lengths]


# ---------------------------------------------------------------------------------------
# Curvature estimate
# ---------------------------------------------------------------------------------------

def _section_of(scene: Scene, s: np.ndarray) -> np.ndarray:
    edges = np.cumsum([sec.length for sec in scene.sections])
    return np.minimum(np.searchsorted(edges, s, side="right"), len(scene.sections) - 1)


def _zero(scene: Scene, s: np.ndarray, note: str) -> CurvatureEstimate:
    return CurvatureEstimate(s, np.zeros_like(s), np.zeros_like(s), np.zeros_like(s), note)


def curvature_estimate(scene: Scene, s: np.ndarray) -> CurvatureEstimate:
    """Estimated static curvature [1/m] at unstretched arc lengths ``s`` [m] (see the
    module docstring). Zero, with a note, where no estimate exists."""
    s = np.asarray(s, dtype=float)
    if "free" in (scene.top.type, scene.bottom.type):
        return _zero(scene, s, "a free end: the catenary through the scene positions does "
                     "not describe a hanging free end; uniform bodies")
    env = scene.environment
    L = scene.length
    w_sec = np.array([sec.submerged_weight(env) for sec in scene.sections])
    len_sec = np.array([sec.length for sec in scene.sections])
    EI_sec = np.array([sec.EI for sec in scene.sections])
    w = float(np.sum(w_sec * len_sec) / L)
    if w <= 0.0:
        return _zero(scene, s, "mean submerged weight <= 0: no catenary; uniform bodies")
    EA = float(sum(sec.EA * sec.length for sec in scene.sections) / L)
    top = np.asarray(scene.top.position, float)
    bottom = np.asarray(scene.bottom.position, float)
    zb = -env.water_depth if env.seabed is not None else -np.inf
    zb_use = float(zb) if np.isfinite(zb) and abs(bottom[2] - zb) < _SEABED_ON else None
    try:
        cat = solve_catenary(top, bottom, L, w, EA=EA, seabed_z=zb_use)
    except ValueError as exc:
        return _zero(scene, s, f"no catenary estimate ({exc}); uniform bodies")
    st = cat.evaluate(np.clip(s, 0.0, L))
    sec = _section_of(scene, s)
    T = st.tension
    H = cat.H
    with np.errstate(divide="ignore", invalid="ignore"):
        k_cat = np.where(T > 0.0, np.abs(w_sec[sec]) * H / T**2, 0.0)
        V = cat.V_top - w * np.clip(s, 0.0, L)
        # |d2 kappa / ds2| / 12 of the catenary: 2 w^3 H |3 V^2 - H^2| / T^6, bounded by
        # 3 V^2 + H^2 so that it does not vanish where kappa' turns (V = H / sqrt 3): the
        # error there is not zero, only its leading term, and a zero left a hole of long
        # bodies in the sagbend
        e = np.where(T > 0.0, np.abs(w_sec[sec]) * w**2 * 2.0 * H
                     * (3.0 * V**2 + H**2) / T**6, 0.0) / 12.0
    if cat.touchdown is not None:
        # the grounded part is straight; the seabed reaction is distributed over the bodies
        # consistently (loads.seabed_contact), so a body resting on it does not bend either
        grounded = s > cat.touchdown
        k_cat[grounded] = 0.0
        e[grounded] = 0.0
    k_bl = np.zeros_like(s)

    def layer(s0: float, jump: float, lam: float) -> None:
        if jump > 0.0 and np.isfinite(lam) and lam > 0.0:
            decay = np.exp(-np.abs(s - s0) / lam)
            k_bl[:] += jump * decay
            e[:] += jump / (12.0 * lam**2) * decay  # its d2 kappa/ds2 over 12, like the rest

    if cat.touchdown is not None and H > 0.0:
        i = int(_section_of(scene, np.array([cat.touchdown]))[0])
        layer(cat.touchdown, abs(w_sec[i]) / H, math.sqrt(EI_sec[i] / H))
    # section joints: the weight jump is a curvature jump the beam smooths over lambda
    joints = np.cumsum(len_sec)[:-1]
    if joints.size and H > 0.0:
        Tj = cat.evaluate(joints).tension
        for j, (sj, tj) in enumerate(zip(joints, Tj)):
            if cat.touchdown is not None and sj > cat.touchdown:
                continue  # on the seabed the catenary has no curvature to jump
            if tj > 0.0:
                layer(sj, abs(w_sec[j] - w_sec[j + 1]) * H / tj**2,
                      math.sqrt(min(EI_sec[j], EI_sec[j + 1]) / tj))
    # stiff ends: the imposed end angle is taken up within lambda = sqrt(EI/T)
    ends = cat.evaluate(np.array([0.0, L]))
    for end, s0, tangent, T_end, EI in ((scene.top, 0.0, ends.tangents[0], ends.tension[0],
                                         EI_sec[0]),
                                        (scene.bottom, L, -ends.tangents[1], ends.tension[1],
                                         EI_sec[-1])):
        if end.type not in ("clamped", "tensioner", "flexjoint") or end.axis is None:
            continue
        if not T_end > 0.0:
            continue
        axis = np.asarray(end.axis, float) / np.linalg.norm(end.axis)
        dtheta = math.acos(float(np.clip(axis @ tangent, -1.0, 1.0)))
        stiff = math.sqrt(EI * T_end)  # end moment per radian of a clamped beam-column
        moment = dtheta * stiff if end.type != "flexjoint" else (
            dtheta / (1.0 / max(end.stiffness, 1e-300) + 1.0 / stiff))
        layer(s0, moment / EI, math.sqrt(EI / T_end))
    note = "" if np.any(k_cat + k_bl > 0.0) else \
        "the static line is straight (no catenary curvature, no boundary layer); uniform bodies"
    return CurvatureEstimate(s, k_cat, k_bl, e, note)


def _lambda_min(scene: Scene) -> float:
    """A lower estimate of the boundary-layer length [m] to size the monitor cells:
    sqrt(EI / T) with the largest plausible tension (the whole line's weight, or the
    tensioner force)."""
    env = scene.environment
    T = sum(abs(sec.submerged_weight(env)) * sec.length for sec in scene.sections)
    T = max(T, scene.top.tension, scene.bottom.tension, 1e-300)
    return math.sqrt(min(sec.EI for sec in scene.sections) / T)


# ---------------------------------------------------------------------------------------
# Equidistribution
# ---------------------------------------------------------------------------------------

def _clipped(M: np.ndarray, dx: float, n: int, h_min: float | None,
             h_max: float | None) -> np.ndarray:
    """The monitor clipped to [F/(n h_max), F/(n h_min)], F its own integral (fixed point),
    so that equidistributing n bodies bounds every body to [h_min, h_max]."""
    L = dx * M.size
    a = 0.0 if h_max is None else 1.0 / (n * h_max)
    b = math.inf if h_min is None else 1.0 / (n * h_min)
    if a * L >= 1.0 - 1e-12 or b * L <= 1.0 + 1e-12:  # the bounds leave only uniform bodies
        return np.ones_like(M)
    F0 = float(np.sum(M) * dx)
    if np.all((M / F0 >= a) & (M / F0 <= b)):
        return M

    def psi(t: float) -> float:  # integral of the normalised clipped monitor, minus 1
        return float(np.sum(np.clip(M / math.exp(t), a, b)) * dx) - 1.0

    lo = hi = math.log(F0)
    while psi(lo) < 0.0:  # psi decreases in t; psi(-inf) = bL - 1 > 0
        lo -= 1.0
    while psi(hi) > 0.0:  # psi(+inf) = aL - 1 < 0
        hi += 1.0
    t = brentq(psi, lo, hi, xtol=1e-14, rtol=4 * np.finfo(float).eps, maxiter=500)
    return np.clip(M, a * math.exp(t), b * math.exp(t))


def _equidistribute(M: np.ndarray, length: float, n: int) -> np.ndarray:
    """Lengths of n bodies over a section of ``length`` [m] on which the piecewise-constant
    monitor M (equal cells) is equidistributed; they sum to ``length``."""
    if n == 1:
        return np.array([float(length)])
    x = np.linspace(0.0, length, M.size + 1)
    F = np.concatenate([[0.0], np.cumsum(M)])
    nodes = np.interp(F[-1] * np.arange(1, n) / n, F, x)
    edges = np.concatenate([[0.0], nodes, [float(length)]])
    out = np.diff(edges)
    out[-1] = length - math.fsum(out[:-1])  # telescoping sum exact to rounding
    return out


def _cap_counts(total: int, weights: list[float], caps: list[int]) -> list[int]:
    """``total`` bodies in proportion to ``weights`` (largest remainder, at least one each)
    but none above its cap: a capped section keeps its cap and the rest is distributed
    again over the others."""
    fixed: dict[int, int] = {}
    while True:
        free = [i for i in range(len(weights)) if i not in fixed]
        rest = total - sum(fixed.values())
        sub = distribute(rest, [weights[i] for i in free]) if rest >= len(free) \
            else [1] * len(free)
        over = [i for i, n in zip(free, sub) if n > caps[i]]
        if not over:
            counts = dict(fixed)
            counts.update(zip(free, sub))
            return [counts[i] for i in range(len(weights))]
        for i in over:
            fixed[i] = caps[i]


def _uniform(scene: Scene, counts: list[int], note: str) -> Grading:
    return Grading(tuple(np.full(n, sec.length / n) for sec, n in zip(scene.sections, counts)),
                   "uniform", note)


@lru_cache(maxsize=64)
def _grade(scene: Scene) -> Grading:

    disc = scene.discretisation
    file = scene.path
    h_min = disc.min_body_length
    lengths = [sec.length for sec in scene.sections]
    if disc.max_body_length is not None and h_min is not None and h_min > disc.max_body_length:
        raise SceneError(file, "discretisation.min_body_length", h_min,
                         f"must not exceed discretisation.max_body_length = "
                         f"{disc.max_body_length!r} m")
    lam = _lambda_min(scene)
    notes = set()
    s0 = 0.0
    roots = []  # sqrt(E) on the cells of each section
    for sec in scene.sections:
        cells = int(min(_CELLS_MAX, max(_CELLS_MIN, math.ceil(_CELLS_PER_LAMBDA * sec.length
                                                              / lam))))
        mid = s0 + (np.arange(cells) + 0.5) * (sec.length / cells)
        est = curvature_estimate(scene, mid)
        roots.append(np.sqrt(est.error_density))
        if est.note:
            notes.add(est.note)
        s0 += sec.length
    r_mean = sum(float(np.sum(r)) * lsec / r.size for r, lsec in zip(roots, lengths)) \
        / scene.length
    if notes or not r_mean > 0.0:
        note = "; ".join(sorted(notes)) or "no curvature; uniform bodies"
        return _uniform(scene, body_counts_uniform(scene), note)
    monitors = [1.0 + GRADING_WEIGHT * r / r_mean for r in roots]
    integrals = [float(np.sum(M)) * lsec / M.size for M, lsec in zip(monitors, lengths)]
    h_max_sec = [min(disc.max_body_length or math.inf, sec.max_body_length or math.inf)
                 for sec in scene.sections]
    caps = [max(1, math.floor(lsec / h_min + 1e-9)) if h_min is not None else 10**9
            for lsec in lengths]
    if disc.max_body_length is not None:
        counts = [max(1, math.ceil(F / h - 1e-9)) for F, h in zip(integrals, h_max_sec)]
        for i, (n, cap, lsec) in enumerate(zip(counts, caps, lengths)):
            if n > cap:
                if ceil_count(lsec, h_max_sec[i]) > cap:
                    raise SceneError(file, "discretisation.min_body_length", h_min,
                                     f"section {i} ({lsec:.6g} m) cannot be cut into bodies "
                                     f"between {h_min!r} m and {h_max_sec[i]!r} m long")
                counts[i] = cap
    else:
        total = disc.bodies if disc.bodies is not None else DEFAULT_BODIES
        if sum(caps) < total:
            raise SceneError(file, "discretisation.min_body_length", h_min,
                             f"{total} bodies of at least {h_min!r} m do not fit in the "
                             f"{scene.length:.6g} m line (at most {sum(caps)})")
        counts = _cap_counts(total, integrals, caps)
        for i, lsec in enumerate(lengths):  # a section's own max_body_length raises its count
            if math.isfinite(h_max_sec[i]):
                counts[i] = max(counts[i], ceil_count(lsec, h_max_sec[i]))
                if counts[i] > caps[i]:
                    raise SceneError(file, f"line.sections[{i}].max_body_length",
                                     h_max_sec[i], f"cannot be met with bodies of at least "
                                     f"min_body_length = {h_min!r} m")
    out = []
    for M, lsec, n, hm in zip(monitors, lengths, counts, h_max_sec):
        Mc = _clipped(M, lsec / M.size, n, h_min if lsec >= (h_min or 0.0) else None,
                      hm if math.isfinite(hm) else None)
        out.append(_equidistribute(Mc, lsec, n))
    return Grading(tuple(out), "curvature")


def grade(scene: Scene) -> Grading:
    """Body lengths per section [m] for ``scene`` (top section first); uniform bodies per
    section for ``grading = "uniform"``. Raises :class:`SceneError` for a discretisation
    that cannot be met."""
    if scene.discretisation.grading != "curvature":

        return _uniform(scene, body_counts_uniform(scene), "")
    g = _grade(scene)
    return Grading(tuple(x.copy() for x in g.lengths), g.kind, g.note)


def section_body_lengths(scene: Scene) -> list[np.ndarray]:
    """Body lengths [m] of each section, top section first (see :func:`grade`)."""
    return list(grade(scene).lengths)


# Body counts: uniform per section, or graded by the curvature monitor above

def ceil_count(length: float, max_length: float) -> int:
    """Smallest n >= 1 with length / n <= max_length (forgiving float noise of 1e-9)."""
    return max(1, math.ceil(length / max_length - 1e-9))


def distribute(total: int, lengths: list[float]) -> list[int]:
    """``total`` bodies over sections proportional to length: at least one each, largest
    remainder, summing exactly to ``total`` (requires total >= len(lengths))."""
    quota = [total * length / sum(lengths) for length in lengths]
    counts = [max(1, math.floor(q)) for q in quota]
    while sum(counts) < total:  # give to the largest remainder (first on ties)
        i = max(range(len(counts)), key=lambda k: (quota[k] - counts[k], -k))
        counts[i] += 1
    while sum(counts) > total:  # only possible after raising zeros to one
        i = min((k for k in range(len(counts)) if counts[k] > 1),
                key=lambda k: (quota[k] - counts[k], k))
        counts[i] -= 1
    return counts


def body_counts(scene: Scene) -> list[int]:
    """Number of bodies in each section, top section first.

    ``grading = "uniform"``: see :func:`body_counts_uniform`. ``grading = "curvature"``: the
    counts of the graded bodies (:func:`pipeline_fmu.grading.grade`): the same ``bodies``
    total (or ``max_body_length`` bound), distributed by the curvature monitor instead of
    by length. Raises :class:`SceneError` for a discretisation that cannot be met.
    """
    if scene.discretisation.grading == "curvature":
        return grade(scene).counts
    return body_counts_uniform(scene)


def body_counts_uniform(scene: Scene) -> list[int]:
    """Number of equal bodies in each section, top section first.

    ``discretisation.bodies``: distributed over sections proportional to length (at least
    one each, largest remainder, sum = bodies), then each count is raised so the section's
    body length is <= its own ``max_body_length`` (if given). ``discretisation.max_body_length``:
    ceil(length / min(that, section max_body_length)) per section. Neither given: 100 bodies.
    """
    disc = scene.discretisation
    lengths = [s.length for s in scene.sections]
    if disc.max_body_length is not None:
        return [ceil_count(s.length, min(disc.max_body_length, s.max_body_length or math.inf))
                for s in scene.sections]
    total = disc.bodies if disc.bodies is not None else DEFAULT_BODIES
    counts = distribute(total, lengths)
    return [n if s.max_body_length is None else max(n, ceil_count(s.length, s.max_body_length))
            for n, s in zip(counts, scene.sections)]


def node_count(scene: Scene) -> int:
    """Number of nodes N + 1 (node 0 = top end, node N = bottom end)."""
    return sum(body_counts(scene)) + 1


def resolve_node(scene: Scene, node: int) -> int:
    """A point-load node index (negative counts from the bottom, -1 = node N) as 0..N."""
    n_nodes = node_count(scene)
    if not -n_nodes <= node < n_nodes:
        raise IndexError(f"node {node} out of range for {n_nodes} nodes")
    return node % n_nodes
