"""What a command-line call costs once the kernels are compiled (issue 11: every later CLI
call for the default scene under 3 s).

Runs each command ``--repeats`` times as a fresh process (after one untimed call, so that
numba's cache and the OS file cache are warm) and prints the median wall time and the
median CPU time of the child (user + system; what the code costs, while the wall time
also counts the other processes of a shared machine). Then, in one more child each, where
the time goes: the package's imports (``import pipeline_fmu.cli``), loading the compiled
kernels (``warmup.ensure_compiled``) and the rest.

Commands (the default scene models/scr_1000m.toml):
- ``statics``: ``pipeline-fmu statics models/scr_1000m.toml``
- ``simulate``: ``pipeline-fmu simulate models/scr_1000m.toml --motion
  examples/data/heave_2m_10s.csv --duration 20`` (summary printed, no file written)

Output: examples/results/bench_cli.csv (``--out``).

Run:  .venv/bin/python examples/bench_cli.py [--repeats 5]
"""
from __future__ import annotations

import argparse
import csv
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
TARGET = 3.0
SCENE = "models/scr_1000m.toml"
MOTION = "examples/data/heave_2m_10s.csv"


def commands(tmp: Path) -> dict[str, list[str]]:
    exe = [sys.executable, "-m", "pipeline_fmu"]
    return {"statics": exe + ["statics", SCENE],
            "simulate": exe + ["simulate", SCENE, "--motion", MOTION, "--duration", "20"]}


def run(cmd: list[str]) -> tuple[float, float]:
    """(wall, child CPU) seconds of one call; raises on a non-zero exit."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {out.returncode}:\n{out.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


PIECES = """
import time, resource
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
c0, w0 = cpu(), time.perf_counter()
import pipeline_fmu.cli
c1, w1 = cpu(), time.perf_counter()
from pipeline_fmu.warmup import ensure_compiled
ensure_compiled()
c2, w2 = cpu(), time.perf_counter()
print(c1 - c0, w1 - w0, c2 - c1, w2 - w1)
"""


def pieces(repeats: int) -> dict:
    rows = []
    for _ in range(repeats):
        out = subprocess.run([sys.executable, "-c", PIECES], cwd=ROOT, capture_output=True,
                             text=True, check=True)
        rows.append([float(x) for x in out.stdout.split()[-4:]])
    med = [statistics.median(r[i] for r in rows) for i in range(4)]
    return {"import_cpu": med[0], "import_wall": med[1], "kernels_cpu": med[2],
            "kernels_wall": med[3]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", type=Path, default=HERE / "results" / "bench_cli.csv")
    a = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores", flush=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, cmd in commands(Path(tmp)).items():
            run(cmd)  # untimed: caches warm
            walls, cpus = [], []
            for _ in range(a.repeats):
                w, c = run(cmd)
                walls.append(w)
                cpus.append(c)
            row = dict(command=name, wall_s=statistics.median(walls),
                       cpu_s=statistics.median(cpus), repeats=a.repeats)
            rows.append(row)
            print(f"{name:>9}: wall {row['wall_s']:.2f} s, CPU {row['cpu_s']:.2f} s (median of "
                  f"{a.repeats}); target wall < {TARGET:g} s", flush=True)
    p = pieces(a.repeats)
    print(f"of which: imports {p['import_cpu']:.2f} s CPU ({p['import_wall']:.2f} s wall), "
          f"loading the kernels (warm-up) {p['kernels_cpu']:.2f} s CPU "
          f"({p['kernels_wall']:.2f} s wall)")
    for r in rows:
        r.update(p)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    tmp_out = a.out.with_suffix(".tmp")
    with tmp_out.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    tmp_out.replace(a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
