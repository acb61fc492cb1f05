"""Standard II for the whole line: the ``"auto"`` presses phased for every robot that serves
them, then each robot's sweep against the dies of its presses and against the line's other robots,
each running its own retimed trajectory from its own base.

Every robot is checked in its own time frame (sample 0 of its retimed cycle at its own time 0):
robot ``q`` at robot ``r``'s own time ``tau`` is at its own time ``tau + o_r - o_q`` (``o``: the
offsets), and a press's phase there is the line's plus ``360 o_r / P_S``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..cell.interference import robot_tops
from ..cell.phase_choice import PhaseChoice, PressObjective, Visitor, choose_phase, upper_die_place
from ..cell.phases import press_phases
from ..cell.scene import RunningRobot, Scene, Track
from ..method.standards import standard_two
from ..run.clearance import check_clearance
from ..run.clock import Clock
from ..run.result import RetimeResult
from .model import Line

Say = Callable[[str], None]


@dataclass(frozen=True)
class Placed:
    """A retimed robot's bodies over the line period, in its own time frame: its tracks, the
    placements at any of its times (``placements(times) -> (n_bodies, n, 4, 4)``), its output
    samples ``times`` [s] and the placements there."""

    tracks: tuple[Track, ...]
    placements: Callable[..., np.ndarray]
    times: np.ndarray
    place: np.ndarray


def placed_robot(result: RetimeResult) -> Placed:
    """The robot's collision bodies and their placements at its output samples."""
    from ..cell.geometry import robot_bodies

    robot, joints = result.robot, result.joints.after
    bodies = robot_bodies(robot.document, robot.package_dirs)
    links = list(dict.fromkeys(b.link for b in bodies))
    period = result.timing.line_period

    def placements(times, only=None):
        times = np.atleast_1d(np.asarray(times, dtype=float))
        placed = robot.link_placements(joints(times % period), links)
        return np.stack([placed[links.index(b.link)] for b in bodies])

    tracks = tuple(Track(b, "robot") for b in bodies)
    return Placed(tracks, placements, result.grid, placements(result.grid))


def placed_robots(results: dict[str, RetimeResult]) -> dict[str, Placed]:
    """Every robot's :func:`placed_robot`, made once for the offsets and the phases."""
    return {name: placed_robot(r) for name, r in results.items()}


def tops_under_presses(line: Line, period: float, name: str, p: Placed) -> dict[str, np.ndarray]:
    """Robot ``name``'s highest point under each of its presses' upper dies that stay level
    (:func:`~kinetime.cell.interference.robot_tops`, all in one pass over its bodies), by the
    die's body name, at its samples ``p.times`` (NaN where none is): what the phase stage and
    the interference diagram of its check both take (``p``: its placements)."""
    from ..cell.geometry import solid_body

    stations = [line.press(n) for n in line.robot(name).presses]
    stations = [st for st in stations if st.upper_die is not None and st.press is not None]
    dies = [Track(solid_body(st.upper_die, moving=True), st.name, "upper_die") for st in stations]
    place = [upper_die_place(st, p.times, period)[None] for st in stations]
    return robot_tops(Scene([*p.tracks, *dies], None), np.concatenate([p.place, *place]), p.times)


def fill_tops(line: Line, period: float, placed: dict, tops: dict, names) -> dict:
    """``tops`` (robot -> its :func:`tops_under_presses`) with the robots ``names``' made where
    missing (``placed``: their placements)."""
    for name in names:
        if name not in tops:
            tops[name] = tops_under_presses(line, period, name, placed[name])
    return tops


def press_tops(line: Line, period: float, press: str, placed: dict, tops: dict | None):
    """The tops of the robots that serve ``press`` under its upper die (:func:`visitor_tops`),
    theirs made into ``tops`` where missing (None: none made)."""
    station = line.press(press)
    if tops is None or station.upper_die is None:
        return None
    names = [r.name for r in line.served_by(press)]
    return visitor_tops(station, names, fill_tops(line, period, placed, tops, names))


def visitor_tops(station, names: list[str], tops: dict | None) -> list | None:
    """The robots ``names``' tops under the station's upper die, from ``tops`` (robot -> its
    :func:`tops_under_presses`), for :class:`~kinetime.cell.phase_choice.PressObjective`;
    None (it makes them itself) unless every one is there."""
    if station.upper_die is None or not tops:
        return None
    known = [tops.get(n, {}).get(station.upper_die.name) for n in names]
    return None if any(top is None for top in known) else known


