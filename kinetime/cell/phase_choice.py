"""Standard II made optimal: the phase of a press (``phase_deg = "auto"``) that keeps the robots
serving it furthest clear of its upper die, and the range of phases that keeps them clear at all.

The objective of a press is ``c(phase)``: the smallest clearance minus margin over every body of
every robot that serves it against its upper die, over one line period. A phase moves only that
die (a time shift of its stroke curve), so the presses are chosen one at a time, and the robots'
placements are computed once: a phase costs one sweep of those robot bodies against one die.

How the optimum is found:

1. A surrogate from the distance history: the highest robot point under the die's footprint at
   every sample (:func:`~kinetime.cell.interference.interference`) against the underside at that
   phase, on a grid of :data:`SURROGATE_STEP_DEG`; vectorised over phases and samples.
2. The exact objective (coal, the sweep of :mod:`~kinetime.cell.collision` restricted to the
   die and the samples where a robot body comes within reach of its footprint) maximised by
   scipy's bounded scalar minimiser in the surrogate's feasible run around its best phase, to
   0.05 deg (:func:`~kinetime.cell.circle.maximise_on_circle`). ``c`` rises as the die's
   opening moves off the robot's entry and falls as it moves onto its exit; it is unimodal there.
3. The range: from the optimum outwards, the first phases where ``c`` falls below 0, bracketed in
   2 deg steps from the surrogate's edges and bisected to the resolution.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..progress import Progress
from .circle import RESOLUTION_DEG, maximise_on_circle
from .collision import NEAR, SEARCH_TOLERANCE
from .die_sweep import DieSweep
from .interference import interference, robot_tops
from .model import PairRule, Station
from .press import CrankPress
from .scene import Scene, Track, upper_die_placements
from .stroke_floor import least_gaps

#: The surrogate's grid of phases [deg].
SURROGATE_STEP_DEG = 0.25


@dataclass(frozen=True)
class Visitor:
    """One robot that goes near a press's upper die, in its own time frame.

    Attributes:
        name: the robot's name in reports ("" in a cell: its body names alone).
        tracks: its bodies (role "robot").
        placements: ``placements(times, only) -> (n_bodies, n, 4, 4)`` of its bodies at its
            own times [s].
        times: its sweep samples over one line period [s].
        place: ``placements(times)``.
        phase_offset_deg: the press's phase in this robot's time frame is the line's plus this
            (``360 * offset / P_S`` for a robot that starts ``offset`` seconds into line time).
        rules: its pair rules (its body names, the die's "station.upper_die").
    """

    name: str
    tracks: tuple[Track, ...]
    placements: Callable[..., np.ndarray]
    times: np.ndarray
    place: np.ndarray
    phase_offset_deg: float = 0.0
    rules: tuple[PairRule, ...] = ()


@dataclass(frozen=True)
class PhaseChoice:
    """The chosen phase of one press.

    Attributes:
        station: the press's station.
        phase_deg: the chosen phase, in [0, 360) [deg] (line time).
        clearance: the smallest clearance minus margin at it [m] (exact; < 0: no phase keeps
            every robot clear of this die).
        pair: the binding robot body and die ("feeder/tool", "press-2.upper_die").
        time: when, in line time [s].
        range_deg: (low, high) phases that keep every pair at or above its margin, low <= chosen
            <= high (high may pass 360); None when no phase does.
        resolution_deg: the optimum's and the range ends' resolution [deg].
        evaluations: exact sweeps run.
    """

    station: str
    phase_deg: float
    clearance: float
    pair: tuple[str, str]
    time: float
    range_deg: tuple[float, float] | None
    resolution_deg: float
    evaluations: int

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {
            "station": self.station,
            "phase_deg": self.phase_deg,
            "clearance_minus_margin": self.clearance,
            "pair": list(self.pair),
            "time": self.time,
            "range_deg": None if self.range_deg is None else list(self.range_deg),
            "resolution_deg": self.resolution_deg,
            "evaluations": self.evaluations,
            "method": "surrogate (highest robot point under the die) then a bounded Brent "
            "search and bisection on exact FCL sweeps",
        }


class PressObjective:
    """``c(phase)`` of one press: exact per-robot sweeps against its upper die.

    Args:
        station: the press (its upper die and stroke curve).
        visitors: the robots that serve it.
        period: P_S [s].
        margin: the safety margin [m] of pairs no rule names (each visitor has its rules).
        say: where the search's progress lines go (None: nowhere).
        tops: per visitor, its highest point under the die's footprint at its times (NaN where
            none is), if already made (:func:`~.interference.robot_tops`); else made when first
            wanted.
    """

    def __init__(
        self,
        station: Station,
        visitors: Sequence[Visitor],
        period: float,
        margin: float,
        say: Callable[[str], None] | None = None,
        tops: list | None = None,
    ) -> None:
        from .geometry import solid_body

        self.station, self.period, self.margin = station, period, margin
        self.die = Track(solid_body(station.upper_die, moving=True), station.name, "upper_die")
        self.pose = station.upper_die.pose.matrix()
        self.visitors = list(visitors)
        self.near = [self._near(v) for v in self.visitors]
        self.evaluations = 0
        self.decisions = 0  # sweeps asked only whether c falls below 0 (:meth:`clears`)
        self._given_tops = tops
        self._top_cache: list | None = None
        self._sweeps: dict[int, DieSweep] = {}
        self.queries = 0  # coal queries of the exact objective
        self._cache: dict[float, tuple[float, tuple[str, str], float]] = {}
        self.progress = Progress(say)

    def _press(self, phase_deg: float):
        return replace(self.station.press, phase_deg=float(phase_deg))

    def _near(self, v: Visitor) -> tuple[list[int], np.ndarray]:
        """The robot bodies that ever come within reach (the largest margin + NEAR) of the die at
        any phase, and the samples where one does: elsewhere no phase brings the die that near.
        The die at every phase lies in its box swept over the stroke; the bodies' sphere chains
        are measured against that box."""
        from .screen import cover_spheres, placed_components

        frame_local, half = self.die.body.box
        lo, hi = self._stroke_range()
        frame = self.pose @ frame_local
        if not np.allclose(np.abs(frame[:3, 2]), [0.0, 0.0, 1.0]):  # a tilted die: no filter
            return list(range(len(v.tracks))), np.arange(len(v.times))
        centre = frame[:3, 3] + np.array([0.0, 0.0, 0.5 * (lo + hi)])
        half = half + np.array([0.0, 0.0, 0.5 * (hi - lo)])
        reach = max([self.margin] + [r.margin or 0.0 for r in v.rules]) + NEAR
        keep, bodies = np.zeros(len(v.times), dtype=bool), []
        for i, track in enumerate(v.tracks):
            points, radii = cover_spheres(track.body)
            world = placed_components(v.place[i], points)  # (k, 3, n)
            excess = np.zeros(world.shape[::2])
            for j in range(3):
                loc = sum((world[:, m] - centre[m]) * frame[m, j] for m in range(3))
                excess += np.maximum(np.abs(loc) - half[j], 0.0) ** 2
            near = np.any(np.sqrt(excess) - radii[:, None] < reach, axis=0)
            if near.any():
                bodies.append(i)
                keep |= near
        return bodies, np.nonzero(keep)[0]

    def _stroke_range(self) -> tuple[float, float]:
        """The lowest and highest underside over a period (any phase) [m]."""
        t = np.linspace(0.0, self.period, 3601)
        z = self.station.press.underside(t, self.period)
        return float(z.min()) - 1e-3, float(z.max()) + 1e-3

    def _sweep(self, k: int) -> DieSweep | None:
        """Visitor ``k``'s near bodies against the die on its near samples (made once; None
        when none comes near)."""
        v, (bodies, near) = self.visitors[k], self.near[k]
        if not len(near):
            return None
        if k not in self._sweeps:
            # the visitor's placements as they are where every sample is near, else one copy
            place = v.place if len(near) == len(v.times) else v.place[:, near]
            self._sweeps[k] = DieSweep(
                v.tracks, place, self.die, self.pose, self.margin, v.rules, among=bodies
            )
        return self._sweeps[k]

    def _visitor_minimum(self, k: int, phase_deg: float, below: float | None = None):
        """Visitor ``k``'s die sweep at a line phase (:meth:`~.die_sweep.DieSweep.minimum`,
        ``below`` as there), and its near samples' times; None when no body comes near."""
        v, sweep = self.visitors[k], self._sweep(k)
        if sweep is None:
            return None
        times = v.times[self.near[k][1]]
        heights = self._press(phase_deg + v.phase_offset_deg).underside(times, self.period)
        found = sweep.minimum(heights, SEARCH_TOLERANCE, below)
        self.queries += found.queries
        return found, times

    def _visitor_clearance(self, k: int, phase_deg: float):
        v, measured = self.visitors[k], self._visitor_minimum(k, phase_deg)
        if measured is None or measured[0].sample < 0:  # none near, or every pair excluded
            return np.inf, ("", ""), 0.0
        worst, times = measured
        t_line = (times[worst.sample] + v.phase_offset_deg / 360.0 * self.period) % self.period
        body = f"{v.name}/{worst.body}" if v.name else worst.body
        return worst.value, (body, self.die.label), float(t_line)

    def __call__(self, phase_deg: float) -> tuple[float, tuple[str, str], float]:
        """(clearance minus margin [m], the binding pair, its line time [s]) at a line phase."""
        key = round(float(phase_deg) % 360.0, 9)
        if key not in self._cache:
            self.evaluations += 1
            found = [self._visitor_clearance(k, key) for k in range(len(self.visitors))]
            self._cache[key] = min(found, key=lambda f: f[0])
            self.progress.tick(self._progress_line)
        return self._cache[key]

    def _progress_line(self) -> str:
        best = max(value for value, _pair, _t in self._cache.values())
        return (
            f"choosing {self.station.name}'s phase: {self.evaluations} sweeps, "
            f"best clearance minus margin so far {best:.4f} m"
        )

    def value(self, phase_deg: float) -> float:
        return self(phase_deg)[0]

    def clears(self, phase_deg: float) -> float:
        """A figure >= 0 exactly where ``c`` is, at a line phase: each visitor's sweep asked
        only whether it falls below 0 (:meth:`~.die_sweep.DieSweep.minimum` with ``below``:
        it stops at the first exact figure below 0, or once every bound is at or above it).
        The range's ends are bisected on it."""
        key = round(float(phase_deg) % 360.0, 9)
        if key in self._cache:
            return self._cache[key][0]
        least = np.inf
        for k in range(len(self.visitors)):
            measured = self._visitor_minimum(k, key, below=0.0)
            least = least if measured is None else min(least, measured[0].value)
            if least < 0.0:
                break
        self.decisions += 1
        return least

    def surrogate(self, phases_deg: np.ndarray, offsets_deg=None) -> np.ndarray:
        """The vertical clearance minus margin at each phase [m]: the underside against the
        highest robot point under the die's footprint (+inf where no robot goes under).

        Args:
            phases_deg: line phases [deg].
            offsets_deg: each visitor's phase offset [deg], default its own (a robot's offset
                being chosen, :mod:`~kinetime.line.offsets`).
        """
        offsets = (
            offsets_deg if offsets_deg is not None else [v.phase_offset_deg for v in self.visitors]
        )
        out = np.full(len(phases_deg), np.inf)
        for k, offset in enumerate(offsets):
            out = np.minimum(out, self.visitor_surrogate(k, np.asarray(phases_deg) + offset))
        return out

    def visitor_surrogate(self, k: int, phases_deg: np.ndarray) -> np.ndarray:
        """:meth:`surrogate` of visitor ``k`` alone at the phases ``phases_deg`` [deg] of its
        own clock (the line phase plus its offset), (len(phases_deg),) [m]."""
        t, top = self._tops()[k]
        phases_deg = np.asarray(phases_deg, dtype=float)
        if not len(t):
            return np.full(len(phases_deg), np.inf)
        press, lift = self.station.press, self.pose[2, 3]
        if isinstance(press, CrankPress):
            return least_gaps(press, phases_deg, t, top, self.period, lift) - self.margin
        z = np.stack([self._press(p).underside(t, self.period) for p in phases_deg])
        return (z + lift - top).min(axis=1) - self.margin

    def _tops(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per visitor, its samples under the die's footprint and its highest point there."""
        if self._top_cache is None:
            self._top_cache = []
            for k, v in enumerate(self.visitors):
                if self._given_tops is not None:
                    top = self._given_tops[k]
                else:
                    scene = Scene([*v.tracks, self.die], None)
                    die = upper_die_place(self.station, v.times, self.period)[None]
                    top = interference(scene, v.times, np.concatenate([v.place, die], axis=0))
                    top = top[self.die.body.name]["robot_top"]
                under = np.isfinite(top)
                self._top_cache.append((v.times[under], top[under]))
        return self._top_cache


def upper_die_place(station: Station, times: np.ndarray, period: float) -> np.ndarray:
    """The world placements of the station's upper die at its press's phase, at line times
    ``times`` [s], (len(times), 4, 4) (``period``: P_S [s])."""
    return upper_die_placements(station.upper_die.pose.matrix(), station.press, times, period)


def choose_phase(objective: PressObjective) -> PhaseChoice:
    """The phase that maximises the press's objective, and its feasible range (see the module's
    docstring)."""
    grid = np.arange(0.0, 360.0, SURROGATE_STEP_DEG)
    coarse = objective.surrogate(grid)
    phase, phase_range = maximise_on_circle(objective.value, grid, coarse, 3.0, objective.clears)
    value, pair, when = objective(phase)
    return PhaseChoice(
        objective.station.name,
        float(phase % 360.0),
        float(value),
        pair,
        when,
        phase_range,
        RESOLUTION_DEG,
        objective.evaluations,
    )


def choose_cell_phases(
    scene: Scene, place: np.ndarray, times: np.ndarray, cell, period: float, say=None, tops=None
):
    """A cell's ``"auto"`` presses phased for its retimed robot (``say``: its progress lines;
    ``tops``: :func:`~.interference.robot_tops`, if already made).

    Args:
        scene: the cell's scene (the robot's placements do not depend on the phases).
        place: ``scene.placements(times)``.
        times: the sweep's samples [s].
        cell: the cell; its stations with ``auto_phase`` are chosen.
        period: P_S [s].

    Returns:
        The cell with those presses at their chosen phases, and the choices in station order.
    """
    ids = scene.robot

    def placements(t, only=None):
        return scene.placements(t, set(ids))[ids]

    tracks = tuple(scene.tracks[i] for i in ids)
    visitor = Visitor("", tracks, placements, times, place[ids], 0.0, cell.pairs)
    stations = list(cell.stations)
    auto = [i for i, st in enumerate(stations) if st.auto_phase]
    tops = robot_tops(scene, place, times) if tops is None else tops

    def known(station) -> list | None:  # the one visitor's, where made
        top = tops.get(station.upper_die.name)
        return None if top is None else [top]

    # a phase moves only its press's die: the presses are chosen apart
    found = {
        i: choose_phase(
            PressObjective(
                stations[i], [visitor], period, cell.safety_margin, say, known(stations[i])
            )
        )
        for i in auto
    }
    for i in auto:
        press = replace(stations[i].press, phase_deg=found[i].phase_deg)
        stations[i] = replace(stations[i], press=press)
    return replace(cell, stations=tuple(stations)), tuple(found[i] for i in auto)
