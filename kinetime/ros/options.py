"""The ROS 2 and controller outputs a run writes, as options: ``--ros2``, ``--ros2-storage``,
``--ros2-topic``, ``--rate`` / ``--controller``, ``--joints``, checked before any
stage runs, and ``--topic`` (a bag's, in place of the CSV). Light: the command line builds its
parser from :func:`add_ros_arguments`."""

from __future__ import annotations

import argparse
import re
from dataclasses import dataclass

from ..errors import ConfigError
from .presets import CONTROLLERS, Controller, controller_of

#: A ROS 2 topic name: tokens of letters, digits and underscores (not starting with a digit)
#: joined by "/", absolute or relative.
_TOPIC = re.compile(r"/?[A-Za-z_][A-Za-z0-9_]*(?:/[A-Za-z_][A-Za-z0-9_]*)*")
STORAGES = ("mcap", "sqlite3")


@dataclass(frozen=True)
class Exports:
    """What a run writes besides its usual outputs.

    Attributes:
        ros2: write ``ros2/`` (a rosbag2 folder) and ``retimed.trajectory.yaml``.
        storage: the bag's storage, "mcap" or "sqlite3".
        topic: the JointTrajectory's topic.
        states_topic: the JointState stream's topic.
        controller: write ``controller/<name>.csv`` and ``.json`` for it, or None.
        joints: the joints the goal, the bag's JointTrajectory and the controller file carry,
            in this order (default the moving ones, URDF order: :mod:`.joints`).
    """

    ros2: bool = False
    storage: str = "mcap"
    topic: str = "/joint_trajectory"
    states_topic: str = "/joint_states"
    controller: Controller | None = None
    joints: tuple[str, ...] | None = None

    @property
    def any(self) -> bool:
        return self.ros2 or self.controller is not None


def add_ros_arguments(parser: argparse.ArgumentParser, retime: bool = True) -> None:
    """The options of :class:`Exports` (``retime``: and ``--joints``, and
    ``--topic`` for a bag in place of the CSV)."""
    if retime:
        parser.add_argument(
            "--topic",
            metavar="NAME",
            help="with a ROS 2 bag in place of the CSV: its JointState or JointTrajectory "
            "topic (default: the only one)",
        )
    parser.add_argument(
        "--ros2",
        action="store_true",
        help="also write ros2/ (a rosbag2 folder ROS 2 Humble reads: one JointTrajectory and "
        "the JointState stream) and retimed.trajectory.yaml (a FollowJointTrajectory goal)",
    )
    parser.add_argument("--ros2-storage", choices=STORAGES, help="the bag's storage (default mcap)")
    parser.add_argument(
        "--ros2-topic",
        metavar="NAME",
        help="the JointTrajectory's topic (default /joint_trajectory)",
    )
    parser.add_argument(
        "--rate", type=float, metavar="S", help="also write a controller file at this cycle [s]"
    )
    parser.add_argument(
        "--controller",
        metavar="NAME",
        help=f"also write a controller file for a preset: {', '.join(CONTROLLERS)}",
    )
    if retime:
        parser.add_argument(
            "--joints",
            "--controller-joints",
            dest="joints",
            metavar="A,B",
            help="the joints the goal, the bag's JointTrajectory and the controller file carry, "
            "in the controller's order (default: the joints the cycle moves, URDF order)",
        )


def exports_from_args(args: argparse.Namespace) -> Exports:
    """The :class:`Exports` the options give, checked.

    Raises:
        ConfigError: a bag option without ``--ros2``, a bad topic name, a bad controller,
            ``--joints`` without an export or naming a joint twice.
    """
    ros2 = bool(getattr(args, "ros2", False))
    storage, topic = getattr(args, "ros2_storage", None), getattr(args, "ros2_topic", None)
    for option, value in (("--ros2-storage", storage), ("--ros2-topic", topic)):
        if value is not None and not ros2:
            raise ConfigError("writes the bag: give --ros2 with it", option)
    if topic is not None and (not _TOPIC.fullmatch(topic) or topic.lstrip("/") == "joint_states"):
        raise ConfigError(
            f"{topic!r} is not a ROS 2 topic name of its own (letters, digits, '_' joined by "
            "'/', not /joint_states); e.g. --ros2-topic /arm/joint_trajectory",
            "--ros2-topic",
        )
    controller = controller_of(getattr(args, "rate", None), getattr(args, "controller", None))
    text = getattr(args, "joints", None)
    order = tuple(n.strip() for n in text.split(",") if n.strip()) if text is not None else None
    if order is not None and not order:
        raise ConfigError(f"{text!r} names no joint; e.g. --joints J1,J2", "--joints")
    if order is not None and not ros2 and controller is None:
        raise ConfigError(
            "chooses the joints of the ROS 2 and controller outputs: give --ros2, --rate or "
            "--controller with it",
            "--joints",
        )
    if order is not None and len(set(order)) < len(order):
        twice = next(n for n in order if order.count(n) > 1)
        raise ConfigError(f"{text!r} names the joint {twice!r} twice; name each once", "--joints")
    return Exports(
        ros2=ros2,
        storage=storage or "mcap",
        topic=topic or Exports.topic,
        controller=controller,
        joints=order,
    )
