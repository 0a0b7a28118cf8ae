"""pipeline_fmu.roots.brentq takes the same steps as scipy.optimize.brentq: the same root,
bit for bit, and the same number of function calls, on smooth, flat, steep and
one-sided functions (scipy is the reference here, not a dependency of the package's
start-up)."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq as scipy_brentq

from pipeline_fmu.roots import brentq

CASES = [
    (lambda x: x**3 - 2.0 * x - 5.0, 2.0, 3.0),
    (lambda x: math.cos(x) - x, 0.0, 1.0),
    (lambda x: math.exp(x) - 1e6, 0.0, 40.0),
    (lambda x: math.tanh(50.0 * (x - 0.3)), -1.0, 1.0),
    (lambda x: (x - 1e-3) ** 5, -2.0, 3.0),
    (lambda x: math.log(x) + 700.0, 1e-310, 1.0),
    (lambda x: x, -1.0, 0.0),  # a root at an end
    (lambda x: math.sinh(x) - 3.0 * x, 1.0, 5.0),
    (lambda x: 1.0 / (x - 0.5) if x != 0.5 else 0.0, 0.0, 1.0),  # a pole, sign change
]


class Counted:
    def __init__(self, f):
        self.f, self.n = f, 0

    def __call__(self, x):
        self.n += 1
        return self.f(x)


@pytest.mark.parametrize("k", range(len(CASES)))
@pytest.mark.parametrize("xtol", [2e-12, 1e-14, 1e-3])
def test_same_root_and_calls_as_scipy(k, xtol):
    f, a, b = CASES[k]
    ours, theirs = Counted(f), Counted(f)
    x = brentq(ours, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps, maxiter=500)
    y = scipy_brentq(theirs, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps, maxiter=500)
    assert x == y
    assert ours.n == theirs.n


def test_refusals():
    with pytest.raises(ValueError, match="different signs"):
        brentq(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(RuntimeError, match="no convergence"):
        brentq(lambda x: x**3 - 2.0 * x - 5.0, 2.0, 3.0, xtol=1e-300, maxiter=3)
