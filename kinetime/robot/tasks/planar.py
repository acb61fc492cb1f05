"""Planar: a robot moving in a world plane, with one angle about the plane's normal.

The angle about world axis ``a`` is read from two entries of the tool rotation ``R``:
``pitch = atan2(R[0, 2], R[0, 0])`` about y (the x-z plane), ``yaw = atan2(R[1, 0], R[0, 0])``
about z, ``roll = atan2(R[2, 1], R[1, 1])`` about x; unbounded (unwrapped along a path), and for
a rotation that is not about ``a`` still a smooth function whose Jacobian is exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..rotations import wrap_angle
from .base import ANGLE, Task, split_names

#: The plane a planar robot moves in, by the axis it turns about: its three channels.
PLANES = {1: ("x", "z", "pitch"), 2: ("x", "y", "yaw"), 0: ("y", "z", "roll")}
#: The entries (row, column) of R whose atan2 is the angle about each axis: (sine, cosine).
ENTRIES = {1: ((0, 2), (0, 0)), 2: ((1, 0), (0, 0)), 0: ((2, 1), (1, 1))}


@dataclass(frozen=True)
class PlanarTask(Task):
    """Positions and one angle about world axis ``axis``.

    Attributes:
        axis: the rotation axis (0 x, 1 y, 2 z).
    """

    axis: int = 1

    accepts = (
        "positions with one angle (a planar robot's: pitch about y, yaw about z, roll about x)"
    )

    @classmethod
    def from_names(cls, names: tuple[str, ...], planar_axis: int = -1) -> PlanarTask | None:
        positions, angles = split_names(names)
        if len(angles) != 1:
            return None
        return cls(tuple(names), positions, ANGLE[angles[0]] if planar_axis < 0 else planar_axis)

    @property
    def plane_axis(self) -> int:
        return self.axis

    def _angle(self, rot: np.ndarray) -> np.ndarray:
        (si, sj), (ci, cj) = ENTRIES[self.axis]
        return np.arctan2(rot[:, si, sj], rot[:, ci, cj])

    def angle_values(self, rot: np.ndarray) -> np.ndarray:
        return np.unwrap(self._angle(rot))[:, None]

    def angle_error(self, rot: np.ndarray, targets: np.ndarray) -> np.ndarray:
        return wrap_angle(self._angle(rot) - targets[:, 0])[:, None]

    def angle_jacobian(self, rot: np.ndarray, jac_w: np.ndarray, targets) -> np.ndarray:
        (si, sj), (ci, cj) = ENTRIES[self.axis]
        s, c = rot[:, si, sj], rot[:, ci, cj]
        ds, dc = _entry_rate(rot, jac_w, si, sj), _entry_rate(rot, jac_w, ci, cj)
        return ((c[:, None] * ds - s[:, None] * dc) / (s * s + c * c)[:, None])[:, None, :]

    def angle_difference(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return wrap_angle(a - b)


def _entry_rate(rot: np.ndarray, jac_w: np.ndarray, row: int, col: int) -> np.ndarray:
    """Jacobian (n, nv) of ``R[row, col]``: column ``col`` of ``R`` turns as ``w x R[:, col]``."""
    i, j = (row + 1) % 3, (row + 2) % 3
    return jac_w[:, i] * rot[:, j, col, None] - jac_w[:, j] * rot[:, i, col, None]
