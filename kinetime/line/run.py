"""A line at one period, stage by stage: every robot retimed to it (in parallel), the timetable
of die-area visits, the ``"auto"`` presses phased for all their robots, and each robot's standard
II against its presses and the line's other robots.

:func:`run_line` is the Python API behind ``kinetime line``; :func:`retime_robot` is the task a
worker runs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass, field, replace

from ..cell.phase_choice import PhaseChoice
from ..errors import KinetimeError
from ..run.pipeline import warp_failed_clearance
from ..run.result import RetimeResult
from .check import placed_robots
from .check_stage import check_line
from .executor import InProcess
from .model import Line
from .plan import Visit, check_one_robot_per_die, visits

Say = Callable[[str], None]


@dataclass(frozen=True)
class LineResult:
    """What a line run produced.

    Attributes:
        line: the line file's content.
        period: P_S [s].
        own_periods: robot -> its own cycle's period P_M [s].
        robots: robot -> its retime, standard II as checked in the line.
        phases: press -> its phase at line time 0 [deg] (chosen or given).
        choices: press -> how an ``"auto"`` phase was chosen.
        visits: every die-area visit in line time.
        seconds: wall time per stage [s], and "total".
        offsets: robot -> how an ``"auto"`` offset was chosen (its ``time_shift``: the offset).
        figures: robot -> its figures (name -> PNG content), when the run drew them.
    """

    line: Line
    period: float
    own_periods: dict[str, float]
    robots: dict[str, RetimeResult]
    phases: dict[str, float]
    choices: dict[str, PhaseChoice]
    visits: list[Visit]
    seconds: dict[str, float] = field(default_factory=dict)
    offsets: dict = field(default_factory=dict)
    figures: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.robots.values())

    @property
    def bottleneck(self) -> str:
        """The slowest robot: its own period is the shortest the line can run at."""
        return max(self.own_periods, key=lambda n: (self.own_periods[n], n))

    def failures(self) -> list[tuple[str, str]]:
        """(robot, standard) of every standard that fails, robots in file order."""
        return [
            (name, key)
            for name, result in self.robots.items()
            for key, std in result.standards.items()
            if not std.passed
        ]


def own_periods(line: Line, cycles: dict | None = None) -> dict[str, float]:
    """Every robot's own cycle period P_M [s] (``cycles``: robot -> its cycle, default read:
    :func:`~kinetime.line.reader.line_cycles`)."""
    from .reader import line_cycles

    cycles = line_cycles(line) if cycles is None else cycles
    return {name: cycle.period for name, cycle in cycles.items()}


def line_period(line: Line, periods: dict[str, float], period: float | None = None) -> float:
    """The period a run uses: ``period``, else the file's, else the slowest robot's own."""
    from ..errors import TimingError

    chosen = period if period is not None else line.period
    if chosen is None:
        return max(periods.values())
    slowest = max(periods, key=periods.get)
    if not math.isfinite(chosen) or chosen <= 0:
        raise TimingError(f"period = {chosen} must be a positive number of seconds", str(line.path))
    if chosen < periods[slowest] * (1 - 1e-12):
        raise TimingError(
            f"line period {chosen:.6g} s is shorter than the own period of robot {slowest!r}, "
            f"{periods[slowest]:.6g} s; retiming only stretches: give a period >= that, or "
            '"auto"',
            str(line.path),
        )
    return float(chosen)


#: A robot whose own period is within this fraction of the line's keeps its trajectory.
SAME_PERIOD = 1e-9


#: Endings of the files an error may name (else its source is a key or an option).
_FILES = (".toml", ".csv", ".urdf", ".yaml", ".yml", ".json", ".stl", ".obj", ".dae")


def _a_key(source: str | None) -> bool:
    """An error's source is a key (``die_areas``, ``pairs[1].b``) or an option (``--redundant``),
    not a file."""
    if not source or source == "trajectory":
        return False
    return "/" not in source and not source.lower().endswith(_FILES)


#: The line's allocation: the normal curve's search, weighing the warp. The line chooses its
#: presses' phases after the retimes, so the convex stretch of the default (``best``) would have
#: no press bounds to keep; the line's fallback (``warp`` False) is the normal curve's alone.
LINE = "normal"


def retime_robot(
    line: Line, name: str, period: float, warp: bool = True, trajectory=None, fallback=None
) -> RetimeResult:
    """One robot retimed to the line period (the worker's task; ``trajectory``: its cycle,
    where read, else read here).

    Its presses come without their dies: the die areas are found and the press phases read as
    in its own cell, but standard II waits for the line's check, beside the other robots and
    with the line's phases (:mod:`~kinetime.line.check`): no sweep here, ``"II"`` absent. A
    robot already at the line period keeps its trajectory: no search, no ignored samples, so
    the refit passes through every sample. The line's fallback: ``fallback``, the first
    retime's search's (:class:`~kinetime.allocation.search.Fallback`: its normal-curve
    finalists combined again, none scored again), or ``warp`` False: the normal curve's
    districts searched again."""
    from ..method.timing import DistrictParams
    from ..method.trajectory import read_trajectory
    from ..run.pipeline import retime
    from .check import phases_at

    robot = line.robot(name)
    full = line.cell_for(name, period)
    bare = tuple(
        replace(st, lower_die=None, upper_die=None, auto_phase=False) for st in full.stations
    )
    cell = replace(full, stations=bare, pairs=(), warp=full.warp and warp)
    try:
        if trajectory is None:
            trajectory = read_trajectory(robot.trajectory)
        if abs(period - trajectory.period) <= SAME_PERIOD * period:
            keep = tuple(DistrictParams(ignore=0) for _ in cell.die_areas)
            cell = replace(cell, tune=False, districts=keep)
        result = retime(
            trajectory, cell, robot=robot.urdf, package_dirs=line.package_dirs, allocation=LINE,
            clearance=False, fallback=fallback,  # standard II: the line's check
        )  # fmt: skip
    except KinetimeError as exc:
        if _a_key(exc.source):  # a key or an option's name: the robot's key in the line file
            exc.source = f"{line.path}: robot {name!r}, {(exc.source or '').lstrip('-')}"
            exc.args = (f"{exc.source}: {exc.message}",)
        raise exc.naming(str(robot.trajectory)) from None
    # the die areas matched to the presses by their dies' places, not by order
    return replace(result, press_phases=phases_at(result, full.stations))


@dataclass
class Pending:
    """A line whose robots' retimes are submitted (see :func:`submit_line`)."""

    line: Line
    period: float
    own_periods: dict[str, float]
    futures: dict
    start: float
    pool: Executor
    cycles: dict = field(default_factory=dict)


