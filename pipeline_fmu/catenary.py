"""Catenary lines: the start configuration for the static solver and a reference for tests.

Frame and units
---------------
Global frame, SI units: z up, z = 0 at mean water level, the seabed is the plane
z = ``seabed_z`` (= -water_depth). A line of *unstretched* length ``L`` [m] hangs from
its TOP end (node 0, arc length s = 0) to its BOTTOM end (s = L). ``s`` is always the
unstretched arc length measured from the top. The line carries its submerged weight
``w`` [N per unstretched m], acting in -z, and has axial stiffness ``EA`` [N]
(``np.inf`` = inextensible). Bending stiffness, current and seabed friction are ignored.

The catenary lies in the vertical plane through the two ends. Inside that plane the
horizontal unit vector ``e_h`` points from the top towards the bottom end (``+x`` when
the ends are vertically aligned). Two constants describe the suspended part:

* ``H`` [N] >= 0, horizontal tension, constant along the line (the line pulls the top
  end towards ``+e_h``);
* ``V_top`` [N], vertical force the line exerts on the top end, positive DOWNWARDS.
  The vertical force at s is ``V(s) = V_top - w s``; the line heads downwards where
  ``V(s) > 0`` and its lowest point (vertex) is where ``V(s) = 0``.

Elastic catenary (Irvine, *Cable Structures*; MoorPy's ``catenary``), T = sqrt(H^2+V^2):

    du/ds = H/T (1 + T/EA),        dz/ds = -V/T (1 + T/EA),

    u(s) = H/w [asinh(V_top/H) - asinh(V(s)/H)] + H s/EA,
    z(s) - z_top = -(T_top - T(s))/w - (V_top s - w s^2/2)/EA.

With the lower part of the line on a flat seabed (bottom end on the seabed) the
suspended part ends with a horizontal tangent at the touchdown point (V = 0, so
``V_top = w * touchdown``) and the rest lies straight on the seabed towards the anchor
with tension H (no friction) and stretch H/EA.

Public API: :func:`ideal_catenary_profile`, :func:`solve_catenary`,
:class:`CatenaryLine`, :class:`CatenaryState`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["ideal_catenary_profile", "CatenaryState", "CatenaryLine", "solve_catenary", "SEABED_TOL"]

SEABED_TOL = 1.0e-6  # m: an end within this height of the seabed is "on the seabed"
_VERTICAL_TOL = 1.0e-12  # horizontal span / L below which the line is treated as vertical
_DECADE = math.log(10.0)
_MAX_DECADES = 80  # bracket expansion limit for the horizontal tension (log10 steps)


# ----------------------------------------------------------------------------- ideal profile
def ideal_catenary_profile(
    x: np.ndarray | float, T0: float, w: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inextensible catenary measured from its vertex (seed paper eq. 33-35).

    Parameters
    ----------
    x : horizontal distance from the lowest point (vertex) [m], signed.
    T0 : horizontal tension (tension at the vertex) [N], > 0.
    w : weight per unit length [N/m], > 0.

    Returns
    -------
    y : height above the vertex [m], ``(T0/w)(cosh(w x/T0) - 1)``.
    slope : ``tan(theta) = dy/dx = sinh(w x/T0)`` [-].
    T_vertical : vertical tension component ``T0 sinh(w x/T0)`` [N] (signed like x).
    """
    if not (math.isfinite(T0) and T0 > 0.0):
        raise ValueError(f"ideal_catenary_profile: T0 must be finite and > 0 N, got {T0!r}")
    if not (math.isfinite(w) and w > 0.0):
        raise ValueError(f"ideal_catenary_profile: w must be finite and > 0 N/m, got {w!r}")
    xi = np.asarray(x, dtype=float) * (w / T0)
    y = (T0 / w) * 2.0 * np.sinh(0.5 * xi) ** 2  # = (T0/w)(cosh xi - 1) without cancellation
    slope = np.sinh(xi)
    return y, slope, T0 * slope


