"""The whole retime, stage by stage: timing, refit, IK, metrics, standards, collision.

:func:`retime` is the Python API the ``kinetime retime`` command is a thin shell over.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from .cell.reader import Cell
from .errors import ConfigError
from .limits import Limits
from .problem import Problem, prepare
from .refit import Refit
from .robot.ik import IKSolver
from .robot.model import Robot
from .robot.roles import Roles, resolve_roles
from .spline import PeriodicSpline, fit_periodic, uniform_grid
from .standards import Metrics, StandardResult, measure, standard_one, standard_three
from .timing import DieArea, DistrictParams, Timing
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
    cell: Cell | None = None,
    *,
    robot: Robot | None = None,
    roles: Roles | None = None,
    line_period: float | None = None,
    die_areas: list[DieArea] | tuple[DieArea, ...] | None = None,
    districts: list[DistrictParams] | tuple[DistrictParams, ...] | None = None,
    dt: float | None = None,
    limits: dict[str, dict[str, float]] | None = None,
    tune: bool | None = None,
    allocation: str = "normal",
    progress: Callable[[str], None] | None = None,
) -> RetimeResult:
    """Retime a cycle to the line period: the Python API behind ``kinetime retime``.

    Without a robot every column is an independent axis. With one, the task channels and the
    redundant joints are retimed and IK gives the other joints at every output sample; with
    stations or neighbours in the cell, standard II is checked with FCL.

    Args:
        trajectory: one cycle, uniformly sampled.
        cell: the cell file's content; the keyword arguments below override it.
        robot: the robot (see :class:`~kinetime.robot.Robot`), or None.
        roles: its joints' roles (see :func:`~kinetime.robot.roles.resolve_roles`).
        line_period: P_S [s].
        die_areas: sample windows whose timing is kept.
        districts: per-district parameters, in cycle order after ``die_areas[0]``.
        dt: output grid step [s]; default the input's t_M.
        limits: name -> {"a_max", "j_max"}; default the cell's limits file; names neither
            gives default to the original's peaks x margin.
        tune: choose the district parameters automatically (step 7); default the cell's.
        allocation: "normal" (the paper's curve) or "optimal" (a jerk-optimal smooth shape
            per district, see :mod:`~kinetime.allocation.optimal`; it replaces the search).
        progress: called with a short line per stage.
    """
    say = progress or (lambda _m: None)
    cell = cell or Cell()
    imports = _import_stages(robot is not None and bool(cell.stations or cell.neighbours))
    clock = _Clock()
    over = {}
    if line_period is not None:
        over["line_period"] = line_period
    if die_areas is not None:
        over["die_areas"] = tuple(die_areas)
    if districts is not None:
        over["districts"] = tuple(districts)
    if tune is not None:
        over["tune"] = tune
    cell = replace(cell, **over)
    if cell.line_period is None:
        raise ConfigError("no line period given; pass --line-period S or set line_period", "cell")
    dt_out = _output_step(dt, trajectory.dt)
    if limits is None and cell.limits is not None:
        from .limits import read_limits_file

        limits = read_limits_file(cell.limits)
    if robot is not None and roles is None:
        roles = resolve_roles(robot, trajectory.names, cell.redundant, cell.hold, cell.task)
    problem = prepare(trajectory, cell, robot, roles, limits)
    clock.lap("prepare")
    say(f"prepared the original cycle ({trajectory.n_samples} samples)")
    tuning_report = None
    params = list(cell.districts)
    if allocation not in ("normal", "optimal"):
        raise ConfigError(
            f"allocation {allocation!r} must be 'normal' or 'optimal'", "--allocation"
        )
    if allocation == "optimal":
        from .allocation.optimal import optimise

        choice = optimise(problem, params, dt_out)
        params, tuning_report = list(choice.params), choice.report
        clock.lap("search")
        say(f"optimal allocation: {choice.report['candidates']} evaluations")
    elif cell.tune:
        from .allocation.search import search

        choice = search(problem, params, dt_out)
        params, tuning_report = list(choice.params), choice.report
        clock.lap("search")
        say(f"searched {choice.report['candidates']} parameter sets")
    result = finish(problem, params, dt_out, cell, clock, say)
    result.seconds["imports"] = imports
    if tuning_report is not None:
        result.extra["tuning"] = tuning_report
    return result


def _import_stages(collision: bool) -> float:
    """Import the stages' libraries up front, so the stage timings are compute alone [s]."""
    start = time.perf_counter()
    import scipy.interpolate  # noqa: F401

    if collision:  # trimesh loads only for URDFs and dies with meshes
        import fcl  # noqa: F401
    return time.perf_counter() - start


