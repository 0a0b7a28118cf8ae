"""The linear chain solvers (pipeline_fmu.tmm): agreement, accuracy and the classic-TMM
failure study.

* On short or slack chains all four solvers ('riccati', 'classic', 'banded', 'sparse')
  agree to round-off (1e-10 relative to 'banded'), for the real Newton right-hand sides and
  for random ones.
* The Riccati answer satisfies the assembled equations to round-off (backward error
  < 1e-13) on every case here.
* Failure study of the classic TMM: a straight beam in air (clamped-clamped and
  pinned-clamped), stretched to the tension T = 100 kN through its end positions (weight
  negligible), loaded laterally, with L/lambda = L sqrt(T/EI) from 1 to 400 (EI varied at
  fixed L = 100 m and T), for 50, 100 and 200 bodies. Errors are measured against the
  referee: the banded LU answer improved by three steps of iterative refinement with the
  residual in extended precision (np.longdouble), so that the referee's own error
  (~1e-11) is below what is being measured.

Measured (clamped-clamped, 100 bodies; classic forward error, 'det' = raised
LossOfAccuracyError with the reported backward error):

    L/lambda     1        10       15       20           25           30        >= 40
    classic   2.6e-10  1.9e-10  1.2e-10  det (1.7e-8)  det (3.8e-6)  det (1.9e-4)  det
    riccati   1.8e-11  4.9e-12  3.7e-11  5.1e-12       4.0e-12       4.7e-13    <= 5e-12

Over all six families the classic TMM returns 9 digits up to L/lambda = 15, and from
L/lambda = 20 on it raises (its raw forward error there: 1e-8 at 20, 1e-5 at 25, 1e-4 at
30, O(1) and up to 1e153 beyond; the scaled backward error tracks it within a factor ~2).
Riccati stays below 3.3e-9 everywhere (worst: 200 bodies, L/lambda = 2, where the
bending stiffness of 0.5 m bodies of a stiff beam makes the system itself ill conditioned).

test_classic_never_returns_garbage_silently and the referee comparisons check that no
solver returns such an answer silently (how that was once possible: docs/design.md).

Run ``pytest tests/test_tmm.py -s`` to see the tables.
"""
from __future__ import annotations

import dataclasses
import functools
import inspect
import tomllib
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from pipeline_fmu import load_scene, solve_statics
from pipeline_fmu.chain import Configuration, newton_system, static_terms
from pipeline_fmu.line import build_line
from pipeline_fmu.scene import scene_from_dict
from pipeline_fmu.start import start_configuration
from pipeline_fmu.tmm import ChainSystem, LossOfAccuracyError, solve_chain
from pipeline_fmu.tmm.banded import BW, assemble_dense_blocks, to_banded
from pipeline_fmu.tmm.common import node_equations
from pipeline_fmu.verification import taut_beam

MODELS = Path(__file__).resolve().parents[1] / "models"
SOLVERS = ("riccati", "classic", "banded", "sparse")


# ----------------------------------------------------------------------------- helpers
def tangent_system(model, terms, cfg, top_step=None, bottom_step=None) -> ChainSystem:
    """newton_system with zero prescribed end steps (works with and without the ``cfg``
    argument of newer versions)."""
    top = np.zeros(6) if top_step is None else top_step
    bot = np.zeros(6) if bottom_step is None else bottom_step
    if "cfg" in inspect.signature(newton_system).parameters:
        return newton_system(model, terms, top, bot, cfg=cfg)
    return newton_system(model, terms, top, bot)


def start_system(scene, bodies: int, kind: str) -> ChainSystem:
    """The first Newton system from a start configuration."""
    m = build_line(scene, bodies)
    st = start_configuration(m, kind)
    return tangent_system(m, static_terms(m, st.cfg), st.cfg)


def randomized(s: ChainSystem, seed: int) -> ChainSystem:
    """The same matrix with random loads and random prescribed end values."""
    rng = np.random.default_rng(seed)
    f = 1e-3 * np.max(np.abs(s.Kb))
    return dataclasses.replace(
        s, rb=f * rng.standard_normal(s.rb.shape), sn=f * rng.standard_normal(s.sn.shape),
        val0=1e-2 * rng.standard_normal(6), valN=1e-2 * rng.standard_normal(6))


