"""Stress harness for the FMU's life cycle in a host process: does any host crash?

    python examples/fmu_stress.py [--children 200] [--error-children 20] [--cli 100]
                                  [--jobs 2] [--binary ours|pythonfmu] [--fmu-dir build/stress]
                                  [--out examples/results/fmu_stress.csv]

Two scene FMUs are built once into ``--fmu-dir`` (A: the default SCR with 10 bodies, B:
the paper's clamped tube; ``--binary pythonfmu`` makes copies that carry pythonfmu's own
``libpythonfmu-export.so`` instead of our binary, to measure the crashes before the fix).
Then, each in a fresh child process that must exit normally (exit code 0):

* lifecycle (``--children``, child k through host k mod 3), A, B and A again:
  ``simulate_fmu``: ``fmpy.simulate_fmu`` three times (A under the 2 m heave);
  ``FMU2Slave``: fmpy's FMU2Slave, A instantiated and freed with no call between, then A
  and B side by side (instantiate, initialize, steps, a serialized state round trip,
  terminate, free, in an order that depends on k); ``libcosim``: one libcosimpy execution
  with A, B and a second A, destroyed by the child or (every second one) left to the
  interpreter's teardown. The child prints one JSON line of results and returns from
  ``main``;
* ``errors`` (``--error-children``): argument errors, each twice with a doStep or a
  setFMUstate between (getReal of value reference 99999 and 2^32-1, setReal on an output,
  getReal of an Integer); the instance must stay usable after each;
* ``cli`` (``--cli``): ``fmpy simulate A --input-file heave_2m_10s.csv --stop-time 1
  --output-interval 0.2 --output-file o.csv``, the output must have its 6 rows.

A run is a crash when its exit code is not 0 (a signal: -6 abort, -11 segfault), or when it
printed no result. The table gives, per scenario, runs, clean exits, crashes and the exit
codes seen; ``--out`` keeps one row per (binary, scenario), replacing that of an earlier
run. ``tests/test_fmu_stress.py`` runs it (short by default, the full counts slow-marked).
"""
from __future__ import annotations

import argparse
import collections
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
HEAVE = REPO / "examples" / "data" / "heave_2m_10s.csv"
SCENES = {  # name: (scene file, bodies)
    "stress_scr": (REPO / "models" / "scr_1000m.toml", 10),
    "stress_tube": (REPO / "models" / "paper_example.toml", None),
}
CHILD_TIMEOUT = 900.0  # s; a child that hangs counts as a crash
CLI_ROWS = 6  # 0 .. 1 s every 0.2 s


# ---------------------------------------------------------------------------------------
# The FMUs
# ---------------------------------------------------------------------------------------

def _scene_copy(src: Path, name: str, folder: Path) -> Path:
    import re

    text = src.read_text(encoding="utf-8")
    text, n = re.subn(r'(?m)^name\s*=\s*"[^"]*"', f'name = "{name}"', text, count=1)
    if n != 1:
        raise ValueError(f"{src}: no [scene] name to replace")
    path = folder / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def build_fmus(folder: str | Path, binary: str = "ours", quiet: bool = True) -> dict[str, Path]:
    """The two scene FMUs in ``folder`` ({"A": path, "B": path}), built when missing.
    ``binary="pythonfmu"``: copies with pythonfmu's own Linux library instead of ours."""
    from pipeline_fmu.fmu.build import build_fmu

    folder = Path(folder).resolve()
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for key, (name, (src, bodies)) in zip("AB", SCENES.items()):
        fmu = folder / f"{name}.fmu"
        if not fmu.is_file():
            scene = _scene_copy(src, name, folder)
            if not quiet:
                print(f"building {fmu}", flush=True)
            build_fmu(scene, fmu, nodes="0,-1", bodies=bodies)
        if binary == "pythonfmu":
            fmu = _with_pythonfmu_binary(fmu)
        out[key] = fmu
    return out


