"""Load kernels: values against their formulas, derivatives against finite differences.

Newton (statics and generalized-alpha) converges quadratically only if the load
stiffness K = -dQ/dx and damping C = -dQ/dv it is given are the true derivatives; these
tests check each kernel's against central differences at random states.
"""
from __future__ import annotations

import numpy as np
import pytest

from pipeline_fmu.loads import (CONTACT_SMOOTHING, contact_law, distributed_loads, ramp_slope,
                                hydro_loads, morison_drag, seabed_contact,
                                seabed_friction)
from pipeline_fmu.rotations import expm

rng = np.random.default_rng(7)


def fd_columns(f, x, eps):
    """Central-difference Jacobian of f (array) w.r.t. the flat array x."""
    x = np.asarray(x, float)
    cols = []
    for j in range(x.size):
        dx = np.zeros(x.size)
        dx[j] = eps
        cols.append(((f((x.ravel() + dx).reshape(x.shape)) -
                      f((x.ravel() - dx).reshape(x.shape))) / (2 * eps)).ravel())
    return np.stack(cols, axis=1)


@pytest.mark.parametrize("seed", range(6))
def test_morison_drag_value_and_jacobians(seed):
    r = np.random.default_rng(seed)
    d = r.normal(size=3) * 10.0
    v = r.normal(size=3)
    cn, ct = 165.0, 3.5
    Jd, Jv = np.empty((3, 3)), np.empty((3, 3))
    Q = morison_drag(d, v, cn, ct, Jd, Jv)
    t = d / np.linalg.norm(d)
    vt = v @ t
    vn = v - vt * t
    expected = cn * np.linalg.norm(vn) * np.linalg.norm(d) * vn + ct * abs(vt) * vt * d
    np.testing.assert_allclose(Q, expected, rtol=1e-13, atol=1e-12)
    A, B = np.empty((3, 3)), np.empty((3, 3))
    fd_d = fd_columns(lambda x: morison_drag(x, v, cn, ct, A, B), d, 1e-6)
    fd_v = fd_columns(lambda x: morison_drag(d, x, cn, ct, A, B), v, 1e-7)
    assert np.abs(Jd - fd_d).max() <= 1e-7 * np.abs(fd_d).max()
    assert np.abs(Jv - fd_v).max() <= 1e-7 * np.abs(fd_v).max()


def _chain(n=6, L=10.0):
    r = np.cumsum(np.vstack([np.zeros(3), rng.normal(size=(n, 3)) + [L, 0.0, -L]]), axis=0)
    r[:, 2] -= 50.0
    return np.ascontiguousarray(r)


def test_distributed_loads_stiffness_is_minus_dQ_dx():
    r = _chain()
    n = r.shape[0] - 1
    L = np.full(n, 14.0)
    w = np.full(n, 700.0)
    D = np.full(n, 0.3)
    cd = np.full(n, 1.2)
    ct = np.full(n, 0.01)
    depths = np.array([0.0, 100.0])
    vel = np.array([[0.8, 0.2, 0.0], [0.1, 0.4, 0.0]])
    Q, K = distributed_loads(r, L, w, D, cd, ct, 1025.0, depths, vel, 0.7)
    # body k's 12 load components depend on r_k, r_k+1; compare body 2
    k = 2

    def q_of(x):
        rr = r.copy()
        rr[k:k + 2] = x.reshape(2, 3)
        return distributed_loads(rr, L, w, D, cd, ct, 1025.0, depths, vel, 0.7)[0][k]

    fd = fd_columns(q_of, r[k:k + 2].ravel(), 1e-6)
    Kr = K[k][:, [0, 1, 2, 6, 7, 8]]
    # the current profile varies with depth; the kernel neglects dU/dz (documented), so
    # compare on a uniform current as well
    depths_u, vel_u = np.array([0.0]), np.array([[0.8, 0.2, 0.0]])
    Qu, Ku = distributed_loads(r, L, w, D, cd, ct, 1025.0, depths_u, vel_u, 0.7)

    def q_u(x):
        rr = r.copy()
        rr[k:k + 2] = x.reshape(2, 3)
        return distributed_loads(rr, L, w, D, cd, ct, 1025.0, depths_u, vel_u, 0.7)[0][k]

    fdu = fd_columns(q_u, r[k:k + 2].ravel(), 1e-6)
    np.testing.assert_allclose(-Ku[k][:, [0, 1, 2, 6, 7, 8]], fdu, atol=1e-6 * np.abs(fdu).max())
    assert np.abs(-Kr - fd).max() < 0.05 * np.abs(fd).max()


