"""The task space: which tool channels are retimed and how they follow from a tool pose.

Orientation channels: in 6-D ``roll, pitch, yaw`` are fixed-axis XYZ angles of the tool frame in
the world (``R = Rz(yaw) Ry(pitch) Rx(roll)``); a planar robot's single angle is the rotation about
the plane's normal (``pitch = atan2(R[0, 2], R[0, 0])`` for the x-z plane), unbounded. Both are
unwrapped along a trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import RobotError

TASK_CHANNELS = ("x", "y", "z", "roll", "pitch", "yaw")
POSITION = {"x": 0, "y": 1, "z": 2}
ANGLE = {"roll": 0, "pitch": 1, "yaw": 2}
#: The plane a planar robot moves in, by the axis it turns about.
PLANES = {1: ("x", "z", "pitch"), 2: ("x", "y", "yaw"), 0: ("y", "z", "roll")}


@dataclass(frozen=True)
class Task:
    """The task channels and how they are computed.

    Attributes:
        channels: names, a subset of x y z roll pitch yaw in that order.
        positions: indices 0..2 of the position channels.
        orientation: "none", "planar" (one angle about ``axis``) or "full" (roll, pitch, yaw).
        axis: the planar rotation axis (0 x, 1 y, 2 z), or -1.
    """

    channels: tuple[str, ...]
    positions: tuple[int, ...]
    orientation: str
    axis: int = -1

    @property
    def dim(self) -> int:
        return len(self.channels)

    def units(self) -> dict[str, str]:
        return {c: ("m" if c in POSITION else "rad") for c in self.channels}


def make_task(channels: tuple[str, ...] | list[str], planar_axis: int = -1) -> Task:
    """A task from channel names; raises :class:`RobotError` for unknown or unsupported sets."""
    unknown = [c for c in channels if c not in TASK_CHANNELS]
    if unknown:
        raise RobotError(
            f"task channel {unknown[0]!r} is unknown; task channels are {', '.join(TASK_CHANNELS)}",
            "--task",
        )
    ordered = tuple(c for c in TASK_CHANNELS if c in channels)
    angles = [c for c in ordered if c in ANGLE]
    positions = tuple(POSITION[c] for c in ordered if c in POSITION)
    if not angles:
        return Task(ordered, positions, "none")
    if len(angles) == 3:
        return Task(ordered, positions, "full")
    if len(angles) == 1:
        axis = ANGLE[angles[0]] if planar_axis < 0 else planar_axis
        return Task(ordered, positions, "planar", axis)
    raise RobotError(
        f"task {','.join(ordered)} has two of roll, pitch, yaw; give all three (6-D) or one "
        "(a planar robot's angle)",
        "--task",
    )


def planar_angle(rot: np.ndarray, axis: int) -> np.ndarray:
    """Rotation angle about world ``axis`` of rotations about that axis, shape (n,) [rad]."""
    if axis == 1:
        return np.arctan2(rot[:, 0, 2], rot[:, 0, 0])
    if axis == 2:
        return np.arctan2(rot[:, 1, 0], rot[:, 0, 0])
    return np.arctan2(rot[:, 2, 1], rot[:, 1, 1])


def task_from_poses(pos: np.ndarray, rot: np.ndarray, task: Task) -> np.ndarray:
    """Task channels from tool positions (n, 3) and rotations (n, 3, 3), angles unwrapped."""
    cols = [pos[:, i] for i in task.positions]
    if task.orientation == "planar":
        cols.append(np.unwrap(planar_angle(rot, task.axis)))
    elif task.orientation == "full":
        from scipy.spatial.transform import Rotation

        rpy = np.unwrap(Rotation.from_matrix(rot).as_euler("xyz"), axis=0)
        cols += [rpy[:, 0], rpy[:, 1], rpy[:, 2]]
    return np.column_stack(cols)
