"""Which joints the joint exports carry: the goal YAML, the bag's JointTrajectory and the
controller file.

A ros2_control joint_trajectory_controller refuses a goal that names a joint it does not own, so
an export naming every URDF joint of a robot that drives 8 of its 48 (TIAGo: torso and arm; the
fingers, head and wheels held still) is of no use to the arm's controller. By default the
exports carry the joints the cycle drives: every joint the run does not hold (the cell's
``[hold]``, the joints off the tool's chain), in URDF order, whether or not it happens to move
(press7's J4 and J6 stay at 0 through its cycle, but its controller owns all seven); a
robot-free run's every joint column. ``--joints A,B`` names them instead, in the controller's
own order. The bag's JointState stream keeps every joint: robot_state_publisher computes a
link's transform only from a JointState that gives its joint.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

from ..errors import ConfigError
from ..robot.tasks import TASK_CHANNELS
from .motion import JointMotion

#: The option that names the exported joints (``--controller-joints`` is its old name).
OPTION = "--joints"


@dataclass(frozen=True)
class ExportedJoints:
    """The joints a run's joint exports carry.

    Attributes:
        motion: those joints (their names, units, positions and spline), in export order.
        left_out: the run's other joints, in URDF (column) order.
        named: the user named them (``--joints``); else they are the joints not held.
    """

    motion: JointMotion
    left_out: tuple[str, ...]
    named: bool

    def summary(self, what: str) -> str:
        """One line for report.txt: which joints ``what`` ("ros2", "controller") carries and
        how many were left out."""
        names, out = self.motion.names, len(self.left_out)
        line = f"{what}: {_count(len(names), 'joint')} exported ({', '.join(names)})"
        if not out:
            return line + "; none left out"
        if self.named:
            return line + f" as {OPTION} names them; {_count(out, 'joint')} left out"
        return line + f"; {_count(out, 'held joint')} left out: pass {OPTION} to name them"


def _count(n: int, noun: str) -> str:
    """``n`` and ``noun``, plural unless one."""
    return f"{n} {noun}" + ("s" if n != 1 else "")


def exported_joints(
    motion: JointMotion, named: tuple[str, ...] | None, held: Collection[str] = ()
) -> ExportedJoints:
    """The joints of ``motion`` the exports carry: ``named`` in its order, else those not
    ``held`` (every joint if all are).

    Raises:
        ConfigError: a name in ``named`` that is not one of ``motion``'s joints (a run checks
            them before any stage, :func:`check_joint_names`).
    """
    if named:
        check_joint_names(named, motion.names, motion.names)
    driven = tuple(n for n in motion.names if n not in set(held))
    names = tuple(named) if named else (driven or motion.names)
    left_out = tuple(n for n in motion.names if n not in names)
    return ExportedJoints(motion.select(names), left_out, bool(named))


def check_joint_names(
    named: tuple[str, ...], joints: tuple[str, ...], columns: tuple[str, ...]
) -> None:
    """Refuse ``--joints`` names that are not joints of the run.

    Args:
        named: the names given, in the controller's order (no repeats: the option checks).
        joints: the run's joints.
        columns: the trajectory's columns.

    Raises:
        ConfigError: naming the first bad name, what it is and the joints to choose from.
    """
    for name in named:
        if name in joints:
            continue
        if name in TASK_CHANNELS or name in columns:
            raise ConfigError(
                f"{name!r} is a task channel (the tool's pose), not a joint: it has no joint "
                f"position to export; name joints of the run: {', '.join(joints)}",
                OPTION,
            )
        raise ConfigError(
            f"{name!r} is not a joint of the run; its joints are {', '.join(joints)}", OPTION
        )