def test_hydro_loads_stiffness_and_damping():
    r = _chain()
    n = r.shape[0] - 1
    v = rng.normal(size=(n + 1, 3))
    uw = rng.normal(size=(n, 3)) * 0.3
    aw = rng.normal(size=(n, 3)) * 0.2
    L = np.full(n, 14.0)
    D = np.full(n, 0.3)
    cd = np.full(n, 1.2)
    ct = np.full(n, 0.01)
    ca = np.full(n, 1.0)
    depths, vel = np.array([0.0]), np.array([[0.5, 0.0, 0.0]])
    args = (L, D, cd, ct, ca, 1025.0, depths, vel, True)
    Q, K, C = hydro_loads(r, v, uw, aw, *args)
    k = 3

    def q_r(x):
        rr = r.copy()
        rr[k:k + 2] = x.reshape(2, 3)
        return hydro_loads(rr, v, uw, aw, *args)[0][k]

    def q_v(x):
        vv = v.copy()
        vv[k:k + 2] = x.reshape(2, 3)
        return hydro_loads(r, vv, uw, aw, *args)[0][k]

    cols = [0, 1, 2, 6, 7, 8]
    fd_r = fd_columns(q_r, r[k:k + 2].ravel(), 1e-6)
    fd_v = fd_columns(q_v, v[k:k + 2].ravel(), 1e-7)
    np.testing.assert_allclose(-K[k][:, cols], fd_r, atol=1e-6 * np.abs(fd_r).max())
    np.testing.assert_allclose(-C[k][:, cols], fd_v, atol=1e-6 * np.abs(fd_v).max())


def test_seabed_contact_law_is_c1_and_derivatives_match():
    d = CONTACT_SMOOTHING
    for p in (-0.5 * d, 0.3 * d, 0.99 * d, 1.01 * d, 3 * d):
        pe, dpe, _ = contact_law(p)
        h = 1e-9
        fd = (contact_law(p + h)[0] - contact_law(p - h)[0]) / (2 * h)
        assert abs(dpe - fd) < 1e-6
    # continuity of value and slope of the force at both ends of the band; the damping
    # ramp is continuous (linear in the band, the pre-change law), its slope ramp_slope
    # is checked against finite differences inside the band and is 0 outside
    for p0 in (0.0, d):
        lo, hi = contact_law(p0 - 1e-12), contact_law(p0 + 1e-12)
        assert abs(lo[0] - hi[0]) < 1e-11 and abs(lo[1] - hi[1]) < 1e-8
        assert abs(lo[2] - hi[2]) < 1e-8
    assert ramp_slope(-0.1 * d) == 0.0 and ramp_slope(1.5 * d) == 0.0
    for p in (0.3 * d, 0.5 * d, 0.99 * d):
        h = 1e-9
        fd = (contact_law(p + h)[2] - contact_law(p - h)[2]) / (2 * h)
        assert abs(ramp_slope(p) - fd) < 1e-5 / d

    n = 5
    zb = -100.0
    r = np.zeros((n, 3))
    r[:, 0] = np.arange(n) * 10.0
    r[:, 2] = zb - np.array([0.2, 0.6, 2.0, 5.0, 0.05]) * d  # every regime
    v = rng.normal(size=(n, 3)) * 0.02
    v[:, 2] = -np.abs(v[:, 2])  # sinking: the normal force is positive at every node
    R = np.stack([expm(np.array([0.0, 0.1, 0.3 * i])) for i in range(n)])
    Dn = np.full(n, 0.3)
    ln = np.full(n, 10.0)
    args = (Dn, ln, zb, 3e6, 3e5, 0.5, 0.8, 0.01)
    Q, K, C = seabed_friction(r, v, R, *args)
    assert np.all(np.abs(Q[:, :3]).max(axis=1) > 0.0)  # every node in contact slides
    for i in range(n):
        def q_z(z):
            rr = r.copy()
            rr[i, 2] = z[0]
            return seabed_friction(rr, v, R, *args)[0][i, :3]

        def q_v(x):
            vv = v.copy()
            vv[i] = x
            return seabed_friction(r, vv, R, *args)[0][i, :3]

        fz = fd_columns(q_z, np.array([r[i, 2]]), 1e-7)[:, 0]
        np.testing.assert_allclose(-K[i, :3, 2], fz, rtol=1e-6, atol=1e-3)
        fv = fd_columns(q_v, v[i], 1e-8)
        np.testing.assert_allclose(-C[i, :3, :3], fv, rtol=1e-6, atol=1e-3 * np.abs(fv).max())