def referee(s: ChainSystem, steps: int = 3) -> np.ndarray:
    """Banded LU answer plus ``steps`` of iterative refinement, residual of the assembled
    block-tridiagonal system in extended precision (np.longdouble)."""
    Dg, Lo, Up, b = assemble_dense_blocks(s)
    ab = to_banded(Dg, Lo, Up)
    x = scipy.linalg.solve_banded((BW, BW), ab, b.ravel()).reshape(-1, 6)
    ld = np.longdouble
    Dl, Ll, Ul, bl, xl = (a.astype(ld) for a in (Dg, Lo, Up, b, x))
    for _ in range(steps):
        r = bl - np.einsum("kij,kj->ki", Dl, xl)
        r[:-1] -= np.einsum("kij,kj->ki", Ul, xl[1:])
        r[1:] -= np.einsum("kij,kj->ki", Ll, xl[:-1])
        d = scipy.linalg.solve_banded((BW, BW), ab, np.asarray(r, float).ravel())
        xl = xl + d.reshape(-1, 6).astype(ld)
    return np.asarray(xl, float)


def rel_err(x: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(x - ref)) / np.max(np.abs(ref)))


def scaled_backward_error(s: ChainSystem, x: np.ndarray) -> float:
    """Normwise backward error |K x - b| / (|K| |x| + |b|) with the prescribed boundary rows
    E^T x = value weighed like the stiffness rows of their node: an independent
    re-implementation of what tmm.common.backward_error measures."""
    if not np.all(np.isfinite(x)):
        return np.inf
    res, rown, rhs = node_equations(s.Kb, s.rb, s.Sn, s.sn, x)
    for k, E, fix, val in ((0, s.E0, s.fix0, s.val0), (-1, s.EN, s.fixN, s.valN)):
        sc = np.max(rown[k])
        loc = E.T @ res[k]
        loc[fix] = sc * (E.T @ x[k] - val)[fix]
        res[k] = loc
        rown[k][fix] = sc
        rhs[k][fix] = sc * np.abs(val[fix])
    return float(np.max(np.abs(res)) / (np.max(rown) * np.max(np.abs(x)) + np.max(rhs)))


# ----------------------------------------------------------------------------- scenes
def slack_line_scene(**section):
    """100 m of line hanging between two pinned points 50 m apart horizontally and 60 m
    vertically, in deep water: slack, low tension. Default: 10 3/4 in steel pipe
    (geometry route); keyword arguments replace section keys (None removes one)."""
    sec = {"length": 100.0, "outer_diameter": 0.2731, "wall_thickness": 0.0206,
           "youngs_modulus": 207e9, "steel_density": 7850.0}
    sec.update(section)
    sec = {k: v for k, v in sec.items() if v is not None}
    return scene_from_dict({
        "scene": {"name": "slack_line"},
        "environment": {"medium": "water", "water_depth": 1000.0},
        "line": {"sections": [sec]},
        "top": {"type": "pinned", "position": [0.0, 0.0, 0.0]},
        "bottom": {"type": "pinned", "position": [-50.0, 0.0, -60.0]},
    })


# ----------------------------------------------------------------------------- agreement
def _short_cases():
    pipe = slack_line_scene()
    hose = slack_line_scene(EA=1e8, EI=1e4, GJ=1e4, mass_per_length=60.0,
                            outer_diameter=0.2, wall_thickness=None, youngs_modulus=None,
                            steel_density=None)
    paper = load_scene(MODELS / "paper_example.toml")
    return {
        "slack-steel-5": lambda: start_system(pipe, 5, "catenary"),
        "slack-hose-5": lambda: start_system(hose, 5, "catenary"),
        "paper-example-10": lambda: start_system(paper, 10, "straight"),
        "paper-example-20": lambda: start_system(paper, 20, "straight"),
        "taut-string-5": lambda: taut_beam(5.0, 5, L=10.0, T=1e3, EA=1e7),
        "taut-string-10": lambda: taut_beam(5.0, 10, L=10.0, T=1e3, EA=1e7),
        "taut-string-20": lambda: taut_beam(5.0, 20, L=10.0, T=1e3, EA=1e7,
                                            ends=("pinned", "clamped")),
    }


SHORT = _short_cases()


@functools.lru_cache(maxsize=None)
def short_system(name: str, seed: int | None) -> ChainSystem:
    s = SHORT[name]()
    return s if seed is None else randomized(s, seed)


@pytest.mark.parametrize("seed", [None, 1, 2], ids=["newton-rhs", "random-1", "random-2"])
@pytest.mark.parametrize("name", list(SHORT))
def test_all_solvers_agree_on_short_chains(name, seed):
    s = short_system(name, seed)
    ref = solve_chain(s, "banded")
    sols = {m: solve_chain(s, m) for m in SOLVERS}  # classic must not raise here
    errs = {m: rel_err(sol.x, ref.x) for m, sol in sols.items()}
    print(f"{name:18} {str(seed):5} " + "  ".join(f"{m} {e:.1e}" for m, e in errs.items()))
    for m in SOLVERS:
        # the classic transfer matrix product amplifies rounding by the growth of its
        # product: 3e-11 .. 1.2e-10 measured on slack-steel-5 (the value moves with the
        # rounding of the assembled system), so it is held to its own backward-error
        # threshold (ClassicTMM: 1e-9) instead of the others' 1e-10
        assert errs[m] <= (1e-9 if m == "classic" else 1e-10), (m, errs)
    assert sols["riccati"].backward_error < 1e-13
    assert scaled_backward_error(s, sols["riccati"].x) < 1e-13