def finish(
    problem: Problem,
    params: list[DistrictParams],
    dt_out: float,
    cell: Cell,
    clock: _Clock | None = None,
    say: Callable[[str], None] = lambda _m: None,
) -> RetimeResult:
    """The retime for chosen parameters: refit, IK at every output sample, the joints refitted,
    metrics, standards I and III, and standard II where the cell has bodies to check."""
    clock = clock or _Clock()
    timing = problem.timing(params)
    fitted_all = problem.refit(timing)
    n_ch = problem.n_channels
    fitted = Refit(
        fitted_all.spline.columns(0, n_ch),
        fitted_all.ignored,
        fitted_all.ignored_displacement[:n_ch],
    )
    before = problem.original
    clock.lap("refit")
    grid = uniform_grid(timing.line_period, dt_out)
    on_grid = fitted_all.spline(grid)
    ch_group = make_group(
        problem.channels,
        before.columns(0, n_ch),
        fitted.spline,
        problem.trajectory.dt,
        dt_out,
        problem.metrics.take(slice(0, n_ch)),
    )
    jt_group = None
    extra: dict = {"units": problem.units}
    robot, roles = problem.robot, problem.roles
    if robot is None:
        output = Trajectory(dt_out, problem.channels, on_grid[:, :n_ch])
    else:
        solver = IKSolver(robot, roles.task, roles.solved)
        targets, seeds = on_grid[:, : roles.task.dim], on_grid[:, n_ch:]
        for k, name in enumerate(roles.redundant):
            seeds[:, robot.joint_names.index(name)] = on_grid[:, roles.task.dim + k]
        solved = solver.solve(targets, seeds, grid)
        joints_out = solved.values
        clock.lap("ik")
        say(f"IK at {len(grid)} output samples")
        joint_spline = fit_periodic(grid, joints_out, timing.line_period, problem.drift[n_ch:])
        fk_error, between = fk_check(
            robot, roles.task, joints_out, targets, grid, joint_spline, fitted.spline
        )
        names = robot.joint_names
        jt_group = make_group(
            names,
            before.columns(n_ch, n_ch + len(names)),
            joint_spline,
            problem.trajectory.dt,
            dt_out,
            problem.metrics.take(slice(n_ch, n_ch + len(names))),
        )
        output = Trajectory(dt_out, names + roles.task.channels, np.hstack([joints_out, targets]))
        extra["_robot"] = robot
        extra["robot"] = {
            "urdf": str(robot.urdf),
            "name": robot.name,
            "tool": robot.tool_name,
            "task": list(roles.task.channels),
            "redundant": list(roles.redundant),
            "solved": list(roles.solved),
            "held": roles.held,
            "input": roles.form,
        }
        extra["ik"] = {
            "max_error": fk_error,
            "max_error_between_samples": between,
            "failures": 0,
            "iterations": solved.iterations,
            "tolerance": 1e-9,
        }
        clock.lap("fk_check")
    mb = _merged(ch_group, jt_group, problem)
    ma = _merged(ch_group, jt_group, problem, after=True)
    standards = {
        "I": standard_one(problem.names, mb, ma, problem.limits),
        "III": standard_three(problem.names, mb, ma, problem.limits),
    }
    clock.lap("metrics")
    if robot is not None and (cell.stations or cell.neighbours):
        from .cell.collision import interference, sweep
        from .cell.scene import build_scene

        scene = build_scene(robot, joint_spline, cell, timing.line_period)
        place = scene.placements(grid)
        clock.lap("scene")
        swept = sweep(
            scene, grid, cell.safety_margin, cell.pairs, timing.line_period, place, progress=say
        )
        standards["II"] = standard_two(swept)
        extra["collision"] = collision_report(swept)
        extra["_scene"] = scene
        clock.lap("collision")
        extra["_interference"] = interference(scene, grid, place)
        clock.lap("interference")
        say(f"collision sweep: {swept.exact_queries} exact distance queries")
    extra["die_areas_from"] = problem.die_areas_from
    return RetimeResult(
        timing,
        fitted,
        output,
        ch_group,
        jt_group,
        problem.limits,
        standards,
        extra,
        clock.total(),
    )


