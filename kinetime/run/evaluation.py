"""A whole retime evaluated for some district parameters: the timing, the refit of every column,
IK at every output sample, the joints refitted over P_S, the metrics on the output grid.

The search's verdict (:func:`~kinetime.allocation.verdict.judge`) evaluates its candidates so; the
chosen one's :class:`Evaluation` travels with the choice, and the final run
(:func:`~kinetime.run.pipeline.finish`) takes it as it is instead of computing it again.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..allocation.die_move import DieAreaMove, die_area_moves
from ..method.path_speed import PathSpeed, path_speed
from ..method.refit import Refit
from ..method.spline import PeriodicSpline, fit_periodic, uniform_grid
from ..method.standards import Metrics, measure
from ..method.timing import DistrictParams, Timing
from ..robot.ik import IKResult, IKSolver
from .problem import Problem


@dataclass(frozen=True)
class Evaluation:
    """A whole retime of a problem for ``params`` on the output grid of step ``dt_out``.

    Attributes:
        params: per district, in cycle order.
        dt_out: the output grid step [s].
        timing: eq. (1)-(8) for ``params``.
        refit: every column of the problem's ``samples`` refitted (joints: the quick estimate).
        grid: the output times [s], (n_out,).
        on_grid: ``refit`` at ``grid``, (n_out, n_columns).
        whole: the metrics of every column of ``refit`` on the output grid.
        solved: IK at every output sample (robot runs; else None).
        joint_spline: the solved joints refitted over P_S (robot runs; else None).
        joint_metrics: its metrics, every joint (robot runs; else None).
        die_move: the largest moves inside the die areas.
        path_speed: the slowest path speed and the problem's ``min_speed``.
    """

    params: tuple[DistrictParams, ...]
    dt_out: float
    timing: Timing = field(repr=False)
    refit: Refit = field(repr=False)
    grid: np.ndarray = field(repr=False)
    on_grid: np.ndarray = field(repr=False)
    whole: Metrics = field(repr=False)
    solved: IKResult | None = field(repr=False)
    joint_spline: PeriodicSpline | None = field(repr=False)
    joint_metrics: Metrics | None = field(repr=False)
    die_move: DieAreaMove = field(repr=False)
    path_speed: PathSpeed | None = field(default=None, repr=False)

    def of(self, params, dt_out: float) -> bool:
        """Whether this is the evaluation of ``params`` on the grid of step ``dt_out``."""
        return self.params == tuple(params) and self.dt_out == dt_out


def evaluate(
    problem: Problem,
    params: list[DistrictParams] | tuple[DistrictParams, ...],
    dt_out: float,
    solver: IKSolver | None = None,
) -> Evaluation:
    """The whole retime of ``problem`` with these district parameters.

    Args:
        solver: an IK solver to reuse (robot runs; else the problem's own).

    Raises:
        TimingError: the parameters make no timing. IKError: IK fails on the output grid.
    """
    timing = problem.timing(params)
    fitted = problem.refit(timing)
    n_ch = problem.n_channels
    grid = uniform_grid(timing.line_period, dt_out)
    on_grid = fitted.spline(grid)
    solved = joint_spline = joint_metrics = None
    if problem.robot is not None:
        solved = problem.solve_joints(on_grid, grid, solver)
        joint_spline = fit_periodic(grid, solved.values, timing.line_period, problem.drift[n_ch:])
        joint_metrics = measure(joint_spline, dt_out)
    channels = fitted.spline.columns(0, n_ch)
    return Evaluation(
        params=tuple(params),
        dt_out=dt_out,
        timing=timing,
        refit=fitted,
        grid=grid,
        on_grid=on_grid,
        whole=measure(fitted.spline, dt_out),
        solved=solved,
        joint_spline=joint_spline,
        joint_metrics=joint_metrics,
        die_move=die_area_moves(problem, timing, channels, joint_spline),
        path_speed=path_speed(timing, problem.min_speed),
    )
