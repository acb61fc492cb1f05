"""The prepared problem's IK of retimed columns: kept for a repeat of the same input (the
search's verdict and the final run solve the chosen parameters' output grid alike)."""

import numpy as np
import pytest
from helpers import ROOT, feeder5_problem

from kinetime.method.spline import uniform_grid
from kinetime.run.problem import KEPT_SOLVES

EXAMPLE = ROOT / "examples" / "feeder5"


@pytest.fixture(scope="module")
def problem():
    return feeder5_problem()[0]


def test_a_repeated_solve_is_the_same_result_and_another_input_is_solved(problem):
    fitted = problem.refit(problem.timing([]))
    grid = uniform_grid(problem.line_period, problem.trajectory.dt)[:600]
    on_grid = fitted.spline(grid)
    first = problem.solve_joints(on_grid, grid)
    assert problem.solve_joints(on_grid.copy(), grid.copy()) is first  # equal bytes: kept
    assert not first.values.flags.writeable
    assert first.residual.max() < 1e-9
    moved = on_grid.copy()
    moved[0, 0] += 1e-9  # one target a nanometre away: solved again
    other = problem.solve_joints(moved, grid)
    assert other is not first and np.abs(other.values - first.values).max() < 1e-6
    for k in range(KEPT_SOLVES):  # the oldest is dropped
        problem.solve_joints(on_grid[: 10 + k], grid[: 10 + k])
    assert problem.solve_joints(on_grid, grid) is not first
