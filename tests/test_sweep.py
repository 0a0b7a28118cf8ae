"""pipeline-fmu sweep: a 3 x 2 x 2 study of short cases on a real LocalCluster (2 worker
processes) against the synchronous run, bit for bit; the fault tests (a worker killed
mid-study, the whole study killed and resumed, a diverging case); bad study files; the
report; the time-series store; one case through the FMU.

The cases are tiny (the 1000 m riser at 8 bodies, 2 s of simulated time at dt 0.2 s):
they check the machinery, not the riser."""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from pipeline_fmu.cli import main
from pipeline_fmu.sweep import load_study, run_study
from pipeline_fmu.sweep.case import run_case
from pipeline_fmu.sweep.engine import start_client
from pipeline_fmu.sweep.outputs import COLUMNS, OUTPUTS
from pipeline_fmu.sweep.report import cell_grid, limiting_hs
from pipeline_fmu.sweep.store import ResultsStore, table_columns
from pipeline_fmu.sweep.study import StudyError

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "models" / "scr_1000m_tuned.toml"
RAOS = ROOT / "examples" / "data" / "barge_raos_headings.csv"
RUN_ONLY = ("wall_time", "worker", "attempts")  # differ from run to run by nature

STUDY = f'''[study]
name = "tiny"
scene = "{SCENE}"

[vessel]
raos = "{RAOS}"
hangoff = [40.0, 10.0, 0.0]

[sea]
components = 60

[simulation]
duration = 2.0
ramp = 1.0
window_start = 0.6
bodies = 8

[matrix]
headings = [150, 180, 210]
seeds = [5]

[matrix.scatter]
hs = [1.0, 3.0]
tp = [7.0, 10.0]

[limits]
top_tension_max = 1.2e6
bending_moment_max = 1.5e6
'''


