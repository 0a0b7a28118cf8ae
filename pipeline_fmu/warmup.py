"""Compile (or load) every numba kernel of the statics and the time step once, outside
every timed region: the Makefile's install step runs :func:`main`, so that the first real
call does not wait. Each solver warms itself up on first use as well
(:func:`pipeline_fmu.statics.compile_statics`, :func:`pipeline_fmu.simulation.compile_dynamics`;
the bookkeeping and numba's cache key are in :mod:`pipeline_fmu.kernel_cache`), so solve
times and wall times never include compilation; a statics call loads only the statics'
kernels.
"""
from __future__ import annotations

import sys
import time

from .kernel_cache import seconds
from .simulation import compile_dynamics
from .statics import compile_statics


def ensure_compiled(quiet: bool = False) -> float:
    """Compile (first use on this machine) or load (later) the kernels of the statics and
    of the time step, once per process; returns the seconds it took (0 when already done
    in this process)."""
    before = seconds()
    compile_statics(quiet)
    compile_dynamics(quiet)
    return seconds() - before


def main() -> int:
    t0 = time.process_time()
    w0 = time.perf_counter()
    ensure_compiled()
    print(f"pipeline_fmu: numba kernels ready ({time.perf_counter() - w0:.1f} s wall, "
          f"{time.process_time() - t0:.1f} s CPU)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
