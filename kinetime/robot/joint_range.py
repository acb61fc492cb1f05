"""Joint values against the URDF's position ranges: where an input leaves them, and the range
grown to hold an input the cell allows outside them (``limits_outside = "report"``), so IK
follows such an input instead of pinning the joint at its limit.

Continuous joints have no range.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import RobotError
from ..method.limits import RANGE_TOLERANCE
from .model import Robot


@dataclass(frozen=True)
class OutsideRange:
    """A joint whose values leave its range.

    Attributes:
        joint: its URDF name; unit: "m" or "rad".
        lower, upper: its range [m or rad].
        first: the first sample outside it; time: that sample's time [s]; value: its value.
        excess: how far the worst sample is outside [m or rad]; samples: how many are.
    """

    joint: str
    unit: str
    lower: float
    upper: float
    first: int
    time: float
    value: float
    excess: float
    samples: int

    def text(self) -> str:
        """One line: the joint, the first sample, the excess."""
        side = "above upper" if self.value > self.upper else "below lower"
        return (
            f"joint {self.joint!r} leaves its URDF range [{self.lower:.6g}, {self.upper:.6g}] "
            f"{self.unit}: {self.value:.6g} at sample {self.first} (t = {self.time:.6g} s), "
            f"{abs(self.value - (self.upper if self.value > self.upper else self.lower)):.3g} "
            f"{self.unit} {side}; {self.samples} samples outside, the most by {self.excess:.3g} "
            f"{self.unit}"
        )


def outside_range(robot: Robot, values: np.ndarray, times: np.ndarray) -> list[OutsideRange]:
    """The joints whose values leave their range by more than ``RANGE_TOLERANCE``.

    Args:
        robot: the model.
        values: every joint, shape (n, n_joints) [m or rad].
        times: the samples' times [s], shape (n,).
    """
    values = np.asarray(values, dtype=float)
    lower, upper = robot.lower(), robot.upper()
    below, above = lower - values, values - upper  # inf - inf never: continuous are +-inf
    excess = np.maximum(np.maximum(below, above), 0.0)
    out = []
    for k in np.flatnonzero((excess > RANGE_TOLERANCE).any(axis=0)):
        bad = np.flatnonzero(excess[:, k] > RANGE_TOLERANCE)
        j = robot.joints[k]
        out.append(
            OutsideRange(
                j.name,
                j.unit,
                j.lower,
                j.upper,
                int(bad[0]),
                float(times[bad[0]]),
                float(values[bad[0], k]),
                float(excess[:, k].max()),
                len(bad),
            )
        )
    return out


def refuse_outside(found: list[OutsideRange], source: str) -> None:
    """Raise for the first joint outside its range, if any.

    Raises:
        RobotError: naming the joint, its first sample outside and the excess, and the fixes.
    """
    if found:
        more = f" (and {len(found) - 1} more joints)" if len(found) > 1 else ""
        raise RobotError(
            f"{found[0].text()}{more}; bring the trajectory inside the range, or set "
            'limits_outside = "report" in the cell to retime it anyway, reported',
            source,
        )


def widened_bounds(robot: Robot, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each joint's range grown to hold ``values`` (n, n_joints): (lower, upper), (n_joints,)."""
    values = np.asarray(values, dtype=float)
    return np.minimum(robot.lower(), values.min(axis=0)), np.maximum(
        robot.upper(), values.max(axis=0)
    )
