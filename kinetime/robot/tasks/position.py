"""Position only: the tool's world position ``x, y, z`` [m] (any subset), its orientation free."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import Task, split_names


@dataclass(frozen=True)
class PositionTask(Task):
    """Tool positions only; the rotation is left to the joints."""

    accepts = "positions only (x, y, z or some of them)"

    @classmethod
    def from_names(cls, names: tuple[str, ...], planar_axis: int = -1) -> PositionTask | None:
        positions, angles = split_names(names)
        return cls(tuple(names), positions) if positions and not angles else None

    def angle_values(self, rot: np.ndarray) -> np.ndarray:
        return np.zeros((len(rot), 0))

    def angle_error(self, rot: np.ndarray, targets: np.ndarray) -> np.ndarray:
        return np.zeros((len(rot), 0))

    def angle_jacobian(self, rot, jac_w: np.ndarray, targets) -> np.ndarray:
        return np.zeros((len(jac_w), 0, jac_w.shape[2]))

    def angle_difference(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.zeros((len(a), 0))
