"""How slowly a retime moves the tool along its path: each original interval's ``t_M`` over its
new length, the fraction of its original speed the path is traversed at there (1 in the die
areas, below 1 where the districts take their extra time), and its slowest.

The cell's ``min_speed`` bounds it: a retime that crawls (the convex stretch, free of it, slows
feeder5's tool to about 3% of its speed in places) is not what a press line wants of a feeder
moving a panel. Like ``max_die_move`` it is a bound on the result: every allocation's verdict
holds it, the convex stretch as a constraint of its steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .timing import District, DistrictParams, Timing

#: Relative rounding within which a slowest speed at the bound holds it.
ROUNDING = 1e-9


@dataclass(frozen=True)
class PathSpeed:
    """A retime's slowest path speed and its bound.

    Attributes:
        slowest: the least ``t_M`` / new interval over the cycle (1: the original's speed).
        time: the line time where that interval starts [s].
        min_speed: the cell's ``min_speed``, or None (no bound).
    """

    slowest: float
    time: float
    min_speed: float | None = None

    @property
    def within(self) -> bool:
        """No bound, or the slowest speed at or above it."""
        return self.min_speed is None or self.slowest >= self.min_speed * (1 - ROUNDING)

    def failure(self) -> str | None:
        """One line when below the bound (None within it)."""
        if self.within:
            return None
        return (
            f"path speed {self.slowest:.4g} of the original's at t = {self.time:.4f} s "
            f"< min_speed {self.min_speed:.4g}"
        )

    def as_dict(self) -> dict:
        return {
            "slowest": self.slowest,
            "time": self.time,
            "min_speed": self.min_speed,
            "within": self.within,
        }


def path_speed(timing: Timing, min_speed: float | None = None) -> PathSpeed:
    """The slowest path speed of ``timing`` (see :class:`PathSpeed`)."""
    ratio = timing.dt / np.asarray(timing.intervals)
    k = int(np.argmin(ratio))
    return PathSpeed(float(ratio[k]), float(timing.times[k]), min_speed)


def slowness(dt: float, district: District, params: DistrictParams, min_speed) -> float:
    """How far ``district`` with ``params`` (its extra time spread over its intervals of ``dt``
    [s] by the shape's weights) falls below ``min_speed``, relative (0 at or above it, or
    without a bound): a candidate's excess, as the search weighs ``max_die_move``'s."""
    if min_speed is None or not district.intervals:
        return 0.0
    weights = params.shape.weights(district.intervals)
    slowest = dt / (dt + district.extra_time * float(np.max(weights)))
    return max(min_speed - slowest, 0.0) / min_speed