def _with_pythonfmu_binary(fmu: Path) -> Path:
    """A copy of the FMU (``<name>_pythonfmu.fmu``) whose Linux binary is pythonfmu's
    ``libpythonfmu-export.so`` (what pythonfmu's builder bundles)."""
    import pythonfmu

    from pipeline_fmu.fmu.native import CONFIG_NAME, PLATFORM, replace_in_fmu

    stock = Path(pythonfmu.__file__).parent / "resources" / "binaries" / PLATFORM / \
        "libpythonfmu-export.so"
    dest = fmu.with_name(fmu.stem + "_pythonfmu.fmu")
    if not dest.is_file() or dest.stat().st_mtime < fmu.stat().st_mtime:
        from fmpy import read_model_description

        ident = read_model_description(str(fmu)).coSimulation.modelIdentifier
        tmp = dest.with_suffix(".tmp")
        shutil.copy2(fmu, tmp)
        replace_in_fmu(tmp, {f"binaries/{PLATFORM}/{ident}.so": stock.read_bytes(),
                             f"resources/{CONFIG_NAME}": b"# pythonfmu's binary\n"})
        os.replace(tmp, dest)
    return dest


# ---------------------------------------------------------------------------------------
# Children (each runs in a fresh interpreter: python fmu_stress.py --child SCENARIO ...)
# ---------------------------------------------------------------------------------------

def _vr(md) -> dict[str, int]:
    return {v.name: v.valueReference for v in md.modelVariables}


