"""The line's ``"auto"`` offsets chosen, one robot at a time in file order, the others held:
its :class:`~kinetime.line.offsets.OffsetObjective` maximised on its grid by branch and bound
(:class:`~kinetime.cell.grid_search.GridSearch`).

The search first looks for an offset that keeps the robot clear; where none does, the least bad
is chosen on every 8th sample. The feasible range's ends are bracketed, then narrowed to one
grid step where the line through the figures either side crosses 0
(:meth:`~kinetime.cell.grid_search.GridSearch.edge`). A probe there is decided by the bounds
where they can: below 0 by the ceiling, at or above 0 by each robot pair's lower bound
(:meth:`~kinetime.cell.shift_choice.ShiftObjective.floor`: a figure made, less the sweeps'
tolerance and what the other robot travels between the two offsets) with the press term; else
by the press term first (:meth:`~kinetime.line.offsets.OffsetObjective.decide`). The presses'
phases are then chosen with the offsets fixed.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import replace

import numpy as np

from ..cell.circle import BRACKET_STEP_DEG, RESOLUTION_DEG
from ..cell.collision import SEARCH_TOLERANCE
from ..cell.grid_search import GridSearch
from ..cell.shift_choice import COARSE_STRIDE, ShiftChoice
from ..run.result import RetimeResult
from .check import Placed, placed_robots
from .model import Line
from .offsets import OffsetObjective


def choose_offsets(
    line: Line,
    period: float,
    results: dict[str, RetimeResult],
    say=None,
    hints: dict[str, float] | None = None,
    must_clear: Collection[str] = (),
    placed: dict[str, Placed] | None = None,
    tops: dict | None = None,
):
    """Every ``"auto"`` offset chosen (in file order, each with the earlier ones fixed).

    Args:
        say: where the progress lines go.
        hints: robot -> an offset [s] evaluated first (a search's on other motions of the
            robots: a good first bound prunes more).
        must_clear: robots for which only an offset with c >= 0 is of use (a line check kept
            only if they pass standard II): the search stops once none can reach it.
        placed, tops: every robot's placements (:func:`~kinetime.line.check.placed_robots`,
            default made here) and its tops under its presses' dies (filled here, kept for the
            phase stage; None: each press objective makes its own).

    Returns:
        The line with the chosen offsets (None when a ``must_clear`` robot has no offset
        with c within the sweeps' tolerance of 0), and the choices (robot ->
        :class:`ShiftChoice`, its ``time_shift`` the offset [s]).
    """
    choices = {}
    placed = placed_robots(results) if placed is None else placed
    for robot in line.robots:
        if not robot.auto_offset:
            continue
        hint = (hints or {}).get(robot.name)
        floor = -SEARCH_TOLERANCE if robot.name in must_clear else None
        choice = _choose_offset(line, robot.name, period, results, say, hint, floor, placed, tops)
        if choice is None:
            return None, choices
        choices[robot.name] = choice
        robots = tuple(
            replace(r, offset=choice.time_shift) if r.name == robot.name else r for r in line.robots
        )
        line = replace(line, robots=robots)
    return line, choices


def _choose_offset(
    line, name, period, results, say, hint, floor, placed, tops
) -> ShiftChoice | None:
    """One robot's offset (see :func:`choose_offsets`; None: c stays below ``floor``).

    The search first looks for an offset that keeps the robot clear (c >= 0 within the
    sweeps' tolerance; an evaluation stops at the first sample it shows below that). Where
    none does and the robot need not clear, the least bad offset is the best on every
    :data:`~kinetime.cell.shift_choice.COARSE_STRIDE`-th sample (how deep the robots overlap
    at every overlapping sample is what a line that cannot pass spends its time on), its c
    then measured on every sample."""
    n = int(round(360.0 / RESOLUTION_DEG))
    step, to_s = 360.0 / n, period / 360.0
    objective = OffsetObjective(line, name, period, results, say, placed, tops)
    gaps = objective.separations(np.arange(n) * step)
    fixed = np.where(gaps < 0, -1.0 + gaps, np.nan)
    ceiling = objective.press_ceiling(n)
    start = [] if hint is None else [int(round(hint / to_s / step)) % n]
    tolerance = max(SEARCH_TOLERANCE, objective.step_change(n))

    def grid_search() -> GridSearch:
        return GridSearch(
            lambda k, enough: objective.evaluate(k, n, enough), fixed, ceiling,
            lambda k: objective.certify(k, n), lambda k, exact: objective.decide(k, n, exact),
        )  # fmt: skip

    search = grid_search()
    best = search.maximise(tolerance, start, -SEARCH_TOLERANCE if floor is None else floor)
    if best is None and floor is not None:
        return None
    if best is None:
        if say is not None:
            say(f"no offset keeps {name} clear: the least bad on every {COARSE_STRIDE}th sample")
        objective.stride = COARSE_STRIDE
        search = grid_search()
        best = search.maximise(tolerance, start)
        objective.stride = 1
        value = objective(360.0 * best / n)
    else:
        value = search.at(best)
    found = None
    if value >= 0:
        bracket = int(round(BRACKET_STEP_DEG / step))
        low = search.edge(best, -1, bracket)
        found = (low, search.edge(best, +1, bracket, low + n))
    span = None if found is None else (found[0] * step * to_s, found[1] * step * to_s)
    return ShiftChoice(
        name, float(best * step * to_s), value, ("", ""), 0.0, span, step * to_s,
        objective.evaluations,
    )  # fmt: skip
