"""Write a run's ROS 2 and controller outputs into its output folder's stage, and check their
options against the run's joints and period before any stage runs."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ..errors import ConfigError
from ..files import write_text_atomic
from ..run.result import RetimeResult
from .motion import check_has_joints, joint_motion, joint_names_of
from .options import Exports
from .presets import Controller

#: Where the outputs go in the output folder.
BAG_FOLDER = "ros2"
GOAL_FILE = "retimed.trajectory.yaml"
CONTROLLER_FOLDER = "controller"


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
        ConfigError: no joints to write, a controller joint that is not one, too few rows.
    """
    if not exports.any:
        return ()
    check_has_joints(columns, robot_joints)
    joints = joint_names_of(columns, robot_joints)
    notes: tuple[str, ...] = ()
    if exports.ros2:
        from .goal import goal_note
        from .requirements import require_rosbags

        require_rosbags("--ros2")
        notes = tuple(n for n in [goal_note(rows + 1, len(joints))] if n)
    if exports.controller is None:
        return notes
    unknown = [n for n in exports.controller_joints or () if n not in joints]
    if unknown:
        raise ConfigError(
            f"{unknown[0]!r} is not a joint of the run; its joints are {', '.join(joints)}",
            "--controller-joints",
        )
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
    [s] (a line's robot: its offset; the goal starts on receipt)."""
    if not exports.any:
        return
    motion = joint_motion(result)
    if exports.ros2:
        from .bag import write_bag
        from .goal import goal_yaml

        stage.mkdir(parents=True, exist_ok=True)
        count = write_bag(
            motion,
            stage / BAG_FOLDER,
            storage=exports.storage,
            topic=exports.topic,
            states_topic=exports.states_topic,
            start=start,
        )
        write_text_atomic(stage / GOAL_FILE, goal_yaml(motion))
        progress(f"wrote the ROS 2 bag ({exports.storage}, {count} messages) and the goal")
    if exports.controller is not None:
        from .controller import controller_file, format_rows, sidecar

        found = controller_file(motion, exports.controller, exports.controller_joints)
        folder = stage / CONTROLLER_FOLDER
        write_text_atomic(folder / f"{found.controller.name}.csv", format_rows(found))
        write_text_atomic(folder / f"{found.controller.name}.json", sidecar(found))
        progress(f"wrote the controller file ({found.cycle.rows} rows)")
