"""``pipeline-fmu sweep``: run an operability study, or redraw its report.

    pipeline-fmu sweep STUDY.toml [--scheduler ADDRESS|local|synchronous] [--workers N]
                       [--resume] [-o RESULTS_DIR] [--retries N] [--timeseries]
                       [--via direct|fmu]
    pipeline-fmu sweep --report RESULTS_DIR

The arguments are :func:`pipeline_fmu.cli.add_sweep_arguments`. Exit codes: 0 every case
finished with status ok; 1 some cases failed, were lost with their worker, or the run was
interrupted (their rows say why; ``--resume`` runs what is
missing); 2 bad input (study, scene or RAO file, arguments, a results folder in use).
"""
from __future__ import annotations

import signal
import sys
from pathlib import Path

DEFAULT_OUT = Path("out")


def _terminate(signum, frame):
    raise KeyboardInterrupt


def _err(msg: str) -> int:
    print(f"pipeline-fmu sweep: {msg}", file=sys.stderr)
    return 2


def run(args) -> int:
    """Run ``pipeline-fmu sweep`` from its parsed arguments
    (:func:`pipeline_fmu.cli.add_sweep_arguments`); the exit code."""
    from ..scene import SceneError
    from .engine import SweepError, run_study
    from .report import write_report
    from .study import StudyError, load_study

    if args.report:
        if args.study:
            return _err("give either a study file or --report RESULTS_DIR, not both")
        root = Path(args.report)
        if not (root / "results.parquet").is_file() or not (root / "study.json").is_file():
            return _err(f"--report {root}: no results.parquet and study.json there (a "
                        "results folder written by pipeline-fmu sweep)")
        report = write_report(root)
        print(report.text)
        print("wrote " + ", ".join(str(f) for f in report.files))
        return 0
    if not args.study:
        return _err("a study file is required (or --report RESULTS_DIR)")
    if args.workers is not None and args.workers < 1:
        return _err(f"--workers must be >= 1, got {args.workers}")
    if args.retries < 0:
        return _err(f"--retries must be >= 0, got {args.retries}")
    try:
        study = load_study(args.study)
    except (StudyError, SceneError) as exc:
        return _err(str(exc))
    out = Path(args.out) if args.out else DEFAULT_OUT / Path(args.study).stem
    previous = signal.signal(signal.SIGTERM, _terminate)  # like Ctrl-C: keep what is done
    try:
        result = run_study(study, out, scheduler=args.scheduler, workers=args.workers,
                           resume=args.resume, retries=args.retries,
                           timeseries=args.timeseries, via=args.via,
                           progress=not args.no_progress)
    except SweepError as exc:
        return _err(str(exc))
    finally:
        signal.signal(signal.SIGTERM, previous)
    c = result.counts
    print(f"{study.name}: {result.n_cases} cases, {result.n_skipped} already done, "
          f"{result.n_run} run now ({c.get('ok', 0)} ok, {c.get('failed', 0)} failed, "
          f"{c.get('lost-worker', 0)} lost-worker) in {result.wall_time:.1f} s on "
          f"{result.scheduler} ({result.workers} worker(s))")
    if result.interrupted:
        print(f"interrupted: the finished cases are in {out}; run again with --resume",
              file=sys.stderr)
    report = write_report(out)
    print(report.text)
    print("wrote " + ", ".join(str(f) for f in [out / "results.parquet"] + report.files))
    from .store import ResultsStore

    rows = ResultsStore(out).rows()
    done = {r["case_id"] for r in rows.values() if r["status"] == "ok"}
    complete = all(cs.case_id in done for cs in study.cases(via=args.via))
    return 0 if complete and not result.interrupted else 1
