"""A top end heaved through the water surface: our top tension against MoorDyn's (issue 12).

Scene: the slack jumper models/jumper_170m.toml (170 m flexible pipe, top pinned at
(0, 0, -5) m, bottom pinned at (-100, 0, -55) m, water density 1000 kg/m^3, still water,
planar). Motion: the top heaved from 5 m below the surface to 5 m above it and back,

    z(t) = -5 + 5 f(t) (1 - cos(2 pi t / T)) [m],  T = 20 s,

with the smooth ramp f = s^3 (6 s^2 - 15 s + 10), s = min(t / 10 s, 1); 80 s, compared over
t >= 20 s (three crests, at t = 30, 50, 70 s; the top is out of the water while z > 0).

MoorDyn (v2, through pipeline_fmu.peer_moordyn, RK2, dynamic-relaxation initial condition,
BA -0.8) has partial submergence of lines in still water (Line.cpp, calcSubSeg and the
node loop of getStateDeriv): each segment's submerged fraction F is that of its
"hypotenuse" between the lower node shifted down by the radius (normal to the segment, in
the vertical plane) and the upper node shifted up by it; a node's submerged length is
half the submerged lengths of its two segments, and its buoyancy, added mass, drag and
Froude-Krylov scale with it; the node's mass (and so its weight in air) does not. MoorDyn's
top tension here is |force of the line on the coupled point|: the top segment's tension
plus the top node's (partly wet) weight and hydrodynamic loads, without its inertia.
Ours: the support reaction at node 0 (the top half-body's weight, inertia and loads
included).

The script labels our rows with the model it runs on: "before" (every body carries its
submerged weight whatever its height: main before issue 12) or "after" (wetted loads
integrated on the wetted length: the waterline branch), detected from the package
(``pipeline_fmu.waterline`` importable). Rows of the other label and MoorDyn's rows are
kept from the CSV (MoorDyn's unless ``--recompute-moordyn``), so running it before and
after the merge fills both.

Outputs: examples/results/peer_waterline_dynamics.csv (one row per run: top tension
min / max / mean over t >= 20 s, the mean over the out-of-water phase (z_top > 0) and the
in-water phase (z_top < -1 m), and, for our rows, the difference from MoorDyn's finest run
in the out-of-water phase), examples/results/peer_waterline_dynamics_series.csv (the
finest run of each code and label, every 0.05 s) and
examples/figures/peer_waterline_dynamics.png.

Run:  .venv/bin/python examples/peer_waterline_dynamics.py [--quick] [--recompute-moordyn]
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import importlib.util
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

from pipeline_fmu.motion import TopMotion  # noqa: E402
from pipeline_fmu.peer_moordyn import moordyn_available, run_moordyn, secant_driver  # noqa: E402
from pipeline_fmu.scene import load_scene  # noqa: E402
from pipeline_fmu.simulation import simulate  # noqa: E402
from pipeline_fmu.statics import solve_statics  # noqa: E402

SCENE = ROOT / "models" / "jumper_170m.toml"
OUT_CSV = HERE / "results" / "peer_waterline_dynamics.csv"
SERIES_CSV = HERE / "results" / "peer_waterline_dynamics_series.csv"
FIGURE = HERE / "figures" / "peer_waterline_dynamics.png"
Z0, RISE, PERIOD, RAMP = -5.0, 10.0, 20.0, 10.0  # m, m, s, s
DURATION, T_FROM = 80.0, 20.0  # s
MD_DT_OUT = 0.002  # s: MoorDyn coupling interval (secant-velocity driver)
OURS = [(20, 0.05), (40, 0.05), (80, 0.025)]  # bodies, dt [s]; the last is the finest
MOORDYN = [(50, 4e-4), (100, 2e-4), (200, 2e-4)]  # segments, dtM [s]; the last is finest
FIELDS = ["code", "label", "setting", "resolution", "dt", "wall_s", "static_kN", "min_kN",
          "max_kN", "mean_kN", "mean_out_kN", "mean_in_kN", "diff_out_kN", "diff_out_pct",
          "diff_in_kN", "diff_in_pct",
          "worst_out_kN", "worst_out_pct"]


def model_label() -> str:
    """'after' when the package integrates wetted loads (the waterline module), else
    'before'."""
    return "after" if importlib.util.find_spec("pipeline_fmu.waterline") else "before"


def heave_through_surface(dt: float = 0.01) -> TopMotion:
    """The top's motion: z = Z0 + (RISE / 2) f(t) (1 - cos(2 pi t / T)), x = y = 0."""
    t = np.linspace(0.0, DURATION, int(round(DURATION / dt)) + 1)
    w = 2.0 * math.pi / PERIOD
    s = np.minimum(t / RAMP, 1.0)
    f = s ** 3 * (6.0 * s ** 2 - 15.0 * s + 10.0)
    df = np.where(t < RAMP, 30.0 * s ** 2 * (s - 1.0) ** 2 / RAMP, 0.0)
    a = 0.5 * RISE
    pos = np.zeros((t.size, 3))
    pos[:, 2] = Z0 + a * f * (1.0 - np.cos(w * t))
    vel = np.zeros_like(pos)
    vel[:, 2] = a * (df * (1.0 - np.cos(w * t)) + f * w * np.sin(w * t))
    zeros = np.zeros_like(pos)
    return TopMotion(time=t, position=pos, attitude=zeros, velocity=vel,
                     angular_velocity=zeros, source="peer_waterline_dynamics heave")