# ----------------------------------------------------------------------------- profile maths
def _asinh_diff(a: float, b: np.ndarray, a_minus_b: np.ndarray) -> np.ndarray:
    """asinh(a) - asinh(b), given a - b exactly, without cancellation when a and b are
    large and close (taut lines)."""
    b = np.asarray(b, dtype=float)
    d = np.asarray(a_minus_b, dtype=float)
    flip = (a < 0.0) & (b < 0.0)  # asinh(a) - asinh(b) = asinh(-b) - asinh(-a)
    p = np.where(flip, -b, a)
    q = np.where(flip, -a, b)
    same = (p > 0.0) & (q > 0.0)
    m = np.where(same, np.maximum(p, q), 1.0)
    # sinh(A - B) = a sqrt(1 + b^2) - b sqrt(1 + a^2) = (a^2 - b^2) / (a sqrt(1+b^2) + b sqrt(1+a^2))
    num = d * ((p + q) / m)
    den = np.where(same, (p / m) * np.hypot(1.0, q) + (q / m) * np.hypot(1.0, p), 1.0)
    return np.where(same, np.arcsinh(num / den), np.arcsinh(a) - np.arcsinh(b))


def _suspended(
    s: np.ndarray | float, H: float, V_top: float, w: float, c: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Elastic catenary from the top: (u, z - z_top, T, V) at unstretched arc length s.

    u is the horizontal distance along e_h [m]; c = 1/EA [1/N]. Valid for H >= 0.
    """
    s = np.asarray(s, dtype=float)
    V = V_top - w * s
    T = np.hypot(H, V)
    T_top = math.hypot(H, V_top)
    if H > 0.0:
        u = (H / w) * _asinh_diff(V_top / H, V / H, (w / H) * s) + H * c * s
    else:
        u = np.zeros_like(s)
    # (T_top - T)/w = s (2 V_top - w s) / (T_top + T): no cancellation for taut lines
    den = T_top + T
    k = s * (2.0 * V_top - w * s)
    dz = -(np.divide(k, den, out=np.zeros_like(k), where=den > 0.0) + 0.5 * c * k)
    return u, dz, T, V


def _end(L: float, H: float, V_top: float, w: float, c: float) -> tuple[float, float]:
    """(u, z - z_top) at s = L."""
    u, dz, _, _ = _suspended(L, H, V_top, w, c)
    return float(u), float(dz)


# ----------------------------------------------------------------------------- root finding
def _root(f, lo: float, hi: float, xtol: float) -> float:
    from scipy.optimize import brentq  # here: the import costs a command-line call ~0.8 s

    return brentq(f, lo, hi, xtol=xtol, rtol=4.0 * np.finfo(float).eps, maxiter=500)


def _solve_V_top(H: float, L: float, Z: float, w: float, c: float) -> float:
    """V_top such that the end at s = L is at height Z relative to the top.

    z(L) decreases strictly with V_top, from +L (+inf if elastic) to -L (-inf)."""
    def f(V: float) -> float:
        return _end(L, H, V, w, c)[1] - Z

    scale = w * L + H
    lo = hi = 0.5 * w * L  # vertex at mid-length
    step = scale
    if f(lo) > 0.0:
        for _ in range(2000):
            hi = lo + step
            if f(hi) <= 0.0:
                break
            lo, step = hi, 2.0 * step
        else:  # pragma: no cover - only for |Z| >= L inextensible, rejected before
            raise RuntimeError("solve_catenary: no bracket for the vertical force")
    else:
        for _ in range(2000):
            lo = hi - step
            if f(lo) >= 0.0:
                break
            hi, step = lo, 2.0 * step
        else:  # pragma: no cover
            raise RuntimeError("solve_catenary: no bracket for the vertical force")
    return _root(f, lo, hi, xtol=1e-15 * scale)


def _solve_suspended(L: float, X: float, Z: float, w: float, c: float) -> tuple[float, float]:
    """Fully suspended line, horizontal span X > 0, height Z of the bottom above the top.

    Outer brentq on log(H) for the span (increasing in H), inner brentq for V_top."""
    def g(t: float) -> float:
        H = math.exp(t)
        return _end(L, H, _solve_V_top(H, L, Z, w, c), w, c)[0] - X

    t0 = math.log(w * L)
    lo = hi = t0
    g0 = g(t0)
    if g0 < 0.0:
        for _ in range(_MAX_DECADES):
            hi = lo + _DECADE
            if g(hi) >= 0.0:
                break
            lo = hi
        else:
            raise ValueError(
                f"solve_catenary: the ends cannot be reached: no finite tension spans "
                f"{X:.6g} m horizontally with a {L:.6g} m line"
            )
    elif g0 > 0.0:
        for _ in range(_MAX_DECADES):
            lo = hi - _DECADE
            if g(lo) <= 0.0:
                break
            hi = lo
        else:  # pragma: no cover - span below the vertical tolerance
            raise RuntimeError("solve_catenary: no bracket for the horizontal tension")
    t = t0 if g0 == 0.0 else _root(g, lo, hi, xtol=1e-15)
    H = math.exp(t)
    return H, _solve_V_top(H, L, Z, w, c)


def _suspended_length(H: float, h: float, w: float, c: float) -> float:
    """Unstretched length of a suspended part with horizontal tangent at its lower end,
    for horizontal tension H and a drop h > 0 (inverse of the vertical equation)."""
    if H == 0.0:  # hanging vertically: Ls + w Ls^2/(2 EA) = h
        return 2.0 * h / (1.0 + math.sqrt(1.0 + 2.0 * w * h * c))

    def q(Ls: float) -> float:
        wl = w * Ls
        return wl * Ls / (math.hypot(H, wl) + H) + 0.5 * c * wl * Ls - h

    hi = math.sqrt(h * h + 2.0 * h * H / w)  # inextensible value, an upper bound
    while q(hi) < 0.0:  # rounding only
        hi *= 1.0 + 1e-12
    return _root(q, 0.0, hi, xtol=1e-15 * hi)


def _solve_touchdown(L: float, X: float, h: float, w: float, c: float) -> tuple[float, float]:
    """Line whose lower part lies on the seabed: returns (H, touchdown arc length Ls).

    H = 0 (and Ls = the vertical hanging length) when the line is so slack that even
    hanging vertically its grounded part is longer than the horizontal span."""
    Ls0 = _suspended_length(0.0, h, w, c)
    if Ls0 >= L:  # rounding at the switch (V_bottom ~ 0 of a vertical line): no grounded part
        return 0.0, L

    def F(t: float) -> float:
        H = math.exp(t)
        Ls = min(_suspended_length(H, h, w, c), L)
        return (H / w) * math.asinh(w * Ls / H) + H * c * Ls + (L - Ls) * (1.0 + H * c) - X

    if L - Ls0 - X >= 0.0:
        return 0.0, Ls0
    # largest H with Ls <= L: sqrt(H^2 + w^2 L^2) - H = k
    k = w * (h - 0.5 * w * L * L * c)
    t_max = math.log((w * L - k) * (w * L + k) / (2.0 * k)) if k > 0.0 else math.inf
    hi = t_max if math.isfinite(t_max) else math.log(w * L)
    if not math.isfinite(t_max):
        for _ in range(_MAX_DECADES):
            if F(hi) >= 0.0:
                break
            hi += _DECADE
    if F(hi) < 0.0:  # boundary case: touchdown exactly at the bottom end
        H = math.exp(hi)
        return H, min(_suspended_length(H, h, w, c), L)
    lo = hi
    for _ in range(_MAX_DECADES):
        lo -= _DECADE
        if F(lo) < 0.0:
            break
    else:  # the tension that spans X is negligibly small: slack
        return 0.0, Ls0
    H = math.exp(_root(F, lo, hi, xtol=1e-15))
    return H, min(_suspended_length(H, h, w, c), L)


# ----------------------------------------------------------------------------- results
@dataclass(frozen=True)
class CatenaryState:
    """A catenary sampled at unstretched arc lengths ``s`` [m] (from the top).

    positions : (n, 3) global positions [m].
    tangents : (n, 3) unit tangents, pointing towards increasing s (top -> bottom).
    tension : (n,) effective tension magnitude [N].
    """

    s: np.ndarray
    positions: np.ndarray
    tangents: np.ndarray
    tension: np.ndarray


@dataclass(frozen=True)
class CatenaryLine:
    """A solved catenary (see the module docstring for frame and sign conventions).

    top, bottom : (3,) global end positions [m] (s = 0 and s = L).
    length : unstretched length L [m].
    w : submerged weight per unstretched length [N/m], > 0.
    EA : axial stiffness [N] (np.inf = inextensible).
    H : horizontal tension [N], >= 0 (0 for a vertical or slack line).
    V_top : vertical force of the line on the top end [N], positive downwards.
    touchdown : unstretched arc length [m] from the top to the touchdown point, or None
        when the line is fully suspended. Beyond it the line lies straight on the seabed.
    seabed_z : seabed height [m] (None = no seabed).

    Degenerate cases: a vertical line (horizontal span <= 1e-12 L) has H = 0; if it is
    longer than needed to reach the bottom end it either folds back (no seabed: the
    tension vanishes at the fold) or, with the bottom on the seabed, its excess lies on
    the seabed from the touchdown point along ``e_h`` (+x for aligned ends). The same
    "slack" layout (H = 0, vertical drop, excess straight along e_h) is used whenever the
    grounded part would be longer than the horizontal span; then ``is_slack`` is True and
    the point at s = L lies beyond ``bottom`` along e_h.
    """

    top: np.ndarray
    bottom: np.ndarray
    length: float
    w: float
    EA: float
    H: float
    V_top: float
    touchdown: float | None
    seabed_z: float | None

    # -- geometry -----------------------------------------------------------------------
    @property
    def e_h(self) -> np.ndarray:
        """Horizontal unit vector (3,) from the top towards the bottom end (+x if aligned)."""
        d = np.array([self.bottom[0] - self.top[0], self.bottom[1] - self.top[1], 0.0])
        n = math.hypot(d[0], d[1])
        return d / n if n > 0.0 else np.array([1.0, 0.0, 0.0])

    @property
    def _c(self) -> float:
        return 0.0 if math.isinf(self.EA) else 1.0 / self.EA

    def evaluate(self, s: np.ndarray | float) -> CatenaryState:
        """Positions, unit tangents and effective tension at unstretched arc lengths s [m]
        from the top, 0 <= s <= L."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        L = self.length
        if s.ndim != 1 or not np.all(np.isfinite(s)):
            raise ValueError("CatenaryLine.evaluate: s must be a finite 1-D array of arc lengths")
        tol = 1e-12 * L
        if np.any(s < -tol) or np.any(s > L + tol):
            raise ValueError(f"CatenaryLine.evaluate: s must lie in [0, L] = [0, {L:.6g}] m")
        s = np.clip(s, 0.0, L)
        H, c, e_h = self.H, self._c, self.e_h
        ls = L if self.touchdown is None else self.touchdown
        ss = np.minimum(s, ls)
        u, dz, T, V = _suspended(ss, H, self.V_top, self.w, c)
        tang = np.empty((s.size, 3))
        tang[:, :2] = (H * e_h[:2])[None, :]
        tang[:, 2] = -V
        ok = T > 0.0
        tang[ok] /= T[ok, None]
        tang[~ok] = (0.0, 0.0, -1.0)  # fold point of a vertical slack line (T = 0)
        tension = T.copy()
        z = self.top[2] + dz
        if self.touchdown is not None:  # grounded part, straight on the seabed
            g = s > ls
            u = u + (s - ss) * (1.0 + H * c)
            z = np.where(g, self.bottom[2], z)
            tang[g] = e_h
            tension[g] = H
        pos = self.top[None, :] + u[:, None] * e_h[None, :]
        pos[:, 2] = z
        return CatenaryState(s=s, positions=pos, tangents=tang, tension=tension)

    # -- end forces ---------------------------------------------------------------------
    @property
    def V_bottom(self) -> float:
        """Vertical force of the suspended line at its lower end [N], positive downwards
        (0 with touchdown; < 0 means the line arrives at the bottom end from below)."""
        return 0.0 if self.touchdown is not None else self.V_top - self.w * self.length

    @property
    def top_tension(self) -> float:
        """Effective tension at the top end [N]."""
        return math.hypot(self.H, self.V_top)

    @property
    def top_angle(self) -> float:
        """Angle [rad] between the line at the top and the downward vertical,
        atan2(H, V_top), in [0, pi] (pi/2 = horizontal, > pi/2 = line rises from the top)."""
        return math.atan2(self.H, self.V_top)

    @property
    def bottom_tension(self) -> float:
        """Effective tension at the bottom end [N] (= H with touchdown, no friction)."""
        return math.hypot(self.H, self.V_bottom)

    @property
    def is_slack(self) -> bool:
        """True for the degenerate H = 0 layout with excess line on the seabed (the point
        at s = L then lies beyond ``bottom`` along e_h)."""
        return self.touchdown is not None and self.H == 0.0 and (
            self.length - self.touchdown
            > math.hypot(*(self.bottom[:2] - self.top[:2])) + SEABED_TOL
        )


# ----------------------------------------------------------------------------- solver
def _point(name: str, p) -> np.ndarray:
    a = np.array(p, dtype=float).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"solve_catenary: {name} must be 3 finite coordinates [m], got {p!r}")
    return a


