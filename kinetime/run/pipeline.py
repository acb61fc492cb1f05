"""The whole retime, stage by stage: prepare, choose the parameters (step 7), retime the
channels, solve the output joints, measure, judge standards I and III, check the clearances
(standard II).

:func:`retime` is the Python API the ``kinetime retime`` command is a thin shell over; each stage
below is a function that takes only its part and returns typed values.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..allocation import Choice, get_allocation
from ..allocation.die_move import die_area_moves
from ..cell.model import Cell
from ..lapack import single_threaded
from ..method.refit import Refit
from ..method.spline import PeriodicSpline, fit_periodic, uniform_grid
from ..method.standards import (
    Metrics,
    StandardResult,
    measure,
    standard_one,
    standard_three,
    standard_two,
)
from ..method.timing import DieArea, DistrictParams, Timing
from ..method.trajectory import MAX_SAMPLES, Trajectory
from ..robot.ik import TOLERANCE as IK_TOLERANCE
from ..robot.model import Robot
from ..robot.roles import Roles, resolve_roles
from .problem import Problem, prepare
from .resolve import (
    apply_overrides,
    output_step,
    resolve_limits,
    resolve_robot,
)
from .result import CollisionCheck, Group, IKReport, RetimeResult

Say = Callable[[str], None]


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


@single_threaded()
def retime(
    trajectory: Trajectory,
    cell: Cell | None = None,
    *,
    robot: Robot | str | Path | None = None,
    roles: Roles | None = None,
    line_period: float | None = None,
    die_areas: list[DieArea] | tuple[DieArea, ...] | None = None,
    districts: list[DistrictParams] | tuple[DistrictParams, ...] | None = None,
    dt: float | None = None,
    limits: dict[str, dict[str, float]] | None = None,
    tune: bool | None = None,
    allocation: str = "normal",
    package_dirs: tuple[Path, ...] = (),
    max_samples: int = MAX_SAMPLES,
    progress: Say | None = None,
) -> RetimeResult:
    """Retime a cycle to the line period: the Python API behind ``kinetime retime``.

    Without a robot every column is an independent axis. With one, the task channels and the
    redundant joints are retimed and IK gives the other joints at every output sample; with
    stations or neighbours in the cell, standard II is checked with FCL. The cell's ``tool``,
    ``base``, ``task``, ``hold``, ``redundant`` and ``ik_seed`` apply as in ``kinetime retime``.

    Args:
        trajectory: one cycle, uniformly sampled.
        cell: the cell file's content; the keyword arguments below override it.
        robot: the robot (a :class:`~kinetime.robot.Robot`, whose explicitly given tool and
            base win over the cell's, or a URDF path), or None.
        roles: its joints' roles (default: :func:`~kinetime.robot.roles.resolve_roles` from the
            trajectory's columns and the cell).
        line_period: P_S [s].
        die_areas: sample windows whose timing is kept.
        districts: per-district parameters, in cycle order after ``die_areas[0]``.
        dt: output grid step [s]; default the input's t_M.
        limits: name -> {"a_max", "j_max"}; default the cell's limits file; names neither
            gives default to the original's peaks x margin.
        tune: choose the district parameters automatically (step 7); default the cell's.
        allocation: a name registered in :data:`kinetime.allocation.ALLOCATIONS`: "normal"
            (the paper's curve, searched when ``tune``) or "optimal" (a jerk-optimal smooth
            shape per district, see :mod:`~kinetime.allocation.optimal`).
        package_dirs: where ``package://`` URIs resolve (a URDF path as ``robot``).
        max_samples: the most output samples (a bound on work and memory).
        progress: called with a short line per stage.

    On Linux, with a core idle and no other Python thread in the process, a share of the search
    and of the sweep runs in a forked process (:mod:`kinetime.forking`; the same results
    either way); ``KINETIME_FORK=0`` in the environment keeps everything in this process.
    numpy's BLAS runs on one thread meanwhile (:func:`~kinetime.lapack.single_threaded`).
    """
    say = progress or (lambda _m: None)
    cell = apply_overrides(
        cell or Cell(), line_period=line_period, die_areas=die_areas, districts=districts, tune=tune
    )
    dt_out = output_step(trajectory, cell, dt, max_samples)
    limits = resolve_limits(cell, limits)
    robot, roles = _robot_and_roles(trajectory, cell, robot, roles, package_dirs)
    collision = robot is not None and bool(cell.stations or cell.neighbours)
    urdfs = [robot.urdf] + [n.urdf for n in cell.neighbours if n.urdf is not None] if robot else []
    imports = import_stages(collision, collision and reads_meshes(urdfs, cell.stations))
    clock = _Clock()
    get_allocation(allocation)  # --- allocation: an unknown name is refused before any stage
    problem = prepare(trajectory, cell, robot, roles, limits)
    clock.lap("prepare")
    say(f"prepared the original cycle ({trajectory.n_samples} samples)")
    choice = choose_parameters(problem, cell, allocation, dt_out, say)
    searched = choice if choice.report is not None else None
    if searched is not None:
        clock.lap("search")
    result = finish(problem, list(choice.params), dt_out, cell, clock, say, search=searched)
    if _warp_failed_clearance(result, allocation, cell) and choice.without_warp is not None:
        # a warp keeps the path but moves when the robot is where: standard II decides
        say("the warped districts fail standard II: judging the normal curve's finalists alone")
        choice = choice.without_warp()
        clock.lap("search")
        again = finish(problem, list(choice.params), dt_out, cell, clock, say, search=choice)
        if again.standards["II"].passed:
            result = again
    result.seconds["imports"] = imports
    from ..method.rounding import rounding_warnings

    return replace(result, warnings=tuple(rounding_warnings(trajectory, problem)))


def _warp_failed_clearance(result: RetimeResult, allocation: str, cell: Cell) -> bool:
    """The searched (normal allocation) choice warps a district and fails standard II."""
    from ..allocation.warp import WarpShape

    two = result.standards.get("II")
    warped = any(isinstance(d.params.shape, WarpShape) for d in result.timing.districts)
    return allocation == "normal" and cell.tune and warped and two is not None and not two.passed


def _robot_and_roles(trajectory, cell, robot, roles, package_dirs):
    """The robot placed as the cell says, and its joints' roles (as given, or resolved)."""
    if robot is None:
        return None, None
    robot = resolve_robot(robot, cell, package_dirs, trajectory.names)
    if roles is None:
        roles = resolve_roles(
            robot, trajectory.names, cell.redundant, cell.hold, cell.task, trajectory.values
        )
    return robot, roles


def choose_parameters(
    problem: Problem, cell: Cell, allocation: str, dt_out: float, say: Say
) -> Choice:
    """Step 7: the districts' parameters from the registered allocation's chooser (its report
    None when the cell's are used as given)."""
    choice = get_allocation(allocation).choose(problem, list(cell.districts), dt_out, cell.tune)
    if choice.report is not None:
        say(f"{allocation} allocation: {choice.report.candidates} candidates")
    return choice


def reads_meshes(urdfs, stations) -> bool:
    """Whether the sweep's scenes read meshes: a collision element of one of ``urdfs`` (the
    robots', the neighbours') or a die of one of ``stations`` (the URDFs' XML only is read)."""
    from ..cell.geometry import collision_elements

    dies = [d for s in stations for d in (s.lower_die, s.upper_die) if d is not None]
    if any(d.mesh is not None for d in dies):
        return True
    return any(
        kind == "mesh"
        for urdf in {Path(u).resolve() for u in urdfs}
        for _, elements in collision_elements(urdf)
        for _, kind, _, _ in elements
    )


def import_stages(collision: bool, meshes: bool = False) -> float:
    """Import the stages' libraries and modules up front, so the stage timings are compute
    alone (a module imported for the first time is also compiled where no bytecode is kept)
    [s]: with ``meshes``, trimesh and the scipy.spatial its hulls take (0.3-0.5 s). A line
    imports them before its pool forks, so no worker imports them again."""
    start = time.perf_counter()
    import xml.etree.ElementTree  # noqa: F401

    from ..allocation import search  # noqa: F401
    from ..method import rounding  # noqa: F401
    from ..robot import kinematics  # noqa: F401

    if collision:  # trimesh loads only for URDFs and dies with meshes
        import fcl  # noqa: F401

        from ..cell import auto, collision, interference, phases, scene  # noqa: F401
    if meshes:
        import scipy.spatial  # noqa: F401
        import trimesh  # noqa: F401
    return time.perf_counter() - start


def finish(
    problem: Problem,
    params: list[DistrictParams],
    dt_out: float,
    cell: Cell,
    clock: _Clock | None = None,
    say: Say = lambda _m: None,
    search=None,
    others: tuple = (),
) -> RetimeResult:
    """The retime for chosen parameters: retime the channels, solve and refit the joints,
    measure, judge standards I and III, and check standard II where the cell has bodies
    (``others``: a line's other robots, :class:`~kinetime.cell.scene.RunningRobot`)."""
    clock = clock or _Clock()
    timing, fitted_all, fitted = retime_channels(problem, params)
    clock.lap("refit")
    grid = uniform_grid(timing.line_period, dt_out)
    on_grid = fitted_all.spline(grid)
    n_ch = problem.n_channels
    # the channels' figures are the whole refit's (measured once, as the search's verdict did)
    whole = measure(fitted_all.spline, dt_out).take(slice(0, n_ch))
    channels = measure_group(problem, problem.channels, 0, fitted.spline, dt_out, whole)
    robot, roles = problem.robot, problem.roles
    joints, ik, joint_spline = None, None, None
    if robot is None:
        output = Trajectory(dt_out, problem.channels, on_grid[:, :n_ch])
    else:
        targets = on_grid[:, : roles.task.dim]
        values, joint_spline, ik = solve_output_joints(
            problem, timing, on_grid, grid, fitted.spline, clock, say
        )
        joints = measure_group(problem, robot.joint_names, n_ch, joint_spline, dt_out)
        columns = roles.task.to_columns(targets)  # the CSV's task columns (6-D: roll, pitch, yaw)
        output = Trajectory(
            dt_out, robot.joint_names + roles.task.columns, np.hstack([values, columns])
        )
        clock.lap("fk_check")
    standards = judge_smoothness(problem, channels, joints)
    clock.lap("metrics")
    collision = None
    if robot is not None and (cell.stations or cell.neighbours):
        collision = check_clearance(
            robot, joint_spline, cell, timing.line_period, grid, clock, say, others
        )
        standards["II"] = standard_two(collision.sweep)
        say(f"collision sweep: {collision.sweep.exact_queries} exact distance queries")
        cell = collision.cell
    phases = find_press_phases(problem, timing, cell, collision)
    return RetimeResult(
        timing=timing,
        refit=fitted,
        output=output,
        channels=channels,
        joints=joints,
        limits=problem.limits,
        standards=standards,
        units=problem.units,
        die_areas_from=problem.die_areas_from,
        robot=robot,
        roles=roles,
        ik=ik,
        collision=collision,
        search=search,
        # --- die-area motion (issue 10 item 4): the largest move inside the die areas
        die_move=die_area_moves(problem, timing, fitted.spline, joint_spline),
        press_phases=phases,
        seconds=clock.total(),
    )


def find_press_phases(problem: Problem, timing: Timing, cell: Cell, collision) -> tuple:
    """Each die area's line times and its station's press then (see
    :mod:`~kinetime.cell.phases`); empty without stations."""
    if not cell.stations:
        return ()
    from ..cell.phases import press_phases, tool_x_of

    x = tool_x_of(problem.robot, problem.channels, problem.samples)
    found = problem.die_areas_from == "die_area_x"
    under = collision.interference if collision is not None else None
    return tuple(press_phases(timing, cell.stations, x, found, under, cell.safety_margin))


def retime_channels(problem: Problem, params: list[DistrictParams]) -> tuple[Timing, Refit, Refit]:
    """Eq. (1)-(8) and the refit: the timing, the refit of every column (joints: the quick
    estimate), and the refit of the retimed channels alone."""
    timing = problem.timing(params)
    fitted_all = problem.refit(timing)
    n_ch = problem.n_channels
    fitted = Refit(
        fitted_all.spline.columns(0, n_ch),
        fitted_all.ignored,
        fitted_all.ignored_displacement[:n_ch],
    )
    return timing, fitted_all, fitted


def solve_output_joints(
    problem: Problem,
    timing: Timing,
    on_grid: np.ndarray,
    grid: np.ndarray,
    channel_spline: PeriodicSpline,
    clock: _Clock,
    say: Say,
) -> tuple[np.ndarray, PeriodicSpline, IKReport]:
    """IK at every output sample, the joints refitted over P_S, FK checked against the path.

    Args:
        on_grid: the refit of every column at the output times, (n_out, n_columns).
        grid: the output times [s], (n_out,).
        channel_spline: the retimed channels' spline.

    Returns:
        joint values (n_out, n_joints), their periodic spline, the FK check.
    """
    robot, roles = problem.robot, problem.roles
    n_ch = problem.n_channels
    targets = on_grid[:, : roles.task.dim]
    solved = problem.solve_joints(on_grid, grid)
    clock.lap("ik")
    say(f"IK at {len(grid)} output samples")
    joint_spline = fit_periodic(grid, solved.values, timing.line_period, problem.drift[n_ch:])
    at, between = fk_check(
        robot, roles.task, solved.values, targets, grid, joint_spline, channel_spline
    )
    residual = float(solved.residual.max())
    failures = int(np.sum(solved.residual > IK_TOLERANCE))
    report = IKReport(residual, between, solved.iterations, IK_TOLERANCE, failures, at)
    return solved.values, joint_spline, report


def measure_group(
    problem: Problem,
    names: tuple[str, ...],
    first: int,
    after: PeriodicSpline,
    dt_out: float,
    measured: Metrics | None = None,
) -> Group:
    """A group of columns of the problem (from column ``first``): the original's metrics, and
    those of the retimed spline ``after`` (``measured`` when already known)."""
    cols = slice(first, first + len(names))
    before = problem.original.columns(cols.start, cols.stop)
    figures = measure(after, dt_out) if measured is None else measured
    return Group(names, before, after, problem.metrics.take(cols), figures)


def judge_smoothness(
    problem: Problem, channels: Group, joints: Group | None
) -> dict[str, StandardResult]:
    """Standards I and III over the measured names: the channels, then the joints that are not
    channels (the redundant joints are channels)."""
    if joints is None:
        before, after = channels.metrics_before, channels.metrics_after
    else:
        redundant = set(problem.roles.redundant)
        keep = [i for i, n in enumerate(joints.names) if n not in redundant]
        before = Metrics.concatenate([channels.metrics_before, joints.metrics_before.take(keep)])
        after = Metrics.concatenate([channels.metrics_after, joints.metrics_after.take(keep)])
    return {
        "I": standard_one(problem.names, before, after, problem.limits),
        "III": standard_three(problem.names, before, after, problem.limits),
    }


def check_clearance(
    robot: Robot,
    joints: PeriodicSpline,
    cell: Cell,
    line_period: float,
    grid: np.ndarray,
    clock: _Clock,
    say: Say = lambda _m: None,
    others: tuple = (),
) -> CollisionCheck:
    """Standard II's sweep: the scene over one line period, the ``"auto"`` shifts and phases
    (:mod:`~kinetime.cell.auto`), every body pair's closest approach and the interference
    diagram's data (``say`` hears of a long sweep).

    Args:
        others: a line's other robots, each running its own trajectory.
    """
    from ..cell.auto import choose_auto, wants_auto
    from ..cell.collision import sweep
    from ..cell.scene import build_scene

    scene = build_scene(robot, joints, cell, line_period, others=others)
    # the auto choices place every body first; else each of the sweep's lanes places its own
    auto = wants_auto(cell)
    place = scene.placements(grid) if auto else None
    clock.lap("scene")
    shifts = choices = ()
    if auto:
        cell, scene, shifts, choices = choose_auto(
            scene, place, grid, robot, joints, cell, line_period, others, clock.lap, say
        )
    swept = sweep(
        scene, grid, cell.safety_margin, cell.pairs, line_period, place, say, diagram=True
    )
    clock.lap("collision")
    return CollisionCheck(scene, swept, swept.interference, cell, choices, shifts)


#: The FK check between output samples looks at every this many intervals.
MIDPOINT_STRIDE = 4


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
