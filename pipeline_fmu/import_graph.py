"""The package's import graph, read from the sources' AST (nothing is imported): which
package modules each module imports, and which third-party packages. Every ``import``
counts, at module level or inside a function (a lazy import is still an arrow), except
those under ``if TYPE_CHECKING:``, which never run.

Used by the FMU build to bundle only what the FMU's slave imports
(:func:`pipeline_fmu.fmu.build.build_fmu`), and by tests/test_imports.py (no cycles, no
private names imported across modules)."""
from __future__ import annotations

import ast
import sys
from dataclasses import dataclass, field
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent


@dataclass
class ImportGraph:
    """``paths``: module name -> source file; ``edges``: module -> the package modules it
    imports; ``external``: module -> the top-level names of the non-package, non-stdlib
    modules it imports; ``private``: "importer: module._name" for each private name
    imported from another package module."""

    paths: dict[str, Path]
    edges: dict[str, set[str]] = field(default_factory=dict)
    external: dict[str, set[str]] = field(default_factory=dict)
    private: list[str] = field(default_factory=list)

    def closure(self, start: str) -> set[str]:
        """``start`` and every package module it imports, directly or not, with the
        packages (``__init__``) each of them lives in."""
        seen: set[str] = set()
        todo = [start]
        while todo:
            name = todo.pop()
            if name in seen:
                continue
            seen.add(name)
            parts = name.split(".")
            todo.extend(p for p in (".".join(parts[:i]) for i in range(1, len(parts)))
                        if p in self.paths)
            todo.extend(self.edges.get(name, ()))
        return seen

    def cycles(self) -> list[set[str]]:
        """Strongly connected components of more than one module (Tarjan)."""
        return strongly_connected(self.edges)


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph(package_dir: str | Path = PACKAGE_DIR) -> ImportGraph:
    """The graph of the package in ``package_dir`` (its folder name is the package name)."""
    package_dir = Path(package_dir)
    root, top = package_dir.parent, package_dir.name
    graph = ImportGraph({module_name(p, root): p for p in sorted(package_dir.rglob("*.py"))
                         if "__pycache__" not in p.parts})
    for name, path in graph.paths.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                node.body = []  # ast.walk visits children after this: the block is skipped
        base = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        deps: set[str] = set()
        external: set[str] = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                targets = [(a.name, None) for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                head = base[:len(base) - node.level + 1] if node.level else []
                target = ".".join(head + ([node.module] if node.module else []))
                targets = [(target, a.name) for a in node.names]
            else:
                continue
            for target, imported in targets:
                if target != top and not target.startswith(top + "."):
                    first = target.split(".")[0]
                    if first and first not in sys.stdlib_module_names:
                        external.add(first)
                elif imported is not None and f"{target}.{imported}" in graph.paths:
                    deps.add(f"{target}.{imported}")  # a submodule
                else:
                    deps.add(target)
                    if imported is not None and imported.startswith("_"):
                        graph.private.append(f"{name}: {target}.{imported}")
        graph.edges[name] = {d for d in deps if d in graph.paths and d != name}
        graph.external[name] = external
    return graph


def strongly_connected(edges: dict[str, set[str]]) -> list[set[str]]:
    """The strongly connected components of more than one node of a directed graph."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[set[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp: set[str] = set()
            while v not in comp:
                comp.add(stack.pop())
            if len(comp) > 1:
                found.append(comp)

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found