def standard_two(swept) -> StandardResult:
    """Standard II's verdict and figures from a sweep."""
    worst = swept.worst
    figures = {
        "min_clearance": None if worst is None else worst.clearance,
        "pair": None if worst is None else [worst.a, worst.b],
        "time": None if worst is None else worst.time,
        "margin": swept.margin if worst is None else worst.margin,
        "penetration": None if worst is None or worst.clearance >= 0 else -worst.clearance,
        "failing": [[p.a, p.b] for p in swept.pairs if not p.ok],
    }
    return StandardResult(swept.passed, figures)


def collision_report(swept) -> dict:
    """The closest approach per body pair, and the rules applied."""
    return {
        "samples": swept.samples,
        "exact_queries": swept.exact_queries,
        "mesh_queries": swept.mesh_queries,
        "geometry": swept.geometry,
        "safety_margin": swept.margin,
        "rules": [
            {"a": r.a, "b": r.b, "margin": r.margin, "exclude": r.exclude, "reason": r.reason}
            for r in swept.rules
        ],
        "pairs": [
            {
                "a": p.a,
                "b": p.b,
                "clearance": p.clearance,
                "time": p.time,
                "margin": p.margin,
                "excluded": p.excluded,
                "refined": p.exact,
                "measured": p.measured,
            }
            for p in swept.pairs
        ],
    }


def make_group(
    names: tuple[str, ...],
    before: PeriodicSpline,
    after: PeriodicSpline,
    dt_before: float,
    dt_after: float,
    metrics_before: Metrics | None = None,
) -> Group:
    """Measure a group of channels before (unless already measured) and after."""
    mb = metrics_before if metrics_before is not None else measure(before, dt_before)
    return Group(names, before, after, mb, measure(after, dt_after))


#: The FK check between output samples looks at every this many intervals.
MIDPOINT_STRIDE = 4


def fk_check(
    robot, task, joints, targets, grid, joint_spline, channel_spline
) -> tuple[float, float]:
    """FK of the output joints against the retimed path: the largest task-space error at the
    output samples, and halfway between them (joint spline against channel spline, at every
    MIDPOINT_STRIDE-th interval)."""
    at = np.abs(_wrap_task(robot.task_values(joints, task) - targets, task)).max()
    mid = grid[::MIDPOINT_STRIDE] + 0.5 * (grid[1] - grid[0])
    mid = mid[mid < channel_spline.period]
    path = channel_spline(mid)[:, : task.dim]
    between = np.abs(_wrap_task(robot.task_values(joint_spline(mid), task) - path, task)).max()
    return float(at), float(between)


def _wrap_task(diff: np.ndarray, task) -> np.ndarray:
    k = len(task.positions)
    diff = diff.copy()
    diff[:, k:] = (diff[:, k:] + np.pi) % (2 * np.pi) - np.pi
    return diff


def _merged(
    channels: Group, joints: Group | None, problem: Problem, after: bool = False
) -> Metrics:
    """Metrics of the measured names: the channels, then the joints that are not channels."""
    pick = (lambda g: g.metrics_after) if after else (lambda g: g.metrics_before)
    if joints is None:
        return pick(channels)
    redundant = set(problem.roles.redundant)
    keep = [i for i, n in enumerate(joints.names) if n not in redundant]
    return Metrics.concatenate([pick(channels), pick(joints).take(keep)])


def _output_step(dt: float | None, dt_in: float) -> float:
    if dt is None:
        return dt_in
    if not (np.isfinite(dt) and dt > 0):
        raise ConfigError(f"--dt {dt} must be a positive step in seconds, e.g. --dt 0.001", "--dt")
    return float(dt)