def submit_line(
    line: Line, period: float | None = None, pool: Executor | None = None, cycles=None
) -> Pending:
    """Read the robots' own periods, fix the line period and submit every robot's retime to
    ``pool`` (default: this process), each with its cycle (``cycles``, default each CSV read
    once here: :func:`~kinetime.line.reader.line_cycles`). Several lines can be submitted
    before any is finished."""
    from .reader import line_cycles

    start = time.perf_counter()
    cycles = line_cycles(line) if cycles is None else cycles
    periods = own_periods(line, cycles)
    period = line_period(line, periods, period)
    pool = pool or InProcess()
    futures = {
        r.name: pool.submit(retime_robot, line, r.name, period, trajectory=cycles[r.name])
        for r in line.robots
    }
    return Pending(line, period, periods, futures, start, pool, cycles)


def finish_line(pending: Pending, say: Say = lambda _m: None, figures: bool = False) -> LineResult:
    """The submitted retimes collected, the timetable checked, the ``"auto"`` presses phased and
    every robot checked beside the others (its figures drawn there too with ``figures``).
    Where a robot's warped districts fail standard II in the line, the decision a retime makes
    (:func:`~kinetime.run.pipeline.warp_failed_clearance`): those robots retimed on the normal
    curve's finalists alone and the line checked again, kept if they pass there and no other
    robot fails that passed.

    Raises:
        KinetimeError: a robot's input is wrong, or two robots share a die area at once.
    """
    line, period = pending.line, pending.period
    results = {name: f.result() for name, f in pending.futures.items()}
    clock = {"retime": time.perf_counter() - pending.start}
    drawing = _draw_retimes(pending.pool, results) if figures else {}
    say(f"{line.path}: retimed {len(results)} robots to {period:.4f} s")
    first = _checked_line(line, period, results, pending.pool, say, figures, clock)
    fell = [
        n
        for n, r in first.checked.items()
        if warp_failed_clearance(r, LINE, line.cell_for(n, period))
    ]
    result = first
    if fell:
        say(f"{', '.join(fell)}: the warped districts fail standard II in the line; judging the "
            "normal curve's finalists alone")  # fmt: skip
        mark = time.perf_counter()
        again = {
            n: pending.pool.submit(
                retime_robot,
                line,
                n,
                period,
                False,
                trajectory=pending.cycles.get(n),
                fallback=_fallback_of(results[n]),
            )
            for n in fell
        }
        redone = {**results, **{n: f.result() for n, f in again.items()}}
        clock["fallback"] = time.perf_counter() - mark
        hints = {n: c.time_shift for n, c in first.offsets.items()}
        second = _checked_line(line, period, redone, pending.pool, say, figures, {}, (hints, fell))
        if second is not None and _better(first.checked, second.checked, fell):
            result = second
            if figures:  # the robots retimed again: their retime's figures drawn anew
                drawing.update(_draw_retimes(pending.pool, {n: redone[n] for n in fell}))
        else:
            say("the normal curve's finalists do not pass either: the warped districts kept")
    drawn = {n: {**f.result(), **result.drawn.get(n, {})} for n, f in drawing.items()}
    clock["total"] = time.perf_counter() - pending.start
    return LineResult(
        result.line, period, pending.own_periods, result.checked, result.phases, result.choices,
        result.found, {**clock, **result.clock}, result.offsets, drawn,
    )  # fmt: skip