def solve_catenary(
    top, bottom, length: float, w: float, EA: float = np.inf, seabed_z: float | None = None
) -> CatenaryLine:
    """Static catenary of a line hanging from ``top`` to ``bottom`` (global, z up) [m].

    length : unstretched length L [m] > 0; w : submerged weight [N/m] > 0;
    EA : axial stiffness [N] > 0 (np.inf = inextensible); seabed_z : seabed height [m]
    or None. Handles a fully suspended line (either end may be the higher one), a line
    whose lower part rests on the seabed (bottom end on the seabed within 1e-6 m and a
    suspended solution that would dip below it, V_bottom < 0), vertical lines (H = 0)
    and the taut limit.

    Raises ValueError for non-finite or non-positive inputs, ends an inextensible line
    cannot reach (distance >= L), ends below the seabed, and configurations that would
    need seabed contact other than a touchdown towards the bottom end.
    """
    top = _point("top", top)
    bottom = _point("bottom", bottom)
    L, w, EA = float(length), float(w), float(EA)
    if not (math.isfinite(L) and L > 0.0):
        raise ValueError(f"solve_catenary: length must be finite and > 0 m, got {length!r}")
    if not (math.isfinite(w) and w > 0.0):
        raise ValueError(f"solve_catenary: w (submerged weight) must be finite and > 0 N/m, got {w!r}")
    if math.isnan(EA) or EA <= 0.0:
        raise ValueError(f"solve_catenary: EA must be > 0 N (np.inf = inextensible), got {EA!r}")
    if seabed_z is not None:
        seabed_z = float(seabed_z)
        if not math.isfinite(seabed_z):
            raise ValueError(f"solve_catenary: seabed_z must be finite or None, got {seabed_z!r}")
        for name, p in (("top", top), ("bottom", bottom)):
            if p[2] < seabed_z - SEABED_TOL:
                raise ValueError(
                    f"solve_catenary: {name} end z = {p[2]:.6g} m is below the seabed z = {seabed_z:.6g} m"
                )
    c = 0.0 if math.isinf(EA) else 1.0 / EA
    X = math.hypot(bottom[0] - top[0], bottom[1] - top[1])
    Z = bottom[2] - top[2]
    D = math.hypot(X, Z)
    if c == 0.0 and D >= L:
        raise ValueError(
            f"solve_catenary: the ends are {D:.9g} m apart but the inextensible line is only "
            f"{L:.9g} m long; no finite tension can reach (give a longer line or a finite EA)"
        )

    if X <= _VERTICAL_TOL * L:
        H, V_top = 0.0, _solve_V_top(0.0, L, Z, w, c)
    else:
        H, V_top = _solve_suspended(L, X, Z, w, c)
    touchdown = None

    if seabed_z is not None:
        on_seabed = abs(bottom[2] - seabed_z) <= SEABED_TOL
        if on_seabed and V_top - w * L < 0.0:
            h = top[2] - bottom[2]
            if h <= SEABED_TOL:
                raise ValueError(
                    "solve_catenary: both ends are on the seabed; the line would lie on it "
                    "(not a catenary, use a straight start)"
                )
            H, touchdown = _solve_touchdown(L, X, h, w, c)
            V_top = w * touchdown
        else:
            s_v = V_top / w  # vertex (lowest point) of the suspended line
            if 0.0 < s_v < L:
                z_min = top[2] + float(_suspended(s_v, H, V_top, w, c)[1])
                if z_min < seabed_z - SEABED_TOL:
                    raise ValueError(
                        f"solve_catenary: the line would sag to z = {z_min:.6g} m, below the "
                        f"seabed z = {seabed_z:.6g} m, while its bottom end is above the seabed; "
                        "only a touchdown towards a bottom end resting on the seabed is supported"
                    )

    return CatenaryLine(
        top=top, bottom=bottom, length=L, w=w, EA=EA, H=H, V_top=V_top,
        touchdown=touchdown, seabed_z=seabed_z,
    )
