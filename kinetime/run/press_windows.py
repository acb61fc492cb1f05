"""How high each upper die must be at each sample, independent of the allocation: what an
allocation that moves samples in line time (``--allocation convex``) keeps the presses above.

The path does not change with the allocation (every sample keeps its value), so where each robot
body is at each sample is the original cycle's. What an allocation sets is the line time of each
sample, and so the height of each upper die then. At each sample, the lowest underside at which
every robot body's cover spheres are at least their margin from the die's box
(:meth:`~kinetime.cell.die_sweep.DieSweep.bounds`, a lower bound of the exact clearance, found
by bisection over the press's stroke) is what the press must be above. A press with
``phase_deg = "auto"`` gives no bound: its phase is chosen after the allocation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..cell.die_sweep import DieSweep
from ..cell.geometry import solid_body
from ..cell.model import Cell
from ..cell.press import Press
from ..cell.scene import Track, build_scene
from .problem import Problem


@dataclass(frozen=True)
class DieVisit:
    """The samples at which a robot body is under one station's upper die.

    Attributes:
        station: the station's name.
        press: its press (a given phase).
        samples: the samples' indices in the cycle, increasing, shape (m,).
        clear_above: the height the underside must stay above at each [m], (m,): the robot's
            highest point under the footprint plus the safety margin.
    """

    station: str
    press: Press
    samples: np.ndarray = field(repr=False)
    clear_above: np.ndarray = field(repr=False)


#: Heights of the stroke scanned from the top, then bisection steps between two of them.
LEVELS, BISECTIONS = 64, 16


def die_visits(problem: Problem, cell: Cell) -> tuple[DieVisit, ...]:
    """Every station of given phase whose upper die bounds the robot: its :class:`DieVisit`
    (none without a robot or such stations)."""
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
    out = []
    for station in stations:
        die = Track(solid_body(station.upper_die, moving=True), station.name, "upper_die")
        pose = station.upper_die.pose.matrix()
        sweep = DieSweep(tracks, place, die, pose, cell.safety_margin, cell.pairs)
        samples, heights = _clear_above(sweep, station.press, problem.line_period)
        if len(samples):
            out.append(DieVisit(station.name, station.press, samples, heights))
    return tuple(out)


def _clear_above(sweep: DieSweep, press: Press, period: float) -> tuple[np.ndarray, np.ndarray]:
    """The samples at which some underside of the stroke is too low, and at each the lowest
    underside from which every higher one clears every body by its margin.

    The die comes down from above, so what counts is the clear run of heights at the top of
    the stroke (a die box lower than a body at the bottom of its stroke is passed through on
    the way, and the continuous check sees that): heights are scanned from the top in
    :data:`LEVELS` steps, then the first too low is bisected. Samples that no height clears (a
    body beside the die at every height) are left out: no allocation changes them."""
    z = press.underside(np.linspace(0.0, period, 3601), period)
    n = sweep.place.shape[1]
    if not sweep.bodies:
        return np.zeros(0, dtype=int), np.zeros(0)

    def clears(heights) -> np.ndarray:
        return sweep.bounds(np.broadcast_to(heights, (n,))).min(axis=0) >= 0.0

    levels = np.linspace(float(z.max()), float(z.min()), LEVELS + 1)
    low, high = np.full(n, np.nan), np.full(n, levels[0])
    open_ = clears(levels[0])
    for level in levels[1:]:
        shut = open_ & np.isnan(low) & ~clears(level)
        low[shut] = level
        high[np.isnan(low) & open_] = level
    samples = np.nonzero(np.isfinite(low))[0]
    low, high = low[samples], high[samples]
    for _ in range(BISECTIONS):
        middle = 0.5 * (low + high)
        full = np.full(n, levels[0])
        full[samples] = middle
        ok = clears(full)[samples]
        high = np.where(ok, middle, high)
        low = np.where(ok, low, middle)
    return samples, high