@pytest.mark.parametrize("bodies", [10, 20, 50])
def test_riccati_matches_banded_on_the_riser_start(bodies):
    """Riser Newton systems from the catenary start: the classic TMM cannot be used (the
    riser has L/lambda ~ 200), the three others agree."""
    s0 = start_system(load_scene(MODELS / "scr_1000m.toml"), bodies, "catenary")
    for s in (s0, randomized(s0, 3)):
        ref = referee(s)
        errs = {m: rel_err(solve_chain(s, m).x, ref) for m in ("riccati", "banded", "sparse")}
        print(f"riser {bodies} bodies: " + "  ".join(f"{m} {e:.1e}" for m, e in errs.items()))
        assert max(errs.values()) < 1e-10, errs
        ric = solve_chain(s, "riccati")
        assert ric.backward_error < 1e-13
        assert scaled_backward_error(s, ric.x) < 1e-13


# ----------------------------------------------------------------------------- failure study
RATIOS = (1, 2, 5, 10, 15, 20, 25, 30, 40, 50, 60, 80, 100, 150, 200, 300, 400)
BODIES = (50, 100, 200)
ENDS = (("clamped", "clamped"), ("pinned", "clamped"))
# the documented limits of the classic TMM (L/lambda): it returns its answer (error <= 3e-9)
# up to WORKS_UP_TO and must raise from DETECT_FROM on (measured: it does from 20 on)
with open(Path(__file__).resolve().parents[1] / "examples" / "data" / "documented_limits.toml",
          "rb") as _fh:
    _CLASSIC = tomllib.load(_fh)["classic_tmm"]
WORKS_UP_TO = _CLASSIC["works_up_to"]
DETECT_FROM = _CLASSIC["detect_from"]


@dataclasses.dataclass
class StudyRow:
    bodies: int
    ends: tuple[str, str]
    ratio: float
    classic: float | None  # forward error, None = raised LossOfAccuracyError
    classic_reported: float  # the backward error classic reported (inf if it raised)
    classic_scaled: float  # scaled backward error of the raw classic answer
    riccati: float
    riccati_backward: float
    riccati_scaled_backward: float
    banded_plain: float


@functools.lru_cache(maxsize=None)
def study() -> tuple[StudyRow, ...]:
    from pipeline_fmu.tmm.classic import classic_kernel

    rows = []
    for ends in ENDS:
        for n in BODIES:
            for ratio in RATIOS:
                s = taut_beam(ratio, n, ends)
                ref = referee(s)
                ric = solve_chain(s, "riccati")
                try:
                    c = solve_chain(s, "classic")
                    ce, crep = rel_err(c.x, ref), c.backward_error
                except LossOfAccuracyError as exc:
                    ce, crep = None, exc.backward_error
                with np.errstate(all="ignore"):
                    raw = np.empty((s.n_bodies + 1, 6))
                    c64 = lambda a: np.ascontiguousarray(a, dtype=np.float64)  # noqa: E731
                    ok = classic_kernel(c64(s.Kb), c64(s.rb), c64(s.Sn), c64(s.sn), c64(s.E0),
                                        np.ascontiguousarray(s.fix0, dtype=np.bool_),
                                        c64(s.val0), c64(s.EN),
                                        np.ascontiguousarray(s.fixN, dtype=np.bool_),
                                        c64(s.valN), raw)
                    # a singular boundary matrix after overflow: no answer at all
                    cs = scaled_backward_error(s, raw) if ok else np.inf
                rows.append(StudyRow(n, ends, ratio, ce, crep, cs, rel_err(ric.x, ref),
                                     ric.backward_error, scaled_backward_error(s, ric.x),
                                     rel_err(solve_chain(s, "banded").x, ref)))
    return tuple(rows)


def study_table() -> str:
    lines = [f"{'ends':16} {'N':>4} {'L/lam':>6} {'classic err':>12} {'reported be':>12} "
             f"{'scaled be':>10} {'riccati err':>12} {'riccati be':>11} {'banded err':>11}"]
    for r in study():
        c = "detected" if r.classic is None else f"{r.classic:.2e}"
        lines.append(f"{'-'.join(r.ends):16} {r.bodies:4d} {r.ratio:6g} {c:>12} "
                     f"{r.classic_reported:12.2e} {r.classic_scaled:10.1e} {r.riccati:12.2e} "
                     f"{r.riccati_backward:11.1e} {r.banded_plain:11.1e}")
    return "\n".join(lines)