def _fallback_of(result: RetimeResult):
    """The fallback of a robot's search, where it made one and sent it (else None: the
    normal curve searched again)."""
    return getattr(result.search, "without_warp", None)


def _draw_retimes(pool: Executor, results: dict[str, RetimeResult]) -> dict:
    """Each robot's retime figures submitted (:func:`~kinetime.line.figures.retime_specs`):
    robot -> its future. Submitted as the retimes come in, they are drawn in the workers while
    this process chooses the offsets and phases."""
    from .figures import rendered, retime_specs

    return {name: pool.submit(rendered, retime_specs(r)) for name, r in results.items()}


def _better(first: dict, second: dict, fell: list[str]) -> bool:
    """The second check of a line is kept: every robot that fell back passes standard II there,
    and every robot that passed it in the first still does."""
    passes = lambda checked, n: checked[n].standards["II"].passed  # noqa: E731
    return all(passes(second, n) for n in fell) and all(
        passes(second, n) for n in first if passes(first, n)
    )


@dataclass
class _Checked:
    """One round of a line's checks: offsets, visits, phases and every robot beside the others."""

    line: Line
    offsets: dict
    found: list[Visit]
    choices: dict[str, PhaseChoice]
    phases: dict[str, float]
    checked: dict[str, RetimeResult]
    drawn: dict
    clock: dict[str, float]


def _checked_line(line, period, results, pool, say, figures, clock, again=None):
    """The robots' offsets chosen where ``"auto"``, the timetable checked, the presses phased
    and every robot's standard II checked beside the others (their figures drawn there).

    ``again``: a second round's (hints, fell): robot -> the offset [s] the first chose, tried
    first; the robots that must pass for this round to be kept. None (nothing checked) when
    one of those has an ``"auto"`` offset and no offset keeps it clear."""
    clock = dict(clock)
    offsets = {}
    auto = any(r.auto_offset for r in line.robots) or any(p.auto_phase for p in line.presses)
    placed = placed_robots(results) if auto else {}  # the offsets' and the phases'
    tops: dict[str, dict] = {}  # robot -> its tops under its presses' dies, made once for both
    if any(r.auto_offset for r in line.robots):
        from .offset_search import choose_offsets

        mark = time.perf_counter()
        hints, fell = again or ({}, ())
        line, offsets = choose_offsets(line, period, results, say, hints, fell, placed, tops)
        clock["offsets"] = time.perf_counter() - mark
        if line is None:
            say("no offset keeps the robots that fell back clear")
            return None
        say("offsets: " + ", ".join(f"{n} {c.time_shift:.4f} s" for n, c in offsets.items()))
    found = visits(line, period, results)
    check_one_robot_per_die(line, period, found)
    choices, phases, checked, drawn, stages = check_line(
        line, period, results, pool, placed, figures, say, tops
    )
    clock.update(stages)
    return _Checked(line, offsets, found, choices, phases, checked, drawn, clock)


def run_line(
    line: Line,
    period: float | None = None,
    pool: Executor | None = None,
    say: Say = lambda _m: None,
) -> LineResult:
    """Retime every robot of ``line`` to one period and check the line: the Python API behind
    ``kinetime line``.

    Args:
        line: the line.
        period: P_S [s] (default the file's; ``"auto"`` there: the slowest robot's own).
        pool: where the robots' retimes run (default: this process).
        say: called with a short line per stage.

    Raises:
        KinetimeError: a robot's input is wrong, or two robots share a die area at once.
    """
    return finish_line(submit_line(line, period, pool), say)
