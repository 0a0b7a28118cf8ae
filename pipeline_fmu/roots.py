"""A bracketed scalar root finder: Brent's method (Brent 1973, "Algorithms for
minimization without derivatives", ch. 4), in the form of scipy's ``brentq`` (its C
``brentq.c``): the same steps, tests and tolerances, so the same iterates.

Why not scipy.optimize.brentq itself: importing scipy.optimize costs ~0.8 s of CPU (and
several seconds of wall time on a busy machine) at every command-line call, for two root
finds of the catenary and the body grading that take microseconds.
tests/test_roots.py checks that the roots equal scipy's, bit for bit, on a set of
functions.
"""
from __future__ import annotations

import math
from collections.abc import Callable

_EPS = 2.220446049250313e-16


def brentq(f: Callable[[float], float], a: float, b: float, xtol: float = 2e-12,
           rtol: float = 4 * _EPS, maxiter: int = 100) -> float:
    """A root of f in [a, b] (f(a) and f(b) of opposite signs, or one of them zero), to
    within xtol + rtol |x| (as scipy.optimize.brentq). Raises ValueError if f(a) and f(b)
    have the same sign, RuntimeError if maxiter iterations do not converge."""
    if xtol <= 0.0:
        raise ValueError(f"xtol must be > 0, got {xtol}")
    if rtol < 4 * _EPS:
        raise ValueError(f"rtol must be >= {4 * _EPS}, got {rtol}")
    xpre, xcur = float(a), float(b)
    fpre, fcur = float(f(xpre)), float(f(xcur))
    if fpre * fcur > 0.0:
        raise ValueError("f(a) and f(b) must have different signs")
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    xblk = fblk = spre = scur = 0.0
    for _ in range(maxiter):
        if fpre != 0.0 and fcur != 0.0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # interpolate (secant)
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # extrapolate (inverse quadratic)
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):  # good short step
                spre, scur = scur, stry
            else:  # bisect
                spre = scur = sbis
        else:  # bisect
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0.0 else -delta
        fcur = float(f(xcur))
    raise RuntimeError(f"brentq: no convergence in {maxiter} iterations")
