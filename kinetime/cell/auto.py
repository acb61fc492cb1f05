"""A cell's ``"auto"`` values chosen for its retimed robot before standard II's sweep: the
neighbours' time shifts (:mod:`~kinetime.cell.shift_choice`), then the presses' phases
(:mod:`~kinetime.cell.phase_choice`). The robot's placements do not depend on either, so they are
computed once; only the moved bodies' rows are placed again."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .scene import Scene, build_scene


def wants_auto(cell) -> bool:
    """Whether the cell leaves a neighbour's time shift or a press's phase to the run."""
    return any(nb.auto_shift for nb in cell.neighbours) or any(
        st.auto_phase for st in cell.stations
    )


def choose_auto(
    scene: Scene,
    place: np.ndarray,
    grid: np.ndarray,
    robot,
    joints,
    cell,
    period: float,
    others: tuple = (),
    lap: Callable[[str], None] = lambda _s: None,
    say: Callable[[str], None] = lambda _m: None,
    tops: dict | None = None,
):
    """The cell with its ``"auto"`` shifts and phases chosen, its scene, and the choices.

    ``place`` (``scene.placements(grid)``) is updated in place for the bodies that moved;
    ``tops``: the robot's highest points under the level upper dies
    (:func:`~.interference.robot_tops`), if already made.

    Returns:
        (cell, scene, shifts, phases): the choices as tuples, empty when nothing was auto.
    """
    shifts = phases = ()

    def again(role: str) -> Scene:
        new = build_scene(robot, joints, cell, period, others=others)
        moved = [i for i, t in enumerate(new.tracks) if t.role == role]
        place[moved] = new.placements(grid, set(moved))[moved]
        return new

    if any(nb.auto_shift for nb in cell.neighbours):
        from .shift_choice import choose_cell_shifts

        cell, shifts = choose_cell_shifts(scene, place, grid, robot, joints, cell, period, say)
        scene = again("neighbour")
        lap("shifts")
        say("time shifts: " + ", ".join(f"{c.name} {c.time_shift:.4f} s" for c in shifts))
    if any(st.auto_phase for st in cell.stations):
        from ..report.angles import phases_text
        from .phase_choice import choose_cell_phases

        cell, phases = choose_cell_phases(scene, place, grid, cell, period, say, tops)
        scene = again("upper_die")
        lap("phases")
        say(phases_text((c.station, c.phase_deg) for c in phases))
    return cell, scene, shifts, phases
