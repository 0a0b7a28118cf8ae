"""The FMU in hosts that are not Python (README "The FMU's binary").

- a C master written for these tests (tests/c_host/fmi2_host.c, compiled here, linked
  with nothing but libc): no libpython in the process and nothing preloaded; the FMU's
  binary loads libpython itself, runs the scene twice in turn (dlclose/dlopen between),
  gives the top tension that fmpy's FMU2Slave gives for the same calls, and answers the
  probe's argument errors with fmi2Error twice in a row while the instance steps on;
- without any loadable libpython (cfg and environment pointing nowhere): instantiate
  fails with a message naming what it tried, exit code 1, no signal;
- Ecos (``ecos simulate``, the C++ engine from ecospy; needs libtbb12): runs the FMU with
  no LD_PRELOAD, and its CSV has fmpy's top tension.

The Python hosts (fmpy's simulate_fmu and FMU2Slave, libcosimpy) are tests/test_fmu.py,
tests/test_libcosim.py and the stress harness tests/test_fmu_stress.py.
"""
from __future__ import annotations

import csv
import importlib.util
import math
import os
import shutil
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description

REPO = Path(__file__).resolve().parents[1]
C_HOST = Path(__file__).resolve().parent / "c_host" / "fmi2_host.c"
H, STEPS = 0.2, 3
REL = 1e-12  # same code, same calls: agreement to rounding of the printed digits


def _env_without_python() -> dict:
    env = {k: v for k, v in os.environ.items()
           if k not in ("LD_PRELOAD", "LD_LIBRARY_PATH") and not k.startswith("PYTHON")}
    return env


