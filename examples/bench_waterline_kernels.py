"""Cost of the wetted-part kernels (pipeline_fmu.waterline) per body, against the cost of
one body's existing consistent load spread, in one run (median of repeats, JIT warmed up).

    .venv/bin/python examples/bench_waterline_kernels.py

Prints a table: ns per body for a fully wet body (the fast path the load assembly keeps),
a body crossing the surface (9 quadrature points), and the surface height of a node in a
regular wave and in a 200-component JONSWAP sea.
"""
from __future__ import annotations

import time

import numpy as np
from numba import njit

from pipeline_fmu.loads import spread_body_load
from pipeline_fmu.waterline import (node_surface_heights, quadrature_scratch,
                                    spread_wetted_load, wetted_hermite_weights)
from pipeline_fmu.waves import irregular_wave, regular_wave

N = 2000


@njit(cache=True)
def _wetted(h, r, delta, reps, qs, qw, qv, W, dWi, dWj, gi, gj, qL, Jd, Q, K):
    acc = 0.0
    for _ in range(reps):
        for k in range(h.shape[0] - 1):
            f, sc = wetted_hermite_weights(h[k], h[k + 1], delta, qs, qw, qv, W, dWi, dWj)
            d = r[k + 1] - r[k]
            for i in range(12):
                Q[i] = 0.0
            spread_wetted_load(d, qL, Jd, W, dWi, dWj, gi, gj, True, Q, K)
            acc += Q[2] + f
    return acc


@njit(cache=True)
def _today(r, reps, qL, Jd, Qout, Kout):
    acc = 0.0
    for _ in range(reps):
        for k in range(r.shape[0] - 1):
            d = r[k + 1] - r[k]
            spread_body_load(Qout, Kout, 0, d, qL, Jd)
            acc += Qout[0, 2]
    return acc


def median_ns(fn, reps, per):
    fn(1)  # warm-up (compile)
    times = []
    for _ in range(7):
        t0 = time.perf_counter()
        fn(reps)
        times.append(time.perf_counter() - t0)
    return float(np.median(times)) / (reps * per) * 1e9


def main() -> None:
    qs, qw, qv = quadrature_scratch()
    W, dWi, dWj = np.zeros(4), np.zeros(4), np.zeros(4)
    gi = np.array([0.0, 0.0, 1.0])
    gj = gi.copy()
    qL = np.array([0.0, 0.0, 1000.0])
    Jd = np.zeros((3, 3))
    Q = np.zeros(12)
    K = np.zeros((12, 12))
    r = np.zeros((N + 1, 3))
    r[:, 0] = np.linspace(0.0, 0.2 * N, N + 1)
    wet = np.full(N + 1, -5.0)  # every body fully wet
    cross = np.where(np.arange(N + 1) % 2 == 0, -0.1, 0.1)  # every body in the band
    rows = [
        ("spread_body_load (today, full body)",
         median_ns(lambda n: _today(r, n, qL, Jd, np.zeros((1, 12)), np.zeros((1, 12, 12))),
                   20, N)),
        ("wetted weights + spread, fully wet",
         median_ns(lambda n: _wetted(wet, r, 0.15, n, qs, qw, qv, W, dWi, dWj, gi, gj, qL,
                                     Jd, Q, K), 20, N)),
        ("wetted weights + spread, crossing",
         median_ns(lambda n: _wetted(cross, r, 0.15, n, qs, qw, qv, W, dWi, dWj, gi, gj, qL,
                                     Jd, Q, K), 20, N)),
    ]
    h = np.zeros(N + 1)
    gh = np.zeros((N + 1, 3))
    for name, field in (("regular", regular_wave(4.0, 10.0)),
                        ("jonswap 200", irregular_wave(4.0, 10.0, n_components=200))):
        args = (field.amplitude, field.omega, field.k, np.cos(field.direction),
                np.sin(field.direction), field.phase)
        rows.append((f"node surface height, {name}",
                     median_ns(lambda n, a=args: [node_surface_heights(r, 1.0, *a, h, gh)
                                                  for _ in range(n)], 5, N + 1)))
    print(f"{'kernel':40s} {'ns per body/node':>16s}")
    for name, ns in rows:
        print(f"{name:40s} {ns:16.1f}")


if __name__ == "__main__":
    main()
