"""Compile the numba kernels of the statics and the time step once, outside every timed
region.

numba compiles a kernel the first time it is called and keeps the machine code in its
on-disk cache (``__pycache__`` next to the sources); later processes load it in
milliseconds. :func:`ensure_compiled` runs a tiny statics and a few time steps (planar and
3-D) so that every kernel the statics, ``simulate`` and the FMU call is compiled or loaded
before a solve starts its clock: solve times and wall times never include compilation.
On a fresh machine it says so on stderr while it compiles; the Makefile's install step
runs it (:func:`main`) so that the first real call does not wait.

numba checks a cached kernel against its own source file only, not against the kernels it
calls in other files: after an edit of loads.py the cached compiled step would still run
the old loads. So the cache is keyed here by a digest of every source file of the
package (``__pycache__/numba-sources.sha256``); when the sources change, numba's cache
files of the package are deleted before the kernels are compiled again. A cache without
that stamp (a copy of the package with its cache, as in an FMU) is taken as it is. Only
the files that define numba kernels count: editing any other file recompiles nothing.
"""
from __future__ import annotations

import hashlib
import os
import re
import sys
import time
from pathlib import Path

import numpy as np

_state = {"done": set(), "seconds": 0.0}  # the scopes loaded in this process
PACKAGE = Path(__file__).resolve().parent
STAMP = PACKAGE / "__pycache__" / "numba-sources.sha256"
CACHE_SUFFIXES = (".nbi", ".nbc")
KERNEL_DECORATOR = re.compile(rb"^[ \t]*@(?:numba\.)?njit\b", re.MULTILINE)  # a kernel's line


def source_digest() -> str:
    """SHA-256 of the package's Python sources that hold numba kernels (paths and
    contents; an edit of the command line or the FMU's adapter recompiles nothing)."""
    h = hashlib.sha256()
    for path in sorted(PACKAGE.rglob("*.py")):
        text = path.read_bytes()
        if not KERNEL_DECORATOR.search(text):
            continue
        h.update(str(path.relative_to(PACKAGE)).encode())
        h.update(text)
    return h.hexdigest()


def drop_stale_cache() -> bool:
    """Delete numba's cache files of the package if they were made from other sources
    than the current ones; True if it did. Never fails (a read-only install keeps its
    cache)."""
    try:
        digest = source_digest()
        _state["digest"] = digest
        if not STAMP.exists() or STAMP.read_text().strip() == digest:
            return False
        stale = [p for p in PACKAGE.rglob("__pycache__/*") if p.suffix in CACHE_SUFFIXES]
        for p in stale:
            p.unlink(missing_ok=True)
        return bool(stale)
    except OSError:
        return False


def _write_stamp() -> None:
    digest = _state.get("digest")
    if digest is None or (STAMP.exists() and STAMP.read_text().strip() == digest):
        return
    try:
        STAMP.parent.mkdir(exist_ok=True)
        STAMP.write_text(digest + "\n")
    except OSError:
        pass


def _cache_is_cold() -> bool:
    """True if the time step's kernel has no entry in numba's cache yet (then the warm-up
    compiles rather than loads)."""
    try:
        from .integrators.generalized_alpha import ga_newton
        return not os.path.exists(ga_newton._cache._cache_file._index_path)
    except Exception:  # numba internals changed: say nothing rather than fail
        return False


def _tiny_scene(planar: str):
    from .scene import (Discretisation, DynamicsSettings, End, Environment, Scene, Seabed,
                        Section, StaticsSettings)
    # the slack jumper of models/jumper_170m.toml, coarse
    env = Environment(water_depth=100.0, seabed=Seabed(friction_axial=0.3,
                                                        friction_lateral=0.3))
    sec = Section(length=170.0, EA=5.0e8, EI=1.208e5, GJ=9.3e4, mass_per_length=165.0,
                  outer_diameter=0.396)
    return Scene(name="warm-up", environment=env, sections=(sec,),
                 top=End(type="pinned", position=(0.0, 0.0, -5.0)),
                 bottom=End(type="pinned", position=(-100.0, 0.0, -55.0)),
                 discretisation=Discretisation(bodies=10, planar=planar),
                 statics=StaticsSettings(), dynamics=DynamicsSettings(time_step=0.1))


def _exercise(dynamics: bool) -> None:
    from .motion import regular_heave
    from .simulation import simulate
    from .statics import solve_statics

    motion = regular_heave(amplitude=1.0, period=10.0, ramp=2.0, duration=2.0, dt=0.1,
                           position=(0.0, 0.0, -5.0))
    for planar in ("on", "off"):
        scene = _tiny_scene(planar)
        st = solve_statics(scene)
        if dynamics:
            res = simulate(scene, motion, 0.3, statics=st)
            assert np.all(np.isfinite(res.tension))


def ensure_compiled(quiet: bool = False, dynamics: bool = True) -> float:
    """Compile (first use on this machine) or load (later) the kernels, once per process;
    returns the seconds it took (0 when already done in this process). ``dynamics=False``
    (the statics): only the kernels of the statics, so that a statics call does not load
    the time step's (the larger part: ~1 s of a command-line call). The first call of a
    process also checks the cache against the sources (:func:`drop_stale_cache`)."""
    want = ("statics", "dynamics") if dynamics else ("statics",)
    todo = [w for w in want if w not in _state["done"]]
    if not todo:
        return 0.0
    first = not _state["done"]
    # marked before the exercise: the exercise itself calls the solvers that call this
    _state["done"].update(todo)
    dropped = drop_stale_cache() if first else False
    cold = dropped or _cache_is_cold()
    if cold and not quiet:
        print("pipeline_fmu: compiling the numba kernels (first use on this machine, a few "
              "minutes; `make` does this once at set-up) ...", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    _exercise("dynamics" in todo)
    _write_stamp()
    seconds = time.perf_counter() - t0
    _state["seconds"] += seconds
    if cold and not quiet:
        print(f"pipeline_fmu: kernels compiled in {seconds:.0f} s; later runs "
              "load them from numba's cache", file=sys.stderr, flush=True)
    return seconds


def main() -> int:
    t0 = time.process_time()
    seconds = ensure_compiled()
    print(f"pipeline_fmu: numba kernels ready ({seconds:.1f} s wall, "
          f"{time.process_time() - t0:.1f} s CPU)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
