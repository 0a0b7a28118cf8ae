"""Linear (Airy) waves in water of finite or infinite depth.

Frame and units: global frame, z up, z = 0 at mean water level (MWL), seabed at z = -depth;
SI units (m, s, rad). A wave field is a superposition of m long-crested components i with
amplitude a_i [m], angular frequency w_i [rad/s], wavenumber k_i [rad/m] from the
finite-depth dispersion relation  w^2 = g k tanh(k h),  propagation direction b_i [rad]
(measured from +x towards +y) and phase p_i [rad]:

    theta_i = k_i (x cos b_i + y sin b_i) - w_i t + p_i
    eta     = sum_i a_i cos(theta_i)

Particle kinematics of linear theory (potential phi = a g / w cosh(k(z+h))/cosh(kh) sin theta):

    u_h =  a w C(z) cos(theta)      C(z) = cosh(k(z+h)) / sinh(kh)   (along b_i)
    u_z =  a w S(z) sin(theta)      S(z) = sinh(k(z+h)) / sinh(kh)
    a_h =  a w^2 C(z) sin(theta)    (local time derivatives du/dt: the convective
    a_z = -a w^2 S(z) cos(theta)     terms are second order and dropped in linear theory)

C and S are evaluated in an overflow-safe form, with exponents that are never positive for
-h <= z <= 0:

    C(z) = (e^{kz} + e^{-k(z+2h)}) / (1 - e^{-2kh})
    S(z) = e^{kz} (1 - e^{-2k(z+h)}) / (1 - e^{-2kh})

(``expm1`` for the differences), so that deep water (kh large, or depth = inf) gives
C = S = e^{kz} without overflow.

Conventions at the boundaries:

* **Above z = 0** the kinematics are those at z = 0 (constant extrapolation, no Wheeler or
  other stretching). This applies to every point with z > 0, whether or not it is under the
  instantaneous surface eta: deciding which points are wet is the caller's job.
* **Below the seabed** (z < -depth) velocity and acceleration are zero.
* The elevation does not depend on z.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

G = 9.81  # m/s^2

_NEWTON_MAX = 60
_DISPERSION_RTOL = 1e-9  # consistency check of (omega, k) given to WaveField


# ----------------------------------------------------------------------------------------
# Dispersion relation
# ----------------------------------------------------------------------------------------

def _check_depth_g(depth: float, g: float) -> tuple[float, float]:
    depth = float(depth)
    g = float(g)
    if not depth > 0.0:  # also rejects nan
        raise ValueError(f"depth must be positive (or inf for deep water), got {depth!r}")
    if not (g > 0.0 and math.isfinite(g)):
        raise ValueError(f"g must be positive and finite, got {g!r}")
    return depth, g


def wavenumber(omega, depth: float, g: float = G) -> np.ndarray:
    """Wavenumber k [rad/m] of the finite-depth dispersion relation w^2 = g k tanh(k h).

    ``omega`` [rad/s] is a non-negative scalar or array (the result has its shape), ``depth``
    [m] is positive or ``np.inf`` (deep water: k = w^2 / g exactly). The dimensionless
    equation y tanh(y) = x, x = w^2 h / g, y = k h, is solved by Newton's method from Guo's
    (2002) explicit approximation; the relative residual |w^2 - g k tanh(kh)| / w^2 is at
    rounding level (< 1e-12). w = 0 gives k = 0.
    """
    depth, g = _check_depth_g(depth, g)
    w = np.asarray(omega, dtype=float)
    if not np.all(np.isfinite(w)) or np.any(w < 0.0):
        raise ValueError("omega must be finite and non-negative")
    k_deep = w * w / g
    if math.isinf(depth):
        return k_deep
    x = k_deep * depth  # w^2 h / g
    y = np.zeros_like(x)
    pos = x > 0.0
    xp = x[pos]
    # Guo (2002): kh ~ x (1 - exp(-x^{5/4}))^{-2/5}, within 0.75 %; exact for deep water
    with np.errstate(divide="ignore", invalid="ignore"):
        yp = xp / (-np.expm1(-xp**1.25)) ** 0.4
    small = xp < 1e-8  # shallow water: y tanh y ~ y^2, and Guo's form would underflow
    yp[small] = np.sqrt(xp[small]) * (1.0 + xp[small] / 6.0)
    for _ in range(_NEWTON_MAX):
        th = np.tanh(yp)
        f = yp * th - xp
        df = th + yp * (1.0 - th * th)
        step = f / df
        yp = yp - step
        if np.all(np.abs(step) <= 1e-15 * yp):
            break
    y[pos] = yp
    return y / depth


def dispersion_residual(omega, k, depth: float, g: float = G) -> np.ndarray:
    """Relative residual (w^2 - g k tanh(kh)) / w^2 of the dispersion relation (0 where w = 0)."""
    w = np.asarray(omega, dtype=float)
    k = np.asarray(k, dtype=float)
    tanh = 1.0 if math.isinf(depth) else np.tanh(k * depth)
    w2 = w * w
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(w2 > 0.0, (w2 - g * k * tanh) / np.where(w2 > 0.0, w2, 1.0), k)


# ----------------------------------------------------------------------------------------
# Kinematics kernel
# ----------------------------------------------------------------------------------------

@njit(cache=True, inline="always")
def water_kinematics_at(x, y, z, t, amplitude, omega, k, cos_dir, sin_dir, phase, depth,
                        vel, acc):
    """Velocity and acceleration (3,) at one point (x, y, z) and time t, written into
    ``vel`` and ``acc``: the sum over m components (see the module docstring). ``depth``
    may be inf. Allocation-free: the compiled time step calls it per body."""
    for c in range(3):
        vel[c] = 0.0
        acc[c] = 0.0
    if z < -depth:
        return  # below the seabed
    if z > 0.0:
        z = 0.0  # no stretching: hold the MWL value above z = 0
    uh_x = 0.0
    uh_y = 0.0
    uz = 0.0
    ah_x = 0.0
    ah_y = 0.0
    az = 0.0
    for i in range(amplitude.shape[0]):
        ki = k[i]
        wi = omega[i]
        ai = amplitude[i]
        if ki == 0.0 or wi == 0.0 or ai == 0.0:
            continue
        theta = ki * (x * cos_dir[i] + y * sin_dir[i]) - wi * t + phase[i]
        c = math.cos(theta)
        s = math.sin(theta)
        ekz = math.exp(ki * z)
        den = -math.expm1(-2.0 * ki * depth)  # 1 - e^{-2kh}; 1 for depth = inf
        ch = (ekz + math.exp(-ki * (z + 2.0 * depth))) / den
        sh = -ekz * math.expm1(-2.0 * ki * (z + depth)) / den
        aw = ai * wi
        uh = aw * ch * c
        ah = aw * wi * ch * s
        uh_x += uh * cos_dir[i]
        uh_y += uh * sin_dir[i]
        ah_x += ah * cos_dir[i]
        ah_y += ah * sin_dir[i]
        uz += aw * sh * s
        az -= aw * wi * sh * c
    vel[0] = uh_x
    vel[1] = uh_y
    vel[2] = uz
    acc[0] = ah_x
    acc[1] = ah_y
    acc[2] = az


@njit(cache=True)
def _kinematics_kernel(points, t, amplitude, omega, k, cos_dir, sin_dir, phase, depth):
    """Velocity and acceleration (n, 3) at points (n, 3) and time t
    (:func:`water_kinematics_at` per point)."""
    n = points.shape[0]
    vel = np.zeros((n, 3))
    acc = np.zeros((n, 3))
    for j in range(n):
        water_kinematics_at(points[j, 0], points[j, 1], points[j, 2], t, amplitude, omega, k,
                            cos_dir, sin_dir, phase, depth, vel[j], acc[j])
    return vel, acc


# ----------------------------------------------------------------------------------------
# Wave field
# ----------------------------------------------------------------------------------------

def _component_array(name: str, value, m: int | None) -> np.ndarray:
    a = np.array(value, dtype=float, copy=True, ndmin=1)
    if a.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array of components, got shape {a.shape}")
    if m is not None and a.shape[0] != m:
        raise ValueError(f"{name} has {a.shape[0]} components, expected {m}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def _points(x, columns: tuple[int, ...], what: str) -> np.ndarray:
    p = np.asarray(x, dtype=float)
    if p.ndim == 1:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] not in columns:
        raise ValueError(f"{what}: points must have shape (n, {' or '.join(map(str, columns))}),"
                         f" got {np.shape(x)}")
    return p


@dataclass(frozen=True, eq=False)
class WaveField:
    """A linear wave field: m components (arrays of shape (m,), read-only copies).

    ``amplitude`` a [m], ``omega`` w [rad/s], ``k`` [rad/m] (must satisfy the dispersion
    relation for ``depth`` and ``g``; :meth:`from_components` computes it), ``direction`` b
    [rad, from +x towards +y], ``phase`` p [rad]; ``depth`` h [m] (``inf`` = deep water) and
    ``g`` [m/s^2]. See the module docstring for the formulas and boundary conventions.
    Equality compares all arrays exactly.
    """

    amplitude: np.ndarray
    omega: np.ndarray
    k: np.ndarray
    direction: np.ndarray
    phase: np.ndarray
    depth: float = math.inf
    g: float = G

    def __post_init__(self) -> None:
        depth, g = _check_depth_g(self.depth, self.g)
        amplitude = _component_array("amplitude", self.amplitude, None)
        m = amplitude.shape[0]
        arrays = {"amplitude": amplitude}
        for name in ("omega", "k", "direction", "phase"):
            arrays[name] = _component_array(name, getattr(self, name), m)
        if np.any(arrays["amplitude"] < 0.0):
            raise ValueError("amplitude must not be negative")
        if np.any(arrays["omega"] < 0.0) or np.any(arrays["k"] < 0.0):
            raise ValueError("omega and k must not be negative")
        res = dispersion_residual(arrays["omega"], arrays["k"], depth, g)
        if m and np.max(np.abs(res)) > _DISPERSION_RTOL:
            raise ValueError("k does not satisfy the dispersion relation w^2 = g k tanh(k h) "
                             f"(largest relative residual {np.max(np.abs(res)):.3g}); "
                             "use WaveField.from_components or wavenumber()")
        for name, value in arrays.items():
            object.__setattr__(self, name, value)
        object.__setattr__(self, "depth", depth)
        object.__setattr__(self, "g", g)

    # -- construction -------------------------------------------------------------------
    @classmethod
    def from_components(cls, amplitude, omega, direction=0.0, phase=0.0,
                        depth: float = math.inf, g: float = G) -> WaveField:
        """A field from amplitudes [m] and angular frequencies [rad/s]; k from the dispersion
        relation. ``direction`` [rad] and ``phase`` [rad] broadcast against ``amplitude``."""
        amplitude = np.atleast_1d(np.asarray(amplitude, dtype=float))
        omega = np.broadcast_to(np.asarray(omega, dtype=float), amplitude.shape)
        return cls(amplitude=amplitude, omega=omega, k=wavenumber(omega, depth, g),
                   direction=np.broadcast_to(np.asarray(direction, dtype=float),
                                             amplitude.shape),
                   phase=np.broadcast_to(np.asarray(phase, dtype=float), amplitude.shape),
                   depth=depth, g=g)

    @classmethod
    def none(cls, depth: float = math.inf, g: float = G) -> WaveField:
        """The empty field: no components, zero elevation and kinematics everywhere."""
        empty = np.zeros(0)
        return cls(amplitude=empty, omega=empty, k=empty, direction=empty, phase=empty,
                   depth=depth, g=g)

    # -- properties ---------------------------------------------------------------------
    @property
    def n_components(self) -> int:
        return int(self.amplitude.shape[0])

    def __len__(self) -> int:
        return self.n_components

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, WaveField):
            return NotImplemented
        return (self.depth == other.depth and self.g == other.g
                and all(np.array_equal(getattr(self, n), getattr(other, n))
                        for n in ("amplitude", "omega", "k", "direction", "phase")))

    __hash__ = None  # type: ignore[assignment]  # holds arrays: not hashable

    def variance(self) -> float:
        """Variance of the elevation, sum a^2 / 2 [m^2]; 4 sqrt(variance) is Hs."""
        return float(np.sum(self.amplitude**2) / 2.0)

    # -- evaluation ---------------------------------------------------------------------
    def elevation(self, x, t) -> np.ndarray:
        """Surface elevation eta [m] at horizontal positions ``x`` (shape (n, 2) or (n, 3);
        z is ignored; a single point (2,) or (3,) counts as n = 1) and time ``t`` [s].
        Scalar t gives shape (n,); an array t of shape (nt,) gives (n, nt)."""
        p = _points(x, (2, 3), "elevation")
        t_arr = np.asarray(t, dtype=float)
        if t_arr.ndim > 1:
            raise ValueError("t must be a scalar or a 1-D array of times")
        xs = p[:, 0:1]
        ys = p[:, 1:2]
        tt = t_arr.reshape(1, -1)
        eta = np.zeros((p.shape[0], tt.shape[1]))
        cos_b = np.cos(self.direction)
        sin_b = np.sin(self.direction)
        for i in range(self.n_components):
            theta = (self.k[i] * (xs * cos_b[i] + ys * sin_b[i]) - self.omega[i] * tt
                     + self.phase[i])
            eta += self.amplitude[i] * np.cos(theta)
        return eta[:, 0] if t_arr.ndim == 0 else eta

    def kinematics(self, x, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Water particle velocity [m/s] and acceleration [m/s^2], each shape (n, 3), at
        points ``x`` (n, 3) (global, z up) and time ``t`` [s]. Points above z = 0 get the
        z = 0 values (no stretching); points below the seabed get zero."""
        p = np.ascontiguousarray(_points(x, (3,), "kinematics"))
        return _kinematics_kernel(p, float(t), self.amplitude, self.omega, self.k,
                                  np.cos(self.direction), np.sin(self.direction), self.phase,
                                  self.depth)

    def velocity(self, x, t: float) -> np.ndarray:
        """Particle velocity (n, 3) only; see :meth:`kinematics`."""
        return self.kinematics(x, t)[0]


