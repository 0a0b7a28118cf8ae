"""What the tuner hands back: the printed report (:func:`report`, :func:`format_table`),
the tuned scene written behind a provenance header (:func:`write_tuned_scene`), and
:func:`run_tune`, the file-level path that ``pipeline-fmu tune`` and ``build --tune``
share (load, tune with a progress bar, print, write)."""
from __future__ import annotations

import datetime as _dt
import math
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ..scene import Scene, dumps_toml, scene_to_dict
from .search import tune
from .settings import (BODY_LADDER, DEFAULT_GRADINGS, DEFAULT_MAX_BODIES, DEFAULT_PLANAR,
                       DEFAULT_TOLERANCE, DT_LADDER, KEY_LABELS, NO_INTERNAL_MODES,
                       RETIME_REPEATS, Candidate, TuningError, TuningInputError,
                       TuningResult)


def provenance_header(result: TuningResult, source: str | Path | None,
                      motion_source: str | None) -> str:
    """TOML comment lines recording how the scene was tuned (the schema stays as is)."""
    ch = result.chosen
    assert ch is not None
    lines = [f"Tuned by pipeline-fmu tune on {_dt.datetime.now().isoformat(timespec='seconds')}",
             f"from scene {source}" if source else "from an in-memory scene",
             f"mode {result.mode}; tolerance {100 * result.tolerance:g} % on every key "
             f"output ({', '.join(result.keys)})"]
    if result.mode == "dynamics":
        lines.append(f"motion {motion_source}, duration {result.duration:g} s, window "
                     f"t >= {result.t_from:g} s")
    lines += [f"reference: {result.reference.setting.label()}",
              f"convergence check ({result.convergence.coarser.label()} vs the reference): "
              + ", ".join(f"{k} {v:.3g} %" for k, v in result.convergence.changes.items())
              + (" (ok)" if result.convergence.ok
                 else f" (above {result.convergence.limit:.3g} %: not converged)"),
              f"chosen: {ch.setting.label()} ({ch.n_bodies} bodies built)",
              "errors vs the reference: " + ", ".join(f"{k} {v:.3g} %"
                                                      for k, v in ch.errors.items()),
              f"wall time {result.chosen_wall_time:.3g} s (median of {RETIME_REPEATS}"
              + ("; statics solve" if result.mode == "statics" else "; time stepping")
              + (f"), scene as given {result.scene_wall_time:.3g} s"
                 if np.isfinite(result.scene_wall_time) else ")"),
              NO_INTERNAL_MODES]
    return "".join(f"# {line}\n" for line in lines)


def tuned_scene_text(scene: Scene, tuned: Scene) -> str:
    """The TOML text of ``tuned``: the input file's text with only the tuned keys changed
    (name, [discretisation], [dynamics] time_step / rho_inf), when the file can be edited
    so and reads back as ``tuned``; else the whole scene written anew (sections as
    specified)."""
    import tomllib

    from ..scene import scene_from_dict
    from ..tomledit import TomlEditError, set_keys

    if scene.path is not None:
        try:
            original = Path(scene.path).read_text(encoding="utf-8")
            d, dyn = tuned.discretisation, tuned.dynamics
            text = set_keys(original, {
                "scene": {"name": tuned.name},
                "discretisation": {"bodies": d.bodies, "max_body_length": None,
                                   "grading": d.grading, "min_body_length": d.min_body_length,
                                   "planar": d.planar},
                "dynamics": {"time_step": dyn.time_step, "rho_inf": dyn.rho_inf},
            })
            if scene_from_dict(tomllib.loads(text), scene.path) == tuned:
                return text
        except (OSError, TomlEditError, tomllib.TOMLDecodeError, ValueError):
            pass
    return ("# Scene written by pipeline_fmu.scene (SI units, z up, z = 0 at MWL)\n"
            + dumps_toml(scene_to_dict(tuned, as_specified=True)))


def write_tuned_scene(scene: Scene, result: TuningResult, path: str | Path,
                      motion_source: str | None = None) -> Path:
    """Write the tuned scene (:func:`tuned_scene_text`) behind the provenance comment
    header, atomically."""
    from ..results import atomic_write_text

    tuned = result.tuned_scene(scene)
    path = Path(path)
    text = provenance_header(result, scene.path, motion_source) + tuned_scene_text(scene, tuned)
    atomic_write_text(path, text)
    return path


def default_output(scene_path: str | Path) -> Path:
    """``<scene stem>_tuned.toml`` next to the input scene."""
    p = Path(scene_path)
    return p.with_name(f"{p.stem}_tuned.toml")


def check_output(scene_path: str | Path, output: str | Path) -> Path:
    """The output path, refusing the input scene itself."""
    out = Path(output)
    if out.suffix != ".toml":
        raise TuningInputError(f"-o {out}: the tuned scene must end in .toml")
    try:
        same = out.exists() and out.resolve() == Path(scene_path).resolve()
    except OSError:
        same = False
    if same or (not out.exists() and out.absolute() == Path(scene_path).absolute()):
        raise TuningInputError(f"-o {out}: that is the input scene; the tuner does not "
                               f"overwrite it, give another file name")
    return out


def _fmt_err(e: float) -> str:
    if np.isnan(e):
        return "-"
    if np.isinf(e):
        return "lost"
    return f"{e:.2f}"


