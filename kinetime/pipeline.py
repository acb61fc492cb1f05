"""The whole retime, stage by stage: timing, refit, IK, metrics, standards, collision.

:func:`retime` is the Python API the ``kinetime retime`` command is a thin shell over.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .errors import ConfigError
from .ik import IKSolver
from .limits import Limits, resolve_limits
from .refit import Refit, original_spline, refit
from .robot import Robot
from .roles import Roles, joint_matrix
from .spline import PeriodicSpline, fit_periodic, uniform_grid, winding
from .standards import Metrics, StandardResult, measure, standard_one, standard_three
from .timing import DieArea, DistrictParams, Timing, plan_timing
from .trajectory import Trajectory


@dataclass(frozen=True)
class Group:
    """Metrics of a group of channels (task channels, or joints) before and after.

    Attributes:
        names: channel or joint names.
        before: the original cycle as a spline over P_M.
        after: the retimed cycle as a spline over P_S.
        metrics_before: f1, f2, peaks of ``before``.
        metrics_after: the same of ``after``.
    """

    names: tuple[str, ...]
    before: PeriodicSpline
    after: PeriodicSpline
    metrics_before: Metrics
    metrics_after: Metrics


@dataclass(frozen=True)
class RetimeResult:
    """What one retime produced.

    Attributes:
        timing: the new time of every sample, with the districts and their parameters.
        refit: the retimed channels (task channels and redundant joints, or every column).
        output: the retimed cycle on the uniform grid: every joint, then the task channels.
        channels: metrics of the retimed channels.
        joints: metrics of every joint (robot runs), else None.
        limits: a_max, j_max of every channel and joint.
        standards: "I", "II", "III" -> verdict and figures ("II" only with a cell to check).
        extra: further report sections (ik, collision, tuning, robot), JSON-ready.
        seconds: compute time per stage [s], and "total".
    """

    timing: Timing
    refit: Refit
    output: Trajectory
    channels: Group
    joints: Group | None
    limits: Limits
    standards: dict[str, StandardResult]
    extra: dict = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """True when every standard holds."""
        return all(s.passed for s in self.standards.values())

    @property
    def grid(self) -> np.ndarray:
        """The output times [s], shape (n_out,)."""
        return self.output.times


class _Clock:
    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._t = time.perf_counter()
        self._start = self._t

    def lap(self, stage: str) -> None:
        now = time.perf_counter()
        self.seconds[stage] = self.seconds.get(stage, 0.0) + now - self._t
        self._t = now

    def total(self) -> dict[str, float]:
        return {**self.seconds, "total": time.perf_counter() - self._start}


def retime(
    trajectory: Trajectory,
    line_period: float,
    die_areas: list[DieArea] | tuple[DieArea, ...],
    districts: list[DistrictParams] | tuple[DistrictParams, ...] = (),
    *,
    dt: float | None = None,
    limits: dict[str, dict[str, float]] | None = None,
) -> RetimeResult:
    """Retime every column of ``trajectory`` as an independent axis (no robot).

    Args:
        trajectory: one cycle, uniformly sampled.
        line_period: P_S [s].
        die_areas: sample windows whose timing is kept.
        districts: per-district allocation parameters, in cycle order after ``die_areas[0]``.
        dt: output grid step [s]; default the input's t_M.
        limits: name -> {"a_max", "j_max"} from a limits file; others default to the original's
            peaks times the margin.
    """
    clock = _Clock()
    dt_out = _output_step(dt, trajectory.dt)
    timing = plan_timing(
        trajectory.n_samples, trajectory.dt, line_period, list(die_areas), list(districts)
    )
    clock.lap("timing")
    fitted = refit(trajectory.values, timing)
    before = original_spline(trajectory.values, trajectory.dt)
    clock.lap("refit")
    grid = uniform_grid(timing.line_period, dt_out)
    output = Trajectory(dt_out, trajectory.names, fitted.spline(grid))
    clock.lap("resample")
    group = make_group(trajectory.names, before, fitted.spline, trajectory.dt, dt_out)
    lim = resolve_limits(
        group.names, group.metrics_before.a_peak, group.metrics_before.j_peak, limits
    )
    standards = {
        "I": standard_one(group.names, group.metrics_before, group.metrics_after, lim),
        "III": standard_three(group.names, group.metrics_before, group.metrics_after, lim),
    }
    clock.lap("metrics")
    return RetimeResult(timing, fitted, output, group, None, lim, standards, {}, clock.total())


def make_group(
    names: tuple[str, ...],
    before: PeriodicSpline,
    after: PeriodicSpline,
    dt_before: float,
    dt_after: float,
) -> Group:
    """Measure a group of channels before and after."""
    return Group(names, before, after, measure(before, dt_before), measure(after, dt_after))


def retime_robot(
    trajectory: Trajectory,
    robot: Robot,
    roles: Roles,
    line_period: float,
    die_areas: list[DieArea] | tuple[DieArea, ...],
    districts: list[DistrictParams] | tuple[DistrictParams, ...] = (),
    *,
    dt: float | None = None,
    limits: dict[str, dict[str, float]] | None = None,
    ik_seed: dict[str, float] | None = None,
) -> RetimeResult:
    """Retime a robot's cycle: the task channels and redundant joints by the method, the other
    joints by IK at every output sample, then every joint refitted and measured.

    Args:
        trajectory: joint-space input, or the task channels plus the redundant joints.
        robot: the model.
        roles: the joints' roles (see :func:`~kinetime.roles.resolve_roles`).
        line_period, die_areas, districts, dt, limits: as for :func:`retime`.
        ik_seed: joint name -> value whose IK branch the task-form input follows (default: the
            middle of each joint's range).
    """
    clock = _Clock()
    dt_out = _output_step(dt, trajectory.dt)
    solver = IKSolver(robot, roles.task, roles.solved)
    original_q = original_joints(trajectory, robot, roles, solver, ik_seed)
    channels = channel_values(trajectory, robot, roles, original_q)
    clock.lap("ik_original")
    timing = plan_timing(
        trajectory.n_samples, trajectory.dt, line_period, list(die_areas), list(districts)
    )
    clock.lap("timing")
    n_ch = len(roles.channels)
    samples = np.hstack([channels, original_q])
    units = {**roles.task.units(), **{j.name: j.unit for j in robot.joints}}
    angular = np.array([units[n] == "rad" for n in roles.channels + robot.joint_names])
    drift = winding(samples, angular)
    fitted_all = refit(samples, timing, drift)
    fitted = Refit(
        fitted_all.spline.columns(0, n_ch),
        fitted_all.ignored,
        fitted_all.ignored_displacement[:n_ch],
    )
    before = original_spline(samples, trajectory.dt, drift)
    clock.lap("refit")
    grid = uniform_grid(timing.line_period, dt_out)
    on_grid = fitted_all.spline(grid)
    targets, seeds = on_grid[:, : roles.task.dim], on_grid[:, n_ch:]
    for k, name in enumerate(roles.redundant):
        seeds[:, robot.joint_names.index(name)] = on_grid[:, roles.task.dim + k]
    solved = solver.solve(targets, seeds, grid)
    joints_out = solved.values
    clock.lap("ik")
    joint_spline = fit_periodic(grid, joints_out, timing.line_period, drift[n_ch:])
    fk_error, between = fk_check(
        robot,
        roles.task,
        joints_out,
        on_grid[:, : roles.task.dim],
        grid,
        joint_spline,
        fitted.spline,
    )
    clock.lap("fk_check")
    names = robot.joint_names
    ch_group = make_group(
        roles.channels, before.columns(0, n_ch), fitted.spline, trajectory.dt, dt_out
    )
    jt_group = make_group(
        names, before.columns(n_ch, n_ch + len(names)), joint_spline, trajectory.dt, dt_out
    )
    all_names, mb, ma = _merge(ch_group, jt_group, roles.redundant)
    lim = resolve_limits(all_names, mb.a_peak, mb.j_peak, limits)
    standards = {
        "I": standard_one(all_names, mb, ma, lim),
        "III": standard_three(all_names, mb, ma, lim),
    }
    clock.lap("metrics")
    output = Trajectory(dt_out, names + roles.task.channels, np.hstack([joints_out, targets]))
    extra = {
        "robot": {
            "urdf": str(robot.urdf),
            "name": robot.name,
            "tool": robot.tool_name,
            "task": list(roles.task.channels),
            "redundant": list(roles.redundant),
            "solved": list(roles.solved),
            "held": roles.held,
            "input": roles.form,
        },
        "ik": {
            "max_error": fk_error,
            "max_error_between_samples": between,
            "failures": 0,
            "iterations": solved.iterations,
            "tolerance": 1e-9,
        },
        "units": units,
    }
    return RetimeResult(
        timing, fitted, output, ch_group, jt_group, lim, standards, extra, clock.total()
    )


def original_joints(
    trajectory: Trajectory,
    robot: Robot,
    roles: Roles,
    solver: IKSolver,
    ik_seed: dict[str, float] | None = None,
) -> np.ndarray:
    """Every joint of the original cycle, shape (n, n_joints): from the CSV, or by IK."""
    q = joint_matrix(robot, roles, trajectory.names, trajectory.values)
    if roles.form == "joints":
        return q
    start = robot.mid_values()
    for name, value in (ik_seed or {}).items():
        start[robot.joint_names.index(name)] = value
    targets = trajectory.select(roles.task.channels).values
    return solver.solve_path(targets, q, start, trajectory.times).values


def channel_values(
    trajectory: Trajectory, robot: Robot, roles: Roles, joints: np.ndarray
) -> np.ndarray:
    """The retimed channels of the original: task channels (FK of joint input) + redundant."""
    if roles.form == "joints":
        task = robot.task_values(joints, roles.task)
    else:
        task = trajectory.select(roles.task.channels).values
    red = [robot.joint_names.index(n) for n in roles.redundant]
    return np.hstack([task, joints[:, red]])


def fk_check(
    robot, task, joints, targets, grid, joint_spline, channel_spline
) -> tuple[float, float]:
    """FK of the output joints against the retimed path: the largest task-space error at the
    output samples, and halfway between them (joint spline against channel spline)."""
    at = np.abs(robot.task_values(joints, task) - targets).max()
    mid = grid + 0.5 * (grid[1] - grid[0])
    mid = mid[mid < channel_spline.period]
    path = channel_spline(mid)[:, : task.dim]
    between = np.abs(_wrap_task(robot.task_values(joint_spline(mid), task) - path, task)).max()
    return float(at), float(between)


def _wrap_task(diff: np.ndarray, task) -> np.ndarray:
    k = len(task.positions)
    diff = diff.copy()
    diff[:, k:] = (diff[:, k:] + np.pi) % (2 * np.pi) - np.pi
    return diff


def _merge(channels: Group, joints: Group, redundant: tuple[str, ...]):
    """Names and metrics of the channels and the joints not already among them."""
    keep = [i for i, n in enumerate(joints.names) if n not in redundant]
    names = channels.names + tuple(joints.names[i] for i in keep)

    def cat(a: Metrics, b: Metrics) -> Metrics:
        return Metrics(
            *(
                np.concatenate([getattr(a, f), getattr(b, f)[keep]])
                for f in ("f1", "f2", "a_peak", "j_peak", "sharpness")
            )
        )

    return (
        names,
        cat(channels.metrics_before, joints.metrics_before),
        cat(channels.metrics_after, joints.metrics_after),
    )


def _output_step(dt: float | None, dt_in: float) -> float:
    if dt is None:
        return dt_in
    if not (np.isfinite(dt) and dt > 0):
        raise ConfigError(f"--dt {dt} must be a positive step in seconds, e.g. --dt 0.001", "--dt")
    return float(dt)
