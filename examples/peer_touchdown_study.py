"""The riser's touchdown accuracy question against MoorDyn (issue 12, study B).

Question (issue 12): under the 2 m / 10 s heave (examples/data/heave_2m_10s.csv, t >= 20 s)
our converged top tension range on models/scr_1000m.toml is [697, 1013] kN, MoorDyn's
(400 segments, dtM 0.2 ms, its line tension) [708, 999]: ours 8.6 % wider; in a
free-hanging variant (1250 m from (0, 0, 0) to (-700, 0, -1000), no contact) the ranges
agree to 0.2 % but our mean is ~13 kN lower. Which model difference explains each?

What this script runs (each row: one run of one code; top tension over t >= 20 s):

- ``convergence``: ours at 100/200/400 bodies and dt 0.05/0.025 s; MoorDyn at 200 and 400
  segments, and at 400 segments with the top point driven at coupling intervals h = 0.05,
  0.01 and 0.002 s (``Step`` moves the coupled point along the secant over each interval,
  :func:`pipeline_fmu.peer_moordyn.secant_driver`; h = 0.05 s is ``run_moordyn``'s
  default ``dt_out``);
- ``free``: the free-hanging variant, ours 200 bodies dt 0.05 s, MoorDyn 400 segments at
  h = 0.05 and 0.002 s;
- ``align``: one model difference aligned at a time in both codes (ours 200 bodies dt
  0.05 s, MoorDyn 200 segments dtM 0.4 ms h = 0.002 s): no seabed damping (cBot = 0), no
  normal added mass (Ca = 0), no tangential drag (Cdt = 0), and a soft seabed (kBot 3e4
  Pa/m: the static penetration, 8 cm, is far beyond our 1 cm contact smoothing, so the
  smoothed onset no longer matters). The top node's share (MoorDyn's line tension
  against its force on the coupled point) is in every MoorDyn row (``md_line_*``).

Our top tension: the support reaction at node 0 (|force|, the top half-body's weight,
inertia and loads included). MoorDyn's: |force of the line on the coupled point|
(``top_tension``: the top segment's tension plus the top node's weight and hydrodynamic
loads, without its inertia) and ``GetLineFairTen`` (the top segment's tension+damping).

Runs are cached in examples/results/peer_touchdown_study.csv by their key (case, code,
setting): a MoorDyn run at 400 segments and dtM 0.2 ms takes ~70 s of CPU (4-5 min wall on
a shared machine), so re-running the script only prints the table and redraws the chart;
``--recompute`` redoes every run, ``--only KEY`` one. Chart:
examples/figures/peer_touchdown_study.png.

Run:  .venv/bin/python examples/peer_touchdown_study.py [--recompute]
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
try:
    import pipeline_fmu  # noqa: F401
except ImportError:  # run from a checkout without installing
    sys.path.insert(0, str(ROOT))

from pipeline_fmu.motion import load_motion  # noqa: E402
from pipeline_fmu.peer_moordyn import moordyn_available, run_moordyn, secant_driver  # noqa: E402
from pipeline_fmu.scene import load_scene  # noqa: E402
from pipeline_fmu.simulation import simulate  # noqa: E402
from pipeline_fmu.statics import solve_statics  # noqa: E402

SCENE = ROOT / "models" / "scr_1000m.toml"
MOTION = HERE / "data" / "heave_2m_10s.csv"
OUT_CSV = HERE / "results" / "peer_touchdown_study.csv"
FIGURE = HERE / "figures" / "peer_touchdown_study.png"
DURATION, T_FROM = 50.0, 20.0  # s

# (case, variant, description)
VARIANTS = {
    "base": "the bundled riser as it is",
    "free": "free-hanging: 1250 m to (-700, 0, -1000), no contact",
    "no_cbot": "seabed damping off (cBot = 0) in both",
    "no_ca": "normal added mass off (Ca = 0) in both",
    "no_cdt": "tangential drag off (Cdt = 0) in both",
    "soft_bed": "soft seabed kBot = 3e4 Pa/m (8 cm static penetration) in both",
}
# (key, case, variant, code, resolution (bodies / segments), dt or dtM [s], h [s])
RUNS = [
    ("conv", "base", "ours", 100, 0.05, None),
    ("conv", "base", "ours", 200, 0.05, None),
    ("conv", "base", "ours", 200, 0.025, None),
    ("conv", "base", "ours", 400, 0.025, None),
    ("conv", "base", "moordyn", 400, 2e-4, 0.05),
    ("conv", "base", "moordyn", 400, 2e-4, 0.01),
    ("conv", "base", "moordyn", 400, 2e-4, 0.002),
    ("conv", "base", "moordyn", 200, 4e-4, 0.002),
    ("conv", "base", "moordyn", 800, 1e-4, 0.002),
    ("free", "free", "ours", 200, 0.05, None),
    ("free", "free", "ours", 200, 0.025, None),
    ("free", "free", "moordyn", 400, 2e-4, 0.05),
    ("free", "free", "moordyn", 400, 2e-4, 0.002),
    ("free", "free", "moordyn", 200, 4e-4, 0.002),
    ("free", "free", "ours", 400, 0.025, None),
    ("align", "base", "ours", 200, 0.05, None),
    ("align", "base", "moordyn", 200, 4e-4, 0.002),
    ("align", "no_cbot", "ours", 200, 0.05, None),
    ("align", "no_cbot", "moordyn", 200, 4e-4, 0.002),
    ("align", "no_ca", "ours", 200, 0.05, None),
    ("align", "no_ca", "moordyn", 200, 4e-4, 0.002),
    ("align", "no_cdt", "ours", 200, 0.05, None),
    ("align", "no_cdt", "moordyn", 200, 4e-4, 0.002),
    ("align", "soft_bed", "ours", 200, 0.05, None),
    ("align", "soft_bed", "moordyn", 200, 4e-4, 0.002),
]
FIELDS = ["group", "variant", "code", "resolution", "dt", "h", "setting", "wall_s",
          "static_kN", "min_kN", "max_kN", "range_kN", "mean_kN", "md_line_min_kN",
          "md_line_max_kN", "md_line_range_kN", "md_line_mean_kN"]


def run_key(group: str, variant: str, code: str, res: int, dt: float, h) -> str:
    return f"{group}|{variant}|{code}|{res}|{dt:g}|{'' if h is None else format(h, 'g')}"


def scene_variant(variant: str, bodies: int | None = None):
    """The riser with one model setting changed (see VARIANTS), planar."""
    sc = load_scene(SCENE)
    env, sec = sc.environment, sc.sections[0]
    if variant == "free":
        sec = dataclasses.replace(sec, length=1250.0)
        sc = dataclasses.replace(sc, bottom=dataclasses.replace(
            sc.bottom, position=(-700.0, 0.0, -1000.0)))
    elif variant == "no_cbot":
        env = dataclasses.replace(env, seabed=dataclasses.replace(env.seabed, damping=0.0))
    elif variant == "no_ca":
        sec = dataclasses.replace(sec, added_mass_normal=0.0)
    elif variant == "no_cdt":
        sec = dataclasses.replace(sec, drag_tangential=0.0)
    elif variant == "soft_bed":
        env = dataclasses.replace(env, seabed=dataclasses.replace(env.seabed, stiffness=3.0e4))
    elif variant != "base":
        raise ValueError(f"unknown variant {variant!r}")
    disc = dataclasses.replace(sc.discretisation, planar="on",
                               **({"bodies": bodies} if bodies else {}))
    return dataclasses.replace(sc, environment=env, sections=(sec,), discretisation=disc)


def stats(t: np.ndarray, T: np.ndarray, prefix: str = "") -> dict:
    s = t >= T_FROM - 1e-9
    lo, hi = float(T[s].min()) / 1e3, float(T[s].max()) / 1e3
    out = {f"{prefix}min_kN": lo, f"{prefix}max_kN": hi, f"{prefix}range_kN": hi - lo,
           f"{prefix}mean_kN": float(T[s].mean()) / 1e3}
    if not prefix:
        out["static_kN"] = float(T[0]) / 1e3
    return out


def run(group, variant, code, res, dt, h) -> tuple[dict, np.ndarray, np.ndarray]:
    motion = load_motion(MOTION)
    row = {"group": group, "variant": variant, "code": code, "resolution": res, "dt": dt,
           "h": "" if h is None else h}
    if code == "ours":
        sc = scene_variant(variant, res)
        st = solve_statics(sc)
        r = simulate(sc, motion, DURATION, dt=dt, statics=st)
        row.update(setting=f"{res} bodies, dt {dt:g} s", wall_s=r.wall_time,
                   **stats(r.time, r.top_tension))
        return row, r.time, r.top_tension
    sc = scene_variant(variant)
    out = run_moordyn(sc, secant_driver(motion, h, DURATION), DURATION, res, dt, dt_out=h)
    if out["status"] != "ok":
        raise RuntimeError(f"MoorDyn {variant} {res} segments: {out['status']}")
    row.update(setting=f"{res} seg, dtM {dt * 1e3:g} ms, h {h:g} s", wall_s=out["wall_time"],
               **stats(out["time"], out["top_tension"]),
               **stats(out["time"], out["line_top_tension"], "md_line_"))
    return row, out["time"], out["top_tension"]


def read_rows(path: Path) -> dict[str, dict]:
    if not path.exists():
        return {}
    with open(path, newline="") as f:
        rows = list(csv.DictReader(ln for ln in f if not ln.startswith("#")))
    out = {}
    for r in rows:
        for k in FIELDS[7:]:
            r[k] = float(r[k]) if r.get(k) not in (None, "") else math.nan
        r["resolution"], r["dt"] = int(r["resolution"]), float(r["dt"])
        h = None if r["h"] == "" else float(r["h"])
        out[run_key(r["group"], r["variant"], r["code"], r["resolution"], r["dt"], h)] = r
    return out


def write_rows(rows: dict[str, dict], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    with open(tmp, "w", newline="") as f:
        f.write("# examples/peer_touchdown_study.py: scr_1000m under heave_2m_10s.csv, top "
                "tension [kN] over t >= 20 s (ours: support reaction at node 0; MoorDyn: "
                "|force on the coupled point|, md_line_*: GetLineFairTen); dt = our time step "
                "or MoorDyn's dtM [s]; h = MoorDyn's coupling interval [s]; wall_s = stepping "
                "only\n")
        w = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows.values():
            w.writerow({k: (f"{v:.7g}" if isinstance(v, float) else v) for k, v in r.items()})
    tmp.replace(path)


def fmt(x, spec=".1f") -> str:
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def print_table(rows: dict[str, dict]) -> None:
    print(f"{'group':6s} {'variant':9s} {'code':8s} {'setting':28s} {'static':>7s} {'min':>7s} "
          f"{'max':>7s} {'range':>7s} {'mean':>7s} | {'line min':>8s} {'line max':>8s} "
          f"{'line rng':>8s} {'line mean':>9s}")
    for r in rows.values():
        print(f"{r['group']:6s} {r['variant']:9s} {r['code']:8s} {r['setting']:28s} "
              f"{fmt(r['static_kN']):>7s} {fmt(r['min_kN']):>7s} {fmt(r['max_kN']):>7s} "
              f"{fmt(r['range_kN']):>7s} {fmt(r['mean_kN']):>7s} | "
              f"{fmt(r.get('md_line_min_kN')):>8s} {fmt(r.get('md_line_max_kN')):>8s} "
              f"{fmt(r.get('md_line_range_kN')):>8s} {fmt(r.get('md_line_mean_kN')):>9s}")
    print("\naligned one at a time (ours 200 bodies dt 0.05 s; MoorDyn 200 seg, dtM 0.4 ms, "
          "h 0.002 s): range [kN], mean [kN], ours - MoorDyn")
    print(f"{'variant':9s} {'ours range':>10s} {'MD range':>9s} {'diff %':>7s} "
          f"{'ours mean':>9s} {'MD mean':>8s} {'diff':>6s}   description")
    for v, desc in VARIANTS.items():
        o = [r for r in rows.values() if r["group"] == "align" and r["variant"] == v
             and r["code"] == "ours"]
        m = [r for r in rows.values() if r["group"] == "align" and r["variant"] == v
             and r["code"] == "moordyn"]
        if not (o and m):
            continue
        o, m = o[0], m[0]
        print(f"{v:9s} {o['range_kN']:10.1f} {m['range_kN']:9.1f} "
              f"{100 * (o['range_kN'] / m['range_kN'] - 1):7.2f} {o['mean_kN']:9.1f} "
              f"{m['mean_kN']:8.1f} {o['mean_kN'] - m['mean_kN']:6.1f}   {desc}")


def plot(rows: dict[str, dict], series: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 5))
    # left: the MoorDyn range against the coupling interval h, ours as a band
    for variant, col in (("base", "tab:blue"), ("free", "tab:orange")):
        group = "conv" if variant == "base" else "free"
        md = sorted([r for r in rows.values() if r["group"] == group and r["code"] == "moordyn"
                     and r["resolution"] == 400], key=lambda r: r["h"])
        ours = [r for r in rows.values() if r["group"] == group and r["code"] == "ours"]
        if not (md and ours):
            continue
        best = max(ours, key=lambda r: (r["resolution"], -r["dt"]))
        ref = best["range_kN"]
        hs = [float(r["h"]) for r in md]
        a1.plot(hs, [100 * (r["range_kN"] / ref - 1) for r in md], "o-", color=col,
                label=f"{variant}: MoorDyn 400 seg, force on the point")
        a1.plot(hs, [100 * (r["md_line_range_kN"] / ref - 1) for r in md], "s--", color=col,
                mfc="none", label=f"{variant}: MoorDyn 400 seg, line tension")
    a1.axhline(0.0, color="k", lw=0.8, label="ours (finest run)")
    a1.set_xscale("log")
    a1.set_xlabel("MoorDyn coupling interval h [s] (secant-velocity driver)")
    a1.set_ylabel("top tension range, MoorDyn / ours - 1 [%]")
    a1.set_title("the range gap is MoorDyn's coupling interval")
    a1.grid(alpha=0.3, which="both")
    a1.legend(fontsize=8)
    # right: time series around a peak
    for label, (t, T, style) in series.items():
        a2.plot(t, np.asarray(T) / 1e3, style, lw=1.0, label=label)
    a2.set_xlim(38.0, 50.0)
    a2.set_xlabel("time [s]")
    a2.set_ylabel("top tension [kN]")
    a2.set_title("scr_1000m, 2 m / 10 s heave")
    a2.grid(alpha=0.3)
    a2.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


SERIES_CSV = HERE / "results" / "peer_touchdown_study_series.csv"
SERIES_RUNS = {  # label -> (run key args, style)
    "ours 400 bodies dt 0.025 s": (("conv", "base", "ours", 400, 0.025, None), "k-"),
    "MoorDyn 400 seg h 0.05 s": (("conv", "base", "moordyn", 400, 2e-4, 0.05), "r--"),
    "MoorDyn 400 seg h 0.01 s": (("conv", "base", "moordyn", 400, 2e-4, 0.01), "m-."),
    "MoorDyn 400 seg h 0.002 s": (("conv", "base", "moordyn", 400, 2e-4, 0.002), "c:"),
}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--recompute", action="store_true", help="redo every run")
    p.add_argument("--only", default=None, help="(re)do the runs whose key contains this")
    p.add_argument("--code", choices=("ours", "moordyn"), default=None,
                   help="run only this code's missing runs")
    a = p.parse_args(argv)
    rows = read_rows(OUT_CSV)
    grid = np.round(np.arange(0.0, DURATION + 1e-9, 0.01), 10)
    series_cols: dict[str, np.ndarray] = {}
    if SERIES_CSV.exists():
        with open(SERIES_CSV) as f:
            lines = [ln for ln in f if not ln.startswith("#")]
        names = lines[0].strip().split(",")
        data = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
        series_cols = {n: data[:, i] for i, n in enumerate(names) if n != "time"}
    todo = [r for r in RUNS if a.recompute or run_key(*r) not in rows
            or (a.only and a.only in run_key(*r))]
    todo = [r for r in todo if a.code in (None, r[2])]
    if any(r[2] == "moordyn" for r in todo) and not moordyn_available():
        print("MoorDyn is not installed (pip install moordyn)", file=sys.stderr)
        return 2
    for i, spec in enumerate(todo):
        key = run_key(*spec)
        t0 = time.perf_counter()
        row, t, T = run(*spec)
        rows[key] = row
        for label, (args, _) in SERIES_RUNS.items():
            if run_key(*args) == key:
                series_cols[label] = np.interp(grid, t, T)
        print(f"[{i + 1}/{len(todo)}] {key}: range {row['range_kN']:.1f} kN, mean "
              f"{row['mean_kN']:.1f} kN ({time.perf_counter() - t0:.0f} s)", flush=True)
        write_rows(dict(sorted(rows.items(), key=lambda kv: order(kv[0]))), OUT_CSV)
        write_series(grid, series_cols)
    rows = dict(sorted(rows.items(), key=lambda kv: order(kv[0])))
    print_table(rows)
    plot(rows, {lab: (grid, series_cols[lab], SERIES_RUNS[lab][1]) for lab in SERIES_RUNS
                if lab in series_cols}, FIGURE)
    print(f"wrote {OUT_CSV}, {FIGURE}")
    return 0


def order(key: str) -> int:
    keys = [run_key(*r) for r in RUNS]
    return keys.index(key) if key in keys else len(keys)


def write_series(grid: np.ndarray, cols: dict[str, np.ndarray]) -> None:
    if not cols:
        return
    names = list(cols)
    tmp = SERIES_CSV.with_suffix(".tmp")
    with open(tmp, "w") as f:
        f.write("# examples/peer_touchdown_study.py: top tension [N] of the plotted runs, "
                "every 0.01 s\n")
        f.write(",".join(["time"] + names) + "\n")
        for i in range(grid.size):
            f.write(",".join([f"{grid[i]:.10g}"] + [f"{cols[n][i]:.8g}" for n in names]) + "\n")
    tmp.replace(SERIES_CSV)


if __name__ == "__main__":
    sys.exit(main())
