"""Full 6-D: the tool's world position and its orientation, charted without gimbal lock.

Orientation convention:

- **In the CSV** (input and ``retimed.csv``) the orientation is ``roll, pitch, yaw`` [rad], fixed
  axes XYZ of the tool frame in the world: ``R = Rz(yaw) Ry(pitch) Rx(roll)``. Any triple is
  read, ``|pitch| > 90 deg`` and pitch exactly +-90 deg included. The output writes the triple
  that is continuous along the cycle, starting from the input's first row (or, for joint input,
  from ``|pitch| <= 90 deg``); where the tool is in gimbal lock (pitch +-90 deg, only
  ``roll -/+ yaw`` defined) yaw keeps its value and roll takes the rest.
- **Retimed and measured** are ``rx, ry, rz`` [rad]: the rotation vector ``r`` (axis times angle,
  world axes) of the tool orientation relative to the cycle's reference orientation ``R_ref``,
  ``R = exp([r]x) R_ref``. ``R_ref`` is the mean orientation of the original cycle (the rotation
  nearest the mean of its rotation matrices), so ``r`` is small, smooth and free of gimbal lock
  for any orientation the tool takes; along a path it stays continuous past ``|r| = pi``. Their
  f1, f2 and peaks are those of the tool's angular motion (for a turn about one axis, exactly the
  angle's). A cycle that turns the tool by a whole turn is not charted (the chart is singular at
  ``|r| = 2 pi``).
- **IK error** is measured on SO(3): ``log3(R R_target^T)``, its norm the angle [rad].
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..rotations import (
    continue_rotvec,
    exp3,
    log3,
    log3_jacobian,
    matrix_to_rpy,
    mean_rotation,
    rpy_to_matrix,
)
from .base import Task, split_names

#: The retimed orientation channels: the rotation vector relative to the reference [rad].
ROTVEC = ("rx", "ry", "rz")
#: The CSV's orientation columns: fixed-axis XYZ angles [rad].
EULER = ("roll", "pitch", "yaw")
_IDENTITY = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class FullTask(Task):
    """Positions and the full orientation.

    Attributes:
        reference: ``R_ref``, the cycle's reference orientation, row-major (9 floats).
        start: the CSV's roll, pitch, yaw [rad] at the cycle's first sample (empty: none).
    """

    reference: tuple[float, ...] = _IDENTITY
    start: tuple[float, ...] = ()

    accepts = "positions with roll, pitch and yaw (6-D)"

    @classmethod
    def from_names(cls, names: tuple[str, ...], planar_axis: int = -1) -> FullTask | None:
        positions, angles = split_names(names)
        if len(angles) != 3:
            return None
        return cls(tuple(names[: len(positions)]) + ROTVEC, positions)

    @property
    def columns(self) -> tuple[str, ...]:
        return self.channels[: len(self.positions)] + EULER

    @property
    def reference_rotation(self) -> np.ndarray:
        """``R_ref``, shape (3, 3)."""
        return np.array(self.reference).reshape(3, 3)

    def anchored(self, columns: np.ndarray) -> FullTask:
        k = len(self.positions)
        rot = rpy_to_matrix(np.asarray(columns, dtype=float)[:, k:])
        ref = tuple(float(v) for v in mean_rotation(rot).ravel())
        return replace(self, reference=ref, start=tuple(float(v) for v in columns[0, k:]))

    # -- columns --------------------------------------------------------------------------------
    def from_columns(self, values: np.ndarray) -> np.ndarray:
        k = len(self.positions)
        values = np.asarray(values, dtype=float)
        return np.hstack([values[:, :k], self.angle_values(rpy_to_matrix(values[:, k:]))])

    def to_columns(self, values: np.ndarray) -> np.ndarray:
        k = len(self.positions)
        values = np.asarray(values, dtype=float)
        rot = exp3(values[:, k:]) @ self.reference_rotation
        return np.hstack([values[:, :k], matrix_to_rpy(rot, self.start or None)])

    def columns_from_poses(self, pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
        return np.hstack([pos[:, list(self.positions)], matrix_to_rpy(rot)])

    # -- the orientation part -------------------------------------------------------------------
    def angle_values(self, rot: np.ndarray) -> np.ndarray:
        return continue_rotvec(log3(rot @ self.reference_rotation.T))

    def angle_error(self, rot: np.ndarray, targets: np.ndarray) -> np.ndarray:
        target = exp3(targets) @ self.reference_rotation
        return log3(rot @ target.transpose(0, 2, 1))

    def angle_jacobian(self, rot: np.ndarray, jac_w: np.ndarray, targets) -> np.ndarray:
        if targets is None:
            return jac_w.copy()
        return log3_jacobian(self.angle_error(rot, targets)) @ jac_w

    def angle_difference(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return log3(exp3(a) @ exp3(b).transpose(0, 2, 1))

    def residual(self, error: np.ndarray) -> np.ndarray:
        """The largest position error [m] and the rotation angle ``|log3(R R_target^T)|`` [rad]."""
        k = len(self.positions)
        angle = np.linalg.norm(error[:, k:], axis=1)
        return np.maximum(np.abs(error[:, :k]).max(axis=1, initial=0.0), angle)
