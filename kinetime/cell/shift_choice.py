"""Time shifts chosen for clearance: a cell's neighbour with ``time_shift = "auto"``, and the
robot-robot part of a line robot's ``offset = "auto"`` (:mod:`~kinetime.line.offsets`).

The objective of a shift ``s`` is the smallest clearance minus margin between the robot's bodies
and the other robot's, the other on its own trajectory (for a cell's neighbour, the robot's) at
``t + s``. The robot's placements are computed once, and the other robot's sphere centres on a
grid of its cycle; each shift costs one sweep of the robot-other pairs that may be the worst
(:mod:`~kinetime.cell.worst_pair`), the other robot's FK made only for the bodies of those pairs
(on a full evaluation, first the pair its sweep of every :data:`COARSE_STRIDE`-th sample found
worst). A shift is an angle of the line period (360 deg = P_S), so it is found as a phase is
(:func:`~kinetime.cell.circle.maximise_on_circle`): a coarse scan of :data:`COARSE_STEPS` shifts
on every :data:`COARSE_STRIDE`-th sample, a bounded Brent search in the best run, the feasible
range's ends bisected, to 0.05 deg of the period (under 1 ms at 5.7 s).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..method.spline import PeriodicSpline
from ..progress import Progress
from ..robot.model import Robot
from .circle import RESOLUTION_DEG, maximise_on_circle
from .collision import NEAR, SEARCH_TOLERANCE
from .geometry import robot_bodies
from .model import PairRule
from .scene import Scene, Track
from .screen import body_motion, components, motion_points, placed_from
from .worst_pair import Kept, Near, worst_pair

#: Shifts of the coarse scan (every 360 / this deg of the period).
COARSE_STEPS = 48
#: The coarse scan looks at every this many samples.
COARSE_STRIDE = 8
#: A step's chord times this bounds what a body point moves anywhere within that step.
MOVE_PAD = 1.05


@dataclass(frozen=True)
class ShiftChoice:
    """The chosen time shift of one other robot.

    Attributes:
        name: the neighbour (or line robot) whose shift was chosen.
        time_shift: the chosen shift [s], in [0, P_S).
        clearance: the smallest clearance minus margin at it [m] (< 0: no shift keeps clear).
        pair: the binding bodies.
        time: when [s] (the robot's time).
        range: (low, high) shifts [s] that keep every pair at or above its margin, low <=
            chosen <= high (high may pass P_S); None when none does.
        resolution: the shift's and the range ends' resolution [s].
        evaluations: exact sweeps run.
    """

    name: str
    time_shift: float
    clearance: float
    pair: tuple[str, str]
    time: float
    range: tuple[float, float] | None
    resolution: float
    evaluations: int

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {
            "name": self.name,
            "time_shift": self.time_shift,
            "clearance_minus_margin": self.clearance,
            "pair": list(self.pair),
            "time": self.time,
            "range": None if self.range is None else list(self.range),
            "resolution": self.resolution,
            "evaluations": self.evaluations,
        }


class ShiftObjective:
    """The smallest clearance minus margin between the robot and another robot at a shift.

    Args:
        tracks: the robot's bodies (owner "robot").
        place: their placements at ``times``, (n_bodies, n, 4, 4).
        placements: ``placements(times) ->`` the same at any times.
        times: the sweep's samples [s].
        name: the other robot's name (its bodies' owner).
        other: the other robot at its base.
        joints: its joints over the period, in its own time.
        period: P_S [s].
        margin: the safety margin [m]; rules: the pair rules.
        base_shift: added to every shift [s] (a line robot's own offset, see
            :mod:`~kinetime.line.offsets`).
        say: where the search's progress lines go (None: nowhere).
    """

    def __init__(
        self,
        tracks: tuple[Track, ...],
        place: np.ndarray,
        placements,
        times: np.ndarray,
        name: str,
        other: Robot,
        joints: PeriodicSpline,
        period: float,
        margin: float,
        rules: tuple[PairRule, ...] = (),
        base_shift: float = 0.0,
        say=None,
    ) -> None:
        self.tracks, self.place, self.placements, self.times = tracks, place, placements, times
        self.other, self.joints, self.period = other, joints, period
        self.margin, self.rules, self.base_shift = margin, rules, base_shift
        bodies = robot_bodies(other.document, other.package_dirs)
        self.other_tracks = tuple(Track(b, name, "neighbour") for b in bodies)
        self.links = list(dict.fromkeys(b.link for b in bodies))
        self.evaluations = 0
        self._cache: dict[tuple[float, int], tuple[float, tuple[str, str], float]] = {}
        #: keys cached as an upper bound only -> the cap the exact figure is known at or above
        #: (-inf: known only to be below the ``enough`` its search stopped at)
        self._bounds: dict[tuple[float, int], float] = {}
        self._kept: dict[int, Kept] = {}  # stride -> what the floors and sweeps keep
        self._moves: np.ndarray | None = None
        self._table: tuple[np.ndarray, np.ndarray] | None = None
        self.name, self.progress = name, Progress(say)

    def _other_place(self, times: np.ndarray, shift: float) -> list[np.ndarray]:
        """The other robot's tracks' placements at ``times`` (+ ``shift``), (n, 4, 4) each."""
        placed = self.other.link_placements(self.joints((times + shift) % self.period), self.links)
        return [placed[self.links.index(t.body.link)] for t in self.other_tracks]

    def _near(self, times: np.ndarray, shift: float) -> Near:
        """Where the other robot's tracks are at ``times`` (+ ``shift``): each sphere centre
        from the nearest earlier sample of a grid of as many samples over its cycle as the
        robot has (made once), within the farthest it moves in one step of that grid (its
        chord, :data:`MOVE_PAD`); its placements by FK of the links asked only."""
        grid = len(self.times)
        if self._table is None:
            place = self._other_place(np.arange(grid + 1) * (self.period / grid), 0.0)
            centres = np.stack(
                [placed_from(components(p), t.body.center[None, :])[0]
                 for p, t in zip(place, self.other_tracks, strict=True)]
            )  # fmt: skip
            chords = np.sqrt((np.diff(centres, axis=2) ** 2).sum(axis=1))
            self._table = centres, MOVE_PAD * chords * (1.0 + 1e-12) + 1e-12
        centres, grow = self._table
        at = (times + shift) % self.period
        step = np.minimum((at / (self.period / grid)).astype(int), grid - 1)
        values = self.joints(at)

        def make(positions: list[int]) -> list[np.ndarray]:
            tracks = [self.other_tracks[j] for j in positions]
            links = list(dict.fromkeys(t.body.link for t in tracks))
            placed = self.other.link_placements(values, links)
            return [placed[links.index(t.body.link)] for t in tracks]

        return Near(centres[:, :, step], grow[:, step], make)

    def __call__(
        self, angle_deg: float, stride: int = 1, enough: float = -np.inf, cap: float = np.inf
    ):
        """(clearance minus margin [m], the binding pair, its time [s]) at the shift
        ``angle_deg / 360 * P_S`` (+ the base shift), on every ``stride``-th sample; once
        shown below ``enough`` [m], that figure (an upper bound of the exact one there); at or
        above ``cap``, a figure of one of the sweep's distances shown at or above it (a sign:
        an upper bound of the exact one, which is at least ``cap``)."""
        key = (round(float(angle_deg) % 360.0, 9), stride)
        cached, shown = self._cache.get(key, (np.nan,))[0], self._bounds.get(key)
        if shown is not None and not (cached < enough or cap <= shown):  # a bound of no use now
            del self._bounds[key], self._cache[key]
        if key not in self._cache:
            self.evaluations += 1
            shift = self.base_shift + key[0] / 360.0 * self.period
            times = self.times[::stride]

            def placements(t, only=None):
                t = np.atleast_1d(np.asarray(t, dtype=float))
                return np.concatenate([self.placements(t), np.stack(self._other_place(t, shift))])

            place = [*self.place[:, ::stride], *[None] * len(self.other_tracks)]
            scene = Scene([*self.tracks, *self.other_tracks], placements)
            kept = self._kept.setdefault(stride, Kept())
            coarse = self._cache.get((key[0], COARSE_STRIDE)) if stride == 1 else None
            hint = None if coarse is None or not np.isfinite(coarse[0]) else (coarse[1], coarse[0])
            args = (scene, times, place, self.margin, self.rules, kept, enough, hint)
            worst = worst_pair(*args, self._near(times, shift), cap)
            found = (np.inf, ("", ""), 0.0)
            if worst is not None:
                found = (worst.clearance - worst.margin, (worst.a, worst.b), float(worst.time))
            self._cache[key] = found
            if found[0] < enough:
                self._bounds[key] = -np.inf
            elif found[0] >= cap:
                self._bounds[key] = cap
            self.progress.tick(
                lambda: f"choosing {self.name}'s time shift: {self.evaluations} sweeps"
            )
        return self._cache[key]

    def value(self, angle_deg: float) -> float:
        return self(angle_deg)[0]

    def ceiling(self, found: tuple, angle_deg: float, n: int) -> np.ndarray:
        """Upper bounds of the clearance minus margin [m] at the shifts ``k * 360 / n`` [deg],
        (n,), from ``found = self(angle_deg)``: the binding pair at the binding time, the other
        robot moved along its trajectory from that shift, the shorter way round its cycle (its
        body points' farthest moves over each of ``n`` equal steps, :meth:`moves`)."""
        value, _, when = found
        if not np.isfinite(value):
            return np.full(n, np.inf)
        cumulative = np.concatenate([[0.0], np.cumsum(MOVE_PAD * self.moves(n))])
        total = cumulative[-1]
        origin = (when + self.base_shift) / self.period * n  # the other's grid at shift 0
        at = np.interp((origin + np.arange(n)) % n, np.arange(n + 1), cumulative)
        start = np.interp((origin + angle_deg / 360.0 * n) % n, np.arange(n + 1), cumulative)
        ahead = (at - start) % total if total > 0 else np.zeros(n)
        return value + np.minimum(ahead, total - ahead)

    def floor(self, angle_deg: float, n: int) -> float:
        """A lower bound of the figure at the shift ``angle_deg`` [deg] [m] from every figure
        made on every sample: each (capped at :data:`~kinetime.cell.pair_search.NEAR`, beyond
        which a sweep's figure is a far pair's, not its minimum) less the sweeps'
        :data:`~kinetime.cell.collision.SEARCH_TOLERANCE` and the most the other robot's body
        points travel along its trajectory in any stretch of as many of ``n`` steps as the two
        shifts lie apart (:meth:`moves`); -inf before any such figure."""
        moves = MOVE_PAD * self.moves(n)
        cumulative = np.concatenate([[0.0], np.cumsum(np.tile(moves, 2))])
        out = -np.inf
        for key, (value, _, _) in self._cache.items():
            if key[1] != 1 or key in self._bounds:
                continue
            apart = abs(key[0] - float(angle_deg) % 360.0) / (360.0 / n)
            steps = min(int(np.ceil(min(apart, n - apart) - 1e-9)), n)
            travel = float((cumulative[steps : steps + n] - cumulative[:n]).max())
            out = max(out, min(value, NEAR) - SEARCH_TOLERANCE - travel)
        return out

    def moves(self, n: int) -> np.ndarray:
        """The farthest any hull point of the other robot's bodies moves [m] over each of ``n``
        equal steps of its cycle (chords; step i from its time ``i * P_S / n``), (n,)."""
        if self._moves is None or len(self._moves) != n:
            place = self._other_place(np.arange(n + 1) * (self.period / n), 0.0)
            moves = [
                body_motion(components(place[i]), motion_points(t.body))
                for i, t in enumerate(self.other_tracks)
            ]
            self._moves = np.max(moves, axis=0) if moves else np.zeros(n)
        return self._moves


def choose_shift(objective: ShiftObjective, name: str) -> ShiftChoice:
    """The shift that keeps the two robots furthest apart, and its feasible range."""
    grid = np.arange(COARSE_STEPS) * (360.0 / COARSE_STEPS)
    coarse = np.array([objective(a, COARSE_STRIDE)[0] for a in grid])
    angle, found = maximise_on_circle(objective.value, grid, coarse, 360.0 / COARSE_STEPS)
    value, pair, when = objective(angle)
    to_s = objective.period / 360.0
    return ShiftChoice(
        name,
        float((angle % 360.0) * to_s),
        float(value),
        pair,
        when,
        None if found is None else (found[0] * to_s, found[1] * to_s),
        RESOLUTION_DEG * to_s,
        objective.evaluations,
    )


def choose_cell_shifts(
    scene: Scene, place: np.ndarray, times: np.ndarray, robot, joints, cell, period: float, say=None
):
    """A cell's ``"auto"`` neighbours shifted for its retimed robot (``say``: its progress
    lines).

    Returns:
        The cell with those neighbours at their chosen shifts, and the choices.
    """
    from dataclasses import replace

    from .scene import neighbour_robot

    ids = scene.robot

    def placements(t, only=None):
        return scene.placements(t, set(ids))[ids]

    tracks = tuple(scene.tracks[i] for i in ids)
    neighbours, choices = list(cell.neighbours), []
    for i, nb in enumerate(neighbours):
        if nb.auto_shift:
            other = neighbour_robot(robot, nb)
            objective = ShiftObjective(
                tracks, place[ids], placements, times, nb.name, other, joints,
                period, cell.safety_margin, cell.pairs, say=say,
            )  # fmt: skip
            found = choose_shift(objective, nb.name)
            neighbours[i] = replace(nb, time_shift=found.time_shift)
            choices.append(found)
    return replace(cell, neighbours=tuple(neighbours)), tuple(choices)
