"""The output joints of a robot run: IK's solution at every output sample checked by FK against
the retimed path, at the samples and halfway between them, and the output file's columns."""

from __future__ import annotations

import numpy as np

from ..method.spline import PeriodicSpline
from ..method.trajectory import Trajectory
from ..robot.ik import TOLERANCE as IK_TOLERANCE
from .evaluation import Evaluation
from .problem import Problem
from .result import IKReport

#: The FK check between output samples looks at every this many intervals.
MIDPOINT_STRIDE = 4


def ik_report(problem: Problem, done: Evaluation, channel_spline: PeriodicSpline) -> IKReport:
    """How well the evaluation's solved joints meet the retimed path ``channel_spline``."""
    task, values = problem.roles.task, done.solved.values
    targets = done.on_grid[:, : task.dim]
    at, between = fk_check(
        problem.robot, task, values, targets, done.grid, done.joint_spline, channel_spline
    )
    residual = done.solved.residual
    failures = int(np.sum(residual > IK_TOLERANCE))
    return IKReport(
        float(residual.max()), between, done.solved.iterations, IK_TOLERANCE, failures, at
    )


def joint_output(problem: Problem, done: Evaluation) -> Trajectory:
    """The output file's columns: every joint in URDF order, then the task channels (6-D:
    roll, pitch, yaw)."""
    robot, task = problem.robot, problem.roles.task
    columns = task.to_columns(done.on_grid[:, : task.dim])
    values = np.hstack([done.solved.values, columns])
    return Trajectory(done.dt_out, robot.joint_names + task.columns, values)


def fk_check(
    robot, task, joints, targets, grid, joint_spline, channel_spline
) -> tuple[float, float]:
    """FK of the output joints against the retimed path: the largest task-space error at the
    output samples, and halfway between them (joint spline against channel spline, at every
    MIDPOINT_STRIDE-th interval)."""
    at = task.residual(task.difference(robot.task_values(joints, task), targets)).max()
    mid = grid[::MIDPOINT_STRIDE] + 0.5 * (grid[1] - grid[0])
    mid = mid[mid < channel_spline.period]
    path = channel_spline(mid)[:, : task.dim]
    between = task.residual(task.difference(robot.task_values(joint_spline(mid), task), path)).max()
    return float(at), float(between)
