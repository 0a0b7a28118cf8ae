"""The numba cache key (pipeline_fmu.kernel_cache.source_digest) counts the files that define
kernels, and only those: editing a file that merely mentions ``@njit`` (the warm-up
itself, a docstring) recompiles nothing; editing a kernel recompiles."""
from __future__ import annotations

from pipeline_fmu import kernel_cache

KERNEL = "from numba import njit\n\n\n@njit(cache=True)\ndef f(x):\n    return x\n"
PROSE = '"""Kernels are marked @njit."""\nif b"@njit" in b"": pass\n'


def test_the_cache_key_counts_kernel_files_only(tmp_path, monkeypatch):
    (tmp_path / "kernels.py").write_text(KERNEL)
    (tmp_path / "prose.py").write_text(PROSE)
    monkeypatch.setattr(kernel_cache, "PACKAGE", tmp_path)
    key = kernel_cache.source_digest()
    (tmp_path / "prose.py").write_text(PROSE + "x = 1\n")
    assert kernel_cache.source_digest() == key
    (tmp_path / "kernels.py").write_text(KERNEL.replace("return x", "return 2 * x"))
    assert kernel_cache.source_digest() != key


def test_the_package_kernel_files():
    names = {p.relative_to(kernel_cache.PACKAGE).as_posix() for p in kernel_cache.PACKAGE.rglob("*.py")
             if kernel_cache.KERNEL_DECORATOR.search(p.read_bytes())}
    assert "kernel_cache.py" not in names and "kernel_cache.py" not in names and "cli.py" not in names
    assert {"body.py", "loads.py", "tmm/riccati.py", "integrators/generalized_alpha.py"} <= names
