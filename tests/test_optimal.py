"""The jerk-optimal allocation beyond the normal curve (--allocation optimal)."""

import numpy as np
import pytest
from helpers import (
    N_PAPER,
    P_M_PAPER,
    P_S_PAPER,
    PARAMS_PAPER,
    WINDOWS_PAPER,
    feeder5_problem,
    smooth_cycle,
)

from kinetime.allocation import ALLOCATIONS
from kinetime.allocation.optimal import SmoothShape, optimise
from kinetime.cell.reader import Cell
from kinetime.method.timing import DistrictParams, plan_timing
from kinetime.run.problem import prepare


def smooth_weights(n, shape):
    return SmoothShape(tuple(shape)).weights(n)


DT = P_M_PAPER / N_PAPER


def test_smooth_weights_are_positive_sum_to_one_and_start_and_end_flat():
    for shape in ((), (0.0, 0.7, -0.4, 0.2), (0.0, -2.0, 1.0)):
        w = smooth_weights(460, shape)
        assert np.all(w >= 0) and abs(w.sum() - 1) < 1e-14
        assert w[0] < 1e-3 * w.max() and w[-1] < 1e-3 * w.max()
        # zero slope at the ends: the first increments grow like x^2
        assert w[1] / w[0] == pytest.approx(9.0, rel=0.03)
    bell = smooth_weights(460, ())
    assert bell[1] / bell[0] == pytest.approx(
        (np.sin(1.5 * np.pi / 460) / np.sin(0.5 * np.pi / 460)) ** 2, rel=1e-12
    )


def test_increments_sum_to_the_extra_time_and_keep_the_die_areas():
    shape = (0.0, 0.8, -0.3, 0.1, 0.05)
    params = [
        DistrictParams(shape=SmoothShape(shape)),
        DistrictParams(shape=SmoothShape((0.0, -0.5))),
    ]
    t = plan_timing(N_PAPER, DT, P_S_PAPER, WINDOWS_PAPER, params)
    inc = t.intervals - DT
    assert abs(inc.sum() - (P_S_PAPER - P_M_PAPER)) < 1e-12
    assert np.all(inc >= 0)
    die = np.r_[531:1846, 2306:3552]
    assert np.array_equal(t.intervals[die], np.full(len(die), DT))
    for d in t.districts:  # joins the die-area timing smoothly: increments start near zero
        idx = d.interval_indices(N_PAPER)
        assert inc[idx[0]] < 1e-3 * inc[idx].max() and inc[idx[-1]] < 1e-3 * inc[idx].max()
        assert abs(inc[idx].sum() - d.extra_time) < 1e-12


def test_beats_the_normal_curve_on_a_hand_made_case():
    traj = smooth_cycle(channels=3)
    cell = Cell(line_period=P_S_PAPER, die_areas=tuple(WINDOWS_PAPER))
    problem = prepare(traj, cell)
    choice = optimise(problem, list(PARAMS_PAPER), DT)
    _, _, normal = problem.evaluate(list(PARAMS_PAPER))
    _, fitted, best = problem.evaluate(list(choice.params))
    before = problem.metrics.f2
    assert np.sum(best.f2 / before) < np.sum(normal.f2 / before)  # smoother over the channels
    assert choice.report.f2_score_chosen < choice.report.f2_score_given
    assert len(fitted.ignored) == 0  # every sample keeps its value
    # the verdict it predicts is the final run's: f1 and f2 of the channels, by the standards
    assert choice.report.verdict.f2_score == pytest.approx(np.sum(best.f2 / before), rel=1e-12)
    assert choice.report.verdict.die_move.largest() == {"m": 0.0, "rad": 0.0}  # unit-free columns


def test_an_optimal_shape_predicted_to_fail_falls_back_to_the_best_passing_one():
    """With j_max at 1.1x the original's peaks, the optimal shape's jerk (up to 1.2x) is
    predicted to fail standard I; the normal search's choice passes, and the chooser takes it,
    saying why. Where nothing passes (a_max far below every peak), it keeps the optimal shape
    and says so."""
    problem, cell = feeder5_problem()
    m = problem.metrics.take(problem.measured)
    dt, given = problem.trajectory.dt, list(cell.districts)

    def with_limits(a_factor, j_factor):
        lim = {
            n: {"a_max": a_factor * a, "j_max": j_factor * j}
            for n, a, j in zip(problem.names, m.a_peak, m.j_peak, strict=True)
        }
        return prepare(problem.trajectory, cell, problem.robot, problem.roles, lim)

    tight = with_limits(1.25, 1.1)
    alone = optimise(tight, given, dt)
    assert not alone.report.verdict.passed
    assert any("j_max" in f for f in alone.report.verdict.failed)
    chosen = ALLOCATIONS["optimal"].choose(tight, given, dt, True)
    assert chosen.report.verdict.passed and chosen.report.allocation == "optimal"
    assert chosen.report.kept.startswith("the normal search's choice: the optimal shape is")
    assert not any(isinstance(p.shape, SmoothShape) for p in chosen.params)
    hopeless = with_limits(0.1, 1.1)
    kept = ALLOCATIONS["optimal"].choose(hopeless, given, dt, True)
    assert all(isinstance(p.shape, SmoothShape) for p in kept.params)
    assert "kept, as the normal search found no passing shape either" in kept.report.kept
