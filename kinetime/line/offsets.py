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

It is maximised over a grid of :data:`~kinetime.cell.circle.RESOLUTION_DEG` of the period by
branch and bound (:mod:`.offset_search`, :class:`~kinetime.cell.grid_search.GridSearch`) on the
bounds this module makes. The separation term is known
at every offset at once (the visits are intervals), and so is an upper bound of the press term
(:meth:`OffsetObjective.press_ceiling`). Each exact evaluation bounds c from above at every other
offset: its press term moved by at most what the press's underside moves in that time, each
robot pair's binding bodies at their binding time moved by at most what the other robot's body
points travel along its trajectory between the two offsets (little where it dwells). The offset
whose bound is highest is evaluated next, until none is above the best found plus what c can
change over one grid step (:meth:`OffsetObjective.step_change`, at least the sweeps'
:data:`~kinetime.cell.collision.SEARCH_TOLERANCE`): the result is within that of an exhaustive
search of the grid. An evaluation stops once it shows its offset below the best found, since
such an offset cannot be the result: the robot pairs swept on every 8th sample first (an upper
bound of their figure), then the press term, then the pairs on every sample (each pair's search
stops at a distance below it). The press term is made from the other robots' part of each
surrogate (fixed while ``r``'s offset is chosen) and ``r``'s own only at the phases whose bound
from the ceiling's grid of phases can beat the best phase found.
"""

from __future__ import annotations

import numpy as np

from ..cell.phase_choice import PressObjective, Visitor
from ..cell.shift_choice import COARSE_STRIDE, MOVE_PAD, ShiftObjective
from ..progress import Progress
from ..run.result import RetimeResult
from .check import Placed, placed_robots, press_tops
from .model import Line
from .plan import Visit, separation, visits

#: The surrogate's phase grid [deg] while an offset is chosen.
PHASE_STEP_DEG = 1.0

#: The grid of offsets [deg] on which :meth:`OffsetObjective.press_ceiling` evaluates the press
#: term (a multiple of the offsets' grid that divides :data:`PHASE_STEP_DEG`).
CEILING_STEP_DEG = 0.25

#: Added to a press ceiling [m]: the same surrogate as an evaluation's, its phases summed in
#: another order (rounding of 1e-13 deg).
CEILING_PAD = 1e-9


class OffsetObjective:
    """``c(o)`` of one robot's offset (see the module's docstring); ``o`` as an angle [deg]."""

    def __init__(
        self,
        line: Line,
        name: str,
        period: float,
        results: dict[str, RetimeResult],
        say=None,
        placed: dict[str, Placed] | None = None,
        tops: dict | None = None,
    ):
        self.line, self.name, self.period = line, name, period
        robot = line.robot(name)
        placed = placed_robots(results) if placed is None else placed
        self.visits = visits(line, period, results)
        self.presses = []
        for press in robot.presses:
            servers = line.served_by(press)
            visitors = [
                Visitor(
                    s.name, placed[s.name].tracks, placed[s.name].placements,
                    placed[s.name].times, placed[s.name].place,
                    360.0 * s.offset / period, s.cell.pairs,
                )
                for s in servers
            ]  # fmt: skip
            station, given = line.press(press), press_tops(line, period, press, placed, tops)
            objective = PressObjective(station, visitors, period, line.safety_margin, tops=given)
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
        self.evaluations, self.stride = 0, 1  # stride: the robot pairs' sweeps' (1: every sample)
        #: :meth:`press_ceiling`'s last bounds (empty before it)
        self.press_bound = np.zeros(0)
        self._others: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        #: press -> the robot's own surrogate on the ceiling's grid of phases, and the
        #: search's grid n (:meth:`press_ceiling`)
        self._own_grid: dict[int, tuple[np.ndarray, int]] = {}
        self._press_steps: dict[int, float] = {}
        self.progress = Progress(say)

    def separations(self, angles: np.ndarray) -> np.ndarray:
        """The smallest separation [s] of the robot's visits from the others' at its presses
        less the line's ``min_separation``, at each offset ``angles`` [deg], (len(angles),)."""
        mine = [v for v in self.visits if v.robot == self.name]
        shift = np.asarray(angles) / 360.0 * self.period - self.line.robot(self.name).offset
        out = np.full(len(shift), np.inf)
        for v in mine:
            moved = Visit(v.robot, v.press, (v.start + shift) % self.period, v.duration)
            for w in self.visits:
                if w.press == v.press and w.robot != self.name:
                    out = np.minimum(out, separation(moved, w, self.period))
        return out - self.line.min_separation

    def press_step(self, n: int) -> float:
        """The most the press term changes between offsets one step of ``n`` apart [m]: the
        farthest one of the robot's presses' undersides moves in ``P_S / n`` (chords on a
        uniform grid, times :data:`~kinetime.cell.shift_choice.MOVE_PAD`)."""
        if n not in self._press_steps:
            times = np.arange(n + 1) * (self.period / n)
            moves = [
                float(np.abs(np.diff(objective.station.press.underside(times, self.period))).max())
                for objective, _ in self.presses
            ]
            self._press_steps[n] = MOVE_PAD * max(moves, default=0.0)
        return self._press_steps[n]

    def _press_slack(self, angle: float) -> float:
        """The press term at the offset ``angle`` [deg] [m]: each of the robot's presses'
        surrogate at its best phase (every :data:`PHASE_STEP_DEG` where ``"auto"``), the other
        robots' part of it made once. After :meth:`press_ceiling`, the robot's own part is
        made only at the phases whose bound (its value on the ceiling's grid of phases, moved
        by what the press moves to the nearest) lies above the best phase found: the same
        figure from a fraction of the phases."""
        out = np.inf
        for i, (objective, servers) in enumerate(self.presses):
            phases, others = self._others_part(i)
            mine, mine_at = servers.index(self.name), phases + angle
            upper = np.minimum(others, self._own_bound(i, mine_at))
            best = -np.inf
            for part in np.array_split(np.argsort(-upper, kind="stable"), len(phases) // 24 + 1):
                if not len(part) or upper[part[0]] <= best:
                    break
                own = objective.visitor_surrogate(mine, mine_at[part])
                best = max(best, float(np.minimum(others[part], own).max()))
            out = min(out, best)
        return out

    def _own_bound(self, i: int, phases: np.ndarray) -> np.ndarray:
        """Upper bounds of the robot's own surrogate of press i at ``phases`` [deg] of its
        clock [m]: its value at the nearest phase of :meth:`press_ceiling`'s grid plus what
        the press moves in between (+inf before the ceiling, or at a press of a given phase)."""
        if i not in self._own_grid:
            return np.full(len(phases), np.inf)
        own, n = self._own_grid[i]
        m, step = len(own), 360.0 / n
        nearest = np.rint(phases / (360.0 / m))
        steps = np.ceil(np.abs(phases - nearest * (360.0 / m)) / step - 1e-9)
        return own[nearest.astype(int) % m] + self.press_step(n) * steps + CEILING_PAD

    def _others_part(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Press i's phases [deg] and the other robots' surrogate at each of them [m] (+inf
        where none serves it), at their offsets (fixed while this robot's is chosen)."""
        if i not in self._others:
            objective, servers = self.presses[i]
            station = objective.station
            phases = (
                np.arange(0.0, 360.0, PHASE_STEP_DEG)
                if station.auto_phase
                else np.array([station.press.phase_deg])
            )
            others = np.full(len(phases), np.inf)
            for k, s in enumerate(servers):
                if s != self.name:
                    offset = 360.0 * self.line.robot(s).offset / self.period
                    others = np.minimum(others, objective.visitor_surrogate(k, phases + offset))
            self._others[i] = (phases, others)
        return self._others[i]

    def press_ceiling(self, n: int) -> np.ndarray:
        """Upper bounds of the press term at every offset ``i / n * P_S`` at once, (n,) [m]:
        each press's surrogate of the robot over a grid of its own phases (every
        :data:`CEILING_STEP_DEG`), the other robots' over the line's phases, and the best
        phase of their minimum at each of those offsets; in between, raised by what the
        presses move (:meth:`press_step`) to the nearest."""
        ratio = int(round(CEILING_STEP_DEG * n / 360.0))
        coarse = np.full(n // ratio, np.inf)
        for i in range(len(self.presses)):
            coarse = np.minimum(coarse, self._one_press_ceiling(i, n // ratio, n))
        j = np.arange(n)
        nearest = (j + ratio // 2) // ratio
        bound = coarse[nearest % len(coarse)] + self.press_step(n) * np.abs(j - ratio * nearest)
        self.press_bound = bound
        return bound

    def _one_press_ceiling(self, i: int, m: int, n: int) -> np.ndarray:
        """Press i's term at the offsets ``j / m * P_S`` [m], (m,) (``n``: the search's grid)."""
        objective, servers = self.presses[i]
        mine = servers.index(self.name)
        station = objective.station
        phases, others = self._others_part(i)
        grid = np.arange(m) * (360.0 / m)
        if not station.auto_phase:
            return np.minimum(others[0], objective.visitor_surrogate(mine, phases[0] + grid))
        shift = int(round(PHASE_STEP_DEG * m / 360.0))
        own = np.concatenate(
            [objective.visitor_surrogate(mine, part) for part in np.array_split(grid, 8)]
        )
        self._own_grid[i] = (own, n)
        index = (np.arange(m)[:, None] + shift * np.arange(len(phases))[None, :]) % m
        return np.minimum(others[None, :], own[index]).max(axis=1) + CEILING_PAD

    def step_change(self, n: int) -> float:
        """The most c's clearance terms change over one step of ``n`` [m] (its resolution in
        value: the grid's maximum is within this of the maximum between its points)."""
        moves = [MOVE_PAD * float(other.moves(n).max()) for other in self.others]
        return max([self.press_step(n), *moves])

    def __call__(self, angle: float) -> float:
        """c at the offset ``angle / 360 * P_S`` [m] (any angle [deg])."""
        gap = float(self.separations(np.array([angle]))[0])
        return -1.0 + gap if gap < 0 else self._clearances(angle)[0]

    def _clearances(
        self, angle: float, enough=-np.inf, press_bound=np.inf, cap=np.inf
    ) -> tuple[float, float, list[tuple]]:
        """c at the offset ``angle`` [deg] where its visits are apart (once shown below
        ``enough``, an upper bound of it), its press term (``press_bound``, an upper bound of
        it, where the robot pairs already show c below ``enough``), and each other robot's
        :class:`~kinetime.cell.shift_choice.ShiftObjective` figure there (an upper bound of it
        where c is shown below ``enough`` first; with ``cap``, each pair's shown at or above it
        a sign: an upper bound, at least ``cap``).

        Where only a figure at or above ``enough`` is of use, the cheapest test goes first: the
        robot pairs on every :data:`~kinetime.cell.shift_choice.COARSE_STRIDE`-th sample (an
        upper bound of their figure), then the press term, and the pairs on every sample only
        if neither already falls below ``enough``."""
        self.evaluations += 1
        self.progress.tick(lambda: f"choosing {self.name}'s offset: {self.evaluations} trials")
        press = None
        if self.stride == 1 and np.isfinite(enough):
            coarse = [other(angle, COARSE_STRIDE, enough, cap) for other in self.others]
            pairs = min((f[0] for f in coarse), default=np.inf)
            if pairs < enough:
                return min(press_bound, pairs), press_bound, coarse
            press = self._press_slack(angle)
            if press < enough:
                return press, press, coarse
        found = [other(angle, self.stride, enough, cap) for other in self.others]
        pairs = min((f[0] for f in found), default=np.inf)
        if press is None:
            press = press_bound if pairs < enough else self._press_slack(angle)
        return min(press, pairs), press, found

    def certify(self, k: int, n: int) -> bool:
        """Whether c at the offset ``k / n * P_S`` is shown >= 0 without a sweep: its visits
        apart, each robot pair's lower bound from the figures made on every sample
        (:meth:`~kinetime.cell.shift_choice.ShiftObjective.floor`) and its press term >= 0."""
        angle = 360.0 * k / n
        if self.separations(np.array([angle]))[0] < 0:
            return False
        if min((other.floor(angle, n) for other in self.others), default=np.inf) < 0:
            return False
        return self._press_slack(angle) >= 0

    def decide(self, k: int, n: int, exact: bool = True) -> tuple[float, np.ndarray]:
        """Whether c at the offset ``k / n * P_S`` is >= 0 (a range end's probe), as
        :meth:`evaluate` with ``enough`` 0 returns it (a value >= 0 exactly where c is, an
        upper bound of c either way, and upper bounds at every offset), its press term first:
        the cheapest (about 1 ms against a robot pair's sweep's 20-90 ms), and where it is
        below 0 no pair is swept. Where it is not, the pairs' figures are their exact
        minima once shown >= 0, so that they bound the next probes from below
        (:meth:`certify`); not ``exact`` (a probe far from the others, which no such bound
        would reach), each pair's search stops once shown >= 0: a sign."""
        press = self._press_slack(360.0 * k / n)
        if press < 0:
            return press, self._press_moved(press, k, n)
        return self.evaluate(k, n, 0.0, 0.0 if not exact else np.inf)

    def evaluate(
        self, k: int, n: int, enough: float = -np.inf, cap: float = np.inf
    ) -> tuple[float, np.ndarray]:
        """c at the offset ``k / n * P_S`` [m] (its visits kept apart; once shown below
        ``enough``, an upper bound of it; at or above ``cap``, a sign: an upper bound of it,
        at least ``cap``), and upper bounds of c at every offset
        ``i / n * P_S``, (n,): the press term moved by at most :meth:`press_step` a step, each
        robot pair's by its other robot's motion from a distance it has at one sample
        (:meth:`~kinetime.cell.shift_choice.ShiftObjective.ceiling`)."""
        angle = 360.0 * k / n
        bound = self.press_bound[k] if len(self.press_bound) == n else np.inf
        value, press, found = self._clearances(angle, enough, bound, cap)
        ceiling = self._press_moved(press, k, n)
        for other, figure in zip(self.others, found, strict=True):
            ceiling = np.minimum(ceiling, other.ceiling(figure, angle, n))
        return value, ceiling

    def _press_moved(self, press: float, k: int, n: int) -> np.ndarray:
        """Upper bounds at every offset ``i / n * P_S`` of a press term ``press`` [m] at
        ``k / n * P_S``: moved by at most :meth:`press_step` a step, the shorter way round."""
        steps = np.abs(np.arange(n) - k)
        return press + self.press_step(n) * np.minimum(steps, n - steps)
