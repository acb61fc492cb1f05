"""The line's timetable: when each robot is in each die area, in line time, and the check that
no two robots are in one die at once.

A die area keeps the robot's own sampling (t_M per interval), so its visit lasts
``(exit - enter) * t_M`` whatever the line period; it starts at the retimed time of its entry
sample plus the robot's offset.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..run.result import RetimeResult
from .model import Line


@dataclass(frozen=True)
class Visit:
    """One robot in one die area.

    Attributes:
        robot: the robot's name.
        press: the press's name.
        start: line time of entry, in [0, P_S) [s] (or an array of them: the same visit at
            several offsets, :mod:`~kinetime.line.offsets`).
        duration: how long it stays [s].
    """

    robot: str
    press: str
    start: float
    duration: float

    def covers(self, other: Visit, period: float):
        """How long [s] this visit and ``other`` overlap, on the line's cycle (an array where
        a start is an array of starts)."""
        total = 0.0
        for k in (-1, 0, 1):
            a0, a1 = self.start, self.start + self.duration
            b0 = other.start + k * period
            b1 = b0 + other.duration
            total = total + np.maximum(0.0, np.minimum(a1, b1) - np.maximum(a0, b0))
        return total


def visits(line: Line, period: float, results: dict[str, RetimeResult]) -> list[Visit]:
    """Every robot's die-area visits in line time, robots in file order."""
    out = []
    for robot in line.robots:
        result = results[robot.name]
        for phase in result.press_phases:
            if phase.station is None:
                continue
            duration = (phase.exit - phase.enter) % result.timing.n_samples * result.timing.dt
            start = (phase.enter_time + robot.offset) % period
            out.append(Visit(robot.name, phase.station, float(start), float(duration)))
    return out


def separation(a: Visit, b: Visit, period: float) -> float:
    """The time between two visits on the line's cycle [s]: from the end of one to the start of
    the other, the shorter way round; minus their overlap when they overlap (an array where a
    start is an array of starts)."""
    overlap = a.covers(b, period)
    after_a = (b.start - (a.start + a.duration)) % period
    after_b = (a.start - (b.start + b.duration)) % period
    out = np.where(overlap > 0, -overlap, np.minimum(after_a, after_b))
    return float(out) if out.ndim == 0 else out


def smallest_separation(found: list[Visit], period: float) -> float | None:
    """The smallest :func:`separation` of two robots' visits to one press [s], or None when no
    press has two robots."""
    gaps = [
        separation(a, b, period)
        for i, a in enumerate(found)
        for b in found[i + 1 :]
        if a.press == b.press and a.robot != b.robot
    ]
    return min(gaps) if gaps else None


def check_one_robot_per_die(line: Line, period: float, found: list[Visit]) -> None:
    """Raises :class:`ConfigError` when two robots are in one press's die area at once, or
    closer in time than the line's ``min_separation``."""
    for i, a in enumerate(found):
        for b in found[i + 1 :]:
            if a.press != b.press or a.robot == b.robot:
                continue
            overlap = a.covers(b, period)
            if overlap > 0:
                raise ConfigError(
                    f"robots {a.robot!r} and {b.robot!r} are both in {a.press}'s die area for "
                    f"{overlap:.3f} s (line time {a.start:.3f} s and {b.start:.3f} s) at a line "
                    f"period of {period:.4f} s; change a robot's offset so that one leaves before "
                    "the other enters",
                    str(line.path),
                )
            gap = separation(a, b, period)
            if gap < line.min_separation:
                raise ConfigError(
                    f"robots {a.robot!r} and {b.robot!r} are only {gap:.4f} s apart in "
                    f"{a.press}'s die area (line time {a.start:.3f} s and {b.start:.3f} s) at a "
                    f"line period of {period:.4f} s; the line asks min_separation = "
                    f"{line.min_separation:g} s: change a robot's offset",
                    str(line.path),
                )
