"""Curvature-graded vs uniform bodies on the default riser (models/scr_1000m.toml), statics.

For N = 10 ... 200 bodies and grading = uniform / curvature (pipeline_fmu.grading) the
static solution is compared with a fine uniform reference (1600 bodies, 1.15 m each):
relative error of the peak bending moment, absolute error of the touchdown arc length
(chain.touchdown_arc_length, m) and relative error of the top tension. A failed solve is
reported as such (nan in the CSV).

Writes examples/results/grading_study.csv and examples/figures/grading_study.png
(errors vs bodies, log-log; body length along the arc length for two N, with the
static bending moment of the reference for orientation).

    .venv/bin/python examples/grading_study.py           # ~ 10 s after the numba warm-up
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
from pathlib import Path

import numpy as np

from pipeline_fmu import StaticsConvergenceError, load_scene, solve_statics
from pipeline_fmu.line import build_line

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "models" / "scr_1000m.toml"
CSV = ROOT / "examples" / "results" / "grading_study.csv"
FIGURE = ROOT / "examples" / "figures" / "grading_study.png"
BODIES = (10, 15, 20, 30, 40, 50, 70, 100, 140, 200)
GRADINGS = ("uniform", "curvature")
REFERENCE_BODIES = 1600


def with_grading(scene, grading: str):
    return dataclasses.replace(scene, discretisation=dataclasses.replace(
        scene.discretisation, grading=grading))


def key_values(st) -> tuple[float, float, float]:
    """(peak bending moment [N.m], touchdown arc length [m], top tension [N])."""
    td = st.touchdown_arc_length
    return (float(np.max(st.bending_moment)), float(td) if td is not None else np.nan,
            float(st.tension[0]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference-bodies", type=int, default=REFERENCE_BODIES)
    args = ap.parse_args()
    scene = load_scene(SCENE)
    ref_st = solve_statics(scene, bodies=args.reference_bodies)
    M_ref, td_ref, T_ref = key_values(ref_st)
    print(f"reference: {args.reference_bodies} uniform bodies: peak bending moment "
          f"{M_ref / 1e3:.3f} kN.m, touchdown {td_ref:.3f} m, top tension {T_ref / 1e3:.3f} kN")
    rows = []
    print(f"{'bodies':>6} {'grading':>9} {'err M_peak':>11} {'err s_td [m]':>12} "
          f"{'err T_top':>10} {'L_min':>7} {'L_max':>7} {'iters':>5}")
    for n in BODIES:
        for grading in GRADINGS:
            sc = with_grading(scene, grading)
            L = build_line(sc, n).L
            try:
                st = solve_statics(sc, bodies=n)
                M, td, T = key_values(st)
                e = (abs(M / M_ref - 1.0), abs(td - td_ref), abs(T / T_ref - 1.0))
                its = sum(st.iterations_per_increment)
                status = "ok"
            except StaticsConvergenceError as exc:
                e, its, status = (np.nan, np.nan, np.nan), -1, f"failed: {exc}"
            rows.append(dict(bodies=n, grading=grading, err_peak_bending_moment=e[0],
                             err_touchdown_m=e[1], err_top_tension=e[2],
                             min_body_length_m=float(L.min()),
                             max_body_length_m=float(L.max()), newton_iterations=its,
                             status=status))
            print(f"{n:6d} {grading:>9} {e[0]:11.2e} {e[1]:12.3f} {e[2]:10.2e} "
                  f"{L.min():7.2f} {L.max():7.2f} {its:5d}"
                  + ("" if status == "ok" else f"  {status}"))
    CSV.parent.mkdir(parents=True, exist_ok=True)
    with open(CSV, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {CSV.relative_to(ROOT)}")
    plot(scene, rows, ref_st)


def plot(scene, rows, ref_st) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    metrics = (("err_peak_bending_moment", "peak bending moment, relative error"),
               ("err_touchdown_m", "touchdown arc length, error [m]"),
               ("err_top_tension", "top tension, relative error"))
    style = {"uniform": dict(marker="o", color="tab:blue"),
             "curvature": dict(marker="s", color="tab:red")}
    for ax, (col, title) in zip(axes.flat[:3], metrics):
        for grading in GRADINGS:
            r = [x for x in rows if x["grading"] == grading]
            ax.loglog([x["bodies"] for x in r], [x[col] for x in r], label=grading,
                      **style[grading])
        ax.set_title(title)
        ax.set_xlabel("bodies")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    ax = axes.flat[3]
    for n, ls in ((30, "-"), (100, "--")):
        for grading in GRADINGS:
            m = build_line(with_grading(scene, grading), n)
            mid = 0.5 * (m.s[1:] + m.s[:-1])
            ax.step(mid, m.L, where="mid", ls=ls, color=style[grading]["color"],
                    label=f"{grading}, {n} bodies")
    ax.set_yscale("log")
    ax.set_xlabel("arc length from the top s [m]")
    ax.set_ylabel("body length [m]")
    ax.set_title("body lengths along the line")
    ax2 = ax.twinx()
    ax2.plot(ref_st.arc_length, ref_st.bending_moment / 1e3, color="0.6", lw=1.0)
    ax2.set_ylabel("reference bending moment [kN.m]", color="0.4")
    if ref_st.touchdown_arc_length is not None:
        ax.axvline(ref_st.touchdown_arc_length, color="0.3", lw=0.8, ls=":")
    ax.legend(fontsize=8, loc="upper left")
    fig.suptitle("scr_1000m statics: curvature-graded vs uniform bodies "
                 f"(reference {REFERENCE_BODIES} uniform bodies)")
    fig.tight_layout()
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIGURE, dpi=120)
    print(f"wrote {FIGURE.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
