"""Rotations on SO(3): the small kernels every body and end condition uses.

Conventions (all frames right-handed):
- A node orientation R (3x3) maps body-frame components to global components.
- Rotation increments are *spatial* (global-frame) rotation vectors: R <- exp(dpi~) R.
- ``log`` returns the rotation vector psi with R = exp(psi~), |psi| <= pi.
- ``jac_left(psi)`` is the left Jacobian J with  (d exp(psi~)) exp(-psi~) = (J dpsi)~,
  i.e. the spatial angular increment produced by an increment dpsi of the rotation vector.
- Vessel attitude (roll, pitch, yaw) is intrinsic z-y-x: R = Rz(yaw) Ry(pitch) Rx(roll).

All functions are numba kernels (``cache=True``) over plain float64 arrays, so they can be
called from other kernels and from Python alike.
"""
from __future__ import annotations

import numpy as np
from numba import njit

_SMALL = 1e-4


@njit(cache=True)
def skew(v: np.ndarray) -> np.ndarray:
    """Skew matrix v~ with v~ a = v x a."""
    s = np.zeros((3, 3))
    s[0, 1] = -v[2]
    s[0, 2] = v[1]
    s[1, 0] = v[2]
    s[1, 2] = -v[0]
    s[2, 0] = -v[1]
    s[2, 1] = v[0]
    return s


@njit(cache=True)
def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@njit(cache=True)
def expm(phi: np.ndarray) -> np.ndarray:
    """Rodrigues' formula: exp(phi~)."""
    out = np.empty((3, 3))
    expm_to(phi, 1.0, out)
    return out


@njit(cache=True)
def log_to(R: np.ndarray, out: np.ndarray) -> None:
    """Rotation vector of R (|psi| <= pi) written into ``out`` (3,), robust near 0 and
    near pi; allocation-free (the form the compiled step calls)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    c = min(1.0, max(-1.0, 0.5 * (tr - 1.0)))
    w0 = R[2, 1] - R[1, 2]
    w1 = R[0, 2] - R[2, 0]
    w2 = R[1, 0] - R[0, 1]
    s = 0.5 * np.sqrt(w0 * w0 + w1 * w1 + w2 * w2)  # sin(theta)
    th = np.arctan2(s, c)
    if th < _SMALL:
        f = 0.5 * (1.0 + th * th / 6.0)
    elif th < np.pi - 1e-3:
        f = 0.5 * th / s
    else:
        # near pi: axis from the symmetric part B = (R + R^T)/2 - c I, sign from w
        k = 0
        for i in range(1, 3):
            if R[i, i] - c > R[k, k] - c:
                k = i
        bkk = R[k, k] - c
        sc = 1.0 / np.sqrt(max(bkk, 1e-300))
        a0 = (0.5 * (R[0, k] + R[k, 0]) - (c if k == 0 else 0.0)) * sc
        a1 = (0.5 * (R[1, k] + R[k, 1]) - (c if k == 1 else 0.0)) * sc
        a2 = (0.5 * (R[2, k] + R[k, 2]) - (c if k == 2 else 0.0)) * sc
        n = np.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        if a0 * w0 + a1 * w1 + a2 * w2 < 0.0:
            n = -n
        out[0] = th * a0 / n
        out[1] = th * a1 / n
        out[2] = th * a2 / n
        return
    out[0] = f * w0
    out[1] = f * w1
    out[2] = f * w2


@njit(cache=True)
def log(R: np.ndarray) -> np.ndarray:
    """Rotation vector of R (|psi| <= pi), robust near 0 and near pi."""
    out = np.empty(3)
    log_to(R, out)
    return out


@njit(cache=True)
def expm_to(phi: np.ndarray, alpha: float, out: np.ndarray) -> None:
    """Rodrigues' formula exp((alpha phi)~) written into ``out`` (3,3), allocation-free:
    I + a P + b P^2 with P^2 = p p^T - |p|^2 I, p = alpha phi."""
    p0 = alpha * phi[0]
    p1 = alpha * phi[1]
    p2 = alpha * phi[2]
    th2 = p0 * p0 + p1 * p1 + p2 * p2
    th = np.sqrt(th2)
    if th < _SMALL:
        a = 1.0 - th2 / 6.0 + th2 * th2 / 120.0
        b = 0.5 - th2 / 24.0 + th2 * th2 / 720.0
    else:
        a = np.sin(th) / th
        b = (1.0 - np.cos(th)) / th2
    out[0, 0] = 1.0 + b * (p0 * p0 - th2)
    out[1, 1] = 1.0 + b * (p1 * p1 - th2)
    out[2, 2] = 1.0 + b * (p2 * p2 - th2)
    out[0, 1] = -a * p2 + b * p0 * p1
    out[1, 0] = a * p2 + b * p0 * p1
    out[0, 2] = a * p1 + b * p0 * p2
    out[2, 0] = -a * p1 + b * p0 * p2
    out[1, 2] = -a * p0 + b * p1 * p2
    out[2, 1] = a * p0 + b * p1 * p2


@njit(cache=True)
def rotate_to(R: np.ndarray, phi: np.ndarray, alpha: float, E: np.ndarray,
              out: np.ndarray) -> None:
    """out = exp((alpha phi)~) R (3x3), with E (3,3) as scratch; ``out`` must not be R."""
    expm_to(phi, alpha, E)
    for i in range(3):
        for j in range(3):
            out[i, j] = E[i, 0] * R[0, j] + E[i, 1] * R[1, j] + E[i, 2] * R[2, j]


@njit(cache=True)
def log_relative_to(R: np.ndarray, R0: np.ndarray, M: np.ndarray, out: np.ndarray) -> None:
    """out = log(R R0^T) (the spatial rotation from R0 to R), M (3,3) scratch."""
    for i in range(3):
        for j in range(3):
            M[i, j] = R[i, 0] * R0[j, 0] + R[i, 1] * R0[j, 1] + R[i, 2] * R0[j, 2]
    log_to(M, out)


@njit(cache=True)
def jac_left(psi: np.ndarray) -> np.ndarray:
    th2 = psi @ psi
    th = np.sqrt(th2)
    if th < _SMALL:
        b = 0.5 - th2 / 24.0
        c = 1.0 / 6.0 - th2 / 120.0
    else:
        b = (1.0 - np.cos(th)) / th2
        c = (th - np.sin(th)) / (th2 * th)
    P = skew(psi)
    return np.eye(3) + b * P + c * (P @ P)


@njit(cache=True)
def jac_inv_coefficients(th: float) -> tuple[float, float]:
    """a(th) of J^-1 = I - psi~/2 + a psi~^2, and a'(th)/th."""
    if th < 1e-2:
        t2 = th * th
        return 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0, 1.0 / 360.0 + t2 / 7560.0
    h = 0.5 * th
    cot = np.cos(h) / np.sin(h)
    a = 1.0 / (th * th) - cot / (2.0 * th)
    ap = -2.0 / th**3 + cot / (2.0 * th * th) + 1.0 / (4.0 * th * np.sin(h) ** 2)
    return a, ap / th


