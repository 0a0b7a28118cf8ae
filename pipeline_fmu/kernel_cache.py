"""Numba's on-disk cache of the package's kernels, and the bookkeeping of compiling them
once per process outside every timed region (below the solvers: :mod:`.statics` and
:mod:`.simulation` call :func:`begin` / :func:`end` around their own warm-up on a tiny
scene; :mod:`.warmup` runs both, the Makefile's install step runs it).

numba compiles a kernel the first time it is called and keeps the machine code in its
on-disk cache (``__pycache__`` next to the sources); later processes load it in
milliseconds. numba checks a cached kernel against its own source file only, not against
the kernels it calls in other files: after an edit of loads.py the cached compiled step
would still run the old loads. So the cache is keyed here by a digest of every source file
of the package that defines kernels (``__pycache__/numba-sources.sha256``); when the
sources change, numba's cache files of the package are deleted before the kernels are
compiled again. A cache without that stamp (a copy of the package with its cache, as in
an FMU) is taken as it is. Only the files that define numba kernels count: editing any
other file recompiles nothing.
"""
from __future__ import annotations

import hashlib
import os
import re
import sys
import time
from pathlib import Path

_state = {"done": set(), "cold": set(), "seconds": 0.0, "checked": False, "announced": False}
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


def write_stamp() -> None:
    digest = _state.get("digest")
    if digest is None or (STAMP.exists() and STAMP.read_text().strip() == digest):
        return
    try:
        STAMP.parent.mkdir(exist_ok=True)
        STAMP.write_text(digest + "\n")
    except OSError:
        pass


def cache_is_cold(probe) -> bool:
    """True if the kernel ``probe`` (a numba dispatcher) has no entry in numba's cache yet
    (then the warm-up compiles rather than loads)."""
    try:
        return not os.path.exists(probe._cache._cache_file._index_path)
    except Exception:  # numba internals changed: say nothing rather than fail
        return False


def begin(scope: str, probe, quiet: bool = False) -> float | None:
    """Start the warm-up of ``scope`` ("statics", "dynamics") in this process: None if it
    was done (or is running: the warm-up calls the solvers that call this), else the clock
    (time.perf_counter) to hand to :func:`end`. The first call of a process checks the
    cache against the sources (:func:`drop_stale_cache`); a cold cache (``probe`` not in it)
    is announced on stderr once."""
    if scope in _state["done"]:
        return None
    _state["done"].add(scope)
    dropped = False
    if not _state["checked"]:
        _state["checked"] = True
        dropped = drop_stale_cache()
    if (dropped or cache_is_cold(probe)) and not quiet:
        _state["cold"].add(scope)
    if _state["cold"] and not _state["announced"]:
        _state["announced"] = True
        print("pipeline_fmu: compiling the numba kernels (first use on this machine, a few "
              "minutes; `make` does this once at set-up) ...", file=sys.stderr, flush=True)
    return time.perf_counter()


def end(scope: str, t0: float) -> float:
    """Finish the warm-up started by :func:`begin`; returns its seconds."""
    write_stamp()
    seconds = time.perf_counter() - t0
    _state["seconds"] += seconds
    if scope in _state["cold"]:
        print(f"pipeline_fmu: {scope} kernels compiled in {seconds:.0f} s; later runs load "
              "them from numba's cache", file=sys.stderr, flush=True)
    return seconds


def seconds() -> float:
    """Seconds this process spent compiling or loading kernels in warm-ups so far."""
    return _state["seconds"]


def tiny_scene(planar: str):
    """The warm-up's scene: the slack jumper of models/jumper_170m.toml, coarse (10
    bodies), planar ("on") or 3-D ("off")."""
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


def tiny_motion():
    """The warm-up's top motion: 1 m / 10 s heave at the tiny scene's top."""
    from .motion import regular_heave

    return regular_heave(amplitude=1.0, period=10.0, ramp=2.0, duration=2.0, dt=0.1,
                         position=(0.0, 0.0, -5.0))
