"""The retimed cycle as a ``control_msgs/action/FollowJointTrajectory`` goal in YAML, the form
``ros2 action send_goal <controller>/follow_joint_trajectory
control_msgs/action/FollowJointTrajectory "$(cat retimed.trajectory.yaml)"`` takes: the
JointTrajectory of :func:`~kinetime.ros.bag.trajectory_points` (every value with the digits
that read back to the same float)."""

from __future__ import annotations

import yaml

from .bag import trajectory_points
from .motion import JointMotion, split_ns

try:  # libyaml's emitter where PyYAML has it: the same text, several times faster
    from yaml import CSafeDumper as _Dumper
except ImportError:  # pragma: no cover
    from yaml import SafeDumper as _Dumper


#: The longest single argument Linux passes to a program (MAX_ARG_STRLEN) [bytes].
MAX_ARGUMENT = 131072
#: About the bytes one point of one joint takes (three values of ~20 digits, separators).
POINT_BYTES_PER_JOINT = 72


def goal_note(points: int, joints: int, at_most: bool = False) -> str | None:
    """A note when the goal of ``points`` points of ``joints`` joints is too long for one shell
    argument (``ros2 action send_goal ... "$(cat retimed.trajectory.yaml)"`` then fails with
    "Argument list too long"), else None; ``at_most``: ``joints`` is an upper bound (the held
    joints, left out, are resolved with the run)."""
    size = points * (joints * POINT_BYTES_PER_JOINT + 70)
    if size <= MAX_ARGUMENT:
        return None
    about = "up to about" if at_most else "about"
    return (
        f"retimed.trajectory.yaml will hold {points} points ({about} {size / 1e6:.1f} MB), "
        f"more than the {MAX_ARGUMENT // 1024} KiB one shell argument carries: ros2 action "
        'send_goal "$(cat retimed.trajectory.yaml)" fails with it; send it from a script (an '
        "rclpy action client) or write fewer points with a coarser --dt"
    )


def goal_dict(motion: JointMotion) -> dict:
    """The goal as plain data: ``trajectory.{header, joint_names, points[]}``, each point's
    ``positions``, ``velocities``, ``accelerations`` and ``time_from_start.{sec, nanosec}``.
    Its header stamp is 0, which joint_trajectory_controller reads as "start on receipt" (a
    stamp in the past would make it skip the points already due)."""
    ns, (positions, velocities, accelerations) = trajectory_points(motion)
    points = [
        {
            "positions": p,
            "velocities": v,
            "accelerations": a,
            "time_from_start": dict(zip(("sec", "nanosec"), split_ns(t), strict=True)),
        }
        for t, p, v, a in zip(
            ns.tolist(),
            positions.tolist(),
            velocities.tolist(),
            accelerations.tolist(),
            strict=True,
        )
    ]
    header = {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    return {"trajectory": {"header": header, "joint_names": list(motion.names), "points": points}}


def goal_yaml(motion: JointMotion) -> str:
    """The YAML text of :func:`goal_dict` (lists in flow style, one point per item)."""
    return yaml.dump(
        goal_dict(motion),
        Dumper=_Dumper,
        sort_keys=False,
        default_flow_style=None,
        width=1 << 20,
    )
