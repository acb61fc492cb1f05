"""Write a run's ROS 2 and controller outputs into its output folder's stage, and check their
options against the run's joints and period before any stage runs."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ..files import write_text_atomic
from ..run.result import RetimeResult
from .joints import check_joint_names, exported_joints
from .motion import check_has_joints, joint_motion, joint_names_of
from .options import Exports
from .presets import Controller

#: Where the outputs go in the output folder.
BAG_FOLDER = "ros2"
GOAL_FILE = "retimed.trajectory.yaml"
CONTROLLER_FOLDER = "controller"
#: The report the line on the exported joints is added to.
REPORT_FILE = "report.txt"


def check_exports(
    exports: Exports,
    columns: tuple[str, ...],
    robot_joints: tuple[str, ...] | None,
    line_period: float,
    rows: int = 0,
) -> tuple[str, ...]:
    """Check the options against the run (before any stage); return the notes to print (the
    controller's drift where P_S is not a whole number of its cycles, a goal too long for one
    shell argument).

    Args:
        columns: the trajectory's columns.
        robot_joints: the robot's joints (URDF order), or None for a robot-free run.
        line_period: P_S [s].
        rows: the output samples (``retimed.csv``'s rows).

    Raises:
        ConfigError: no joints to write, a ``--joints`` name that is not a joint, too few rows.
    """
    if not exports.any:
        return ()
    check_has_joints(columns, robot_joints)
    joints = joint_names_of(columns, robot_joints)
    if exports.joints is not None:
        check_joint_names(exports.joints, joints, columns)
    notes: tuple[str, ...] = ()
    if exports.ros2:
        from .goal import goal_note
        from .requirements import require_rosbags

        require_rosbags("--ros2")
        named = exports.joints is not None  # else the held ones (not resolved yet) are left out
        count = len(exports.joints) if named else len(joints)
        notes = tuple(n for n in [goal_note(rows + 1, count, at_most=not named)] if n)
    if exports.controller is None:
        return notes
    return notes + check_controller(exports.controller, line_period)


def check_controller(
    controller: Controller, line_period: float, option: str = "--line-period"
) -> tuple[str, ...]:
    """A controller file's rows at P_S = ``line_period`` [s] checked; its drift note, if any
    (``option``: the one that sets the line period).

    Raises:
        ConfigError: fewer than :data:`~kinetime.ros.controller.MIN_ROWS` rows.
    """
    from .controller import cycle_fit, drift_note

    note = drift_note(controller, cycle_fit(controller, line_period), option)
    return (note,) if note else ()


def write_exports(
    result: RetimeResult,
    stage: Path,
    exports: Exports,
    progress: Callable[[str], None],
    start: float = 0.0,
) -> None:
    """Write ``ros2/``, ``retimed.trajectory.yaml`` and ``controller/<name>.csv|json`` (as
    ``exports`` asks) into the folder ``stage``; ``start``: the cycle's start on the bag's clock
    [s] (a line's robot: its offset; the goal starts on receipt). The goal, the bag's
    JointTrajectory and the controller file carry the joints of :mod:`.joints` (the JointState
    stream every joint); report.txt says which, in one line."""
    if not exports.any:
        return
    motion = joint_motion(result)
    held = () if result.roles is None else tuple(result.roles.held)
    chosen = exported_joints(motion, exports.joints, held)
    if exports.ros2:
        from .bag import write_bag
        from .goal import goal_yaml

        stage.mkdir(parents=True, exist_ok=True)
        count = write_bag(
            chosen.motion,
            stage / BAG_FOLDER,
            states=motion,
            storage=exports.storage,
            topic=exports.topic,
            states_topic=exports.states_topic,
            start=start,
        )
        write_text_atomic(stage / GOAL_FILE, goal_yaml(chosen.motion))
        progress(f"wrote the ROS 2 bag ({exports.storage}, {count} messages) and the goal")
    if exports.controller is not None:
        from .controller import controller_file, format_rows, sidecar

        found = controller_file(chosen.motion, exports.controller)
        folder = stage / CONTROLLER_FOLDER
        write_text_atomic(folder / f"{found.controller.name}.csv", format_rows(found))
        write_text_atomic(folder / f"{found.controller.name}.json", sidecar(found, chosen.left_out))
        progress(f"wrote the controller file ({found.cycle.rows} rows)")
    line = chosen.summary(_what(exports))
    report = stage / REPORT_FILE
    if report.is_file():  # written just before, by the run's outputs
        write_text_atomic(report, report.read_text() + line + "\n")
    progress(line)


def _what(exports: Exports) -> str:
    """The joint exports a run writes, as report.txt's line names them."""
    kinds = ["ros2"] * exports.ros2 + ["controller"] * (exports.controller is not None)
    return " and ".join(kinds)