# ----------------------------------------------------------------------------------------
# Regular and irregular seas
# ----------------------------------------------------------------------------------------

def regular_wave(height: float, period: float, direction: float = 0.0,
                 depth: float = math.inf, g: float = G, phase: float = 0.0) -> WaveField:
    """A single linear wave of height H = 2a [m] and period T [s], travelling in direction
    ``direction`` [rad, from +x towards +y], phase ``phase`` [rad]: eta(0, 0) = H/2 cos(phase)."""
    if not (height >= 0.0 and math.isfinite(height)):
        raise ValueError(f"height must be finite and non-negative, got {height!r}")
    if not (period > 0.0 and math.isfinite(period)):
        raise ValueError(f"period must be positive and finite, got {period!r}")
    return WaveField.from_components([height / 2.0], [2.0 * math.pi / period],
                                     direction, phase, depth, g)


def jonswap_spectrum(f, Hs: float, Tp: float, gamma: float = 3.3) -> np.ndarray:
    """JONSWAP spectral density S(f) [m^2/Hz] at frequencies ``f`` [Hz] (DNV-RP-C205, 3.5.5):

        S(f) = A_g 5/16 Hs^2 fp^4 f^-5 exp(-5/4 (f/fp)^-4) gamma^exp(-(f - fp)^2 / (2 s^2 fp^2))

    with fp = 1/Tp, s = 0.07 for f <= fp and 0.09 above, and A_g = 1 - 0.287 ln(gamma)
    (so that the zeroth moment is ~Hs^2/16; gamma = 1 is Pierson-Moskowitz, exactly
    Hs^2/16). S = 0 for f <= 0."""
    if not (Hs >= 0.0 and math.isfinite(Hs)):
        raise ValueError(f"Hs must be finite and non-negative, got {Hs!r}")
    if not (Tp > 0.0 and math.isfinite(Tp)):
        raise ValueError(f"Tp must be positive and finite, got {Tp!r}")
    if not (gamma >= 1.0 and math.isfinite(gamma)):
        raise ValueError(f"gamma must be >= 1 and finite, got {gamma!r}")
    f = np.asarray(f, dtype=float)
    fp = 1.0 / Tp
    out = np.zeros(f.shape)
    pos = f > 0.0
    fr = f[pos] / fp
    sigma = np.where(fr <= 1.0, 0.07, 0.09)
    pm = 5.0 / 16.0 * Hs**2 / fp * fr**-5 * np.exp(-1.25 * fr**-4)
    peak = gamma ** np.exp(-0.5 * ((fr - 1.0) / sigma) ** 2)
    out[pos] = (1.0 - 0.287 * math.log(gamma)) * pm * peak
    return out


