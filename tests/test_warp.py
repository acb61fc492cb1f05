"""The path-exact warp allocation: its increments, its optimiser's gradient, and the search
weighing it against the normal curve."""

import math
import pickle

import numpy as np
import pytest
from helpers import ROOT, feeder5_problem

from kinetime.allocation import ALLOCATIONS
from kinetime.allocation.scoring import whole_score
from kinetime.allocation.search import search
from kinetime.allocation.warp import (
    COEFFICIENTS,
    LegendreBasis,
    WarpCost,
    WarpShape,
    nodes_on,
    optimise_district,
    warped_jerk,
)
from kinetime.method.limits import still
from kinetime.run.pipeline import retime

EXAMPLE = ROOT / "examples" / "feeder5"


@pytest.fixture(scope="module")
def problem():
    return feeder5_problem()


@pytest.mark.parametrize("coefficients", [(), (0.3, -0.5, 0.2)])
def test_increments_are_positive_sum_to_one_and_start_and_end_flat_to_third_order(coefficients):
    n = 400
    w = WarpShape(coefficients).weights(n)
    assert np.all(w >= 0) and w.sum() == pytest.approx(1.0, abs=1e-12)
    # T' - 1 ~ x^3 at the ends: the first increment is ~ (1/n)^4 of the whole, so the new
    # intervals (and their first two differences) join t_M without a jump
    assert w[0] < 50 * n**-4 and w[-1] < 50 * n**-4
    assert w[:3].tolist() == sorted(w[:3].tolist())
    if not coefficients:  # the closed form I_x(4, 4) is symmetric about x = 1/2
        assert w[: n // 2].sum() == pytest.approx(0.5, abs=1e-12)


def test_the_gradient_is_the_cost_s_derivative(problem):
    cost = WarpCost(problem[0], problem[0].timing([]).districts[1])
    c = 0.3 * np.random.default_rng(0).standard_normal(10)
    h = 1e-6
    fd = np.array([(cost(c + e) - cost(c - e)) / (2 * h) for e in np.eye(10) * h])
    assert np.abs(cost.gradient(c) - fd).max() <= 1e-6 * np.abs(fd).max()


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("scale", [800.0, 1e4])
def test_large_coefficients_neither_overflow_nor_warn(problem, scale):
    """An optimiser's trial step far out (exp(800) overflows a float): the cost, its gradient
    and the weights stay finite, with no RuntimeWarning, and the gradient is still the cost's
    derivative."""
    cost = WarpCost(problem[0], problem[0].timing([]).districts[1])
    c = np.zeros(COEFFICIENTS)
    c[0], c[3] = scale, -0.5 * scale
    value, gradient = cost.value_and_gradient(c)
    assert np.isfinite(value) and np.all(np.isfinite(gradient))
    h = 1e-6 * scale
    fd = np.array([(cost(c + e) - cost(c - e)) / (2 * h) for e in np.eye(10) * h])
    assert np.abs(gradient - fd).max() <= 1e-4 * np.abs(fd).max()
    w = WarpShape(tuple(c)).weights(400)
    assert np.all(w >= 0) and w.sum() == pytest.approx(1.0, abs=1e-12)
    # the shape's bulk sits where P_1 - P_4 / 2 of 2x - 1 is largest, near x = 1
    assert w[-100:].sum() > 0.99


def test_the_legendre_terms_of_2x_minus_1_and_their_x_derivatives_by_hand():
    """P_2(u) = (3u^2 - 1) / 2 and P_3(u) = (5u^3 - 3u) / 2 with u = 2x - 1: by the chain rule
    dP/dx = 2 P'(u), d2P/dx2 = 4 P''(u)."""
    x = np.linspace(0.0, 1.0, 37)
    u = 2 * x - 1
    basis = LegendreBasis(x, 10)
    assert np.allclose(basis.v0[:, 0], u) and np.allclose(basis.v1[:, 0], 2.0)
    assert np.allclose(basis.v2[:, 0], 0.0)
    assert np.allclose(basis.v0[:, 1], (3 * u**2 - 1) / 2, atol=1e-14)
    assert np.allclose(basis.v1[:, 1], 2 * 3 * u) and np.allclose(basis.v2[:, 1], 4 * 3.0)
    assert np.allclose(basis.v0[:, 2], (5 * u**3 - 3 * u) / 2, atol=1e-14)
    assert np.allclose(basis.v1[:, 2], 2 * (15 * u**2 - 3) / 2)
    assert np.allclose(basis.v2[:, 2], 4 * 15 * u)
    assert np.allclose(basis.v0[-1], 1.0) and np.allclose(basis.v0[0], (-1.0) ** np.arange(1, 11))


def test_the_cost_is_the_scaled_sum_of_the_warped_jerks_squared(problem):
    """The Gram-matrix form equals the chain rule's jerk of every moving column at the
    midpoints of the district's intervals, summed as the docstring says."""
    p = problem[0]
    d = p.timing([]).districts[1]
    c = 0.3 * np.random.default_rng(1).standard_normal(COEFFICIENTS)
    dt, n = p.trajectory.dt, d.intervals
    s, weight = nodes_on(d.start * dt, n, dt, per=1)  # the midpoints, weight dt
    assert np.allclose(s, d.start * dt + (np.arange(n) + 0.5) * dt, rtol=0, atol=1e-14)
    assert np.all(weight == dt)
    length = n * dt
    cols = p.measured
    m = p.metrics.take(cols)
    scale = np.where(still(m.span, m.f2), 0.0, 1 / (p.trajectory.period * m.f2**2))
    g0, g1, g2 = LegendreBasis((s - d.start * dt) / length, COEFFICIENTS).terms(c, 3)
    mass_x, mass_w = nodes_on(0.0, 64, 1 / 64)
    k = d.extra_time / (mass_w @ LegendreBasis(mass_x, COEFFICIENTS).terms(c, 3)[0])
    rates = (1 + k * g0 / length, k * g1 / length**2, k * g2 / length**3)
    jerk = warped_jerk(*(p.original(s, o)[:, cols] for o in (1, 2, 3)), rates)
    want = dt * rates[0] @ (jerk**2 @ scale)
    assert np.count_nonzero(scale) >= 2
    assert WarpCost(p, d)(c) == pytest.approx(want, rel=1e-12)


@pytest.mark.parametrize("order", [3, 4, 6])
def test_the_closed_form_blend_is_the_smoothstep_polynomial(order):
    """With no coefficients the increments are those of I_x(p + 1, p + 1), which is the
    polynomial sum_(j > p) C(2p + 1, j) x^j (1 - x)^(2p + 1 - j)."""
    n = 240
    x = np.linspace(0.0, 1.0, n + 1)
    m = 2 * order + 1
    poly = sum(math.comb(m, j) * x**j * (1 - x) ** (m - j) for j in range(order + 1, m + 1))
    w = WarpShape((), order).weights(n)
    assert np.abs(w - np.diff(poly)).max() <= 1e-15
    if order == 3:  # by hand at x = 1/4: (35 * 3^3 + 21 * 3^2 + 7 * 3 + 1) / 4^7
        assert WarpShape((), 3).weights(4)[0] == pytest.approx(1156 / 4**7, rel=1e-15)


@pytest.mark.parametrize("index", [0, 1])
def test_the_optimised_warp_is_a_stationary_point_of_its_cost(problem, index):
    """BFGS stops on its gradient test (the largest component at most 1e-6), below the
    closed-form blend's cost, not on its iteration limit or a failed line search."""
    p, cell = problem
    d = p.timing(list(cell.districts)).districts[index]
    c = np.asarray(optimise_district(p, d).coefficients)
    cost = WarpCost(p, d)
    assert np.abs(c).max() > 1e-3  # a warp, not the closed form kept
    assert np.abs(cost.gradient(c)).max() <= 1e-6 < np.abs(cost.gradient(np.zeros(10))).max()
    assert cost(c) < cost(np.zeros(COEFFICIENTS))
    rng = np.random.default_rng(index)
    assert all(cost(c + 1e-3 * rng.standard_normal(COEFFICIENTS)) > cost(c) for _ in range(5))


def test_the_optimised_warp_beats_the_closed_form_blend(problem):
    p, cell = problem
    d = p.timing(list(cell.districts)).districts[1]
    shape = optimise_district(p, d)
    cost = WarpCost(p, d)
    assert cost(np.asarray(shape.coefficients)) < 0.9 * cost(np.zeros(10))


def test_a_warped_retime_keeps_every_die_area_sample_and_interval(problem, tmp_path):
    p, cell = problem
    res = retime(p.trajectory, cell, robot=p.robot, allocation="warp")
    t = res.timing
    assert all(isinstance(d.params.shape, WarpShape) and d.params.ignore == 0 for d in t.districts)
    inside = np.concatenate([w.samples(t.n_samples)[:-1] for w in t.die_areas])
    assert np.all(np.abs(t.intervals[inside] - t.dt) < 1e-15)  # die-area timing untouched
    assert res.die_move.largest()["m"] < 1e-9 and res.die_move.largest()["rad"] < 1e-9
    assert res.passed


def test_the_search_weighs_the_warp_and_is_no_worse_for_it(problem):
    p, cell = problem
    dt = p.trajectory.dt
    with_warp = search(p, list(cell.districts), dt)
    without = search(p, list(cell.districts), dt, warp=False)
    assert whole_score(p, with_warp.params, dt) <= whole_score(p, without.params, dt) + 1e-12
    # the fallback of a run whose warps fail standard II: the same choice, nothing searched again
    fallback = with_warp.without_warp()
    assert fallback.params == without.params
    assert fallback.report.f2_score_chosen == without.report.f2_score_chosen
    assert without.without_warp is None
    sent = pickle.loads(pickle.dumps(with_warp))  # as a line's worker returns its result
    assert sent.params == with_warp.params
    # sent, the fallback keeps the finalists' figures and the search's counts, not its
    # windows: made again from the problem, the same choice, no candidate scored again
    with pytest.raises(RuntimeError, match="again"):
        sent.without_warp()
    counted = dict(sent.without_warp._counts)
    assert counted["refit"] + counted["ik"] == with_warp.report.candidates > 0
    again = sent.without_warp.again(p, dt)
    assert again.params == without.params == fallback.params
    assert again.report.f2_score_chosen == fallback.report.f2_score_chosen
    assert again.report.candidates == fallback.report.candidates == with_warp.report.candidates
    assert again.report.candidates_judged == fallback.report.candidates_judged
    assert "warp" in ALLOCATIONS
