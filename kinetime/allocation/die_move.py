"""Die-area motion kept within ``max_die_move``: the measure of how far a retime moves it.

The paper keeps the motion inside the die areas; only the samples ignored on the die side of each
district end may move (the refit re-creates them). The move of a channel or joint is the largest
``|retimed - original|`` over every die-area sample, the retimed curve taken at the sample's new
time: task channels (and redundant joints) from the channels' refit, every joint from the joint
spline the pipeline fits to IK. Positions are bounded in [m], angles in [rad]; a robot-free column
of unknown unit is reported but not bounded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..method.spline import PeriodicSpline
from ..method.timing import Timing
from ..run.problem import Problem
from .scoring import DIE_MOVE_UNITS


@dataclass(frozen=True)
class DieAreaMove:
    """The largest move inside the die areas, per channel and per joint, and the limit.

    Attributes:
        channels: task channel or redundant joint name -> largest move [its unit].
        joints: joint name -> largest move [its unit] (empty without a robot).
        units: name -> "m", "rad" or "" (not bounded).
        limit: ``max_die_move``, (metres, radians).
    """

    channels: dict[str, float]
    joints: dict[str, float]
    units: dict[str, str]
    limit: tuple[float, float]

    def largest(self) -> dict[str, float]:
        """The largest move per bounded unit, over channels and joints: {"m": .., "rad": ..}."""
        out = dict.fromkeys(DIE_MOVE_UNITS, 0.0)
        for name, value in [*self.channels.items(), *self.joints.items()]:
            unit = self.units.get(name, "")
            if unit in out:
                out[unit] = max(out[unit], value)
        return out

    def exceeded(self) -> list[str]:
        """One line per channel or joint beyond the limit of its unit, largest first."""
        bound = dict(zip(DIE_MOVE_UNITS, self.limit, strict=True))
        rows = []
        for group, moves in (("", self.channels), ("joint ", self.joints)):
            for name, value in moves.items():
                unit = self.units.get(name, "")
                if unit in bound and value > bound[unit]:
                    rows.append(
                        (
                            value / bound[unit],
                            f"{group}{name} {value:.4g} {unit} > {bound[unit]:.4g} {unit}",
                        )
                    )
        return [text for _, text in sorted(rows, key=lambda r: -r[0])]

    @property
    def within(self) -> bool:
        """True when no channel or joint moves beyond ``max_die_move``."""
        return not self.exceeded()

    def as_dict(self) -> dict:
        """JSON-ready: ``{channels, joints}.<name> = {value, unit}``, the limit, the verdict."""

        def table(moves: dict[str, float]) -> dict:
            return {n: {"value": v, "unit": self.units.get(n, "")} for n, v in moves.items()}

        return {
            "channels": table(self.channels),
            "joints": table(self.joints),
            "largest": self.largest(),
            "limit": dict(zip(DIE_MOVE_UNITS, self.limit, strict=True)),
            "within": self.within,
            "exceeded": self.exceeded(),
        }


def die_area_moves(
    problem: Problem,
    timing: Timing,
    channel_spline: PeriodicSpline,
    joint_spline: PeriodicSpline | None = None,
) -> DieAreaMove:
    """Measure the largest move inside the die areas of a retime.

    Args:
        problem: the original cycle (its samples, units and ``max_die_move``).
        timing: the retime's new sample times.
        channel_spline: the retimed channels (task channels then redundant joints), over P_S;
            extra columns (the joints' quick estimate) are left out.
        joint_spline: every joint, fitted to IK over P_S, or None (robot-free runs).

    Returns:
        The moves per channel and per joint, with their units and the limit.
    """
    die = timing.die_area_samples()
    at = timing.times[die]
    n_ch = problem.n_channels
    ch = np.abs(channel_spline(at)[:, :n_ch] - problem.samples[die, :n_ch]).max(axis=0)
    joints: dict[str, float] = {}
    if joint_spline is not None:
        jt = np.abs(joint_spline(at) - problem.samples[die, n_ch:]).max(axis=0)
        joints = dict(zip(problem.joint_names, map(float, jt), strict=True))
    return DieAreaMove(
        dict(zip(problem.channels, map(float, ch), strict=True)),
        joints,
        dict(problem.units),
        tuple(problem.max_die_move),
    )
