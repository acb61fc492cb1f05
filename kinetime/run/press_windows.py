"""How high each upper die must be at each sample, independent of the allocation: what an
allocation that moves samples in line time (``--allocation convex``) keeps the presses above.

The path does not change with the allocation (every sample keeps its value), so where each robot
body is at each sample is the original cycle's. What an allocation sets is the line time of each
sample, and so the height of each upper die then. At each sample the press must be above the
lowest underside from which every higher one clears every robot body by its margin (the die
comes down from above: a die box lower than a body at the bottom of its stroke has passed
through it on the way, which the continuous check sees).

That height is found as :class:`~kinetime.cell.die_heights.DieHeights` finds it: the
spheres' safe bound at every sample, coal's exact height where an allocation's bound binds
(:meth:`DieVisit.refine`). A press with ``phase_deg = "auto"`` gives no bound: its phase
is chosen after the allocation.
"""

from __future__ import annotations

import numpy as np

from ..cell.die_heights import DieHeights
from ..cell.die_sweep import DieSweep
from ..cell.geometry import solid_body
from ..cell.model import Cell, Station
from ..cell.scene import Track, build_scene
from .problem import Problem


class DieVisit(DieHeights):
    """The samples at which one station's upper die can come too near the robot, and how high
    it must be at each (:class:`~kinetime.cell.die_heights.DieHeights`).

    Args:
        station: the station (its press of given phase and its upper die).
        tracks, place: the robot's bodies and their placements at every original sample.
        margin: the margin of pairs no rule names [m]; rules: the cell's ``[[pairs]]``.

    Attributes:
        station: the station's name; press: its press.
    """

    def __init__(self, station: Station, tracks, place, margin: float, rules) -> None:
        die = Track(solid_body(station.upper_die, moving=True), station.name, "upper_die")
        sweep = DieSweep(tracks, place, die, station.upper_die.pose.matrix(), margin, rules)
        self.station, self.press = station.name, station.press
        z = self.press.underside(np.linspace(0.0, 1.0, 3601), 1.0)
        super().__init__(sweep, float(z.max()), float(z.min()))

    def too_low(self, times: np.ndarray, period: float) -> np.ndarray:
        """The cycle samples at which the underside is below the height it must clear when
        every cycle sample comes at ``times`` (line times, (n,)), increasing: coal's heights
        where the spheres' are not met (measured here once, then kept)."""

        def below(which):
            z = self.press.underside(times[self.samples[which]], period)
            return which[z < self.clear_above[which]]

        self.refine(below(np.arange(len(self.samples))))
        return self.samples[below(np.arange(len(self.samples)))]


def die_clearance(visits: tuple[DieVisit, ...], times: np.ndarray, period: float) -> list[str]:
    """Standard II's figure that the die visits predict for a timing that brings each cycle
    sample at ``times`` (line times [s], (n,)): per upper die that comes down too near the
    robot, one line, e.g. ``"II (predicted): press-2's upper die too low at 51 samples from t
    = 7.3781 s"`` (none: every upper die clears the robot at every sample)."""
    out = []
    for visit in visits:
        low = visit.too_low(times, period)
        if len(low):
            out.append(
                f"II (predicted): {visit.station}'s upper die too low at {len(low)} samples "
                f"from t = {times[low[0]]:.4f} s"
            )
    return out


def die_visits(problem: Problem, cell: Cell) -> tuple[DieVisit, ...]:
    """Every station of given phase whose upper die can come too near the robot: its
    :class:`DieVisit` (none without a robot or such stations)."""
    stations = [
        s for s in cell.stations if s.upper_die is not None and s.press is not None
        and not s.auto_phase
    ]  # fmt: skip
    if problem.robot is None or not stations:
        return ()
    n_ch, traj = problem.n_channels, problem.trajectory
    joints = problem.original.columns(n_ch, n_ch + len(problem.joint_names))
    scene = build_scene(problem.robot, joints, cell, traj.period)
    times = np.arange(traj.n_samples) * traj.dt
    place = scene.placements(times)[scene.robot]
    tracks = [scene.tracks[i] for i in scene.robot]
    visits = [DieVisit(s, tracks, place, cell.safety_margin, cell.pairs) for s in stations]
    return tuple(v for v in visits if len(v.samples))
