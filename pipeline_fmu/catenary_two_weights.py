"""The elastic catenary of a line whose upper part hangs in air: two weights per length,
the dry weight above the water surface and the submerged weight below it.

The static start for lines hung off above the water (a riser hung off on deck, a J-lay
tower, a hose through the splash zone), and a reference for tests.

Frame and conventions are those of :mod:`pipeline_fmu.catenary`: global frame, z up, SI;
``s`` is the unstretched arc length from the TOP end (s = 0) to the BOTTOM end (s = L);
the line lies in the vertical plane through its ends, ``e_h`` the horizontal unit vector
from the top towards the bottom end; ``H`` [N] the constant horizontal tension and
``V(s)`` [N] the vertical force of the line below s on the part above it, positive
DOWNWARDS (the line heads down where V > 0). The water surface is the plane
z = ``z_surface`` (calm water); the top end is above it, the bottom end below.

Weights per unstretched length: ``w_dry`` [N/m] = m g above the surface (the pipe with its
contents in air) and ``w_sub`` [N/m] = (m - rho A) g below it (may be negative: a buoyant
hose). The arc length of the crossing, ``dry_length`` = s_w, is part of the solution.

Each part is an elastic catenary (Irvine, *Cable Structures*) with its own weight w, from
its upper end with vertical force V0 (c = 1/EA, T = sqrt(H^2 + V^2), V(s) = V0 - w s):

    u(s) = H/w [asinh(V0/H) - asinh(V(s)/H)] + c H s,
    z(s) - z0 = -(T0 - T(s))/w - c (V0 s - w s^2/2),

evaluated in forms that stay exact for w -> 0 and either sign of w (:func:`segment`). At
the crossing x, z, H and V are continuous (the effective tension equals the true tension
there: the pressure is zero at the surface). Along each part dT/dz = w / (1 + c T), so the
top tension exceeds the tension at the waterline by the dry weight of the height in air,
w_dry (z_top - z_surface), to O(c T).

Two layouts, as in :func:`pipeline_fmu.catenary.solve_catenary`:

* with touchdown (bottom end on the seabed z = ``seabed_z``, the suspended line would
  dip below it): the submerged part ends with a horizontal tangent at the touchdown point
  (V = 0) and the rest lies straight on the seabed (tension H, stretch H/EA, no friction).
  One unknown, H, found by brentq on the horizontal span; for a given H the submerged
  suspended length follows from the water depth and the dry length from the height in
  air, each a monotone scalar root;
* fully suspended: unknowns H and V_top, solved with scipy.optimize.root on the bottom
  end's position, the crossing found on the dry part.

:meth:`TwoWeightCatenary.evaluate` returns a :class:`pipeline_fmu.catenary.CatenaryState`,
so the start (:mod:`pipeline_fmu.start`, which places nodes on ``cat.evaluate``) can take
either catenary.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, root

from .catenary import SEABED_TOL, CatenaryState, solve_catenary

__all__ = ["TwoWeightCatenary", "solve_two_weight_catenary", "segment"]


def _asinhc(x: np.ndarray) -> np.ndarray:
    """asinh(x) / x (1 at x = 0)."""
    x = np.asarray(x, dtype=float)
    small = np.abs(x) < 1e-4
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(small, 1.0 - x * x / 6.0, np.arcsinh(x) / np.where(small, 1.0, x))
    return out


def segment(s, H: float, V0: float, w: float, c: float):
    """One elastic catenary part from its upper end: horizontal distance u(s) [m] along
    e_h, height change dz(s) [m], tension T(s) [N] and vertical force V(s) [N, positive
    down] at arc lengths s >= 0 [m] from that end, for horizontal tension H > 0 [N],
    vertical force V0 at the end [N], weight w [N/m] (any sign, 0 allowed) and c = 1/EA.
    Free of cancellation: (T0 - T)/w = s (a + b) / (sqrt(1+a^2) + sqrt(1+b^2)) and, for a,
    b of one sign, asinh a - asinh b = asinh((a - b)(a + b)/(a sqrt(1+b^2) + b sqrt(1+a^2)))
    with a = V0/H, b = V(s)/H, a - b = w s/H."""
    s = np.asarray(s, dtype=float)
    a = V0 / H
    V = V0 - w * s
    b = V / H
    ra = math.sqrt(1.0 + a * a)
    rb = np.sqrt(1.0 + b * b)
    T = H * rb
    drop_T = s * (a + b) / (ra + rb)  # (T0 - T)/w
    same = a * b > 0.0
    den = a * rb + b * ra
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where(same, (a + b) / np.where(same, den, 1.0), 0.0)
        delta = w * s / H
        u_same = s * r * _asinhc(delta * r)
        if w != 0.0:
            u_other = (H / w) * (math.asinh(a) - np.arcsinh(b))
        else:
            u_other = s / ra
    u = np.where(same, u_same, u_other)
    if w == 0.0 and a == 0.0:
        u = s.copy()
    u = u + c * H * s
    dz = -drop_T - c * (V0 * s - 0.5 * w * s * s)
    return u, dz, T, V


@dataclass(frozen=True)
class TwoWeightCatenary:
    """A solved two-weight catenary (module docstring for the conventions).

    top, bottom (3,) [m]; length L [m]; w_dry, w_sub [N/m]; EA [N] (inf = inextensible);
    z_surface [m]; H [N] > 0; V_top [N] (positive down); dry_length [m]: arc length from
    the top to the waterline; touchdown [m] arc length from the top to the touchdown
    point, or None (fully suspended); seabed_z [m] or None."""

    top: np.ndarray
    bottom: np.ndarray
    length: float
    w_dry: float
    w_sub: float
    EA: float
    z_surface: float
    H: float
    V_top: float
    dry_length: float
    touchdown: float | None
    seabed_z: float | None

    @property
    def e_h(self) -> np.ndarray:
        d = np.array([self.bottom[0] - self.top[0], self.bottom[1] - self.top[1], 0.0])
        return d / math.hypot(d[0], d[1])

    @property
    def _c(self) -> float:
        return 0.0 if math.isinf(self.EA) else 1.0 / self.EA

    @property
    def V_waterline(self) -> float:
        """Vertical force at the waterline [N, positive down]."""
        return self.V_top - self.w_dry * self.dry_length

    def evaluate(self, s) -> CatenaryState:
        """Positions, unit tangents (towards increasing s) and effective tension at
        unstretched arc lengths s [m] from the top, 0 <= s <= L."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        L = self.length
        if s.ndim != 1 or not np.all(np.isfinite(s)):
            raise ValueError("TwoWeightCatenary.evaluate: s must be a finite 1-D array")
        tol = 1e-12 * L
        if np.any(s < -tol) or np.any(s > L + tol):
            raise ValueError(f"TwoWeightCatenary.evaluate: s must lie in [0, {L:.6g}] m")
        s = np.clip(s, 0.0, L)
        H, c, sw = self.H, self._c, self.dry_length
        end = L if self.touchdown is None else self.touchdown
        u = np.empty_like(s)
        dz = np.empty_like(s)
        T = np.empty_like(s)
        V = np.empty_like(s)
        dry = s <= sw
        ua, za, Ta, Va = segment(s[dry], H, self.V_top, self.w_dry, c)
        u[dry], dz[dry], T[dry], V[dry] = ua, za, Ta, Va
        uw, zw, _, _ = segment(sw, H, self.V_top, self.w_dry, c)
        wet = ~dry
        sb = np.minimum(s[wet], end) - sw
        ub, zb, Tb, Vb = segment(sb, H, self.V_waterline, self.w_sub, c)
        u[wet] = float(uw) + ub
        dz[wet] = float(zw) + zb
        T[wet] = Tb
        V[wet] = Vb
        tang = np.empty((s.size, 3))
        tang[:, :2] = (H * self.e_h[:2])[None, :]
        tang[:, 2] = -V
        tang /= T[:, None]
        z = self.top[2] + dz
        if self.touchdown is not None:
            g = s > end
            u = u + np.where(g, (s - end) * (1.0 + H * c), 0.0)
            z = np.where(g, self.seabed_z, z)
            tang[g] = self.e_h
            T = np.where(g, H, T)
        pos = self.top[None, :] + u[:, None] * self.e_h[None, :]
        pos[:, 2] = z
        return CatenaryState(s=s, positions=pos, tangents=tang, tension=T)

    @property
    def top_tension(self) -> float:
        return math.hypot(self.H, self.V_top)

    @property
    def waterline_tension(self) -> float:
        return math.hypot(self.H, self.V_waterline)


