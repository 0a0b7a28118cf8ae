"""The splash-zone hose (models/splash_zone_hose.toml) in its regular wave: statics (the
two-weight catenary start, calm water) and two wave periods of dynamics with the hang-off
at rest, drawn with the instantaneous water surface of each snapshot; prints the waterline
outputs.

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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "examples" / "figures" / "splash_zone_hose.png"))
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
    plot_simulation(res, args.out, load_case="its 10 m / 11 s wave, hang-off at rest",
                    waves=scene.wave_field())
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