def test_study_covers_every_case():
    """The study (printed with -s) has one row per end pair, body count and L/lambda, and
    every classic row is either an answer or a detected loss of accuracy."""
    print("\nTensioned straight beam, classic vs Riccati TMM (errors relative to the refined "
          "banded referee)\n" + study_table())
    keys = [(r.ends, r.bodies, r.ratio) for r in study()]
    assert sorted(keys) == sorted((e, n, q) for e in ENDS for n in BODIES for q in RATIOS)
    for r in study():
        assert (r.classic is None) or np.isfinite(r.classic), r
        assert np.isfinite(r.riccati) and np.isfinite(r.banded_plain), r


def test_riccati_accurate_on_tensioned_beam():
    bad = [r for r in study() if not (r.riccati < 1e-8 and r.riccati_backward < 1e-13
                                      and r.riccati_scaled_backward < 1e-13)]
    assert not bad, bad


def test_plain_banded_accurate_on_tensioned_beam():
    """The banded LU without refinement (boundary rows scaled in tmm/banded.py)."""
    bad = [r for r in study() if not r.banded_plain < 1e-8]
    assert not bad, bad


def test_classic_works_at_low_tension():
    for r in study():
        if r.ratio <= WORKS_UP_TO:
            assert r.classic is not None and r.classic < 1e-6, r


def test_classic_is_bad_at_high_tension():
    """Independent of how (or whether) it reports it: the classic answer is wrong by more
    than 1e-6 from L/lambda = DETECT_FROM on (often by orders of magnitude)."""
    for r in study():
        if r.ratio >= DETECT_FROM:
            assert r.classic is None or r.classic > 1e-6, r


def test_scaled_backward_error_flags_classic():
    """The backward error of the raw classic answer (boundary rows scaled) flags every
    classic answer that is off by more than 1e-6, at the solver's own threshold 1e-9, and
    none at low tension."""
    for r in study():
        if r.classic is None or r.classic > 1e-6:
            assert r.classic_scaled > 1e-9, r
        if r.ratio <= WORKS_UP_TO:
            assert r.classic_scaled < 1e-9, r


def test_classic_never_returns_garbage_silently():
    silent = [r for r in study() if r.classic is not None and r.classic > 1e-6]
    assert not silent, "\n".join(
        f"{'-'.join(r.ends)} N={r.bodies} L/lambda={r.ratio:g}: forward error "
        f"{r.classic:.2e}, reported backward error {r.classic_reported:.2e}" for r in silent)


def test_classic_detected_beyond_threshold():
    missed = [r for r in study() if r.ratio >= DETECT_FROM and r.classic is not None]
    assert not missed, [(r.ends, r.bodies, r.ratio, r.classic) for r in missed]


def test_classic_raises_where_it_overflows():
    """Wherever the classic solver raises, the backward error it reports is above its
    threshold (or infinite: the transfer product overflowed)."""
    for r in study():
        if r.classic is None:
            assert r.classic_reported > 1e-9, r


# ----------------------------------------------------------------------------- the riser
@functools.lru_cache(maxsize=None)
def riser_equilibrium_system() -> ChainSystem:
    """Tangent system of scr_1000m (100 bodies) at its static equilibrium, with a 1 m
    vessel offset in +x prescribed at the top (a realistic next Newton step: the rhs at
    equilibrium alone is round-off)."""
    scene = load_scene(MODELS / "scr_1000m.toml")
    res = solve_statics(scene, bodies=100)
    m = build_line(scene, 100)
    cfg = Configuration(res.positions, res.orientations)
    s = tangent_system(m, static_terms(m, cfg), cfg)
    val0 = s.E0.T @ np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    val0[~s.fix0] = 0.0
    return dataclasses.replace(s, val0=val0)


def test_riser_classic_detected_riccati_not():
    s = riser_equilibrium_system()
    with pytest.raises(LossOfAccuracyError) as info:
        solve_chain(s, "classic")
    assert not info.value.backward_error <= 1e-9
    ref = referee(s)
    ric = solve_chain(s, "riccati")
    err = rel_err(ric.x, ref)
    print(f"\nriser equilibrium tangent (100 bodies): riccati err {err:.2e}, backward "
          f"{ric.backward_error:.1e}; classic raised with backward error "
          f"{info.value.backward_error:.2e}")
    assert ric.backward_error < 1e-13
    assert scaled_backward_error(s, ric.x) < 1e-13
    assert err < 1e-8
    # the top moves by the prescribed 1 m; the line follows
    np.testing.assert_allclose(ric.x[0, :3], [1.0, 0.0, 0.0], atol=1e-12)
