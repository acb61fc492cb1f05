"""The whole retime, stage by stage: prepare, choose the parameters (step 7), evaluate the
chosen ones (retime the channels, solve and refit the output joints, measure), judge standards I
and III, check the clearances (standard II).

:func:`retime` is the Python API the ``kinetime retime`` command is a thin shell over; each stage
below is a function that takes only its part and returns typed values.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from threadpoolctl import threadpool_limits

from ..allocation import DEFAULT_ALLOCATION, Choice, get_allocation
from ..cell.model import Cell
from ..cell.payload import check_payload
from ..method.refit import Refit
from ..method.spline import PeriodicSpline
from ..method.standards import (
    Metrics,
    StandardResult,
    standard_one,
    standard_three,
    standard_two,
    with_effort,
)
from ..method.timing import DieArea, DistrictParams, NormalCurve, Timing
from ..method.trajectory import MAX_SAMPLES, Trajectory
from ..robot.model import Robot
from ..robot.roles import Roles
from .clearance import check_clearance
from .clock import Clock
from .evaluation import Evaluation, evaluate
from .input_warnings import input_warnings
from .output_joints import ik_report, joint_output
from .problem import Problem, prepare
from .resolve import apply_overrides, cell_roles, output_step, resolve_limits, resolve_robot
from .result import CollisionCheck, Group, IKReport, RetimeResult

if TYPE_CHECKING:
    from ..allocation.search import Fallback

Say = Callable[[str], None]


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
    allocation: str = DEFAULT_ALLOCATION,
    package_dirs: tuple[Path, ...] = (),
    max_samples: int = MAX_SAMPLES,
    progress: Say | None = None,
    clearance: bool = True,
    fallback: Fallback | None = None,
) -> RetimeResult:
    """Retime a cycle to the line period: the Python API behind ``kinetime retime``.

    Without a robot every column is an independent axis. With one, the task channels and the
    redundant joints are retimed and IK gives the other joints at every output sample; with
    stations or neighbours in the cell, standard II is checked with FCL. The cell's keys apply
    as in ``kinetime retime``. It runs in this process, BLAS on one thread.

    Args:
        trajectory: one cycle, uniformly sampled.
        cell: the cell file's content; the keyword arguments below override it.
        robot: the robot (a :class:`~kinetime.robot.Robot`, whose explicitly given tool and
            base win over the cell's, or a URDF path), or None.
        roles: its joints' roles (default: resolved from the trajectory's columns and the cell).
        line_period: P_S [s]; die_areas: sample windows whose timing is kept; districts:
            per-district parameters, in cycle order after ``die_areas[0]``.
        dt: output grid step [s], default the input's t_M; max_samples: the most output samples.
        limits: name -> {"a_max", "j_max"} (default the cell's file, else the peaks x margin).
        tune: choose the district parameters automatically (step 7); default the cell's.
        allocation: a name in :data:`kinetime.allocation.ALLOCATIONS`: "best" (the default),
            "normal" (the paper's curve, searched when ``tune``), "convex", "optimal", "warp".
        package_dirs: where ``package://`` URIs resolve (a URDF path as ``robot``).
        progress: called with a short line per stage; clearance: False: no standard II here.
        fallback: a line's robot's search's fallback, made here in place of a search (its
            :meth:`~kinetime.allocation.search.Fallback.again`)."""
    say = progress or (lambda _m: None)
    cell = apply_overrides(
        cell or Cell(), line_period=line_period, die_areas=die_areas, districts=districts, tune=tune
    )
    dt_out = output_step(trajectory, cell, dt, max_samples)
    limits = resolve_limits(cell, limits)
    robot, roles = _robot_and_roles(trajectory, cell, robot, roles, package_dirs)
    check_payload(cell.payload, trajectory.n_samples, robot is not None, str(cell.path or "cell"))
    get_allocation(allocation)  # an unknown name is refused before any stage
    with threadpool_limits(limits=1, user_api="blas"):
        clock = Clock()
        problem = prepare(trajectory, cell, robot, roles, limits)
        clock.lap("prepare")
        say(f"prepared the original cycle ({trajectory.n_samples} samples)")
        chosen = (problem, cell, allocation, dt_out, clock, say, clearance, fallback)
        result = _chosen_and_finished(*chosen)
    return replace(result, warnings=input_warnings(trajectory, problem))


def _chosen_and_finished(
    problem: Problem,
    cell: Cell,
    allocation: str,
    dt_out: float,
    clock: Clock,
    say: Say,
    clearance: bool = True,
    fallback: Fallback | None = None,
) -> RetimeResult:
    """Step 7 and the final run of its choice; where the search's warped districts fail
    standard II, its choice among the normal curve's finalists alone, if that passes
    (``clearance`` False: standard II not checked, so none fails). ``fallback``: a search's
    fallback (made elsewhere), whose choice is made here in place of step 7's."""
    if get_allocation(allocation).needs_visits:
        from .press_windows import die_visits

        problem = replace(problem, visits=die_visits(problem, cell))
    if fallback is not None:
        say("judging the search's normal-curve finalists alone")
        choice = fallback.again(problem, dt_out)
    else:
        choice = choose_parameters(problem, cell, allocation, dt_out, say)
    searched = choice if choice.report is not None else None
    if searched is not None:
        clock.lap("search")
    result = finish(problem, choice, dt_out, cell, clock, say, searched, clearance=clearance)
    while warp_failed_clearance(result, allocation, cell) and choice.without_warp is not None:
        # a warp keeps the path but moves when the robot is where: standard II decides
        say("the districts off the normal curve fail standard II: judging fewer finalists")
        choice = choice.without_warp()
        clock.lap("search")
        again = finish(problem, choice, dt_out, cell, clock, say, choice, clearance=clearance)
        if again.standards["II"].passed:
            return again
    return result


def warp_failed_clearance(result: RetimeResult, allocation: str, cell: Cell) -> bool:
    """The searched choice of an allocation that falls back (normal, best) takes a district
    off the normal curve (a warp, a convex stretch) and fails standard II: then the normal
    curve's finalists alone are judged (here, and by a line for its robots)."""
    two = result.standards.get("II")
    other = any(not isinstance(d.params.shape, NormalCurve) for d in result.timing.districts)
    searched = get_allocation(allocation).falls_back and cell.tune
    return searched and other and two is not None and not two.passed


def _robot_and_roles(trajectory, cell, robot, roles, package_dirs):
    """The robot placed as the cell says, and its joints' roles (as given, or resolved)."""
    if robot is None:
        return None, None
    robot = resolve_robot(robot, cell, package_dirs, trajectory.names)
    if roles is None:
        roles = cell_roles(robot, trajectory, cell)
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


def finish(
    problem: Problem,
    choice: Choice | list[DistrictParams],
    dt_out: float,
    cell: Cell,
    clock: Clock | None = None,
    say: Say = lambda _m: None,
    search: Choice | None = None,
    others: tuple = (),
    clearance: bool = True,
) -> RetimeResult:
    """The retime for chosen parameters: the whole retime evaluated (the choice's own
    evaluation where its chooser made one), the output joints checked, standards I and III
    judged, and standard II checked where the cell has bodies (``others``: a line's other
    robots, :class:`~kinetime.cell.scene.RunningRobot`) and ``clearance`` is True."""
    clock = clock or Clock()
    params = list(choice.params) if isinstance(choice, Choice) else list(choice)
    done = choice.evaluation if isinstance(choice, Choice) else None
    if done is None or not done.of(params, dt_out):
        done = evaluate(problem, params, dt_out)
    clock.lap("evaluate")
    n_ch = problem.n_channels
    whole = done.refit
    fitted = Refit(whole.spline.columns(0, n_ch), whole.ignored, whole.ignored_displacement[:n_ch])
    channels = measure_group(
        problem, problem.channels, 0, fitted.spline, done.whole.take(slice(0, n_ch))
    )
    output, joints, ik = _output(problem, done, fitted.spline, say)
    clock.lap("fk_check")
    standards = judge_smoothness(problem, channels, joints)
    clock.lap("metrics")
    dynamics = _dynamics(problem, done, standards)
    clock.lap("dynamics")
    collision = _clearance(problem, done, cell, clock, say, others) if clearance else None
    if collision is not None:
        standards["II"] = standard_two(collision.sweep)
        cell = collision.cell
    return RetimeResult(
        timing=done.timing,
        refit=fitted,
        output=output,
        channels=channels,
        joints=joints,
        limits=problem.limits,
        standards=standards,
        units=problem.units,
        die_areas_from=problem.die_areas_from,
        robot=problem.robot,
        roles=problem.roles,
        ik=ik,
        collision=collision,
        search=search,
        die_move=done.die_move,
        path_speed=done.path_speed,
        press_phases=find_press_phases(problem, done.timing, cell, collision),
        dynamics=dynamics,
        seconds=clock.total(),
    )


def _dynamics(problem: Problem, done: Evaluation, standards: dict):
    """The joint torques and energy (robot runs whose URDF has inertias, else None), and their
    torque limits checked in standard III (``standards`` updated)."""
    from ..dynamics import cycle_dynamics, effort_check

    found = cycle_dynamics(problem, done)
    if found is not None:
        standards["III"] = with_effort(standards["III"], effort_check(found))
    return found


def _clearance(
    problem: Problem, done: Evaluation, cell: Cell, clock: Clock, say: Say, others: tuple
) -> CollisionCheck | None:
    """Standard II's sweep of the evaluated retime where the cell has bodies (else None)."""
    if problem.robot is None or not (cell.stations or cell.neighbours):
        return None
    period, joints = done.timing.line_period, done.joint_spline
    found = check_clearance(problem.robot, joints, cell, period, done.grid, clock, say, others)
    say(f"collision sweep: {found.sweep.exact_queries} exact distance queries")
    return found


def _output(
    problem: Problem, done: Evaluation, channel_spline: PeriodicSpline, say: Say
) -> tuple[Trajectory, Group | None, IKReport | None]:
    """The output file's columns, the joints' metrics and the FK check (robot runs)."""
    if problem.robot is None:
        return (
            Trajectory(done.dt_out, problem.channels, done.on_grid[:, : problem.n_channels]),
            None,
            None,
        )
    say(f"IK at {len(done.grid)} output samples")
    names, n_ch = problem.robot.joint_names, problem.n_channels
    joints = measure_group(problem, names, n_ch, done.joint_spline, done.joint_metrics)
    return joint_output(problem, done), joints, ik_report(problem, done, channel_spline)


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


def measure_group(
    problem: Problem, names: tuple[str, ...], first: int, after: PeriodicSpline, figures: Metrics
) -> Group:
    """A group of columns of the problem (from column ``first``): the original's metrics, and
    the retimed spline ``after`` with its metrics ``figures``."""
    cols = slice(first, first + len(names))
    before = problem.original.columns(cols.start, cols.stop)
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
