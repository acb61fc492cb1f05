"""The robot's model for its joint torques: the URDF's inertias, gravity in the model's frame
(the base may stand tilted in the world) and, where the cell gives one, the payload appended to
the tool frame's joint (``pinocchio.Model.appendBodyToJoint``)."""

from __future__ import annotations

import numpy as np

from ..cell.model import Payload

#: Gravity in the world frame [m/s^2] (z up).
GRAVITY_WORLD = np.array([0.0, 0.0, -9.81])


def has_inertia(model) -> bool:
    """Whether any moving body of the Pinocchio ``model`` has a mass (a URDF without
    ``<inertial>`` elements gives none: its torques would be invented zeros)."""
    return any(model.inertias[j].mass > 0 for j in range(1, model.njoints))


def dynamic_model(robot, payload: Payload | None = None):
    """A copy of ``robot``'s Pinocchio model with gravity in its base frame and the payload, if
    any, appended at the tool frame (its ``com`` and inertia in the tool frame).

    Args:
        robot: a :class:`~kinetime.robot.model.Robot` (its model, base, tool frame).
        payload: what the tool carries, or None.
    """
    import pinocchio as pin

    model = pin.Model(robot.model)
    model.gravity = pin.Motion(robot.base[:3, :3].T @ GRAVITY_WORLD, np.zeros(3))
    if payload is not None:
        frame = model.frames[robot.tool_id]
        model.appendBodyToJoint(frame.parentJoint, payload_inertia(payload), frame.placement)
    return model


def payload_inertia(payload: Payload):
    """The payload's spatial inertia in the tool frame (``pinocchio.Inertia``): a point mass,
    a uniform box (``Inertia.FromBox``) or the given matrix, at its ``com``."""
    import pinocchio as pin

    com = np.asarray(payload.com, dtype=float)
    if payload.box is not None:
        box = pin.Inertia.FromBox(payload.mass, *payload.box)
        return pin.Inertia(payload.mass, com, box.inertia)
    rotational = np.zeros((3, 3)) if payload.inertia is None else np.array(payload.inertia)
    return pin.Inertia(payload.mass, com, rotational)
