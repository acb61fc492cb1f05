"""The retimed cycle's joints as a controller takes them: names, units, the positions of
``retimed.csv`` and the spline they lie on, its derivatives anywhere, exact nanosecond stamps.

Which columns are joints: a robot run's joints are its URDF's, in URDF order (``retimed.csv``
lists them first, then the task channels, which no joint controller takes); a robot-free run's
are its columns that are not task channels (``x y z roll pitch yaw``), taken as joints [rad].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..method.spline import PeriodicSpline, columns
from ..robot.tasks import TASK_CHANNELS
from ..run.result import RetimeResult

#: Nanoseconds per second, as ROS 2's ``builtin_interfaces`` count them.
NS = 1_000_000_000


@dataclass(frozen=True)
class JointMotion:
    """The joints of one retimed cycle.

    Attributes:
        names: joint names, URDF order (robot runs) or column order (robot-free).
        units: per joint, "rad" or "m".
        period: P_S [s].
        times: the output grid k * dt [s], shape (n,).
        positions: ``retimed.csv``'s joint columns, shape (n, n_joints).
        spline: the joints' periodic spline over P_S (positions lie on it).
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    period: float
    times: np.ndarray
    positions: np.ndarray
    spline: PeriodicSpline

    def derivatives(self, t: np.ndarray, orders: tuple[int, ...]) -> list[np.ndarray]:
        """The spline's derivatives ``orders`` at times ``t`` [s], each (len(t), n_joints)."""
        return self.spline.derivatives(np.asarray(t, dtype=float), orders)

    def select(self, names: tuple[str, ...]) -> JointMotion:
        """The joints ``names`` (any order, each one of :attr:`names`): their units, columns
        of ``positions`` and spline."""
        index = [self.names.index(n) for n in names]
        units = tuple(self.units[i] for i in index)
        positions = self.positions[:, index]
        return JointMotion(
            tuple(names), units, self.period, self.times, positions, _pick(self.spline, index)
        )

    def stamps(self, start: float = 0.0) -> np.ndarray:
        """The grid's times as whole nanoseconds from ``start`` [s], shape (n,): each rounded
        from its own k * dt (no sum of steps, so no drift)."""
        return nanoseconds(start) + nanoseconds(self.times)


def nanoseconds(t: np.ndarray | float) -> np.ndarray:
    """Times [s] as whole nanoseconds (int64), each rounded to the nearest."""
    return np.rint(np.asarray(t, dtype=float) * NS).astype(np.int64)


def split_ns(ns: int) -> tuple[int, int]:
    """Whole nanoseconds as ROS 2's (sec, nanosec), nanosec in [0, 1e9)."""
    sec, nanosec = divmod(int(ns), NS)
    return sec, nanosec


def joint_names_of(names: tuple[str, ...], robot_joints: tuple[str, ...] | None) -> tuple:
    """The joints among a run's columns: the robot's (URDF order), else the columns that are
    not task channels."""
    if robot_joints is not None:
        return tuple(robot_joints)
    return tuple(n for n in names if n not in TASK_CHANNELS)


def check_has_joints(names: tuple[str, ...], robot_joints: tuple[str, ...] | None) -> None:
    """Refuse a joint export of a run with no joints (a robot-free run of task channels).

    Raises:
        ConfigError: naming the columns and the fix.
    """
    if not joint_names_of(names, robot_joints):
        raise ConfigError(
            f"the trajectory's columns ({', '.join(names)}) are all task channels, so there are "
            "no joints to write; give the robot's URDF before the trajectory",
            "--ros2",
        )


def joint_motion(result: RetimeResult) -> JointMotion:
    """The joints of ``result`` (see the module's docstring)."""
    output = result.output
    if result.joints is not None:
        names, spline = result.joints.names, result.joints.after
    else:
        names = joint_names_of(output.names, None)
        check_has_joints(output.names, None)
        spline = _pick(result.channels.after, [result.channels.names.index(n) for n in names])
    units = tuple("m" if result.units.get(n) == "m" else "rad" for n in names)
    positions = output.select(names).values
    return JointMotion(names, units, spline.period, output.times, positions, spline)


def _pick(spline: PeriodicSpline, index: list[int]) -> PeriodicSpline:
    """The spline of the channels ``index`` (any order)."""
    drift = None if spline.drift is None else spline.drift[index]
    return PeriodicSpline(spline.period, columns(spline.spline, np.array(index)), drift)
