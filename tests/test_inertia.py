"""The fast inertia kernel (pipeline_fmu.inertia.chain_inertia_rotated, eq. 25: the rotated
reference mass and the quadratic velocity force in scalar loops) against the readable
exact kernel body_inertia (the mass and Q_v integrated from the exact acceleration field of
the deformed body, in matrix form).

On straight, undeformed bodies the two are the same algebra and must agree to rounding; on
bent bodies they differ by terms of the order of the elastic deformation (the fast kernel
projects with the undeformed shapes), and that difference must shrink with the
deformation (measured: 1.3 % / 2.4 % (mass / Q_v) at 0.01 rad, linear in it). Also: the
mass is symmetric, positive semi-definite (no mass on the twist: the polar inertia is
lumped at the nodes) and gives the kinetic energy of a translating body exactly (m along
the axis, m + added mass normal to it).
"""
from __future__ import annotations

import numpy as np
import pytest

from pipeline_fmu.inertia import (body_inertia, chain_inertia_rotated, reference_gauss_data,
                                  reference_mass)
from pipeline_fmu.rotations import expm, frame_from_axis

rng = np.random.default_rng(11)


def chain(n: int, L: float, bend: float):
    """n bodies of length L along a random direction; ``bend`` [rad] turns each node
    frame by a random small rotation of that size (bend = 0: straight and undeformed)."""
    t = rng.normal(size=3)
    t /= np.linalg.norm(t)
    R0 = frame_from_axis(t, np.array([0.0, 0.0, 1.0]))
    r = np.array([k * L * t for k in range(n + 1)]) + rng.normal(size=3)
    R = np.stack([expm(bend * rng.normal(size=3)) @ R0 for _ in range(n + 1)])
    return np.ascontiguousarray(r), np.ascontiguousarray(R)


def fast_and_exact(r, R, v, w, L, m, ma):
    n = r.shape[0] - 1
    Ls = np.full(n, L)
    ms = np.full(n, m)
    mas = np.full(n, ma)
    M0 = np.stack([reference_mass(L, m, ma) for _ in range(n)])
    gd = [reference_gauss_data(L) for _ in range(n)]
    Pg = np.ascontiguousarray(np.stack([g[0] for g in gd]))
    LgT = np.ascontiguousarray(np.stack([g[1] for g in gd]))
    Mf, Qf = chain_inertia_rotated(r, R, v, w, Ls, ms, mas, M0, Pg, LgT, True)
    ex = [body_inertia(r[k], R[k], r[k + 1], R[k + 1], v[k], w[k], v[k + 1], w[k + 1], L,
                       m, ma, True) for k in range(n)]
    return Mf, Qf, np.stack([e[0] for e in ex]), np.stack([e[1] for e in ex])


@pytest.mark.parametrize("seed", range(4))
def test_straight_bodies_agree_to_rounding(seed):
    global rng
    rng = np.random.default_rng(seed)
    r, R = chain(6, 12.0, 0.0)
    v = np.ascontiguousarray(rng.normal(size=r.shape) * 0.5)
    w = np.ascontiguousarray(rng.normal(size=r.shape) * 0.05)
    Mf, Qf, Me, Qe = fast_and_exact(r, R, v, w, 12.0, 130.0, 60.0)
    np.testing.assert_allclose(Mf, Me, rtol=0, atol=1e-11 * np.abs(Me).max())
    np.testing.assert_allclose(Qf, Qe, rtol=0, atol=1e-11 * np.abs(Qe).max())
    assert np.abs(Qe).max() > 0.0  # the velocities do produce a quadratic force


def test_difference_is_of_the_order_of_the_deformation():
    diffs = []
    for bend in (1e-2, 1e-3, 1e-4):
        global rng
        rng = np.random.default_rng(5)
        r, R = chain(6, 12.0, bend)
        v = np.ascontiguousarray(rng.normal(size=r.shape) * 0.5)
        w = np.ascontiguousarray(rng.normal(size=r.shape) * 0.05)
        Mf, Qf, Me, Qe = fast_and_exact(r, R, v, w, 12.0, 130.0, 60.0)
        diffs.append((np.abs(Mf - Me).max() / np.abs(Me).max(),
                      np.abs(Qf - Qe).max() / np.abs(Qe).max()))
    print("\nfast vs exact inertia, relative difference at bend 1e-2/1e-3/1e-4:", diffs)
    for (m1, q1), (m2, q2) in zip(diffs, diffs[1:]):
        assert m2 < 0.2 * m1 and q2 < 0.2 * q1  # ~ linear in the deformation
    assert diffs[0][0] < 0.05 and diffs[0][1] < 0.05


def test_mass_is_spd_and_translation_energy_exact():
    r, R = chain(3, 10.0, 0.0)
    v = np.zeros_like(r)
    w = np.zeros_like(r)
    m, ma, L = 130.0, 60.0, 10.0
    Mf, _, _, _ = fast_and_exact(r, R, v, w, L, m, ma)
    t = (r[1] - r[0]) / np.linalg.norm(r[1] - r[0])
    for Mk in Mf:
        np.testing.assert_allclose(Mk, Mk.T, atol=1e-10 * np.abs(Mk).max())
        # positive semi-definite with exactly two null directions: the twists of the two
        # nodes about the body axis (the polar inertia is lumped at the nodes instead)
        ev = np.linalg.eigvalsh(0.5 * (Mk + Mk.T))
        assert ev.min() > -1e-12 * ev.max() and np.sum(ev > 1e-9 * ev.max()) == 10
        for twist in (np.concatenate([np.zeros(3), t, np.zeros(6)]),
                      np.concatenate([np.zeros(9), t])):
            assert abs(twist @ Mk @ twist) < 1e-12 * ev.max()
        for u, mass in ((t, m), (np.cross(t, [0.0, 0.0, 1.0]) / np.linalg.norm(
                np.cross(t, [0.0, 0.0, 1.0])), m + ma)):
            qd = np.concatenate([u, np.zeros(3), u, np.zeros(3)])
            assert qd @ Mk @ qd == pytest.approx(mass * L, rel=1e-12)