def format_table(result: TuningResult) -> str:
    """The candidates, cheapest passing marked, as fixed-width text."""
    keys = result.keys
    head = ["bodies", "grading", "planar"]
    if result.mode == "dynamics":
        head += ["dt [s]", "rho_inf"]
    head += ["wall [s]"] + [f"{KEY_LABELS.get(k, k)} %" for k in keys] + ["worst %",
                                                                          "status"]
    rows = []
    order = sorted(result.candidates,
                   key=lambda c: (c.status != "ok", c.wall_time if np.isfinite(c.wall_time)
                                  else math.inf))
    for c in order:
        s = c.setting
        row = [f"{c.n_bodies}", s.grading, s.planar]
        if result.mode == "dynamics":
            row += [f"{s.dt:g}", f"{s.rho_inf:g}"]
        row += [f"{c.wall_time:.3f}" if np.isfinite(c.wall_time) else "-"]
        row += [_fmt_err(c.errors.get(k, float("nan"))) if c.outputs is not None else "-"
                for k in keys]
        row += [_fmt_err(c.worst_percent) if c.outputs is not None else "-",
                c.status + (f" ({c.role})" if c.role else "")]
        rows.append(row)
    ref = result.reference.setting
    refrow = [f"{result.reference.n_bodies}", ref.grading, ref.planar]
    if result.mode == "dynamics":
        refrow += [f"{ref.dt:g}", f"{ref.rho_inf:g}"]
    refrow += [f"{result.reference.wall_time:.3f}"] + ["0"] * len(keys) + ["0", "reference"]
    rows.append(refrow)
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(head)]
    lines = ["  ".join(h.rjust(w) for h, w in zip(head, widths))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(v.rjust(w) for v, w in zip(r, widths)) for r in rows]
    return "\n".join(lines)


def report(result: TuningResult) -> str:
    """The printed summary: header, table, convergence check, the choice."""
    out = []
    what = ("dynamics: " + ", ".join(result.keys) + f" over t >= {result.t_from:g} s of "
            f"{result.duration:g} s") if result.mode == "dynamics" else \
        "statics: " + ", ".join(result.keys)
    out.append(f"tolerance {100 * result.tolerance:g} % on every key output ({what})")
    out.append(f"cost: {'wall time of the time stepping' if result.mode == 'dynamics' else 'statics solve time'} "
               f"[s], one run per candidate; {NO_INTERNAL_MODES}")
    out.append(f"reference: {result.reference.setting.label()}")
    out.append("")
    out.append(format_table(result))
    out.append("")
    conv = result.convergence
    out.append(f"convergence check ({conv.coarser.label()} vs the reference): "
               + ", ".join(f"{KEY_LABELS.get(k, k)} {_fmt_err(v)} %"
                           for k, v in conv.changes.items())
               + (f"  ok (<= {conv.limit:.3g} %)" if conv.ok
                  else f"  WARNING: above {conv.limit:.3g} % (tolerance / 10)"))
    for n in result.notes:
        out.append(f"note: {n}")
    ch = result.chosen
    if ch is None:
        out.append("no candidate is within the tolerance")
    else:
        out.append(f"chosen: {ch.setting.label()} ({ch.n_bodies} bodies built), worst "
                   f"error {ch.worst_percent:.3g} %, wall time {result.chosen_wall_time:.3g} s "
                   f"(median of {RETIME_REPEATS})")
        if np.isfinite(result.scene_wall_time) and result.scene_candidate is not None:
            sc = result.scene_candidate
            out.append(f"scene as given: {sc.setting.label()}, worst error "
                       f"{_fmt_err(sc.worst_percent)} %, wall time {result.scene_wall_time:.3g} s "
                       f"(median of {RETIME_REPEATS})")
    return "\n".join(out)


def run_tune(scene_path: str | Path, motion_path: str | Path | None, output: str | Path | None,
             *, tolerance: float = DEFAULT_TOLERANCE, duration: float | None = None,
             t_from: float | None = None, max_bodies: int = DEFAULT_MAX_BODIES,
             ladder: Sequence[int] | None = None, dts: Sequence[float] | None = None,
             gradings: Sequence[str] | None = None, planars: Sequence[str] | None = None,
             rho_infs: Sequence[float] | None = None, progress: bool = True,
             echo: Callable[[str], None] | None = print) -> tuple[TuningResult, Path | None]:
    """Load, tune, print and write (the CLI's and ``build --tune``'s shared path). Raises
    SceneError / MotionError / TuningInputError (exit 2) and TuningError (exit 1)."""
    from ..motion import load_motion
    from ..scene import load_scene

    scene = load_scene(scene_path)
    out = check_output(scene_path, output if output is not None else
                       default_output(scene_path))
    motion = load_motion(motion_path) if motion_path is not None else None
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(unit="run", desc="tune", disable=None, leave=False)

    def on_run(c: Candidate) -> None:
        if bar is not None:
            bar.set_postfix_str(f"{c.setting.label()}: {c.status}", refresh=False)
            bar.update(1)

    try:
        result = tune(scene, motion, tolerance=tolerance, duration=duration, t_from=t_from,
                      max_bodies=max_bodies, ladder=ladder or BODY_LADDER,
                      dts=dts or DT_LADDER, gradings=gradings or DEFAULT_GRADINGS,
                      planars=planars or DEFAULT_PLANAR, rho_infs=rho_infs, on_run=on_run)
    finally:
        if bar is not None:
            bar.close()
    if echo is not None:
        echo(report(result))
    if result.chosen is None:
        raise TuningError("no candidate is within the tolerance of the reference; no scene "
                          "written (raise --max-bodies, add finer --dt, or loosen "
                          "--tolerance)")
    write_tuned_scene(scene, result, out, None if motion is None else str(motion_path))
    if echo is not None:
        echo(f"tuned scene: {out}")
    return result, out
