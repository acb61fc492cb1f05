"""The path-exact warp allocation: its increments, its optimiser's gradient, and the search
weighing it against the normal curve."""

import pickle

import numpy as np
import pytest
from helpers import ROOT, feeder5_problem

from kinetime.allocation import ALLOCATIONS
from kinetime.allocation.scoring import whole_score
from kinetime.allocation.search import search
from kinetime.allocation.warp import WarpCost, WarpShape, optimise_district
from kinetime.pipeline import retime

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
    assert sent.params == with_warp.params and sent.without_warp is None
    assert "warp" in ALLOCATIONS
