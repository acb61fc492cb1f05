"""Robots' start offsets chosen for the line (``offset = "auto"``), one robot at a time in file
order, the others held.

The objective of an offset ``o`` for robot ``r`` [m] is the smallest of:

- the separation of its visits from the other robots' at every press they share, when it is
  below the line's ``min_separation`` (``d`` seconds short counts as ``-(1 + d)`` m: never
  chosen while any offset keeps them apart);
- for each of its presses, the press's best vertical clearance minus margin over its phase (the
  surrogate of :class:`~kinetime.cell.phase_choice.PressObjective` with every robot that serves
  it, ``r`` at ``o``), or at its given phase when that is not ``"auto"``;
- the smallest clearance minus margin between ``r``'s bodies and every other robot's, each on its
  own trajectory (:class:`~kinetime.cell.shift_choice.ShiftObjective`).

It is maximised over the cycle as a phase is (:func:`~kinetime.cell.circle.maximise_on_circle`,
a coarse scan of :data:`COARSE_STEPS` offsets, then a bounded Brent search and the range's ends
to 0.05 deg of the period); the presses' phases are then chosen with the offsets fixed.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..cell.circle import RESOLUTION_DEG, maximise_on_circle
from ..cell.phase_choice import PressObjective, Visitor
from ..cell.shift_choice import COARSE_STRIDE, ShiftChoice, ShiftObjective
from ..progress import Progress
from ..run.result import RetimeResult
from .check import placed_robot
from .model import Line
from .plan import Visit, separation, visits

#: Offsets of the coarse scan (every 360 / this deg of the period).
COARSE_STEPS = 72
#: The surrogate's phase grid [deg] while an offset is chosen.
PHASE_STEP_DEG = 1.0


class OffsetObjective:
    """``c(o)`` of one robot's offset (see the module's docstring); ``o`` as an angle [deg]."""

    def __init__(
        self, line: Line, name: str, period: float, results: dict[str, RetimeResult], say=None
    ):
        self.line, self.name, self.period = line, name, period
        robot = line.robot(name)
        placed = {r.name: placed_robot(results[r.name]) for r in line.robots}
        self.visits = visits(line, period, results)
        self.presses = []
        for press in robot.presses:
            servers = line.served_by(press)
            visitors = [
                Visitor(
                    s.name, placed[s.name].tracks, placed[s.name].placements,
                    results[s.name].grid, placed[s.name].place,
                    360.0 * s.offset / period, s.cell.pairs,
                )
                for s in servers
            ]  # fmt: skip
            objective = PressObjective(line.press(press), visitors, period, line.safety_margin)
            self.presses.append((objective, [s.name for s in servers]))
        mine = placed[name]
        result = results[name]
        self.others = [
            ShiftObjective(
                mine.tracks, mine.place, mine.placements, result.grid, q.name,
                results[q.name].robot, results[q.name].joints.after, period,
                line.safety_margin, robot.cell.pairs, -q.offset,
            )
            for q in line.robots
            if q.name != name
        ]  # fmt: skip
        self.evaluations = 0
        self.progress = Progress(say)

    def _separation(self, offset: float) -> float:
        mine = [v for v in self.visits if v.robot == self.name]
        shift = offset - self.line.robot(self.name).offset
        gaps = [
            separation(Visit(v.robot, v.press, (v.start + shift) % self.period, v.duration), w,
                       self.period)
            for v in mine
            for w in self.visits
            if w.press == v.press and w.robot != self.name
        ]  # fmt: skip
        return min(gaps, default=np.inf)

    def _press_slack(self, angle: float) -> float:
        out = np.inf
        for objective, servers in self.presses:
            offsets = [
                angle if s == self.name else 360.0 * self.line.robot(s).offset / self.period
                for s in servers
            ]
            station = objective.station
            phases = (
                np.arange(0.0, 360.0, PHASE_STEP_DEG)
                if station.auto_phase
                else np.array([station.press.phase_deg])
            )
            out = min(out, float(objective.surrogate(phases, offsets).max()))
        return out

    def __call__(self, angle: float, stride: int = 1) -> float:
        """c at the offset ``angle / 360 * P_S`` [m], robot pairs on every ``stride``-th sample."""
        self.evaluations += 1
        self.progress.tick(lambda: f"choosing {self.name}'s offset: {self.evaluations} trials")
        gap = self._separation(angle / 360.0 * self.period) - self.line.min_separation
        if gap < 0:
            return -1.0 + gap
        value = self._press_slack(angle)
        for other in self.others:
            value = min(value, other(angle, stride)[0])
        return value


def choose_offsets(line: Line, period: float, results: dict[str, RetimeResult], say=None):
    """Every ``"auto"`` offset chosen (in file order, each with the earlier ones fixed;
    ``say``: its progress lines).

    Returns:
        The line with the chosen offsets, and the choices (robot -> :class:`ShiftChoice`, its
        ``time_shift`` the offset [s]).
    """
    choices = {}
    for robot in line.robots:
        if not robot.auto_offset:
            continue
        objective = OffsetObjective(line, robot.name, period, results, say)
        grid = np.arange(COARSE_STEPS) * (360.0 / COARSE_STEPS)
        coarse = np.array([objective(a, COARSE_STRIDE) for a in grid])
        angle, found = maximise_on_circle(objective, grid, coarse, 360.0 / COARSE_STEPS)
        to_s = period / 360.0
        offset = float((angle % 360.0) * to_s)
        choices[robot.name] = ShiftChoice(
            robot.name,
            offset,
            float(objective(angle)),
            ("", ""),
            0.0,
            None if found is None else (found[0] * to_s, found[1] * to_s),
            RESOLUTION_DEG * to_s,
            objective.evaluations,
        )
        robots = tuple(
            replace(r, offset=offset) if r.name == robot.name else r for r in line.robots
        )
        line = replace(line, robots=robots)
    return line, choices