def _slave(path: str, name: str):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(path)
    folder = extract(path)
    s = FMU2Slave(guid=md.guid, unzipDirectory=folder,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    return s, md, folder


HOSTS = ("simulate_fmu", "FMU2Slave", "libcosim")  # lifecycle child k uses HOSTS[k % 3]


def _run_simulate(a: str, b: str) -> dict:
    """A, B, then A again through fmpy.simulate_fmu (each call extracts, loads the
    library, runs, frees the instance and deletes the extracted folder), A under the
    2 m heave."""
    import fmpy
    from fmpy.util import read_csv

    heave = read_csv(str(HEAVE))
    out = {}
    for key, path in (("A", a), ("B", b), ("A2", a)):
        res = fmpy.simulate_fmu(path, input=heave if key != "B" else None, stop_time=1.0,
                                output_interval=0.2, output=["top_tension"])
        out[key] = float(res["top_tension"][-1])
    return out


def _run_slaves(a: str, b: str, k: int) -> dict:
    """fmpy's FMU2Slave: A instantiated and freed with no call between, then A (its
    library loaded again) and B side by side: steps, a serialized state round trip,
    terminate (not for every second such child: free is allowed in any state) and free,
    in an order that depends on k."""
    s, md, folder = _slave(a, f"probe{k}")
    s.instantiate()
    s.freeInstance()
    shutil.rmtree(folder, ignore_errors=True)
    slaves = []
    out = {}
    for key, path in (("A", a), ("B", b)):
        s, md, folder = _slave(path, f"{key}{k}")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        slaves.append((key, s, _vr(md), folder))
    t, h = 0.0, 0.2
    for step in range(3):
        for key, s, vr, _ in slaves:
            if key == "A":
                s.setReal([vr["top.vz"]], [0.1 * (step + 1)])
            s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
    for key, s, vr, _ in slaves:  # a serialized state round trip, then one more step
        state = s.getFMUstate()
        blob = s.serializeFMUstate(state)
        s.freeFMUstate(state)
        again = s.deSerializeFMUstate(blob)
        s.setFMUstate(again)
        s.freeFMUstate(again)
        s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        out[key] = s.getReal([vr["top_tension"]])[0]
    order = slaves if (k // 3) % 2 == 0 else slaves[::-1]
    for key, s, _, folder in order:
        if (k // 3) % 4 != 3:
            s.terminate()
        s.freeInstance()
        shutil.rmtree(folder, ignore_errors=True)
    return out


_KEEP = []  # executions left for the interpreter's teardown to destroy


def _run_libcosim(a: str, b: str, k: int) -> dict:
    """One libcosim execution (libcosimpy) with A, B and a second instance of A, three
    steps of 0.2 s; libcosim frees the instances when the execution is destroyed: here
    (even k // 3) or by the interpreter's teardown, after Python was finalized (odd)."""
    from fmpy import read_model_description
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_step_size(step_size=int(0.2e9))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    index, refs = {}, {}
    for key, path in (("A", a), ("B", b), ("A2", a)):
        index[key] = execution.add_local_slave(CosimLocalSlave(fmu_path=path,
                                                               instance_name=f"cosim_{key}"))
        refs[key] = _vr(read_model_description(path))["top_tension"]
    if not execution.step(step_count=3):
        raise RuntimeError("libcosim: a step failed")
    out = {key: observer.last_real_values(index[key], [refs[key]])[0] for key in index}
    if (k // 3) % 2:
        _KEEP.append((execution, observer))
    del observer, execution
    return out


def child_lifecycle(a: str, b: str, k: int) -> dict:
    host = HOSTS[k % len(HOSTS)]
    if host == "simulate_fmu":
        result = _run_simulate(a, b)
    elif host == "FMU2Slave":
        result = _run_slaves(a, b, k)
    else:
        result = _run_libcosim(a, b, k)
    return {"host": host, "top_tension": result}


# the probe's argument errors: (label, call)
ERRORS = (
    ("getReal 99999", lambda s, vr: s.getReal([99999])),
    ("getReal 2^32-1", lambda s, vr: s.getReal([2**32 - 1])),
    ("setReal output", lambda s, vr: s.setReal([vr["top_tension"]], [1.0])),
    ("getReal Integer", lambda s, vr: s.getReal([vr["solver.substeps"]])),
)


def child_errors(a: str, k: int) -> dict:
    """Each argument error twice, with a doStep (even k) or a setFMUstate (odd k) between;
    the status of each call and the top tension after the last step."""
    from fmpy.fmi1 import FMICallException

    s, md, folder = _slave(a, f"errors{k}")
    vr = _vr(md)
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    t, h = 0.0, 0.2
    saved = s.getFMUstate()
    statuses = {}
    for label, call in ERRORS:
        got = []
        for repeat in range(2):
            try:
                call(s, vr)
                got.append(0)
            except FMICallException as exc:
                got.append(int(exc.status))
            if k % 2 == 0:
                s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                t += h
            else:
                s.setFMUstate(saved)
        statuses[label] = got
    if k % 2 == 1:
        s.doStep(currentCommunicationPoint=0.0, communicationStepSize=h)
    s.freeFMUstate(saved)
    tension = s.getReal([vr["top_tension"]])[0]
    s.terminate()
    s.freeInstance()
    shutil.rmtree(folder, ignore_errors=True)
    return {"statuses": statuses, "top_tension": tension}


def child_main(argv: list[str]) -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--child", required=True, choices=("lifecycle", "errors"))
    p.add_argument("--k", type=int, default=0)
    p.add_argument("a")
    p.add_argument("b")
    args = p.parse_args(argv)
    if args.child == "lifecycle":
        result = child_lifecycle(args.a, args.b, args.k)
    else:
        result = child_errors(args.a, args.k)
    print("RESULT " + json.dumps(result), flush=True)
    return 0


# ---------------------------------------------------------------------------------------
# The parent
# ---------------------------------------------------------------------------------------

def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONFAULTHANDLER"] = "1"  # a Python-level traceback of a crash on stderr
    env.pop("PYTHONMALLOC", None)
    return env


def _run(cmd: list[str], cwd: Path) -> dict:
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(cmd, cwd=cwd, env=_env(), capture_output=True, text=True,
                              timeout=CHILD_TIMEOUT)
        code, out, err = proc.returncode, proc.stdout, proc.stderr
    except subprocess.TimeoutExpired as exc:
        code, out, err = "timeout", exc.stdout or "", exc.stderr or ""
        out = out.decode() if isinstance(out, bytes) else out
        err = err.decode() if isinstance(err, bytes) else err
    result = None
    for line in out.splitlines():
        if line.startswith("RESULT "):
            result = json.loads(line[len("RESULT "):])
    return {"code": code, "result": result, "stderr_tail": err.strip().splitlines()[-8:],
            "seconds": time.perf_counter() - t0}


def run_child(scenario: str, k: int, fmus: dict[str, Path], workdir: Path) -> dict:
    cwd = workdir / f"{scenario}_{k}"
    cwd.mkdir(parents=True, exist_ok=True)
    r = _run([sys.executable, str(Path(__file__).resolve()), "--child", scenario, "--k",
              str(k), str(fmus["A"]), str(fmus["B"])], cwd)
    shutil.rmtree(cwd, ignore_errors=True)
    r.update(scenario=scenario, k=k)
    return r


def run_cli(k: int, fmus: dict[str, Path], workdir: Path) -> dict:
    cwd = workdir / f"cli_{k}"
    cwd.mkdir(parents=True, exist_ok=True)
    fmpy_cli = [sys.executable, "-c", "import sys; from fmpy.cli import main; sys.exit(main())"]
    r = _run(fmpy_cli + ["simulate", str(fmus["A"]), "--input-file", str(HEAVE),
                         "--stop-time", "1", "--output-interval", "0.2", "--output-file",
                         "o.csv"], cwd)
    out = cwd / "o.csv"
    rows = len(out.read_text().splitlines()) - 1 if out.is_file() else 0
    r["result"] = {"rows": rows} if rows == CLI_ROWS else None
    shutil.rmtree(cwd, ignore_errors=True)
    r.update(scenario="cli", k=k)
    return r


def crashed(r: dict) -> bool:
    return r["code"] != 0 or r["result"] is None


def _interleave(*groups):
    """Round robin over the groups in proportion to their sizes (so that a partial run
    covers every scenario)."""
    total = sum(len(g) for g in groups)
    out, taken = [], [0] * len(groups)
    for i in range(total):
        # the group furthest behind its share of the first i + 1 tasks
        j = max(range(len(groups)), key=lambda g: (len(groups[g]) * (i + 1) / total - taken[g]
                                                   if taken[g] < len(groups[g]) else -1.0))
        out.append(groups[j][taken[j]])
        taken[j] += 1
    return out


def run_all(fmus: dict[str, Path], children: int, error_children: int, cli: int,
            jobs: int = 2, progress: bool = True, log: Path | None = None) -> list[dict]:
    """Every run of the harness (a dict per child: scenario, k, code, result, ...); with
    ``log``, each finished run is also appended to that file as a JSON line."""
    tasks = _interleave([("lifecycle", k) for k in range(children)],
                        [("errors", k) for k in range(error_children)],
                        [("cli", k) for k in range(cli)])
    lock = __import__("threading").Lock()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks), unit="run", desc="fmu stress")
    with tempfile.TemporaryDirectory(prefix="fmu_stress_") as tmp:
        work = Path(tmp)

        def one(task):
            scenario, k = task
            r = run_cli(k, fmus, work) if scenario == "cli" else \
                run_child(scenario, k, fmus, work)
            if log is not None:
                with lock, open(log, "a", encoding="utf-8") as f:
                    f.write(json.dumps(r) + "\n")
            if bar is not None:
                bar.update(1)
                if crashed(r):
                    bar.write(f"{scenario} #{k}: exit {r['code']}: "
                              + " | ".join(r["stderr_tail"][-3:]))
            return r

        with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
            results = list(pool.map(one, tasks))
    if bar is not None:
        bar.close()
    return results


def summarize(results: list[dict], binary: str) -> list[dict]:
    rows = []
    for scenario in (*HOSTS, "errors", "cli"):
        rs = [r for r in results if r["scenario"] == scenario
              or (r["scenario"] == "lifecycle" and HOSTS[r["k"] % len(HOSTS)] == scenario)]
        if not rs:
            continue
        codes = collections.Counter(str(r["code"]) for r in rs)
        n_crash = sum(crashed(r) for r in rs)
        exit_after_result = sum(1 for r in rs if r["code"] != 0 and r["result"] is not None)
        rows.append({"binary": binary, "scenario": scenario, "runs": len(rs),
                     "clean": len(rs) - n_crash, "crashes": n_crash,
                     "crashed_after_result": exit_after_result,
                     "exit_codes": " ".join(f"{c}x{n}" for c, n in sorted(codes.items())),
                     "median_s": round(sorted(r["seconds"] for r in rs)[len(rs) // 2], 1)})
    return rows


def write_rows(path: Path, rows: list[dict]) -> None:
    from pipeline_fmu.results import atomic_write_text

    fields = ["binary", "scenario", "runs", "clean", "crashes", "crashed_after_result",
              "exit_codes", "median_s"]
    old = []
    if path.is_file():
        with path.open(newline="", encoding="utf-8") as f:
            old = [r for r in csv.DictReader(f)
                   if (r["binary"], r["scenario"]) not in {(x["binary"], x["scenario"])
                                                         for x in rows}]
    import io

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    w.writeheader()
    for r in old + rows:
        w.writerow({k: r[k] for k in fields})
    atomic_write_text(path, buf.getvalue())


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if "--child" in argv:
        return child_main(argv)
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--children", type=int, default=200)
    p.add_argument("--error-children", type=int, default=20)
    p.add_argument("--cli", type=int, default=100)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--binary", choices=("ours", "pythonfmu"), default="ours")
    p.add_argument("--fmu-dir", type=Path, default=REPO / "build" / "stress")
    p.add_argument("--out", type=Path, default=None,
                   help="CSV to keep the counts in (one row per binary and scenario)")
    p.add_argument("--log", type=Path, default=None,
                   help="JSON lines file: every finished run, as it finishes")
    p.add_argument("--summarize", type=Path, default=None, metavar="LOG",
                   help="only print (and with --out keep) the counts of a --log file")
    p.add_argument("--markdown", action="store_true", help="also print the table as Markdown")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    if args.summarize:
        results = [json.loads(line) for line in args.summarize.read_text().splitlines()
                   if line.strip()]
    else:
        fmus = build_fmus(args.fmu_dir, args.binary, quiet=False)
        results = run_all(fmus, args.children, args.error_children, args.cli, args.jobs,
                          log=args.log)
    rows = summarize(results, args.binary)
    print(f"\n{'binary':<10} {'scenario':<10} {'runs':>5} {'clean':>6} {'crashes':>8} "
          f"{'after result':>13}  exit codes")
    for r in rows:
        print(f"{r['binary']:<10} {r['scenario']:<10} {r['runs']:>5} {r['clean']:>6} "
              f"{r['crashes']:>8} {r['crashed_after_result']:>13}  {r['exit_codes']}")
    print(f"({time.perf_counter() - t0:.0f} s, {args.jobs} at a time)")
    if args.markdown:
        print("\n| FMU binary | host / scenario | runs | exit 0 | crashed | exit codes |")
        print("| --- | --- | ---: | ---: | ---: | --- |")
        for r in rows:
            print(f"| {r['binary']} | {r['scenario']} | {r['runs']} | {r['clean']} | "
                  f"{r['crashes']} | {r['exit_codes'].replace('x', ' x')} |")
    values = collections.defaultdict(set)
    for r in results:
        if r["result"] is not None and r["scenario"] == "lifecycle":
            values[r["result"]["host"]].add(json.dumps(r["result"], sort_keys=True))
    for host, seen in values.items():
        if len(seen) > 1:
            print(f"note: the {host} children gave {len(seen)} different results "
                  f"(expected one: the same run each time)")
    if args.out:
        write_rows(args.out, rows)
        print(f"counts in {args.out}")
    return 0 if all(r["crashes"] == 0 for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
