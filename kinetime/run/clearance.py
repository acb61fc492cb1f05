"""Standard II's stage of a run: the scene over one line period, the cell's ``"auto"`` shifts and
phases, and the sweep of every body pair's closest approach (FCL)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..cell.auto import choose_auto, wants_auto
from ..cell.collision import sweep
from ..cell.interference import robot_tops
from ..cell.model import Cell
from ..cell.scene import build_scene
from ..method.spline import PeriodicSpline
from ..robot.model import Robot
from .clock import Clock
from .result import CollisionCheck

Say = Callable[[str], None]


def check_clearance(
    robot: Robot,
    joints: PeriodicSpline,
    cell: Cell,
    line_period: float,
    grid: np.ndarray,
    clock: Clock,
    say: Say = lambda _m: None,
    others: tuple = (),
    tops: dict | None = None,
) -> CollisionCheck:
    """Standard II's sweep: the scene over one line period, the ``"auto"`` shifts and phases
    (:mod:`~kinetime.cell.auto`), every body pair's closest approach and the interference
    diagram's data (``say`` hears of a long sweep).

    Args:
        others: a line's other robots, each running its own trajectory.
        tops: the robot's highest point under some of the upper dies at ``grid``, by die
            (:func:`~kinetime.cell.interference.robot_tops`), where already made; else made
            here for the ``"auto"`` choices and the diagram.
    """
    scene = build_scene(robot, joints, cell, line_period, others=others)
    # the auto choices place every body first; else each of the sweep's lanes places its own
    auto = wants_auto(cell)
    place = scene.placements(grid) if auto else None
    clock.lap("scene")
    shifts = choices = ()
    if auto:  # the robot's tops under the dies: for the phases and the diagram alike
        tops = robot_tops(scene, place, grid) if tops is None else tops
        cell, scene, shifts, choices = choose_auto(
            scene, place, grid, robot, joints, cell, line_period, others, clock.lap, say, tops
        )
    margin, rules = cell.safety_margin, cell.pairs
    swept = sweep(scene, grid, margin, rules, line_period, place, say, diagram=True, tops=tops)
    clock.lap("collision")
    return CollisionCheck(scene, swept, swept.interference, cell, choices, shifts)
