"""The warp's line search against scipy's (MINPACK's dcsrch, which scipy's BFGS runs first):
the same step and value bit for bit, or the same failure."""

import math

import pytest

from kinetime.linesearch import wolfe_search

CASES = [
    # phi, its derivative, the first step: quadratics, a quartic valley, a steep and a flat
    # start, a step far too long and one far too short (the bracket grows, then shrinks)
    (lambda a: (a - 0.3) ** 2, lambda a: 2 * (a - 0.3), 1.0),
    (lambda a: (a - 3.0) ** 2, lambda a: 2 * (a - 3.0), 1e-3),
    (lambda a: (a - 1e-4) ** 2, lambda a: 2 * (a - 1e-4), 50.0),
    (lambda a: (a * a - 2) ** 2 - 4 * a, lambda a: 4 * a * (a * a - 2) - 4, 1.0),
    (lambda a: math.exp(-a) + 0.01 * a * a, lambda a: -math.exp(-a) + 0.02 * a, 1.0),
    (lambda a: -a / (1 + a * a), lambda a: (a * a - 1) / (1 + a * a) ** 2, 10.0),
    (lambda a: -math.sin(3 * a) + 0.1 * a * a, lambda a: -3 * math.cos(3 * a) + 0.2 * a, 2.0),
    (lambda a: (a - 5.0) ** 2, lambda a: 2 * (a - 5.0), 1e-6),
    (
        lambda a: 1 - math.exp(-50 * (a - 0.2) ** 2),
        lambda a: 100 * (a - 0.2) * math.exp(-50 * (a - 0.2) ** 2),
        1.0,
    ),
]


@pytest.mark.parametrize("case", range(len(CASES)))
def test_the_line_search_takes_scipys_steps(case):
    from scipy.optimize._dcsrch import DCSRCH

    phi, slope, first = CASES[case]
    tried = []

    def traced(a):
        tried.append(a)
        return phi(a)

    ours = wolfe_search(traced, slope, phi(0.0), slope(0.0), first)
    ours_tried, tried[:] = list(tried), []
    search = DCSRCH(traced, slope, 1e-4, 0.9, 1e-14, 1e-100, 1e100)
    step, value, _, task = search(first, phi0=phi(0.0), derphi0=slope(0.0), maxiter=100)
    if step is None:
        assert ours is None, task
    else:
        assert ours == (step, value)
    assert ours_tried == tried  # every trial step the same


def test_a_search_uphill_fails():
    assert wolfe_search(lambda a: a, lambda a: 1.0, 0.0, 1.0, 1.0) is None


def test_a_nan_slope_and_the_iteration_limit_are_scipys():
    from scipy.optimize._dcsrch import DCSRCH

    def phi(a):
        return (a - 1) ** 2

    def slope(a):
        return math.nan if 0.2 < a < 0.3 else 2 * (a - 1)

    want = DCSRCH(phi, slope, 1e-4, 0.9, 1e-14, 1e-100, 1e100)(0.25, phi0=1.0, derphi0=-2.0)
    assert wolfe_search(phi, slope, 1.0, -2.0, 0.25) == tuple(want[:2])

    def traced(tried):
        return lambda a: tried.append(a) or (a - 5) ** 2

    for limit in (1, 2, 5):  # a far minimum: the step grows, and the limit stops it
        ours, theirs = [], []
        wolfe_search(traced(ours), lambda a: 2 * (a - 5), 25.0, -10.0, 1e-6, iterations=limit)
        search = DCSRCH(traced(theirs), lambda a: 2 * (a - 5), 1e-4, 0.9, 1e-14, 1e-100, 1e100)
        search(1e-6, phi0=25.0, derphi0=-10.0, maxiter=limit)
        assert ours == theirs and len(ours) == limit