def _check(name: str, value: float, positive: bool = False, allow_inf: bool = False) -> float:
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not allow_inf) or (positive and v <= 0.0):
        raise ValueError(f"solve_two_weight_catenary: {name} must be "
                         f"{'positive' if positive else 'finite'}, got {value!r}")
    return v


def _dry_length(H: float, V_bottom: float, h_air: float, w: float, c: float,
                L: float) -> float:
    """Arc length of the dry part: from the waterline (vertical force V_bottom) up to the
    height h_air above it; the part's top vertical force is V_bottom + w s."""
    if h_air <= 0.0:
        return 0.0

    def f(s):
        return -float(segment(s, H, V_bottom + w * s, w, c)[1]) - h_air

    if f(L) < 0.0:
        return math.inf
    return brentq(f, 0.0, L, xtol=1e-13 * L, rtol=4 * np.finfo(float).eps)


def _grounded_suspension(H: float, depth: float, w: float, c: float, L: float) -> float:
    """Suspended length of the submerged part that ends at the touchdown (V = 0) a
    height ``depth`` below the waterline."""
    def f(s):
        return -float(segment(s, H, w * s, w, c)[1]) - depth

    if f(L) < 0.0:
        return math.inf
    return brentq(f, 0.0, L, xtol=1e-13 * L, rtol=4 * np.finfo(float).eps)