def scene_for(bodies: int | None = None):
    scene = load_scene(SCENE)
    disc = dataclasses.replace(scene.discretisation, planar="on",
                               **({"bodies": bodies} if bodies else {}))
    return dataclasses.replace(scene, discretisation=disc)


def phases(t: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Masks over t >= T_FROM: all, top out of the water (z > 0), top well in (z < -1 m)."""
    sel = t >= T_FROM - 1e-9
    return sel, sel & (z > 0.0), sel & (z < -1.0)


def summarise(t: np.ndarray, T: np.ndarray, z: np.ndarray) -> dict:
    sel, out, inn = phases(t, z)
    return {"static_kN": T[0] / 1e3, "min_kN": T[sel].min() / 1e3, "max_kN": T[sel].max() / 1e3,
            "mean_kN": T[sel].mean() / 1e3, "mean_out_kN": T[out].mean() / 1e3,
            "mean_in_kN": T[inn].mean() / 1e3}


def run_ours(motion: TopMotion, bodies: int, dt: float) -> tuple[dict, np.ndarray, np.ndarray]:
    scene = scene_for(bodies)
    st = solve_statics(scene)
    res = simulate(scene, motion, DURATION, dt=dt, statics=st)
    z = res.position[:, 0, 2]
    row = {"code": "ours", "setting": f"{bodies} bodies, dt {dt:g} s", "resolution": bodies,
           "dt": dt, "wall_s": res.wall_time, **summarise(res.time, res.top_tension, z)}
    return row, res.time, res.top_tension


def run_md(motion: TopMotion, segments: int, dtM: float) -> tuple[dict, np.ndarray, np.ndarray]:
    scene = scene_for()
    drv = secant_driver(motion, MD_DT_OUT, DURATION)
    out = run_moordyn(scene, drv, DURATION, segments, dtM, dt_out=MD_DT_OUT)
    if out["status"] != "ok":
        raise SystemExit(f"MoorDyn {segments} segments, dtM {dtM:g} s: {out['status']}")
    t = out["time"]
    z = np.array([drv(tt)[0][2] for tt in t])
    row = {"code": "moordyn", "label": "moordyn",
           "setting": f"{segments} segments, dtM {dtM * 1e3:g} ms",
           "resolution": segments, "dt": dtM, "wall_s": out["wall_time"],
           **summarise(t, out["top_tension"], z)}
    return row, t, out["top_tension"]


def read_rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(ln for ln in f if not ln.startswith("#")))
    for r in rows:
        for k in FIELDS[3:]:
            r[k] = float(r[k]) if r.get(k) not in (None, "") else math.nan
    return rows


def read_series(path: Path) -> dict[str, np.ndarray]:
    if not path.exists():
        return {}
    with open(path, newline="") as f:
        rows = [ln for ln in f if not ln.startswith("#")]
    names = rows[0].strip().split(",")
    data = np.array([[float(v) for v in ln.split(",")] for ln in rows[1:]])
    return {n: data[:, i] for i, n in enumerate(names)}


def fmt(x: float, spec: str = ".2f") -> str:
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="coarsest settings only (smoke run)")
    p.add_argument("--recompute-moordyn", action="store_true")
    p.add_argument("--label", choices=("before", "after"), default=None,
                   help="label of our rows (default: 'after' if pipeline_fmu.waterline exists)")
    a = p.parse_args(argv)
    label = a.label or model_label()
    motion = heave_through_surface()
    old = read_rows(OUT_CSV)
    series_old = read_series(SERIES_CSV)
    grid = np.round(np.arange(0.0, DURATION + 1e-9, 0.05), 10)
    series = {"time": grid, "z_top": np.interp(grid, motion.time, motion.position[:, 2])}
    for k, v in series_old.items():
        if k not in series and not k.startswith(f"ours_{label}"):
            series[k] = np.interp(grid, series_old["time"], v)
    md_rows = [r for r in old if r["code"] == "moordyn"]
    if a.recompute_moordyn or not md_rows:
        if not moordyn_available():
            print("MoorDyn is not installed (pip install moordyn)", file=sys.stderr)
            return 2
        md_rows = []
        for seg, dtM in MOORDYN[:1] if a.quick else MOORDYN:
            t0 = time.perf_counter()
            row, t, T = run_md(motion, seg, dtM)
            print(f"MoorDyn {row['setting']}: {time.perf_counter() - t0:.0f} s", flush=True)
            md_rows.append(row)
        series["moordyn"] = np.interp(grid, t, T)
    ours_rows = []
    _, out_mask, _ = phases(grid, series["z_top"])
    for b, dt in OURS[:1] if a.quick else OURS:
        row, t, T = run_ours(motion, b, dt)
        row["label"] = label
        # the largest shortfall against MoorDyn's finest run while the top is out
        d = np.interp(grid, t, T) - series["moordyn"]
        k = int(np.argmin(np.where(out_mask, d, np.inf)))
        row["worst_out_kN"] = d[k] / 1e3
        row["worst_out_pct"] = 100.0 * d[k] / series["moordyn"][k]
        print(f"ours ({label}) {row['setting']}: {row['wall_s']:.1f} s", flush=True)
        ours_rows.append(row)
    series[f"ours_{label}"] = np.interp(grid, t, T)
    kept = [r for r in old if r["code"] == "ours" and r["label"] != label]
    rows = md_rows + kept + ours_rows
    ref = md_rows[-1]
    for r in rows:
        for ph in ("out", "in"):
            d = r[f"mean_{ph}_kN"] - ref[f"mean_{ph}_kN"]
            r[f"diff_{ph}_kN"] = d if r["code"] == "ours" else math.nan
            r[f"diff_{ph}_pct"] = 100.0 * d / ref[f"mean_{ph}_kN"] if r["code"] == "ours" \
                else math.nan
        r.setdefault("worst_out_kN", math.nan)
        r.setdefault("worst_out_pct", math.nan)
    print(f"\njumper_170m, top heaved from z = {Z0:g} m by {RISE:g} m (T {PERIOD:g} s), "
          f"t >= {T_FROM:g} s; top tension [kN]; out = top above the water (z > 0), "
          f"in = z < -1 m; diff = ours - MoorDyn {ref['setting']}")
    head = (f"{'code':8s} {'label':8s} {'setting':26s} {'static':>7s} {'min':>7s} {'max':>7s} "
            f"{'mean':>7s} {'mean out':>8s} {'mean in':>8s} {'diff out':>8s} {'%':>6s} "
            f"{'diff in':>8s} {'%':>6s} {'worst out':>9s} {'%':>6s}")
    print(head)
    for r in rows:
        print(f"{r['code']:8s} {r['label']:8s} {r['setting']:26s} {fmt(r['static_kN']):>7s} "
              f"{fmt(r['min_kN']):>7s} {fmt(r['max_kN']):>7s} {fmt(r['mean_kN']):>7s} "
              f"{fmt(r['mean_out_kN']):>8s} {fmt(r['mean_in_kN']):>8s} "
              f"{fmt(r['diff_out_kN']):>8s} {fmt(r['diff_out_pct'], '.1f'):>6s} "
              f"{fmt(r['diff_in_kN']):>8s} {fmt(r['diff_in_pct'], '.1f'):>6s} "
              f"{fmt(r['worst_out_kN']):>9s} {fmt(r['worst_out_pct'], '.1f'):>6s}")
    OUT_CSV.parent.mkdir(parents=True, exist_ok=True)
    tmp = OUT_CSV.with_suffix(".tmp")
    with open(tmp, "w", newline="") as f:
        f.write("# examples/peer_waterline_dynamics.py: jumper_170m heaved through the surface "
                "(see the script's docstring); tensions [kN] over t >= 20 s; wall_s = "
                "stepping only [s]; dt = time step (MoorDyn: dtM) [s]; diff = ours - MoorDyn's "
                "finest run (phase means); worst_out = the most negative ours - MoorDyn "
                "while the top is out (every 0.05 s)\n")
        w = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    tmp.replace(OUT_CSV)
    names = list(series)
    tmp = SERIES_CSV.with_suffix(".tmp")
    with open(tmp, "w") as f:
        f.write("# examples/peer_waterline_dynamics.py: time [s], z_top [m], top tension [N] "
                "of the finest run of each code and label, every 0.05 s\n")
        f.write(",".join(names) + "\n")
        for i in range(grid.size):
            f.write(",".join(f"{series[n][i]:.8g}" for n in names) + "\n")
    tmp.replace(SERIES_CSV)
    plot(series, FIGURE)
    print(f"wrote {OUT_CSV}, {SERIES_CSV}, {FIGURE}")
    return 0


def plot(series: dict[str, np.ndarray], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t, z = series["time"], series["z_top"]
    fig, (ax, ax2, ax3) = plt.subplots(3, 1, figsize=(10, 9), sharex=True,
                                       gridspec_kw={"height_ratios": [3, 2, 1]})
    styles = {"moordyn": ("k", "-", "MoorDyn (partial submergence)"),
              "ours_before": ("tab:red", "--", "ours before (all submerged)"),
              "ours_after": ("tab:blue", "-", "ours after (wetted loads)")}
    for k, (c, ls, lab) in styles.items():
        if k in series:
            ax.plot(t, series[k] / 1e3, color=c, ls=ls, lw=1.2, label=lab)
            if k != "moordyn" and "moordyn" in series:
                ax2.plot(t, (series[k] - series["moordyn"]) / 1e3, color=c, ls=ls, lw=1.2,
                         label=lab.replace("ours", "ours - MoorDyn,"))
    for a in (ax, ax2, ax3):
        a.fill_between(t, 0, 1, where=z > 0, color="0.85", transform=a.get_xaxis_transform(),
                       label="top out of the water" if a is ax else None)
        a.grid(alpha=0.3)
    ax3.plot(t, z, color="tab:green")
    ax3.axhline(0.0, color="tab:cyan", lw=0.8)
    ax.set_ylabel("top tension [kN]")
    ax2.set_ylabel("difference [kN]")
    ax2.axhline(0.0, color="k", lw=0.6)
    ax3.set_ylabel("top z [m]")
    ax3.set_xlabel("time [s]")
    ax.legend(loc="upper left", fontsize=8)
    ax2.legend(loc="lower left", fontsize=8)
    ax.set_title("jumper_170m: top heaved 10 m from 5 m below the surface, ours vs MoorDyn")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