def test_seabed_contact_derivatives_and_balance():
    """The distributed normal reaction: its stiffness and damping are the true
    derivatives in every regime of the smoothed law (out of contact, in the onset band,
    beyond it), and its total equals the trapezoidal integral of the nodal intensities."""
    d = CONTACT_SMOOTHING
    n = 6
    zb = -100.0
    r = np.zeros((n, 3))
    r[:, 0] = np.arange(n) * 10.0
    r[:, 1] = rng.normal(size=n)
    r[:, 2] = zb - np.array([-0.5, 0.2, 0.6, 2.0, 5.0, 0.05]) * d
    v = rng.normal(size=(n, 3)) * 0.02
    L = np.full(n - 1, 10.0)
    D = np.linspace(0.25, 0.35, n - 1)
    args = (zb, 3e6, 3e5)
    Q, K, C = seabed_contact(r, v, L, D, *args)
    for k in range(n - 1):
        cols = np.r_[0:3, 6:9]

        def q_r(x):
            rr = r.copy()
            rr[k:k + 2] = x.reshape(2, 3)
            return seabed_contact(rr, v, L, D, *args)[0][k]

        def q_v(x):
            vv = v.copy()
            vv[k:k + 2] = x.reshape(2, 3)
            return seabed_contact(r, vv, L, D, *args)[0][k]

        fd_r = fd_columns(q_r, r[k:k + 2].ravel(), 1e-8)
        fd_v = fd_columns(q_v, v[k:k + 2].ravel(), 1e-8)
        np.testing.assert_allclose(-K[k][:, cols], fd_r, rtol=1e-6,
                                   atol=1e-6 * np.abs(fd_r).max())
        np.testing.assert_allclose(-C[k][:, cols], fd_v, rtol=1e-6,
                                   atol=1e-6 * np.abs(fd_v).max())
        # rotations do not enter
        assert np.all(K[k][:, 3:6] == 0.0) and np.all(K[k][:, 9:12] == 0.0)
        # total = trapezoid of the intensities k D pe - c D ramp vz
        qi = []
        for a in range(2):
            pe, _, ramp = contact_law(zb - r[k + a, 2])
            qi.append(3e6 * D[k] * pe - 3e5 * D[k] * ramp * v[k + a, 2])
        assert Q[k, 2] + Q[k, 8] == pytest.approx(0.5 * L[k] * (qi[0] + qi[1]), rel=1e-12)


def test_seabed_contact_cancels_weight_on_flat_seabed():
    """A body resting flat (both nodes at the same penetration, reaction = weight) gets
    from the seabed exactly the weight's consistent loads with the opposite sign, moments
    included: no fictitious bending on the seabed."""
    zb = -50.0
    w, D, k_bed = 669.0, 0.2731, 1e5  # soft: the static penetration is past the band
    pen = w / (k_bed * D) + 0.5 * CONTACT_SMOOTHING  # q = k D (pen - delta/2) = w exactly
    assert pen > CONTACT_SMOOTHING
    r = np.array([[0.0, 0.0, zb - pen], [18.35, 0.0, zb - pen], [36.7, 0.0, zb - pen]])
    L = np.array([18.35, 18.35])
    Qs, _, _ = seabed_contact(r, np.zeros_like(r), L, np.full(2, D), zb, k_bed, 0.0)
    Qw, _ = distributed_loads(r, L, np.full(2, w), np.full(2, D), np.zeros(2), np.zeros(2),
                              0.0, np.zeros(0), np.zeros((0, 3)), 1.0)
    np.testing.assert_allclose(Qs + Qw, 0.0, atol=1e-9 * w * L[0] ** 2)
    assert abs(Qs[0, 4]) > 0.05 * w * L[0] ** 2  # the moments are there, and cancel