def write_study(folder: Path, text: str = STUDY, name: str = "study.toml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(text)
    return path


def compare(a: Path, b: Path) -> None:
    """The two results tables hold the same rows, bit for bit (nan = nan), except the
    columns that describe the run itself."""
    ta, tb = pq.read_table(a), pq.read_table(b)
    assert ta.column_names == tb.column_names and ta.num_rows == tb.num_rows
    for name in ta.column_names:
        if name in RUN_ONLY:
            continue
        x, y = ta.column(name).to_pylist(), tb.column(name).to_pylist()
        if isinstance(x[0], float):
            assert np.array_equal(np.array(x, float), np.array(y, float), equal_nan=True), \
                name
        else:
            assert x == y, name


@pytest.fixture(scope="module")
def study_file(tmp_path_factory):
    return write_study(tmp_path_factory.mktemp("study"))


@pytest.fixture(scope="module")
def baseline(study_file, tmp_path_factory):
    """The synchronous run of the tiny study."""
    out = tmp_path_factory.mktemp("sync") / "results"
    run = run_study(load_study(study_file), out, scheduler="synchronous", progress=False)
    assert run.n_run == 12 and run.counts["ok"] == 12, run
    return out


# ----------------------------------------------------------------------------------------
# the study and its cases
# ----------------------------------------------------------------------------------------

def test_matrix_and_case_hashes(study_file, tmp_path):
    study = load_study(study_file)
    cases = study.cases()
    assert study.n_cases == len(cases) == 12
    assert [c.index for c in cases] == list(range(12))
    assert [(c.inputs["heading"], c.inputs["hs"], c.inputs["tp"]) for c in cases[:4]] == \
        [(150.0, 1.0, 7.0), (150.0, 1.0, 10.0), (150.0, 3.0, 7.0), (150.0, 3.0, 10.0)]
    assert len({c.case_id for c in cases}) == 12
    # cases are data: JSON-able, no paths
    text = json.dumps(cases[0].payload)
    assert str(ROOT) not in text
    # the case's sea replaces the scene's waves, at the case's heading (vessel at 0 deg)
    assert cases[5].payload["scene"]["waves"]["direction"] == 180.0
    assert cases[5].payload["scene"]["waves"]["significant_height"] == 1.0
    # the hash is of the inputs: limits do not change it, an input does
    other = write_study(tmp_path, STUDY.replace("top_tension_max = 1.2e6",
                                                "top_tension_max = 9e6"))
    assert [c.case_id for c in load_study(other).cases()] == [c.case_id for c in cases]
    seeds = write_study(tmp_path, STUDY.replace("seeds = [5]", "seeds = [6]"), "s.toml")
    assert not {c.case_id for c in load_study(seeds).cases()} & {c.case_id for c in cases}
    # a scatter diagram: cells of probability 0 are not run
    scatter = write_study(tmp_path, STUDY.replace(
        "tp = [7.0, 10.0]", "tp = [7.0, 10.0]\nprobability = [[0.3, 0.0], [0.2, 0.1]]"),
        "p.toml")
    st = load_study(scatter)
    assert st.n_cases == 9 and st.sea_states == [(1.0, 7.0, 0.3), (3.0, 7.0, 0.2),
                                                 (3.0, 10.0, 0.1)]


def test_offsets_currents_overrides(tmp_path):
    text = STUDY.replace("seeds = [5]", '''seeds = [5]
offsets = { near = [-30.0, 0.0], far = [30.0, 5.0] }''').replace("[limits]", '''
[matrix.overrides.heavy]
"line.sections[0].contents_density" = 1025.0
"top.type" = "pinned"
[matrix.overrides.light]
"line.sections[0].contents_density" = 800.0

[limits]''')
    cases = load_study(write_study(tmp_path, text)).cases()
    assert len(cases) == 12 * 2 * 2
    c = next(c for c in cases if c.inputs["offset"] == "far" and
             c.inputs["override"] == "light")
    assert c.payload["scene"]["top"]["position"] == [30.0, 5.0, 0.0]
    assert c.payload["scene"]["line"]["sections"][0]["contents_density"] == 800.0
    assert (c.inputs["offset_x"], c.inputs["offset_y"]) == (30.0, 5.0)


BAD = [
    ("[study]\n", "[study]\nscene_file = 'x'\n", "study.scene_file", "unknown key"),
    (f'scene = "{SCENE}"', 'scene = "nowhere.toml"', "study.scene", "file not found"),
    ("hs = [1.0, 3.0]", "hs = [1.0, -3.0]", "matrix.scatter.hs[1]", "positive"),
    ("hs = [1.0, 3.0]", "hs = [1.0, 1.0]", "matrix.scatter.hs[1]", "given twice"),
    ("headings = [150, 180, 210]", "headings = [150, 180, 510]", "matrix.headings[2]",
     "same heading"),
    ("tp = [7.0, 10.0]", "tp = [7.0, 10.0]\nprobability = [[0.5], [0.5]]",
     "matrix.scatter.probability[0]", "expected 2 numbers"),
    ("duration = 2.0", "duration = 2.1", "simulation.duration", "whole number"),
    ("window_start = 0.6", "window_start = 2.0", "simulation.window_start", "before the end"),
    ("top_tension_max = 1.2e6", "tension_min = -1.0", "limits.tension_min",
     "lower limit must be positive"),
    ("top_tension_max = 1.2e6", "top_tenson_max = 1.2e6", "limits.top_tenson_max",
     "did you mean 'top_tension_max'"),
    ("top_tension_max = 1.2e6", "stroke_max = 1.0", "limits.stroke_max", "not a tensioner"),
    ("hangoff = [40.0, 10.0, 0.0]", "hangoff = [40.0, 10.0]", "vessel.hangoff",
     "expected [x, y, z]"),
    ("seeds = [5]", 'seeds = [5]\n[matrix.overrides.x]\n"line.sektions[0].EA" = 1.0',
     "matrix.overrides.x.line.sektions[0].EA", "the scene has no line.sektions"),
    ("seeds = [5]", 'seeds = [5]\n[matrix.overrides.x]\n"line.sections[0].EA" = -1.0',
     "matrix.overrides.x", "gives a bad scene"),
    ("seeds = [5]", "seeds = [5]\ncurrent_scales = [0.5]", "matrix.current_scales",
     "no current profile"),
    ("[sea]", "[sea]\ngamma = 9.0", "sea.gamma", "[1, 7]"),
    ("seeds = [5]", "seeds = [5]\noffsets = { mean = [0, 0], far = [400, 0] }",
     "matrix.offsets.far", "gives a bad scene"),
]


@pytest.mark.parametrize("old, new, key, phrase", BAD, ids=[b[2] for b in BAD])
def test_bad_study_files_exit_2(tmp_path, capsys, old, new, key, phrase):
    assert old in STUDY
    path = write_study(tmp_path, STUDY.replace(old, new, 1))
    with pytest.raises(StudyError) as err:
        load_study(path)
    assert err.value.key == key and phrase in str(err.value)
    assert main(["sweep", str(path), "-o", str(tmp_path / "out")]) == 2
    msg = capsys.readouterr().err
    assert str(path) in msg and key in msg and phrase in msg
    assert not (tmp_path / "out").exists()  # nothing written for a bad study


def test_bad_rao_table_and_cli_without_traceback(tmp_path):
    bad = tmp_path / "raos.csv"
    bad.write_text(RAOS.read_text().replace("\n150,0.5,", "\n150,0.5x,", 1))
    path = write_study(tmp_path, STUDY.replace(str(RAOS), str(bad)))
    proc = subprocess.run([sys.executable, "-m", "pipeline_fmu", "sweep", str(path)],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert f"{path}: vessel.raos" in proc.stderr and "column 'omega'" in proc.stderr
    assert "'0.5x' is not a number" in proc.stderr
    assert main(["sweep", "--report", str(tmp_path / "none")]) == 2


# ----------------------------------------------------------------------------------------
# the engine: LocalCluster against synchronous, and the fault tests
# ----------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def cluster():
    """The engine's own LocalCluster (``--scheduler local --workers 2``), shared by the two
    cluster tests (the second one kills a worker, which its nanny restarts)."""
    import pipeline_fmu

    sys.path.insert(0, str(ROOT / "not-here"))  # the workers must not depend on sys.path
    try:
        client, local = start_client("local", 2)
    finally:
        sys.path.remove(str(ROOT / "not-here"))
    files = client.run(lambda: __import__("pipeline_fmu").__file__)
    assert set(files.values()) == {pipeline_fmu.__file__}  # the same package as here
    yield client
    client.close()
    local.close()


def test_local_cluster_equals_synchronous_bit_for_bit(study_file, baseline, cluster,
                                                      tmp_path):
    out = tmp_path / "local"
    run = run_study(load_study(study_file), out, client=cluster, progress=False)
    assert run.workers == 2 and run.n_run == 12 and run.counts["ok"] == 12
    compare(baseline / "results.parquet", out / "results.parquet")
    workers = {r["worker"] for r in ResultsStore(out).rows().values()}
    assert len(workers) == 2  # both worker processes ran cases
    assert os.getpid() not in {int(w.rsplit(":", 1)[1]) for w in workers}


def test_existing_scheduler_by_address(cluster, tmp_path, monkeypatch):
    """DASK_SCHEDULER_ADDRESS (no --scheduler): the study runs on that cluster as it is."""
    text = STUDY.replace("headings = [150, 180, 210]", "headings = [150]").replace(
        "tp = [7.0, 10.0]", "tp = [7.0]")
    address = cluster.scheduler.address
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", address)
    run = run_study(load_study(write_study(tmp_path, text)), tmp_path / "out", progress=False)
    assert run.scheduler == address and run.workers == 2
    assert run.n_run == 2 and run.counts["ok"] == 2
    assert len(cluster.scheduler_info()["workers"]) == 2  # the cluster is left running


def test_killed_worker_loses_no_case(study_file, baseline, cluster, tmp_path):
    """SIGKILL the worker process that wrote the first row, while it runs its next case:
    the study completes, every case once, the killed case sent again."""
    killed = []

    def kill_first(row):
        if not killed:
            pid = int(row["worker"].rsplit(":", 1)[1])
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    out = tmp_path / "killed"
    study = load_study(study_file)
    run = run_study(study, out, client=cluster, progress=False, on_row=kill_first)
    rows = ResultsStore(out).rows()
    assert sorted(rows) == sorted(c.case_id for c in study.cases())  # none missing
    assert run.n_run == 12  # none written twice
    assert all(r["status"] == "ok" for r in rows.values())
    retried = [r for r in rows.values() if r["attempts"] > 1]
    print(f"\nkilled worker {killed}; {len(retried)} case(s) sent again")
    assert retried, "the killed worker held no case (the kill came between cases)"
    assert all(int(r["worker"].rsplit(":", 1)[1]) != killed[0] for r in retried)
    compare(baseline / "results.parquet", out / "results.parquet")


# 60 s cases at 24 bodies (at 20, one case fails its Newton: see the xfail below)
LONG_STUDY = STUDY.replace("duration = 2.0", "duration = 60.0").replace("bodies = 8", "bodies = 24")


@pytest.mark.xfail(strict=True, reason=(
    "open bug (issue 11, coarse models must degrade): the tuned riser at 20 bodies, heading "
    "210 deg, Hs 3 m, Tp 10 s, seed 5 fails its generalized-alpha Newton at t = 21 s; the "
    "residual 2-cycles (1.1e-3 / 2.3e-2) on the seabed-contact nodes at touchdown, not at "
    "the waterline; full Newton with 60 iterations converges, 24 bodies converge"))
def test_coarse_riser_case_in_a_sea_converges(tmp_path):
    study_file = write_study(tmp_path / "coarse", STUDY.replace(
        "duration = 2.0", "duration = 60.0").replace("bodies = 8", "bodies = 20").replace(
        "headings = [150, 180, 210]", "headings = [210]").replace(
        "hs = [1.0, 3.0]", "hs = [3.0]").replace("tp = [7.0, 10.0]", "tp = [10.0]"))
    run = run_study(load_study(study_file), tmp_path / "out", scheduler="synchronous",
                    progress=False)
    assert run.counts["ok"] == 1, run


def test_killed_study_resumes_with_only_the_missing_cases(tmp_path, capsys):
    """The study killed mid-way resumes with only its missing cases. Its cases simulate
    60 s at 24 bodies, long enough for the kill to land mid-study: the tiny study's 2 s
    cases at 8 bodies all finish within one or two part writes with the compiled time
    step (12 cases in ~1 s), before three parts are ever on disk."""
    study_file = write_study(tmp_path / "long", LONG_STUDY)
    baseline = tmp_path / "sync" / "results"
    run = run_study(load_study(study_file), baseline, scheduler="synchronous",
                    progress=False)
    assert run.n_run == 12 and run.counts["ok"] == 12, run
    out = tmp_path / "resumed"
    cmd = [sys.executable, "-m", "pipeline_fmu", "sweep", str(study_file), "-o", str(out),
           "--scheduler", "synchronous", "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    cases_dir = out / "cases"
    store = ResultsStore(out)
    deadline = time.monotonic() + 400.0
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if cases_dir.is_dir() and len(list(cases_dir.glob("*.parquet"))) >= 3:
                break
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read().decode()[-2000:]
    files = {p.name: p.read_bytes() for p in cases_dir.glob("*.parquet")}
    for name in files:  # every visible part is whole: the kill can only leave a temporary
        pq.read_table(cases_dir / name)
    done = store.rows()
    assert 3 <= len(done) < 12
    rc = main(["sweep", str(study_file), "-o", str(out), "--scheduler", "synchronous",
               "--resume", "--no-progress"])
    text = capsys.readouterr().out
    assert rc == 0
    assert f"12 cases, {len(done)} already done, {12 - len(done)} run now" in text
    after = store.rows()
    assert sorted(after) == sorted(c.case_id for c in load_study(study_file).cases())
    assert all(repr(after[cid]) == repr(row) for cid, row in done.items())  # unchanged
    assert all((cases_dir / name).read_bytes() == data for name, data in files.items())
    assert not list(cases_dir.glob(".*")) and not list(out.glob(".*"))  # temporaries swept
    compare(baseline / "results.parquet", out / "results.parquet")


def test_resume_sweeps_the_temporary_a_kill_left(study_file, tmp_path, capsys):
    """A process killed while writing a part leaves its temporary file (SIGKILL runs no
    clean-up, and the write fsyncs, which can take a while): --resume removes it and
    runs the cases whose part it was."""
    out = tmp_path / "out"
    assert main(["sweep", str(study_file), "-o", str(out), "--scheduler", "synchronous",
                 "--no-progress"]) == 0
    cases_dir = out / "cases"
    victim = sorted(cases_dir.glob("*.parquet"))[0]
    lost = pq.read_table(victim).num_rows  # cases that finish together share a part
    stale = cases_dir / f".{victim.name}.0123456789abcdef.tmp"
    stale.write_bytes(victim.read_bytes()[:100])  # what a kill mid-write leaves
    victim.unlink()
    capsys.readouterr()
    assert main(["sweep", str(study_file), "-o", str(out), "--scheduler", "synchronous",
                 "--resume", "--no-progress"]) == 0
    assert f"12 cases, {12 - lost} already done, {lost} run now" in capsys.readouterr().out
    assert not stale.exists() and len(ResultsStore(out).rows()) == 12


def test_diverging_case_is_a_failed_row(tmp_path, capsys):
    """The explicit integrator at dt 0.2 s blows up: the row says failed, and why; the
    study goes on (the other variant is ok) and exits 1."""
    text = STUDY.replace("headings = [150, 180, 210]", "headings = [150]").replace(
        "hs = [1.0, 3.0]", "hs = [1.0]").replace("tp = [7.0, 10.0]", "tp = [7.0]").replace(
        "[limits]", '[matrix.overrides.implicit]\n[matrix.overrides.explicit]\n'
                    '"dynamics.integrator" = "explicit"\n\n[limits]')
    path = write_study(tmp_path, text)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "-o", str(out), "--scheduler", "synchronous",
                 "--no-progress"]) == 1
    table = table_columns(pq.read_table(out / "results.parquet"))
    assert table["override"].tolist() == ["implicit", "explicit"]
    assert table["status"].tolist() == ["ok", "failed"]
    msg = table["message"][1]
    assert "ExplicitInstability" in msg and "blew up" in msg
    assert math.isnan(table["top_tension_max"][1]) and not table["go"][1]
    assert "1 ok, 1 failed" in capsys.readouterr().out


# ----------------------------------------------------------------------------------------
# results a person reads
# ----------------------------------------------------------------------------------------

def test_report_from_the_table(baseline, capsys):
    assert main(["sweep", "--report", str(baseline)]) == 0
    text = capsys.readouterr().out
    for name in ("operability.png", "operability_150.png", "operability_210.png",
                 "limiting_hs.png", "summary.csv", "summary.md"):
        assert (baseline / name).stat().st_size > 1000 or name.startswith("summary")
    cols = table_columns(pq.read_table(baseline / "results.parquet"))
    # go/no-go: a case is a go when every utilisation <= 1
    u = np.fmax(cols["top_tension_max"] / 1.2e6, cols["bending_moment_max"] / 1.5e6)
    assert np.array_equal(cols["utilisation"], u)
    assert np.array_equal(cols["go"], u <= 1.0)
    assert 0 < np.sum(cols["go"]) < 12, "the limits should make some cases go, some not"
    # a cell is the worst of its cases; the limiting Hs follows the cells
    util, state = cell_grid(cols, 150.0, [1.0, 3.0], [7.0, 10.0])
    for i, hs in enumerate([1.0, 3.0]):
        for j, tp in enumerate([7.0, 10.0]):
            sel = (cols["heading"] == 150.0) & (cols["hs"] == hs) & (cols["tp"] == tp)
            assert util[i, j] == np.max(u[sel])
            assert state[i, j] == ("go" if np.all(u[sel] <= 1.0) else "no-go")
    per_tp, worst = limiting_hs(state, [1.0, 3.0])
    assert worst == per_tp.min()
    # the summary names the governing case and where along the line it governs
    rows = list(__import__("csv").DictReader((baseline / "summary.csv").open()))
    assert {r["output"] for r in rows} >= {"top_tension_max", "bending_moment_max",
                                           "tension_min", "touchdown_excursion"}
    bm = next(r for r in rows if r["output"] == "bending_moment_max")
    k = int(np.argmax(cols["bending_moment_max"]))
    assert int(bm["index"]) == int(cols["index"][k])
    assert float(bm["arc_length_m"]) == cols["bending_moment_max_s"][k] > 0.0
    tmin = next(r for r in rows if r["output"] == "tension_min")
    assert float(tmin["value"]) == np.min(cols["tension_min"])
    assert "governing cases" in text


def test_timeseries_store(tmp_path):
    import zarr

    text = STUDY.replace("headings = [150, 180, 210]", "headings = [150]").replace(
        "hs = [1.0, 3.0]", "hs = [3.0]").replace("tp = [7.0, 10.0]", "tp = [7.0]")
    study = load_study(write_study(tmp_path, text))
    out = tmp_path / "out"
    run_study(study, out, scheduler="synchronous", progress=False, timeseries=True)
    case = study.cases()[0]
    row = ResultsStore(out).rows()[case.case_id]
    group = zarr.open_group(str(out / "timeseries.zarr"), mode="r")[case.case_id]
    t = group["time"][:]
    T = group["tension"][:]
    assert t.size == 11 and T.shape == (11, 9)
    sel = t >= 0.6 - 1e-12
    assert np.max(T[sel, 0]) == row["top_tension_max"]
    assert group.attrs["hs"] == 3.0 and group["top_motion"].shape == (11, 6)
    assert not [p for p in out.iterdir() if p.name.startswith(".tmp")]


def test_via_fmu_matches_the_direct_api(tmp_path, monkeypatch):
    """One case through the case scene's FMU (built by pipeline_fmu's builder, run by
    fmpy.simulate_fmu) against the direct API. The FMU holds its inputs over each
    communication step, so the two differ by that coupling; measured on this case
    (8 bodies, dt 0.1 s, a 6 s ramp): 0.01 to 0.31 % (the RMS of the dynamic top
    tension)."""
    monkeypatch.setenv("PIPELINE_FMU_SWEEP_FMU_DIR", str(tmp_path / "fmus"))
    text = STUDY.replace("headings = [150, 180, 210]", "headings = [150]").replace(
        "hs = [1.0, 3.0]", "hs = [2.0]").replace("tp = [7.0, 10.0]", "tp = [8.0]").replace(
        "duration = 2.0", "duration = 12.0\ntime_step = 0.1").replace(
        "ramp = 1.0", "ramp = 6.0").replace("window_start = 0.6", "window_start = 6.0")
    study = load_study(write_study(tmp_path, text))
    try:
        direct = run_case(study.cases()[0].payload)
        fmu = run_case(study.cases(via="fmu")[0].payload)
    finally:
        os.environ.pop("PIPELINE_FMU_SWEEP_FMU_DIR", None)
    assert direct["status"] == "ok" and fmu["status"] == "ok", fmu["message"]
    print()
    for key in ("top_tension_max", "top_tension_min", "tension_min", "bending_moment_max",
                "top_tension_rms"):
        rel = abs(fmu[key] - direct[key]) / abs(direct[key])
        print(f"  {key:20s} direct {direct[key]:.6g}  fmu {fmu[key]:.6g}  ({100 * rel:.3f} %)")
        assert rel < 0.03, key
    assert len(list((tmp_path / "fmus").rglob("*.fmu"))) == 1
    assert set(COLUMNS) <= set(fmu) and set(OUTPUTS) <= set(fmu)
