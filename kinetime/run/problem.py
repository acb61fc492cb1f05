"""A retime problem, prepared once: the original cycle's channels, joints, splines and metrics,
its die areas and limits. Candidate district parameters are then evaluated cheaply against it
(the search of step 7 does so many times); the pipeline finishes the chosen one.

The retimed channels are the task channels plus the redundant joints (robot runs) or every
column (robot-free runs). For a quick estimate of the joints, their original samples are refitted
at the new sample times like the channels: each sample keeps its pose, so it keeps its joints.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..cell.model import MAX_DIE_MOVE, Payload
from ..cell.reader import Cell
from ..errors import IKError, RobotError, TimingError
from ..method.limits import Limits, resolve_limits
from ..method.refit import Refit, original_spline, refit
from ..method.spline import PeriodicSpline, fit_periodic, winding
from ..method.standards import Metrics, measure
from ..method.timing import DieArea, DistrictParams, Timing, die_areas_from_x, plan_timing
from ..method.trajectory import Trajectory
from ..robot.ik import IKResult, IKSolver
from ..robot.joint_range import OutsideRange, outside_range, refuse_outside, widened_bounds
from ..robot.model import Robot
from ..robot.rank import check_rank
from ..robot.roles import Roles, joint_matrix
from ..robot.tasks import Task

ANGLE_CHANNELS = ("roll", "pitch", "yaw")
POSITION_CHANNELS = ("x", "y", "z")


@dataclass(frozen=True)
class Problem:
    """Everything about the original cycle a retime needs.

    Attributes:
        trajectory: the input cycle.
        line_period: P_S [s].
        die_areas: the windows (given, or found from the stations' ``die_area_x``).
        die_areas_from: "cell", "options" or "die_area_x".
        channels: names of the retimed channels.
        joint_names: every joint of the robot (empty without one).
        samples: channels then joints at every original sample, (n, n_channels + n_joints).
        drift: per column of ``samples``, the gain per cycle of winding angles.
        units: name -> "m", "rad" or "" (robot-free columns of unknown unit).
        original: the original cycle's spline of ``samples`` over P_M.
        metrics: its metrics per column.
        names: the measured names: channels, then the joints that are not channels.
        limits: a_max, j_max of every measured name.
        robot: the robot, or None.
        roles: the joints' roles, or None.
        max_die_move: the largest move allowed inside the die areas, [m, rad].
        outside_range: the joints the input takes outside their URDF range (the cell's
            ``limits_outside = "report"``; else such an input is refused).
        ik_bounds: (lower, upper) per joint that IK keeps the output inside: the URDF's
            ranges, grown to hold an input the cell allows outside them; None: the URDF's.
        warp: the search weighs each district's path-exact warp (the cell's ``warp``).
        visits: the die areas' visits under presses of given phase
            (:class:`~kinetime.run.press_windows.DieVisit`), for an allocation that
            moves the die areas in line time; empty unless it asked for them.
        payload: what the tool carries (the cell's ``[payload]``), for the joint torques.
        auto_phased: a press with an upper die is phased after the retime (``phase_deg =
            "auto"``): an allocation that keeps the die areas' line times cannot know them.
        min_speed: the slowest path speed allowed, a fraction of the original's (the cell's
            ``min_speed``), or None.
    """

    trajectory: Trajectory
    line_period: float
    die_areas: tuple[DieArea, ...]
    die_areas_from: str
    channels: tuple[str, ...]
    joint_names: tuple[str, ...]
    samples: np.ndarray = field(repr=False)
    drift: np.ndarray = field(repr=False)
    units: dict[str, str]
    original: PeriodicSpline = field(repr=False)
    metrics: Metrics = field(repr=False)
    names: tuple[str, ...]
    limits: Limits
    robot: Robot | None = None
    roles: Roles | None = None
    max_die_move: tuple[float, float] = MAX_DIE_MOVE
    outside_range: tuple[OutsideRange, ...] = ()
    ik_bounds: tuple[np.ndarray, np.ndarray] | None = field(default=None, repr=False)
    warp: bool = True
    visits: tuple = ()
    payload: Payload | None = None
    auto_phased: bool = False
    min_speed: float | None = None

    @property
    def n_channels(self) -> int:
        return len(self.channels)

    @property
    def measured(self) -> np.ndarray:
        """Column indices of ``samples`` that ``names`` measure, in that order."""
        redundant = set(self.roles.redundant) if self.roles else set()
        joints = [self.n_channels + i for i, n in enumerate(self.joint_names) if n not in redundant]
        return np.array(list(range(self.n_channels)) + joints, dtype=int)

    @property
    def moving(self) -> np.ndarray:
        """Per measured column, whether it moves: a column constant over the cycle (a held
        joint; no drift) stays so under any retime, and its derivatives are the refit's
        rounding, not motion (scores leave it out)."""
        cycle = self.samples[:, self.measured]
        return np.any(cycle != cycle[:1], axis=0) | (self.drift[self.measured] != 0)

    def ik_solver(self) -> IKSolver:
        """The IK solver of the non-redundant joints (robot runs only)."""
        return IKSolver.for_roles(self.robot, self.roles, self.ik_bounds)

    def solve_joints(
        self, on_grid: np.ndarray, times: np.ndarray, solver: IKSolver | None = None
    ) -> IKResult:
        """Every joint by IK along retimed columns, as the pipeline makes the output joints.

        Args:
            on_grid: the retimed channels then joints at ``times``, shape (m, n_channels +
                n_joints); the task channels are the targets, the redundant joints come from
                their channels, the other joints' columns are the seeds.
            times: [s], shape (m,), for error messages.
            solver: a solver to reuse (else :meth:`ik_solver`).

        Raises:
            IKError: a sample did not converge.
        """
        on_grid, times = np.asarray(on_grid, dtype=float), np.asarray(times, dtype=float)
        roles, n_ch = self.roles, self.n_channels
        seeds = np.array(on_grid[:, n_ch:], dtype=float)
        for k, name in enumerate(roles.redundant):
            seeds[:, self.joint_names.index(name)] = on_grid[:, roles.task.dim + k]
        return (solver or self.ik_solver()).solve(on_grid[:, : roles.task.dim], seeds, times)

    def timing(self, params: list[DistrictParams] | tuple[DistrictParams, ...]) -> Timing:
        """Eq. (1)-(8) for these district parameters."""
        t = self.trajectory
        return plan_timing(t.n_samples, t.dt, self.line_period, list(self.die_areas), list(params))

    def refit(self, timing: Timing) -> Refit:
        """The retimed spline of every column of ``samples`` (joints: the quick estimate).

        The ignored samples are re-created by the refit, one channel at a time. When the
        original holds a solved joint still, that is a tie between the task channels (press7's
        wrist rolls J4, J6 stay 0 while its yaw follows atan2(y, x)) that channels re-created
        one by one break, and IK would turn the still joints to meet the pose. Then the
        ignored samples' poses are re-created through the joints: the FK of the joints'
        refit at their new times, which holds the still joints still.
        """
        fitted = refit(self.samples, timing, self.drift)
        if len(fitted.ignored) == 0 or not self.still_solved:
            return fitted
        return self._recreated_through_joints(timing, fitted)

    @property
    def still_solved(self) -> tuple[str, ...]:
        """The joints IK solves that the original holds still (see ``limits.STILL_RANGE``)."""
        if self.roles is None:
            return ()
        still = self.metrics.still[self.n_channels :]
        return tuple(
            n for n, s in zip(self.joint_names, still, strict=True) if s and n in self.roles.solved
        )

    def _recreated_through_joints(self, timing: Timing, fitted: Refit) -> Refit:
        ignored, n_ch = fitted.ignored, self.n_channels
        joints = fitted.spline(timing.times[ignored])[:, n_ch:]
        red = [self.joint_names.index(n) for n in self.roles.redundant]
        chan = np.hstack([self.robot.task_values(joints, self.roles.task), joints[:, red]])
        original = self.samples[ignored, :n_ch]
        angles = np.array([self.units.get(c) == "rad" for c in self.channels])
        turns = np.round((original - chan) / (2 * np.pi)) * angles
        values = np.array(self.samples, copy=True)
        values[ignored, :n_ch] = chan + 2 * np.pi * turns
        values[ignored, n_ch:] = joints
        spline = fit_periodic(timing.times, values, timing.line_period, self.drift)
        moved = np.abs(values[ignored] - self.samples[ignored]).max(axis=0)
        return Refit(spline, ignored, moved)

    def evaluate(self, params, dt_out: float | None = None) -> tuple[Timing, Refit, Metrics]:
        """Timing, refit and metrics of the measured columns for candidate parameters."""
        timing = self.timing(params)
        fitted = self.refit(timing)
        after = measure(fitted.spline, dt_out or self.trajectory.dt)
        return timing, fitted, after.take(self.measured)


def prepare(
    trajectory: Trajectory,
    cell: Cell,
    robot: Robot | None = None,
    roles: Roles | None = None,
    limits: dict[str, dict[str, float]] | None = None,
    die_areas_from: str = "cell",
) -> Problem:
    """Read the original cycle: joints (IK of task-form input), channels, splines, metrics,
    die areas (found from ``die_area_x`` when the cell gives no windows) and limits.

    Raises:
        KinetimeError: no die areas, unreachable poses, bad windows.
    """
    outside, bounds = [], None
    if robot is None:
        channels = trajectory.names
        joint_names: tuple[str, ...] = ()
        samples = np.array(trajectory.values)
        units = {n: column_unit(n) for n in channels}
        tool_x = trajectory.column("x") if "x" in channels else None
    else:
        q, outside, bounds = _checked_joints(trajectory, cell, robot, roles)
        roles = replace(roles, task=anchored_task(trajectory, robot, roles, q))
        chan = channel_values(trajectory, robot, roles, q)
        channels = roles.channels
        joint_names = robot.joint_names
        samples = np.hstack([chan, q])
        units = {**roles.task.units(), **{j.name: j.unit for j in robot.joints}}
        tool_x = robot.tool_poses(q)[0][:, 0] if "x" not in roles.task.channels else chan[:, 0]
    die_areas = tuple(cell.die_areas)
    if not die_areas:
        die_areas, die_areas_from = _die_areas_from_stations(cell, tool_x), "die_area_x"
    drift = winding(samples, np.array([units.get(n) == "rad" for n in channels + joint_names]))
    original = original_spline(samples, trajectory.dt, drift)
    problem = Problem(
        trajectory=trajectory,
        line_period=float(cell.line_period),
        die_areas=die_areas,
        die_areas_from=die_areas_from,
        channels=tuple(channels),
        joint_names=tuple(joint_names),
        samples=samples,
        drift=drift,
        units=units,
        original=original,
        metrics=measure(original, trajectory.dt),
        names=(),
        limits=Limits({}, {}, {}),
        robot=robot,
        roles=roles,
        max_die_move=tuple(cell.max_die_move),
        outside_range=tuple(outside),
        ik_bounds=bounds,
        warp=cell.warp,
        auto_phased=_auto_phased(cell),
        payload=cell.payload,
        min_speed=cell.min_speed,
    )
    return _with_limits(problem, limits, cell.limits_outside == "refuse")


def cycle_joints(trajectory: Trajectory, cell: Cell, robot: Robot, roles: Roles) -> np.ndarray:
    """The original cycle's joints (n, n_joints) as a retime reads them (``view --original``
    plays the same): IK of task-form input from the cell's ``ik_seed``, the task's rank
    checked strictly only where the user chose it or the CSV gives it."""
    solver = IKSolver.for_roles(robot, roles)
    return original_joints(trajectory, robot, roles, solver, cell.ik_seed, bool(cell.task))


def _checked_joints(trajectory: Trajectory, cell: Cell, robot: Robot, roles: Roles):
    """The original's joints (n, n_joints), the joints outside their URDF range and the IK
    bounds that hold them (None when none is).

    Raises:
        RobotError: a joint outside its range, where the cell does not allow it.
    """
    q = cycle_joints(trajectory, cell, robot, roles)
    outside = outside_range(robot, q, trajectory.times)
    if cell.limits_outside == "refuse":
        refuse_outside(outside, "trajectory")
    return q, outside, widened_bounds(robot, q) if outside else None


def _with_limits(
    problem: Problem, limits: dict[str, dict[str, float]] | None, enforce_range: bool
) -> Problem:
    """The problem with its measured names and their limits (the file's, the URDF's, the
    original's peaks)."""
    idx = problem.measured
    names = tuple((problem.channels + problem.joint_names)[i] for i in idx)
    m = problem.metrics.take(idx)
    joints = problem.robot.joints if problem.robot is not None else ()
    lim = resolve_limits(
        names,
        m.a_peak,
        m.j_peak,
        limits,
        urdf_velocity={j.name: j.velocity for j in joints},
        position={j.name: (j.lower, j.upper) for j in joints if j.kind != "continuous"},
        enforce_range=enforce_range,
    )
    return Problem(**{**problem.__dict__, "names": names, "limits": lim})


def _die_areas_from_stations(cell: Cell, tool_x: np.ndarray | None) -> tuple[DieArea, ...]:
    """The windows where the tool's x is inside the stations' ``die_area_x``."""
    ranges = [(s.name, *s.die_area_x) for s in cell.stations if s.die_area_x is not None]
    if not ranges:
        raise TimingError(
            "no die areas: give die_areas = [[enter, exit], ...] or --die-area START:END, "
            "or die_area_x for the stations",
            str(cell.path) if cell.path else "cell",
        )
    if tool_x is None:
        raise TimingError("die_area_x needs the tool's x: an 'x' column or a robot", "die_area_x")
    return tuple(die_areas_from_x(tool_x, ranges))


def column_unit(name: str) -> str:
    """The unit of a robot-free column: "rad" for roll, pitch, yaw, "m" for x, y, z, else ""."""
    return "rad" if name in ANGLE_CHANNELS else "m" if name in POSITION_CHANNELS else ""


def original_joints(
    trajectory: Trajectory,
    robot: Robot,
    roles: Roles,
    solver: IKSolver,
    ik_seed: dict[str, float] | None = None,
    task_given: bool = True,
) -> np.ndarray:
    """Every joint of the original cycle, shape (n, n_joints): from the CSV, or by IK.

    The task must be one the solved joints can move at every sample when the user chose it
    (``task_given``) or the CSV gives it; the robot's own task (joint-space input, no ``task``)
    may cross a singularity, say a wrist's, on the given joints' way.

    Raises:
        RobotError: the task's Jacobian w.r.t. the solved joints loses rank on the cycle.
    """
    q = joint_matrix(robot, roles, trajectory.names, trajectory.values)
    if roles.form == "task":
        start = robot.mid_values()
        for name, value in (ik_seed or {}).items():
            if name not in robot.joint_names:
                raise RobotError(
                    f"ik_seed names {name!r}, not a joint of {robot.name}; its joints are "
                    f"{', '.join(robot.joint_names)}",
                    "ik_seed",
                )
            start[robot.joint_names.index(name)] = value
        targets = roles.task.from_columns(trajectory.select(roles.task.columns).values)
        try:
            q = solver.solve_path(targets, q, start, trajectory.times).values
        except IKError as exc:  # a pose of the input the robot cannot take
            raise exc.naming("trajectory") from None
    strict = task_given or roles.form == "task"
    check_rank(solver, q, trajectory.times, lost_share=0.0 if strict else 0.5)
    return q


#: A 6-D task's reference orientation is the mean of this many samples of the cycle (at most).
ANCHOR_SAMPLES = 256


def anchored_task(trajectory: Trajectory, robot: Robot, roles: Roles, joints: np.ndarray) -> Task:
    """The task anchored to the original cycle (a 6-D task's reference orientation, and the
    Euler angles its output starts from): from the CSV's task columns, or FK of the joints."""
    if roles.form == "task":
        return roles.task.anchored(trajectory.select(roles.task.columns).values)
    step = max(1, len(joints) // ANCHOR_SAMPLES)
    return roles.task.anchored(roles.task.columns_from_poses(*robot.tool_poses(joints[::step])))


def channel_values(
    trajectory: Trajectory, robot: Robot, roles: Roles, joints: np.ndarray
) -> np.ndarray:
    """The retimed channels of the original: task channels (FK of joint input) + redundant."""
    if roles.form == "joints":
        task = robot.task_values(joints, roles.task)
    else:
        task = roles.task.from_columns(trajectory.select(roles.task.columns).values)
    red = [robot.joint_names.index(n) for n in roles.redundant]
    return np.hstack([task, joints[:, red]])


def _auto_phased(cell: Cell) -> bool:
    """A press with an upper die is phased after the retime (``phase_deg = "auto"``)."""
    return any(
        s.auto_phase and s.upper_die is not None and s.press is not None for s in cell.stations
    )
