"""The splash-zone hose (models/splash_zone_hose.toml) in its regular wave: statics (the
two-weight catenary start, calm water) and two wave periods of dynamics with the hang-off
at rest, drawn with the instantaneous water surface of each snapshot; prints the waterline
outputs. Writes the splash zone close up with the waterline and tensions over time
(--out) and the package's configuration plot of the whole run (--out-run).

    .venv/bin/python examples/splash_zone.py [--out examples/figures/splash_zone_hose.png]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from pipeline_fmu.motion import TopMotion
from pipeline_fmu.plotting import plot_simulation
from pipeline_fmu.scene import load_scene
from pipeline_fmu.simulation import simulate
from pipeline_fmu.statics import solve_statics

ROOT = Path(__file__).resolve().parents[1]


def close_up(res, waves, path: str) -> None:
    """The upper 40 m over the second wave period, eight snapshots with their surfaces and
    waterline points (left); waterline arc length and the tensions over time (right)."""
    import matplotlib.pyplot as plt

    from pipeline_fmu.plotting import save_figure

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 5.5))
    t = res.time
    idx = [int(np.argmin(np.abs(t - (11.0 + 11.0 * j / 8)))) for j in range(8)]
    cmap = plt.cm.viridis
    xg = np.linspace(-25.0, 5.0, 300)  # global x: the line runs towards -x
    top = 0
    for n, i in enumerate(idx):
        col = cmap(n / 7)
        p = res.position[i]
        keep = res.arc_length <= 40.0
        ax.plot(p[keep, 0], p[keep, 2], "-o", ms=2, lw=1.2, color=col,
                label=f"t = {t[i]:.1f} s")
        eta = waves.elevation(np.column_stack([xg, np.zeros_like(xg)]), float(t[i]))
        ax.plot(xg, eta, "--", lw=0.8, color=col)
        ax.plot(res.waterline_position[i, 0], res.waterline_position[i, 2], "D", ms=6,
                color=col, mec="k")
        top = max(top, float(p[0, 2]))
    ax.set_xlim(-25.0, 5.0)
    ax.set_ylim(-20.0, top + 2.0)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title("upper 40 m: line (solid), surface (dashed), waterline (diamond)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    ax2.plot(t, res.top_tension / 1e3, label="top tension [kN]")
    ax2.plot(t, res.waterline_tension / 1e3, label="tension at the waterline [kN]")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("kN")
    ax2.grid(alpha=0.3)
    ax3 = ax2.twinx()
    ax3.plot(t, res.waterline_arc_length, color="tab:red", lw=1)
    ax3.set_ylabel("waterline arc length from the top [m]", color="tab:red")
    ax2.legend(fontsize=8, loc="upper left")
    ax2.set_title("the waterline runs up and down the hose")
    fig.suptitle("models/splash_zone_hose.toml: 6 in flexible hung off 15 m above the water, "
                 "regular 10 m / 11 s wave, Wheeler stretching (hang-off at rest)")
    fig.tight_layout()
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "examples" / "figures" / "splash_zone_hose.png"))
    ap.add_argument("--out-run",
                    default=str(ROOT / "examples" / "figures" / "splash_zone_hose_run.png"))
    ap.add_argument("--duration", type=float, default=22.0, help="s (two 11 s periods)")
    args = ap.parse_args(argv)
    scene = load_scene(ROOT / "models" / "splash_zone_hose.toml")
    st = solve_statics(scene)
    print(f"statics: top tension {st.top_tension / 1e3:.3f} kN, {st.iterations} Newton "
          f"iterations ({st.note}); waterline at s = {st.waterline_arc_length:.3f} m, "
          f"tension there {st.waterline_tension / 1e3:.3f} kN, wetted length "
          f"{st.wetted_length:.3f} m, touchdown {st.touchdown_arc_length:.2f} m")
    motion = TopMotion.stationary(scene.top.position, duration=args.duration)
    res = simulate(scene, motion, args.duration, statics=st, progress=True)
    sel = res.time >= 11.0  # the second period
    wl = res.waterline_arc_length[sel]
    print(f"dynamics, t >= 11 s: waterline s in [{wl.min():.2f}, {wl.max():.2f}] m, wetted "
          f"length [{res.wetted_length[sel].min():.2f}, {res.wetted_length[sel].max():.2f}] m, "
          f"top tension [{res.top_tension[sel].min() / 1e3:.2f}, "
          f"{res.top_tension[sel].max() / 1e3:.2f}] kN, tension at the waterline "
          f"[{res.waterline_tension[sel].min() / 1e3:.2f}, "
          f"{res.waterline_tension[sel].max() / 1e3:.2f}] kN, bending there up to "
          f"{np.max(np.abs(res.waterline_bending_moment[sel])) / 1e3:.3f} kN.m; "
          f"{int(res.newton_iterations.sum())} Newton iterations in {res.steps} steps, "
          f"{res.wall_time:.2f} s")
    waves = scene.wave_field()
    plot_simulation(res, args.out_run, load_case="its 10 m / 11 s wave, hang-off at rest",
                    waves=waves)
    close_up(res, waves, args.out)
    print(f"wrote {args.out} and {args.out_run}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