@pytest.fixture(scope="session")
def c_host(tmp_path_factory) -> Path:
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:  # the FMU build needs one too: this cannot happen where FMUs build
        pytest.fail("no C compiler")
    exe = tmp_path_factory.mktemp("c_host") / "fmi2_host"
    out = subprocess.run([cc, "-O1", "-std=c99", "-Wall", "-Werror", "-o", str(exe),
                          str(C_HOST), "-ldl"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    ldd = subprocess.run(["ldd", str(exe)], capture_output=True, text=True).stdout
    assert "libpython" not in ldd, ldd
    return exe


def _extract(fmu: Path, dest: Path) -> dict:
    with zipfile.ZipFile(fmu) as z:
        z.extractall(dest)
    md = read_model_description(str(fmu))
    ident = md.coSimulation.modelIdentifier
    return {"md": md, "vr": {v.name: v.valueReference for v in md.modelVariables},
            "binary": dest / "binaries" / "linux64" / f"{ident}.so",
            "resources": dest / "resources"}


def _fmpy_tensions(fmu: Path, steps: int) -> list[float]:
    """Top tension after each of ``steps`` doSteps of H from the start values (fmpy)."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    folder = extract(str(fmu))
    s = FMU2Slave(guid=md.guid, unzipDirectory=folder,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmpy")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    out = []
    for k in range(steps):
        s.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
        out.append(s.getReal([vr["top_tension"]])[0])
    s.terminate()
    s.freeInstance()
    shutil.rmtree(folder, ignore_errors=True)
    return out


def _run_c_host(exe: Path, fmu: dict, steps: int, errors: bool, env=None, cwd=None):
    vr = fmu["vr"]
    args = [str(exe), str(fmu["binary"]), str(fmu["resources"]), fmu["md"].guid,
            str(vr["top_tension"]), str(steps), repr(H)]
    if errors:
        args += [str(vr["top_tension"]), str(vr["solver.substeps"])]
    return subprocess.run(args, capture_output=True, text=True, timeout=900,
                          env=_env_without_python() if env is None else env, cwd=cwd)


def test_c_host_runs_the_fmu_without_python_in_the_process(scene_fmus, c_host, tmp_path):
    fmu = _extract(scene_fmus["A"], tmp_path / "A")
    proc = _run_c_host(c_host, fmu, STEPS, errors=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    lines = proc.stdout.splitlines()
    values = [float(line.split()[2]) for line in lines if line.startswith("t ")]
    # two rounds (the second after dlclose + dlopen): STEPS steps each, then 2 more
    # steps between the errors of the second round
    assert len(values) == 2 * STEPS + 2
    expected = _fmpy_tensions(scene_fmus["A"], STEPS)
    for got, want in zip(values[:STEPS], expected):
        assert got == pytest.approx(want, rel=REL)
    assert values[STEPS:2 * STEPS] == values[:STEPS]  # the same run again
    assert all(math.isfinite(v) and v > 0.0 for v in values)
    statuses = [line.split() for line in lines if line.startswith("error ")]
    assert len(statuses) == 8 and all(s[2] == "3" for s in statuses), statuses  # fmi2Error
    # each error is explained through the logger, as plain text
    for text in ("fmi2GetReal: CallRefused: unknown value reference 99999",
                 "fmi2GetReal: CallRefused: unknown value reference 4294967295",
                 "fmi2SetReal: CallRefused: top_tension (value reference",
                 "is an Integer: use fmi2GetInteger"):
        assert proc.stderr.count(text) >= 2, (text, proc.stderr[-2000:])


def test_no_libpython_fails_instantiate_with_a_message(scene_fmus, c_host, tmp_path):
    from pipeline_fmu.fmu.native import CONFIG_NAME

    fmu = _extract(scene_fmus["B"], tmp_path / "B")
    (fmu["resources"] / CONFIG_NAME).write_text(
        "libpython=/nonexistent/libpython3.11.so.1.0\nlibpython_soname=libpython-none.so\n")
    env = _env_without_python()
    env["PIPELINE_FMU_LIBPYTHON"] = "/nonexistent/libpython-env.so"
    proc = _run_c_host(c_host, fmu, 1, errors=False, env=env, cwd=tmp_path)
    assert proc.returncode == 1, (proc.returncode, proc.stderr)
    assert "fmi2Instantiate failed" in proc.stderr
    for text in ("no libpython could be loaded", "/nonexistent/libpython-env.so",
                 "/nonexistent/libpython3.11.so.1.0", "PIPELINE_FMU_LIBPYTHON"):
        assert text in proc.stderr, (text, proc.stderr)


def _ecos_binary(tmp_path: Path) -> Path:
    spec = importlib.util.find_spec("ecospy")
    if spec is None:
        pytest.skip("ecospy is not installed (pip install ecospy): the Ecos host is not here")
    src = Path(spec.origin).parent / "binaries" / "ecos"
    if not src.is_file():
        pytest.skip(f"ecospy has no Linux ecos binary at {src}")
    exe = tmp_path / "ecos"
    shutil.copy2(src, exe)  # the wheel installs it without the execute bit
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    ldd = subprocess.run(["ldd", str(exe)], capture_output=True, text=True).stdout
    if "not found" in ldd:
        missing = [line.split()[0] for line in ldd.splitlines() if "not found" in line]
        pytest.skip(f"the ecos binary needs {', '.join(missing)} (Debian: apt-get install "
                    f"libtbb12)")
    assert "libpython" not in ldd, ldd
    return exe


def test_ecos_runs_the_fmu_without_ld_preload(scene_fmus, tmp_path):
    exe = _ecos_binary(tmp_path)
    fmu = scene_fmus["A"]
    steps = 10  # ecos divides by stopTime / stepSize / 10 when it reports progress
    proc = subprocess.run([str(exe), "simulate", "--path", str(fmu), "--stopTime",
                           repr(steps * H), "--stepSize", repr(H)],
                          capture_output=True, text=True, timeout=900,
                          env=_env_without_python(), cwd=tmp_path)
    assert proc.returncode == 0, (proc.returncode, proc.stdout[-2000:], proc.stderr[-2000:])
    csv_files = list(tmp_path.glob("*.csv"))
    assert len(csv_files) == 1, proc.stdout[-2000:]
    with csv_files[0].open(newline="") as f:
        rows = list(csv.reader(f, skipinitialspace=True))
    head = rows[0]
    col = next(i for i, name in enumerate(head) if name.split("::")[-1].startswith("top_tension["))
    ecos = [float(r[col]) for r in rows[1:]]
    assert len(ecos) == steps + 1  # t = 0 and every step
    expected = _fmpy_tensions(fmu, steps)
    # ecos writes 6 decimals: 1e-6 N on ~8e5 N
    for got, want in zip(ecos[1:], expected):
        assert got == pytest.approx(want, rel=1e-11, abs=1e-6)


def test_the_linux_binary_is_ours(scene_fmus, tmp_path):
    """The FMU's Linux library is the one compiled from csrc/fmi2_python.c: it needs no
    libpython and no C++ runtime, exports the FMI 2.0 functions, and the build wrote the
    libpython it needs into resources/pipeline_fmu_native.cfg."""
    import ctypes

    from pipeline_fmu.fmu import native

    fmu = _extract(scene_fmus["B"], tmp_path / "B")
    needed = subprocess.run(["readelf", "-d", str(fmu["binary"])], capture_output=True,
                            text=True).stdout
    assert "NEEDED" in needed and "libpython" not in needed and "libstdc++" not in needed
    lib = ctypes.CDLL(str(fmu["binary"]))
    lib.fmi2GetVersion.restype = lib.fmi2GetTypesPlatform.restype = ctypes.c_char_p
    assert lib.fmi2GetVersion() == b"2.0" and lib.fmi2GetTypesPlatform() == b"default"
    for name in ("fmi2Instantiate", "fmi2DoStep", "fmi2GetFMUstate", "fmi2SerializeFMUstate",
                 "fmi2DeSerializeFMUstate", "fmi2GetRealStatus", "fmi2CancelStep"):
        assert hasattr(lib, name), name
    cfg = dict(line.split("=", 1) for line in
               (fmu["resources"] / native.CONFIG_NAME).read_text().splitlines()
               if line and not line.startswith("#"))
    path, soname = native.libpython()
    assert cfg["python"] == sys.executable and cfg.get("libpython") == path
    assert cfg.get("libpython_soname") == soname
    if path is not None:  # None: a Python built without a shared libpython
        assert os.path.basename(path).startswith("libpython") and os.path.isfile(path)


def test_no_compiler_is_a_clear_build_error(monkeypatch, tmp_path):
    from pipeline_fmu.fmu import native

    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    with pytest.raises(native.NativeBuildError, match="no-such-cc"):
        native.compile_library(tmp_path / "x.so")
    assert not (tmp_path / "x.so").exists()
