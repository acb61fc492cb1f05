"""A candidate's window figures (the search's scores) against the splines evaluated directly."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import feeder5_problem
from scipy.interpolate import make_interp_spline

from kinetime.allocation.scoring import Window, largest_ignore
from kinetime.method.spline import DEGREE, gauss_nodes
from kinetime.method.standards import sharpness
from kinetime.method.timing import DistrictParams, NormalCurve


@pytest.fixture(scope="module")
def feeder5():
    return feeder5_problem()


def _direct(win: Window, params: DistrictParams, solver, dt_out: float):
    """The figures from the refit's and the joints' derivative splines evaluated at the
    candidate's Gauss nodes and grid (no pieces)."""
    problem, cols = win.problem, win.cols
    t, drop = win.times(params), win.dropped(params)
    t0, t1 = t[win.inner[0] - win.idx[0]], t[win.inner[1] - win.idx[0]]
    knots = t[~drop]
    breaks = knots[(knots >= t0) & (knots <= t1)]
    nodes, weights = gauss_nodes(breaks)
    grid = np.arange(t0, t1, win.dt)
    spline = make_interp_spline(t[~drop], win.values[~drop], DEGREE)
    g = np.arange(t[0], t[-1], 2 * dt_out)
    q = problem.solve_joints(spline(g), g, solver).values
    joints = make_interp_spline(g, q, DEGREE)
    n_ch = problem.n_channels

    def evaluate(x, order):  # the derivative splines' values (see BSpline.derivative)
        ch = spline.derivative(order)(x).reshape(-1, spline.c.shape[1])
        jo = joints.derivative(order)(x).reshape(-1, joints.c.shape[1])
        return np.hstack([ch[:, :n_ch], jo])[:, cols]

    acc, jerk = evaluate(nodes, 2), evaluate(nodes, 3)
    return {
        "a2": weights @ acc**2,
        "j2": weights @ jerk**2,
        "a_peak": np.abs(acc).max(axis=0),
        "j_peak": np.abs(jerk).max(axis=0),
        "sharpness": sharpness(evaluate(grid, 3), win.dt),
    }


@pytest.mark.parametrize("ignore", [0, 150])
def test_window_figures_with_ik_are_the_splines_own(feeder5, ignore):
    """With the joints from IK (a finalist's score), the channels' acceleration and jerk from
    the refit's pieces and the joints' from their own fit's pieces, at the refit's Gauss nodes,
    equal the two splines evaluated there: the integrals, peaks and sharpness to 1e-11."""
    problem, cell = feeder5
    base = problem.timing(list(cell.districts))
    k = 1
    win = Window(problem, base.districts[k], largest_ignore(problem, base, k))
    params = DistrictParams(shape=NormalCurve(sigma=2.0, mu=0.5), ignore=ignore)
    solver, dt_out = problem.ik_solver(), problem.trajectory.dt
    got = win.score(params, solver, dt_out)
    want = _direct(win, params, solver, dt_out)
    for name, value in want.items():
        have = getattr(got, name)
        assert have.shape == (len(problem.measured),)
        assert np.all(np.abs(have - value) <= 1e-11 * np.abs(value)), name
    # the refit alone (no IK) scores the joints from their samples: other figures
    alone = win.score(params)
    assert not np.allclose(alone.j2[problem.n_channels :], got.j2[problem.n_channels :])
    assert np.allclose(alone.j2[: problem.n_channels], got.j2[: problem.n_channels], rtol=1e-9)