def irregular_wave(Hs: float, Tp: float, gamma: float = 3.3, direction: float = 0.0,
                   depth: float = math.inf, g: float = G, n_components: int = 200,
                   seed: int = 0, f_range: tuple[float, float] | None = None) -> WaveField:
    """A long-crested irregular sea from the JONSWAP spectrum (random-phase model).

    The band ``f_range`` [Hz] (default 0.3/Tp .. 3/Tp, which holds ~98.5 % of the
    variance) is cut into ``n_components`` equal bins of width df; component i has a
    frequency drawn uniformly inside bin i (so the record does not repeat after 1/df),
    amplitude sqrt(2 S(f_i) df) and a uniform random phase in [0, 2 pi). Randomness comes
    from ``numpy.random.default_rng(seed)``: first the n in-bin offsets, then the n phases.
    All components travel in ``direction`` [rad]."""
    n_components = int(n_components)
    if n_components < 1:
        raise ValueError(f"n_components must be at least 1, got {n_components}")
    if not (Tp > 0.0 and math.isfinite(Tp)):
        raise ValueError(f"Tp must be positive and finite, got {Tp!r}")
    f_lo, f_hi = (0.3 / Tp, 3.0 / Tp) if f_range is None else map(float, f_range)
    if not 0.0 <= f_lo < f_hi < math.inf:
        raise ValueError(f"f_range must be 0 <= f_min < f_max < inf, got {f_range!r}")
    rng = np.random.default_rng(seed)
    df = (f_hi - f_lo) / n_components
    f = f_lo + df * (np.arange(n_components) + rng.uniform(0.0, 1.0, n_components))
    phase = rng.uniform(0.0, 2.0 * math.pi, n_components)
    amplitude = np.sqrt(2.0 * jonswap_spectrum(f, Hs, Tp, gamma) * df)
    return WaveField.from_components(amplitude, 2.0 * math.pi * f, direction, phase, depth, g)
