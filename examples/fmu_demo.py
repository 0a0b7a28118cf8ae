"""The main job: build the default scene's FMU, drive it with fmpy against reference vessel
motion, write the results and draw the plot.

    python examples/fmu_demo.py [--scene models/scr_1000m.toml] [--motion examples/data/heave_2m_10s.csv]
                                [--stop-time 60] [--output-interval 0.1] [--out out/scr_1000m_fmu.csv]

It does what ``python build_fmu.py SCENE -o build/NAME.fmu`` and ``fmpy simulate
build/NAME.fmu --input-file MOTION --output-interval 0.1 --stop-time 60 --output-file
OUT.csv`` do, in one process, and plots the top tension and the top-end heave.
"""
from __future__ import annotations

import argparse
import io
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", default=str(ROOT / "models" / "scr_1000m.toml"))
    p.add_argument("--motion", default=str(ROOT / "examples" / "data" / "heave_2m_10s.csv"))
    p.add_argument("--stop-time", type=float, default=60.0)
    p.add_argument("--output-interval", type=float, default=0.1)
    p.add_argument("--fmu", default=None, help="FMU path (default build/<scene>.fmu)")
    p.add_argument("--out", default=None, help="results CSV (default out/<scene>_fmu.csv)")
    p.add_argument("--plot", default=None, help="PNG (default out/<scene>_fmu.png)")
    args = p.parse_args(argv)

    import fmpy
    from fmpy.util import read_csv

    from pipeline_fmu.fmu.build import build_fmu
    from pipeline_fmu.plotting import plt, save_figure
    from pipeline_fmu.results import atomic_write_text
    from pipeline_fmu.scene import SceneError, load_scene

    try:
        scene = load_scene(args.scene)
    except SceneError as exc:
        print(f"fmu_demo: {exc}", file=sys.stderr)
        return 2
    fmu = Path(args.fmu or ROOT / "build" / f"{scene.name}.fmu")
    out = Path(args.out or ROOT / "out" / f"{scene.name}_fmu.csv")
    png = Path(args.plot or ROOT / "out" / f"{scene.name}_fmu.png")

    t0 = time.perf_counter()
    build_fmu(args.scene, fmu, progress=print)
    print(f"built {fmu} in {time.perf_counter() - t0:.1f} s")

    inputs = read_csv(args.motion)
    t0 = time.perf_counter()
    res = fmpy.simulate_fmu(str(fmu), input=inputs, stop_time=args.stop_time,
                            output_interval=args.output_interval,
                            output=["top_tension", "top.fz", "max_bending_moment",
                                    "touchdown.arc_length", "node[0].z",
                                    "solver.newton_iterations"])
    wall = time.perf_counter() - t0
    buf = io.StringIO()
    np.savetxt(buf, np.column_stack([res[n] for n in res.dtype.names]), delimiter=",",
               header=",".join(res.dtype.names), comments="", fmt="%.10g")
    atomic_write_text(out, buf.getvalue())

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    a1.plot(res["time"], res["node[0].z"], lw=1)
    a1.set_ylabel("top z [m]")
    a1.grid(alpha=0.3)
    a2.plot(res["time"], res["top_tension"] / 1e3, lw=1, color="tab:green")
    a2.set_ylabel("top tension [kN]")
    a2.set_xlabel("time [s]")
    a2.grid(alpha=0.3)
    fig.suptitle(f"{scene.name} FMU driven by fmpy with {Path(args.motion).name} "
                 f"({args.stop_time:g} s in {wall:.1f} s)")
    fig.tight_layout()
    save_figure(fig, png)
    sel = res["time"] >= min(20.0, 0.5 * args.stop_time)
    print(f"fmpy run: {args.stop_time:g} s simulated in {wall:.1f} s "
          f"(real-time factor {args.stop_time / wall:.1f})")
    print(f"top tension max / min (t >= 20 s): {res['top_tension'][sel].max() / 1e3:.1f} / "
          f"{res['top_tension'][sel].min() / 1e3:.1f} kN")
    print(f"results {out}, plot {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