def press_phase(
    line: Line,
    period: float,
    press: str,
    placed: dict[str, Placed],
    tops: dict | None = None,
    say=None,
) -> PhaseChoice:
    """One press's phase for the robots that serve it (``placed``: their placements; ``tops``:
    robot -> its :func:`tops_under_presses`, where made; ``say``: where its search's progress
    lines go)."""
    station = line.press(press)
    visitors = []
    for robot in line.served_by(press):
        p = placed[robot.name]
        offset_deg = 360.0 * robot.offset / period
        visitors.append(
            Visitor(
                robot.name, p.tracks, p.placements, p.times, p.place, offset_deg, robot.cell.pairs
            )
        )
    given = visitor_tops(station, [r.name for r in line.served_by(press)], tops)
    objective = PressObjective(station, visitors, period, line.safety_margin, say, given)
    return choose_phase(objective)


def others_of(line: Line, name: str, results: dict[str, RetimeResult]) -> tuple[RunningRobot, ...]:
    """The line's other robots of ``results`` as robot ``name`` sees them: each at its base,
    on its own retimed trajectory, shifted into ``name``'s time frame."""
    me = line.robot(name)
    return tuple(
        RunningRobot(
            r.name, results[r.name].robot, results[r.name].joints.after, me.offset - r.offset
        )
        for r in line.robots
        if r.name != name and r.name in results
    )


def check_in_line(
    result: RetimeResult,
    line: Line,
    name: str,
    period: float,
    phases: dict[str, float],
    results: dict[str, RetimeResult],
    say: Say = lambda _m: None,
    tops: dict | None = None,
) -> RetimeResult:
    """Robot ``name``'s standard II in the line: its presses at the line's phases, the other
    robots of ``results`` on their own trajectories (``tops``: its
    :func:`tops_under_presses`, where made). The rest of its result is kept."""
    cell = line.cell_for(name, period, phases)
    return check_again(result, cell, others_of(line, name, results), say, tops)


def phases_at(result: RetimeResult, stations, interference=None, margin: float = 0.0) -> tuple:
    """The result's die areas matched to ``stations`` (by ``die_area_x``, else by the tool's x
    against the dies), with those presses' states and open windows
    (:func:`~kinetime.cell.phases.press_phases`)."""
    timing = result.timing
    samples = np.arange(timing.n_samples) * timing.dt
    tool_x = result.robot.tool_poses(result.joints.before(samples))[0][:, 0]
    found = result.die_areas_from == "die_area_x"
    return tuple(press_phases(timing, stations, tool_x, found, interference, margin))


#: The fields of a result that :func:`check_again` replaces (the rest it keeps).
CHECKED_FIELDS = ("collision", "standards", "press_phases", "seconds")


def check_again(
    result: RetimeResult,
    cell,
    others: tuple[RunningRobot, ...] = (),
    say: Say = lambda _m: None,
    tops: dict | None = None,
) -> RetimeResult:
    """Standard II again for a finished retime, in another cell or beside other robots: the
    sweep, the interference data (``tops``: the robot's tops under some upper dies, where
    made) and the press phases; the rest of the result is kept. Its stage times are added
    under ``line.*``."""
    clock = Clock()
    period = result.timing.line_period
    joints = result.joints.after
    collision = check_clearance(
        result.robot, joints, cell, period, result.grid, clock, say, others, tops
    )
    return with_check(result, collision, clock.total())


def with_check(result: RetimeResult, collision, seconds: dict[str, float]) -> RetimeResult:
    """The result with a check's findings (a
    :class:`~kinetime.run.result.CollisionCheck`): standard II judged on its sweep, the press
    phases of its cell's stations with the open windows of its interference data, and the
    check's stage times ``seconds`` [s] added under ``line.*``."""
    standards = {**result.standards, "II": standard_two(collision.sweep)}
    margin = collision.cell.safety_margin
    phases = phases_at(result, collision.cell.stations, collision.interference, margin)
    return replace(
        result,
        collision=collision,
        standards=standards,
        press_phases=phases,
        seconds={**result.seconds, **{f"line.{k}": v for k, v in seconds.items()}},
    )
