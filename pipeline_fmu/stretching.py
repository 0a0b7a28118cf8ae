"""Wave kinematics near the free surface: linear (Airy) kinematics stretched up to the
instantaneous surface z = eta, for a regular wave or a sum of components (JONSWAP).

Frame, units and the wave components are those of :mod:`pipeline_fmu.waves` (z up, z = 0
at mean water level, depth h, ``inf`` = deep water). Linear theory (DNV-RP-C205, Oct 2010,
3.2.2 and Table 3-1) gives, per component of amplitude a, frequency w, wavenumber k:

    u_h = a w C(z) cos(theta),    u_z = a w S(z) sin(theta),
    a_h = a w^2 C(z) sin(theta),  a_z = -a w^2 S(z) cos(theta),
    C(z) = cosh(k(z + h)) / sinh(kh),  S(z) = sinh(k(z + h)) / sinh(kh),

valid up to z = 0 only. Above it the profile must be continued ("stretched"); DNV-RP-C205
(Oct 2010) 3.3.3, "Kinematics in irregular waves", gives the methods used here:

* ``"none"`` (code 0): above z = 0 the kinematics are those at z = 0, at every point with
  z > 0 (DNV's "vertical stretching"; today's behaviour of :mod:`pipeline_fmu.waves`,
  unchanged, bit for bit). Points above the surface are not clamped: deciding what is
  wet is the caller's job (:mod:`pipeline_fmu.waterline`).
* ``"vertical"`` (code 1; ``"extrapolation"`` is accepted for it): linear extrapolation
  from z = 0 with the gradient there (issue 12's name; DNV calls it "linear
  extrapolation", and DNV's own "vertical stretching" is ``"none"`` here),
  C(z) = C(0) + z C'(0) = coth(kh) + k z,  S(z) = 1 + k z coth(kh)  for 0 < z <= eta,
  Airy below z = 0.
* ``"wheeler"`` (code 2): Wheeler stretching; the kinematics at z are Airy's at the
  stretched coordinate  z_s = (z - eta) / (1 + eta/h)  (deep water: z_s = z - eta), so the
  surface z = eta gets the values of z = 0 and the seabed keeps its own; eta is the total
  elevation (the sum of all components), the same z_s for every component.

For ``"vertical"`` and ``"wheeler"`` a point above the instantaneous surface gets the
values of the surface point straight below it (z clamped to eta), so that loads weighted
by a section's wet proportion stay continuous in the splash zone. The accelerations are
stretched with the same factors as the velocities (the local derivative of the stretched
field; the terms from d z_s / dt are second order in the wave steepness and dropped, as
linear theory drops the convective terms). Points below the seabed get zero.

The scene's ``[waves] stretching`` key names the method (:data:`STRETCHING_CODES`).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .scene import STRETCHING_ALIASES, STRETCHING_METHODS

STRETCH_NONE, STRETCH_VERTICAL, STRETCH_WHEELER = 0, 1, 2
# the scene's names (pipeline_fmu.scene.STRETCHING_METHODS) in code order
STRETCHING_CODES = {name: code for code, name in enumerate(STRETCHING_METHODS)}


@njit(cache=True)
def surface_elevation_at(x: float, y: float, t: float, amplitude: np.ndarray,
                         omega: np.ndarray, k: np.ndarray, cos_dir: np.ndarray,
                         sin_dir: np.ndarray, phase: np.ndarray) -> float:
    """eta(x, y, t) [m], the sum of the components."""
    eta = 0.0
    for i in range(amplitude.shape[0]):
        theta = k[i] * (x * cos_dir[i] + y * sin_dir[i]) - omega[i] * t + phase[i]
        eta += amplitude[i] * math.cos(theta)
    return eta


@njit(cache=True)
def stretched_kinematics_at(x: float, y: float, z: float, t: float, amplitude: np.ndarray,
                            omega: np.ndarray, k: np.ndarray, cos_dir: np.ndarray,
                            sin_dir: np.ndarray, phase: np.ndarray, depth: float,
                            method: int, vel: np.ndarray, acc: np.ndarray) -> float:
    """Water particle velocity and acceleration (3,) [m/s, m/s^2, global] at (x, y, z) and
    time t by ``method`` (STRETCH_* code, module docstring), written into vel and acc.
    Returns the surface elevation eta(x, y, t) [m]. Allocation-free (one call per body
    and Newton iteration in the compiled step)."""
    for c in range(3):
        vel[c] = 0.0
        acc[c] = 0.0
    eta = surface_elevation_at(x, y, t, amplitude, omega, k, cos_dir, sin_dir, phase)
    if z < -depth:
        return eta
    extrap = False
    if method == STRETCH_NONE:
        ze = 0.0 if z > 0.0 else z
    elif method == STRETCH_VERTICAL:
        zc = eta if z > eta else z
        if zc > 0.0:
            extrap = True
            ze = zc
        else:
            ze = zc
    else:  # Wheeler
        zc = eta if z > eta else z
        if math.isinf(depth):
            ze = zc - eta
        else:
            ze = (zc - eta) / (1.0 + eta / depth)
        if ze > 0.0:
            ze = 0.0  # rounding at the surface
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
        den = -math.expm1(-2.0 * ki * depth)  # 1 - e^{-2kh}; 1 for depth = inf
        if extrap:
            coth = (1.0 + math.exp(-2.0 * ki * depth)) / den  # coth(kh), 1 deep
            ch = coth + ki * ze
            sh = 1.0 + ki * ze * coth
        else:
            ekz = math.exp(ki * ze)
            ch = (ekz + math.exp(-ki * (ze + 2.0 * depth))) / den
            sh = -ekz * math.expm1(-2.0 * ki * (ze + depth)) / den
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
    return eta


@njit(cache=True)
def _stretched_kernel(points, t, amplitude, omega, k, cos_dir, sin_dir, phase, depth, method,
                      vel, acc, eta):
    for j in range(points.shape[0]):
        eta[j] = stretched_kinematics_at(points[j, 0], points[j, 1], points[j, 2], t,
                                         amplitude, omega, k, cos_dir, sin_dir, phase, depth,
                                         method, vel[j], acc[j])


def stretching_code(method: str) -> int:
    """The STRETCH_* code of a method name; ValueError naming the choices otherwise."""
    try:
        return STRETCHING_CODES[STRETCHING_ALIASES.get(method, method)]
    except (KeyError, TypeError):
        raise ValueError(f"unknown stretching {method!r}; expected one of "
                         f"{', '.join(STRETCHING_METHODS)}") from None


def stretched_kinematics(field, points, t: float, method: str = "none"
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Velocity (n,3) [m/s], acceleration (n,3) [m/s^2] and surface elevation (n,) [m] of a
    :class:`pipeline_fmu.waves.WaveField` at points (n,3) (global) and time t [s],
    stretched by ``method`` ("none", "vertical" (= "extrapolation") or "wheeler")."""
    code = stretching_code(method)
    p = np.ascontiguousarray(np.atleast_2d(np.asarray(points, dtype=float)))
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {np.shape(points)}")
    n = p.shape[0]
    vel = np.zeros((n, 3))
    acc = np.zeros((n, 3))
    eta = np.zeros(n)
    _stretched_kernel(p, float(t), field.amplitude, field.omega, field.k,
                      np.cos(field.direction), np.sin(field.direction), field.phase,
                      float(field.depth), code, vel, acc, eta)
    return vel, acc, eta