def solve_two_weight_catenary(top, bottom, length: float, w_dry: float, w_sub: float,
                              EA: float = math.inf, z_surface: float = 0.0,
                              seabed_z: float | None = None) -> TwoWeightCatenary:
    """Static two-weight catenary from ``top`` (above the surface) to ``bottom`` (below
    it), unstretched length ``length`` [m], weights w_dry > 0 and w_sub (any sign) [N/m],
    axial stiffness EA [N]. With ``seabed_z`` and the bottom end on the seabed a touchdown
    layout is used when w_sub > 0 and the suspended line would otherwise reach below the
    seabed. Raises ValueError for bad inputs, a vertical span, or ends the line cannot
    reach."""
    top = np.array(top, dtype=float).reshape(3)
    bottom = np.array(bottom, dtype=float).reshape(3)
    L = _check("length", length, positive=True)
    w_dry = _check("w_dry", w_dry, positive=True)
    w_sub = _check("w_sub", w_sub)
    EA = _check("EA", EA, positive=True, allow_inf=True)
    z_surface = _check("z_surface", z_surface)
    c = 0.0 if math.isinf(EA) else 1.0 / EA
    if not top[2] >= z_surface > bottom[2]:
        raise ValueError("solve_two_weight_catenary: the top end must be at or above the "
                         f"surface z = {z_surface:g} m and the bottom end below it (got "
                         f"z_top = {top[2]:g} m, z_bottom = {bottom[2]:g} m); a line "
                         "entirely in one medium is pipeline_fmu.catenary.solve_catenary's")
    X = math.hypot(bottom[0] - top[0], bottom[1] - top[1])
    if X <= 1e-9 * L:
        raise ValueError("solve_two_weight_catenary: the ends are vertically aligned; give "
                         "a horizontal span (a vertical line is a straight drop)")
    h_air = top[2] - z_surface
    grounded = (seabed_z is not None and abs(bottom[2] - seabed_z) <= SEABED_TOL
                and w_sub > 0.0)
    if grounded:
        cat = _solve_touchdown(top, bottom, L, w_dry, w_sub, c, EA, z_surface, seabed_z,
                               X, h_air)
        if cat is not None:
            return cat
    return _solve_suspended(top, bottom, L, w_dry, w_sub, c, EA, z_surface, seabed_z, X,
                            h_air)


