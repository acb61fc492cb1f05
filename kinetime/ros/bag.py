"""The retimed cycle as a rosbag2 folder that ROS 2 Humble reads (metadata version 8), written
with ``rosbags`` (pure Python, no ROS install): one ``trajectory_msgs/msg/JointTrajectory``
(positions, velocities and accelerations, so joint_trajectory_controller interpolates
quintically) of the exported joints (:mod:`.joints`) and the ``sensor_msgs/msg/JointState``
stream of every joint at the output step.

The trajectory has one point per row of ``retimed.csv`` and a last one at P_S, the next cycle's
start, so that a controller given it ends where the next cycle begins. Its header stamp is the
cycle's start; every JointState is stamped (and logged) at the start plus its row's time.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .motion import JointMotion, nanoseconds, split_ns
from .requirements import ros_modules

#: The rosbag2 metadata version ROS 2 Humble parses (a newer distro's 9 does not).
BAG_VERSION = 8
TRAJECTORY_TYPE = "trajectory_msgs/msg/JointTrajectory"
STATE_TYPE = "sensor_msgs/msg/JointState"


def trajectory_points(motion: JointMotion) -> tuple[np.ndarray, list[np.ndarray]]:
    """The trajectory's points: their times as whole nanoseconds (n + 1,) and positions,
    velocities, accelerations, each (n + 1, n_joints): ``retimed.csv``'s rows and the spline's
    derivatives there, then the point at P_S (the spline there: the first row again)."""
    times = np.append(motion.times, motion.period)
    ns = np.append(motion.stamps(), nanoseconds(motion.period))
    pos_end, vel, acc = motion.derivatives(times, (0, 1, 2))
    positions = np.vstack([motion.positions, pos_end[-1:]])
    return ns, [np.ascontiguousarray(a) for a in (positions, vel, acc)]


def write_bag(
    motion: JointMotion,
    folder: Path,
    *,
    storage: str = "mcap",
    topic: str = "/joint_trajectory",
    states_topic: str = "/joint_states",
    start: float = 0.0,
    states: JointMotion | None = None,
) -> int:
    """Write the rosbag2 folder ``folder`` (it must not exist); return the messages written.

    Args:
        motion: the JointTrajectory's joints of the retimed cycle.
        storage: "mcap" (rosbag2's default) or "sqlite3".
        topic: the JointTrajectory's topic.
        states_topic: the JointState stream's topic.
        start: the cycle's start on the bag's clock [s] (a line's robot: its offset).
        states: the JointState stream's joints (default ``motion``'s).
    """
    states_motion = motion if states is None else states
    Writer, StoragePlugin, typestore = ros_modules()
    types = typestore.types
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    t0 = int(nanoseconds(start))
    with Writer(folder, version=BAG_VERSION, storage_plugin=plugin) as writer:
        qos = [_reliable_qos()]
        traj = writer.add_connection(
            topic, TRAJECTORY_TYPE, typestore=typestore, offered_qos_profiles=qos
        )
        stream = writer.add_connection(
            states_topic, STATE_TYPE, typestore=typestore, offered_qos_profiles=qos
        )
        message = _trajectory_message(types, motion, t0)
        writer.write(traj, t0, typestore.serialize_cdr(message, TRAJECTORY_TYPE))
        _write_states(writer, stream, typestore, states_motion, start)
    return 1 + len(states_motion.times)


def _write_states(writer, connection, typestore, motion: JointMotion, start: float) -> None:
    """The JointState stream: one message per row of ``retimed.csv``, stamped (and logged) at
    the cycle's ``start`` [s] plus its row's time, with the spline's velocities."""
    types = typestore.types
    velocities = np.ascontiguousarray(motion.derivatives(motion.times, (1,))[0])
    empty, names = np.zeros(0), list(motion.names)
    for ns, position, velocity in zip(
        motion.stamps(start).tolist(),
        np.ascontiguousarray(motion.positions),
        velocities,
        strict=True,
    ):
        state = types[STATE_TYPE](_header(types, ns), names, position, velocity, empty)
        writer.write(connection, ns, typestore.serialize_cdr(state, STATE_TYPE))


def _reliable_qos():
    """The QoS ``ros2 bag play`` offers the topics with: reliable, volatile, keep last 10
    (rclcpp's default), written into the metadata as Humble spells it (an empty profile list
    is no profile to parse)."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    never = QosTime(sec=0, nsec=0)  # 0: the default, no deadline, lifespan or lease
    return Qos(
        QosHistory.KEEP_LAST, 10, QosReliability.RELIABLE, QosDurability.VOLATILE, never, never,
        QosLiveliness.AUTOMATIC, never, False,
    )  # fmt: skip


def _header(types, ns: int):
    sec, nanosec = split_ns(ns)
    stamp = types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
    return types["std_msgs/msg/Header"](stamp=stamp, frame_id="")


def _trajectory_message(types, motion: JointMotion, t0: int):
    """The JointTrajectory of :func:`trajectory_points`, stamped ``t0`` [ns]."""
    ns, (positions, velocities, accelerations) = trajectory_points(motion)
    point, duration = (
        types["trajectory_msgs/msg/JointTrajectoryPoint"],
        types["builtin_interfaces/msg/Duration"],
    )
    empty = np.zeros(0)
    points = [
        point(p, v, a, empty, duration(*split_ns(t)))
        for t, p, v, a in zip(ns.tolist(), positions, velocities, accelerations, strict=True)
    ]
    return types[TRAJECTORY_TYPE](_header(types, t0), list(motion.names), points)
