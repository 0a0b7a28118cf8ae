"""Host processes that load, run and free the FMU exit normally (examples/fmu_stress.py).

Each run is a fresh child process that must exit with code 0 after printing its result:
lifecycle children (child k through fmpy.simulate_fmu, fmpy's FMU2Slave or libcosimpy,
loading two scene FMUs, one of them twice), argument-error children (each of the probe's
argument errors twice, with a doStep or a setFMUstate between: fmi2Error each time, the
instance steps on) and ``fmpy simulate`` CLI runs. Every child of a kind gives the same
numbers (the same run each time).

The default run is short (one lifecycle child per host, 2 error children, one CLI run:
each child costs 5-10 s of CPU, importing numpy, scipy, numba and loading the FMUs); the
full harness (201 / 20 / 100) is slow-marked. The FMUs are the harness's
own, built once per session (shared with tests/test_fmu_hosts.py).
"""
from __future__ import annotations

import json
import math

import pytest
from fmu_builds import load_example

pytest.importorskip("libcosimpy", reason="libcosimpy (a test dependency) is not installed: "
                                         "pip install libcosimpy")

FMI2_ERROR = 3

stress = load_example("fmu_stress")


def _check(results: list[dict]) -> None:
    bad = [(r["scenario"], r["k"], r["code"], r["stderr_tail"][-3:])
           for r in results if stress.crashed(r)]
    assert not bad, f"{len(bad)} of {len(results)} runs crashed: {bad[:5]}"
    by_host: dict[str, set] = {}
    for r in results:
        if r["scenario"] == "lifecycle":
            by_host.setdefault(r["result"]["host"], set()).add(
                json.dumps(r["result"], sort_keys=True))
            values = r["result"]["top_tension"].values()
            assert all(math.isfinite(v) for v in values), r["result"]
        elif r["scenario"] == "errors":
            statuses = r["result"]["statuses"]
            assert set(statuses) == {label for label, _ in stress.ERRORS}
            assert all(s == [FMI2_ERROR, FMI2_ERROR] for s in statuses.values()), statuses
            assert math.isfinite(r["result"]["top_tension"])
    for host, seen in by_host.items():
        assert len(seen) == 1, (host, seen)  # the same run in every child
    hosts = {stress.HOSTS[r["k"] % len(stress.HOSTS)] for r in results
             if r["scenario"] == "lifecycle"}
    assert hosts == set(by_host)


def test_stress_short(scene_fmus):
    results = stress.run_all(scene_fmus, children=3, error_children=2, cli=1, jobs=2,
                             progress=False)
    assert len(results) == 6
    _check(results)
    # the same scene through the three hosts: libcosim and simulate_fmu see the same A
    lifecycle = {r["result"]["host"]: r["result"]["top_tension"] for r in results
                 if r["scenario"] == "lifecycle"}
    assert lifecycle["simulate_fmu"]["A"] == lifecycle["simulate_fmu"]["A2"]
    assert lifecycle["libcosim"]["A"] == lifecycle["libcosim"]["A2"]


@pytest.mark.slow
def test_stress_full(scene_fmus):
    """The README's counts: 201 lifecycle children (67 per host), 20 argument-error
    children and 100 fmpy CLI runs, none may crash."""
    results = stress.run_all(scene_fmus, children=201, error_children=20, cli=100, jobs=2,
                             progress=False)
    assert len(results) == 321
    _check(results)
