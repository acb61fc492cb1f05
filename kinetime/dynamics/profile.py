"""Joint torques over one cycle: q, q', q'' from a cycle's periodic spline (analytic
derivatives, the splines the metrics measure) on a uniform grid, the torques by the RNEA, with
the payload where the cycle carries it."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..method.spline import PeriodicSpline
from .torques import joint_torques


@dataclass(frozen=True)
class TorqueProfile:
    """Every joint's torque and mechanical power over one cycle, on a uniform grid.

    Attributes:
        times: the grid over [0, period) [s], shape (m,).
        torque: tau [N m, N for a prismatic joint], shape (m, n_joints).
        power: tau q' [W], shape (m, n_joints).
        period: the cycle's period [s].
        carried: where the payload is carried, shape (m,) bool.
    """

    times: np.ndarray = field(repr=False)
    torque: np.ndarray = field(repr=False)
    power: np.ndarray = field(repr=False)
    period: float
    carried: np.ndarray = field(repr=False)

    @property
    def step(self) -> float:
        """The grid step [s]."""
        return self.period / len(self.times)

    def peak(self) -> np.ndarray:
        """max |tau| per joint, shape (n_joints,)."""
        return np.abs(self.torque).max(axis=0)

    def peak_time(self) -> np.ndarray:
        """The time of each joint's max |tau| [s], shape (n_joints,)."""
        return self.times[np.abs(self.torque).argmax(axis=0)]

    def rms(self) -> np.ndarray:
        """RMS tau over the cycle per joint (motor heating), shape (n_joints,)."""
        return np.sqrt(np.mean(self.torque**2, axis=0))


def torque_profile(
    robot,
    model,
    loaded,
    spline: PeriodicSpline,
    times: np.ndarray,
    carried: np.ndarray,
) -> TorqueProfile:
    """The torques of the joint spline ``spline`` at ``times``.

    Args:
        robot: the :class:`~kinetime.robot.model.Robot` (its joint order).
        model: its dynamic model without the payload; ``loaded``: with it (or None).
        spline: every joint over one cycle, in the robot's joint order.
        times: a uniform grid over [0, spline.period) [s], shape (m,).
        carried: where ``loaded`` applies, shape (m,) bool.
    """
    q, v, a = spline.derivatives(times, (0, 1, 2))
    carried = np.asarray(carried, dtype=bool) & (loaded is not None)
    tau = carried_torques(robot, model, loaded, q, v, a, carried)
    return TorqueProfile(times, tau, tau * v, spline.period, carried)


def carried_torques(robot, model, loaded, q, v, a, carried: np.ndarray) -> np.ndarray:
    """The torques (n, n_joints) of the samples q, q', q'' (each (n, n_joints)): by ``model``,
    and by ``loaded`` (the model with the payload) where ``carried`` (n,) holds."""
    tau = joint_torques(model, robot, q, v, a)
    if loaded is not None and carried.any():
        tau[carried] = joint_torques(loaded, robot, q[carried], v[carried], a[carried])
    return tau


def carried_windows(payload, time_of: np.ndarray) -> list[tuple[float, float]] | None:
    """The payload's carried sample windows (pick, drop) as times [s] by ``time_of`` (the time
    of each sample); None: always carried (or no payload)."""
    if payload is None or payload.carried is None:
        return None
    return [(float(time_of[a]), float(time_of[b])) for a, b in payload.carried]


def carried_mask(times: np.ndarray, windows: list[tuple[float, float]] | None) -> np.ndarray:
    """Which of ``times`` [s] lie in a carried window (pick time, drop time) [s], ends included;
    a window with pick > drop runs across the cycle's end. None: every time."""
    times = np.asarray(times, dtype=float)
    if windows is None:
        return np.ones(len(times), dtype=bool)
    inside = np.zeros(len(times), dtype=bool)
    for pick, drop in windows:
        if pick <= drop:
            inside |= (times >= pick) & (times <= drop)
        else:
            inside |= (times >= pick) | (times <= drop)
    return inside
