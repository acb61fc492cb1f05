"""The base class of the task forms: what every form computes, and the position part they share.

A task form says which tool channels are retimed and how they follow from tool poses: their
values, the error between a pose and a target, that error's Jacobian rows and the difference of
two channel samples. Positions ``x, y, z`` [m] of the tool frame in the world are the same in
every form; a form adds its orientation channels [rad] (none, one planar angle, a rotation
vector). :class:`~kinetime.robot.ik.IKSolver` uses only this interface.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

#: The tool pose columns a trajectory CSV may give: world position [m] and fixed-axis XYZ angles.
TASK_CHANNELS = ("x", "y", "z", "roll", "pitch", "yaw")
POSITION = {"x": 0, "y": 1, "z": 2}
ANGLE = {"roll": 0, "pitch": 1, "yaw": 2}


@dataclass(frozen=True)
class Task(ABC):
    """The task channels of one form: positions first, then the form's angles.

    Subclasses implement the orientation part (``angle_*``) and :meth:`from_names`; a form with
    other columns than channels (a chart of its own) also overrides the ``*_columns`` methods.

    Attributes:
        channels: names of the retimed channels, positions first.
        positions: world axes 0..2 (x, y, z) of the position channels, in order.
    """

    channels: tuple[str, ...]
    positions: tuple[int, ...]

    #: A one-line description of the channel sets the form accepts (for error messages).
    accepts: ClassVar[str] = ""

    @classmethod
    @abstractmethod
    def from_names(cls, names: tuple[str, ...], planar_axis: int = -1) -> Task | None:
        """The form's task for CSV column names in the order of TASK_CHANNELS, or None when
        the names are not this form's."""

    # -- names --------------------------------------------------------------------------------
    @property
    def dim(self) -> int:
        """The number of task channels (and of the joints IK solves)."""
        return len(self.channels)

    @property
    def columns(self) -> tuple[str, ...]:
        """The CSV columns the task reads and writes (the channels, unless the form charts its
        orientation differently)."""
        return self.channels

    @property
    def plane_axis(self) -> int:
        """The world axis a planar task turns about (0 x, 1 y, 2 z); -1 for other forms."""
        return -1

    def units(self) -> dict[str, str]:
        """Channel name -> "m" or "rad"."""
        k = len(self.positions)
        return {c: ("m" if i < k else "rad") for i, c in enumerate(self.channels)}

    # -- values and errors ----------------------------------------------------------------------
    def values(self, pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """Channel values of tool poses along a path, angles continuous.

        Args:
            pos: tool positions in the world, shape (n, 3) [m].
            rot: tool rotations in the world, shape (n, 3, 3).

        Returns:
            shape (n, dim) [m, rad].
        """
        return np.hstack([pos[:, list(self.positions)], self.angle_values(rot)])

    def error(self, pos: np.ndarray, rot: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """The error of tool poses (n, 3), (n, 3, 3) from target channel values (n, dim):
        position minus target [m], then the form's angle error [rad]; shape (n, dim)."""
        k = len(self.positions)
        return np.hstack(
            [pos[:, list(self.positions)] - targets[:, :k], self.angle_error(rot, targets[:, k:])]
        )

    def jacobian(
        self,
        pos: np.ndarray,
        rot: np.ndarray,
        jac: np.ndarray,
        targets: np.ndarray | None = None,
    ) -> np.ndarray:
        """The Jacobian of :meth:`error` with respect to the joints.

        Args:
            pos: tool positions, shape (n, 3) [m].
            rot: tool rotations, shape (n, 3, 3).
            jac: the tool's world-aligned frame Jacobian (linear rows, then angular), shape
                (n, 6, nv).
            targets: target channel values (n, dim); None: at the poses' own values (zero error).

        Returns:
            shape (n, dim, nv).
        """
        k = len(self.positions)
        angle_targets = None if targets is None else targets[:, k:]
        return np.concatenate(
            [jac[:, list(self.positions)], self.angle_jacobian(rot, jac[:, 3:], angle_targets)],
            axis=1,
        )

    def difference(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``a - b`` of channel values (n, dim), angles as the form measures them, (n, dim)."""
        k = len(self.positions)
        return np.hstack([a[:, :k] - b[:, :k], self.angle_difference(a[:, k:], b[:, k:])])

    def residual(self, error: np.ndarray) -> np.ndarray:
        """The size of each sample's :meth:`error` (n, dim): the largest of its position errors
        [m] and its angle error [rad] (here: the largest component), shape (n,)."""
        return np.abs(error).max(axis=1)

    # -- columns (CSV) --------------------------------------------------------------------------
    def from_columns(self, values: np.ndarray) -> np.ndarray:
        """Channel values (n, dim) of CSV columns (n, len(columns)) along a path."""
        return np.array(values, dtype=float)

    def to_columns(self, values: np.ndarray) -> np.ndarray:
        """CSV columns (n, len(columns)) of channel values (n, dim) along a path."""
        return np.array(values, dtype=float)

    def columns_from_poses(self, pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """CSV columns (n, len(columns)) of tool poses (n, 3), (n, 3, 3) along a path."""
        return self.values(pos, rot)

    def anchored(self, columns: np.ndarray) -> Task:
        """The task anchored to one cycle given as CSV columns (n, len(columns)): a form whose
        chart depends on the cycle (a reference orientation) takes it from there."""
        return self

    # -- the form's orientation part ------------------------------------------------------------
    @abstractmethod
    def angle_values(self, rot: np.ndarray) -> np.ndarray:
        """The angle channels of rotations (n, 3, 3) along a path, shape (n, k) [rad]."""

    @abstractmethod
    def angle_error(self, rot: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """The angle error of rotations (n, 3, 3) from target angles (n, k), shape (n, k)."""

    @abstractmethod
    def angle_jacobian(
        self, rot: np.ndarray, jac_w: np.ndarray, targets: np.ndarray | None
    ) -> np.ndarray:
        """Jacobian rows (n, k, nv) of :meth:`angle_error` from the angular Jacobian (n, 3, nv)."""

    @abstractmethod
    def angle_difference(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """``a - b`` of angle channel values (n, k), shape (n, k) [rad]."""


def split_names(names: tuple[str, ...]) -> tuple[tuple[int, ...], tuple[str, ...]]:
    """World axes of the position names and the angle names among CSV column names."""
    return tuple(POSITION[c] for c in names if c in POSITION), tuple(c for c in names if c in ANGLE)