@njit(cache=True)
def jac_left_inv(psi: np.ndarray) -> np.ndarray:
    a, _ = jac_inv_coefficients(np.sqrt(psi @ psi))
    P = skew(psi)
    return np.eye(3) - 0.5 * P + a * (P @ P)


@njit(cache=True)
def d_jac_left_inv_T(psi: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Derivative d/dpsi of  J^-T(psi) m  (3x3), used by the geometric stiffness."""
    a, ap_th = jac_inv_coefficients(np.sqrt(psi @ psi))
    pm = psi @ m
    ppm = psi * pm - m * (psi @ psi)  # psi x (psi x m)
    D = -0.5 * skew(m) + np.outer(ppm, psi) * ap_th
    D += a * (pm * np.eye(3) + np.outer(psi, m) - 2.0 * np.outer(m, psi))
    return D


@njit(cache=True)
def frame_from_axis(e1: np.ndarray, e2_hint: np.ndarray) -> np.ndarray:
    """Orthonormal frame with first column along e1 and second column as close to
    e2_hint as possible (falls back to a perpendicular when e2_hint is parallel to e1)."""
    t = e1 / np.sqrt(e1 @ e1)
    h = e2_hint - (e2_hint @ t) * t
    n = np.sqrt(h @ h)
    if n < 1e-8:
        trial = np.array([0.0, 1.0, 0.0]) if abs(t[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
        h = trial - (trial @ t) * t
        n = np.sqrt(h @ h)
    e2 = h / n
    R = np.empty((3, 3))
    R[:, 0] = t
    R[:, 1] = e2
    R[:, 2] = cross(t, e2)
    return R


def euler_zyx(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Vessel attitude, intrinsic z-y-x (yaw, then pitch, then roll): Rz Ry Rx."""
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    Rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    Ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return Rz @ Ry @ Rx


@njit(cache=True)
def rotate_all(R: np.ndarray, dpi: np.ndarray, alpha: float = 1.0) -> np.ndarray:
    """exp(alpha dpi_k~) R_k for every node: R (n,3,3), dpi (n,3)."""
    out = np.empty_like(R)
    E = np.empty((3, 3))
    for k in range(R.shape[0]):
        rotate_to(R[k], dpi[k], alpha, E, out[k])
    return out


@njit(cache=True)
def log_all(R: np.ndarray, R0: np.ndarray) -> np.ndarray:
    """log(R_k R0_k^T) for every node (the spatial rotation from R0 to R), (n,3)."""
    out = np.empty((R.shape[0], 3))
    M = np.empty((3, 3))
    for k in range(R.shape[0]):
        log_relative_to(R[k], R0[k], M, out[k])
    return out