def _solve_touchdown(top, bottom, L, w_dry, w_sub, c, EA, z_surface, seabed_z, X, h_air):
    depth = z_surface - seabed_z

    def parts(H):
        sb = _grounded_suspension(H, depth, w_sub, c, L)
        if not math.isfinite(sb):
            return math.inf, math.inf
        sa = _dry_length(H, w_sub * sb, h_air, w_dry, c, L)
        return sa, sb

    def span(H):
        sa, sb = parts(H)
        if not (math.isfinite(sa) and sa + sb <= L):
            return math.inf
        ua = float(segment(sa, H, w_sub * sb + w_dry * sa, w_dry, c)[0])
        ub = float(segment(sb, H, w_sub * sb, w_sub, c)[0])
        return ua + ub + (L - sa - sb) * (1.0 + c * H) - X

    # bracket in log H: small H leaves a long laid part (span short of X), large H lifts
    # the whole line (span = inf marks "no touchdown")
    lo = 1e-9 * w_sub * L
    if span(lo) > 0.0:
        raise ValueError("solve_two_weight_catenary: the line is longer than its vertical "
                         "drop plus the horizontal span: slack on the seabed (no catenary)")
    hi = lo
    for _ in range(200):
        hi *= 2.0
        v = span(hi)
        if v >= 0.0:
            break
    else:
        return None
    if math.isinf(span(hi)):
        # refine the upper end to the lift-off tension, where the laid part vanishes
        a, b = hi / 2.0, hi
        for _ in range(200):
            m = 0.5 * (a + b)
            if math.isinf(span(m)):
                b = m
            else:
                a = m
            if b - a <= 1e-14 * b:
                break
        if span(a) < 0.0:
            return None  # the whole line lifts off before it reaches: fully suspended
        hi = a
    H = brentq(span, lo, hi, xtol=1e-15 * hi, rtol=4 * np.finfo(float).eps, maxiter=500)
    sa, sb = parts(H)
    V_top = w_sub * sb + w_dry * sa
    return TwoWeightCatenary(top=top, bottom=bottom, length=L, w_dry=w_dry, w_sub=w_sub,
                             EA=EA, z_surface=z_surface, H=H, V_top=V_top, dry_length=sa,
                             touchdown=sa + sb, seabed_z=seabed_z)


def _solve_suspended(top, bottom, L, w_dry, w_sub, c, EA, z_surface, seabed_z, X, h_air):
    Z = bottom[2] - top[2]

    def residual(p):
        """Unknowns log H, V_top and the dry length: the dry part ends on the surface, the
        wet part at the bottom end (both scaled by L)."""
        H, V_top, sa = math.exp(p[0]), p[1], p[2]
        ua, za, _, Va = segment(sa, H, V_top, w_dry, c)
        ub, zb, _, _ = segment(L - sa, H, float(Va), w_sub, c)
        return [(float(za) + h_air) / L, (float(ua) + float(ub) - X) / L,
                (float(za) + float(zb) - Z) / L]

    # start: one weight, the length-weighted mean of the two (or the dry one)
    frac = min(max(h_air / (h_air - Z), 0.0), 1.0)
    w_mean = frac * w_dry + (1.0 - frac) * w_sub
    w0 = w_mean if w_mean > 0.05 * w_dry else w_dry
    try:
        ref = solve_catenary(top, bottom, L, w0, EA)
        H0 = max(ref.H, 1e-6 * w_dry * L)
        V0 = ref.V_top + (w_dry - w0) * frac * L
    except ValueError:
        H0, V0 = w_dry * L, w_dry * frac * L
    sol = root(residual, [math.log(H0), V0, frac * L], method="hybr", tol=1e-14)
    res = max(abs(v) for v in residual(sol.x))
    H, V_top, sa = math.exp(sol.x[0]), float(sol.x[1]), float(sol.x[2])
    if not (res <= 1e-10 and 0.0 <= sa <= L):
        raise ValueError(f"solve_two_weight_catenary: no suspended solution found "
                         f"({sol.message}); check the ends and the length")
    # the dry part must stay above the surface until s_a (the first crossing)
    s_chk = np.linspace(0.0, sa, 65)[1:-1]
    if s_chk.size and np.any(segment(s_chk, H, V_top, w_dry, c)[1] < -h_air):
        raise ValueError("solve_two_weight_catenary: the dry part would dip below the "
                         "surface before its end: the line floats along the surface or "
                         "crosses it more than once, which one crossing cannot describe")
    return TwoWeightCatenary(top=top, bottom=bottom, length=L, w_dry=w_dry, w_sub=w_sub,
                             EA=EA, z_surface=z_surface, H=H, V_top=V_top, dry_length=sa,
                             touchdown=None, seabed_z=seabed_z)
