"""The package's import graph (pipeline_fmu.import_graph, read from the sources' AST) has
no cycles, and no module imports another's private name (``from .scene import
_distribute``)."""
from __future__ import annotations

import pytest

from pipeline_fmu.import_graph import import_graph, strongly_connected

# the statics and the simulation call warmup.ensure_compiled, which runs a tiny statics and
# simulation to compile their kernels; these files belong to the compiled-step work (perf
# branch) and are restructured with the hot path. Listed so that no *other* cycle can
# appear, and so that this entry must go when the cycle does.
KNOWN_CYCLES = [{"pipeline_fmu.simulation", "pipeline_fmu.statics", "pipeline_fmu.warmup"}]


@pytest.fixture(scope="module")
def graph():
    return import_graph()


def test_the_graph_sees_the_package(graph):
    edges = graph.edges
    assert "pipeline_fmu.scene" in edges["pipeline_fmu.line"]  # a module-level import
    assert "pipeline_fmu.tmm.riccati" in edges["pipeline_fmu.tmm.solution"]
    assert "pipeline_fmu.simulation" in edges["pipeline_fmu.warmup"]  # one inside a function
    assert "pipeline_fmu.scene" not in edges["pipeline_fmu.grading"]  # under TYPE_CHECKING
    assert "matplotlib" in graph.external["pipeline_fmu.plotting"]
    assert "numpy" in graph.external["pipeline_fmu.scene"]
    assert "tomllib" not in graph.external["pipeline_fmu.scene"]  # the standard library


def test_a_cycle_is_found():
    assert strongly_connected({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [
        {"a", "b", "c"}]
    assert strongly_connected({"a": {"b"}, "b": set()}) == []


def test_no_import_cycles(graph):
    found = graph.cycles()
    new = [sorted(c) for c in found if c not in KNOWN_CYCLES]
    assert not new, f"import cycles: {new}"
    gone = [sorted(c) for c in KNOWN_CYCLES if c not in found]
    assert not gone, f"these cycles are gone: remove them from KNOWN_CYCLES: {gone}"


def test_no_private_names_imported_across_modules(graph):
    assert not graph.private, "make these public where they belong: " + "; ".join(
        graph.private)


@pytest.mark.parametrize("source, expected", [
    ("from .scene import _distribute\n", ["pkg.grading: pkg.scene._distribute"]),
    ("from .scene import distribute\n", []),
    ("def f():\n    from pkg.scene import _distribute\n", ["pkg.grading: pkg.scene._distribute"]),
])
def test_a_private_import_is_found(tmp_path, source, expected):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "scene.py").write_text("def _distribute(): pass\ndef distribute(): pass\n")
    (pkg / "grading.py").write_text(source)
    assert import_graph(pkg).private == expected
