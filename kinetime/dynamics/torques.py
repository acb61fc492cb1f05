"""Joint torques by Pinocchio's recursive Newton-Euler algorithm, many samples at once
(``pinocchio.rneaInParallel`` over a batch, on one thread: the machine's cores are the run's
other stages')."""

from __future__ import annotations

import numpy as np


def configurations(robot, values: np.ndarray) -> np.ndarray:
    """Pinocchio configurations of many joint vectors (a continuous joint as cos, sin).

    Args:
        robot: a :class:`~kinetime.robot.model.Robot`.
        values: joint values [rad or m], shape (n, n_joints).

    Returns:
        shape (nq, n), a column per sample (Pinocchio's batch layout).
    """
    values = np.asarray(values, dtype=float)
    q = np.zeros((robot.model.nq, len(values)))
    for i, joint in enumerate(robot.joints):
        if joint.kind == "continuous":
            q[joint.iq], q[joint.iq + 1] = np.cos(values[:, i]), np.sin(values[:, i])
        else:
            q[joint.iq] = values[:, i]
    return q


def joint_torques(
    model, robot, values: np.ndarray, velocities: np.ndarray, accelerations: np.ndarray
) -> np.ndarray:
    """tau = M(q) q'' + C(q, q') q' + g(q) at every sample.

    Args:
        model: the Pinocchio model (:func:`~kinetime.dynamics.model.dynamic_model`).
        robot: its :class:`~kinetime.robot.model.Robot` (the joints' places in q and v).
        values, velocities, accelerations: q [rad, m], q' [/s], q'' [/s^2], shape
            (n, n_joints) in the robot's joint order.

    Returns:
        the torques [N m, N for a prismatic joint], shape (n, n_joints).
    """
    import pinocchio as pin

    iv = np.array([j.iv for j in robot.joints], dtype=int)
    v = np.zeros((model.nv, len(values)))
    a = np.zeros((model.nv, len(values)))
    v[iv], a[iv] = np.asarray(velocities, dtype=float).T, np.asarray(accelerations, dtype=float).T
    q = configurations(robot, values)
    tau = pin.rneaInParallel(1, pin.ModelPool(model), q, v, a)
    return np.asarray(tau).reshape(model.nv, -1)[iv].T
