"""The fastest line period: the smallest P_S, at or above the slowest robot's own period, at
which every robot meets standards I-III with the presses at their optimal phases.

How it searches:

1. The slowest robot's own period first: if the line holds there, that robot is the bottleneck
   and nothing faster is possible (retiming only stretches).
2. A scan upwards on a geometric grid of :data:`SCAN_STEP` (5%) steps up to the upper bound (the
   line file's period, else :data:`DEFAULT_SPAN` times the slowest own period), in batches as
   wide as the pool; it stops at the first period where the line holds.
3. Trisection of the bracket between the last failing and the first holding grid period (two
   periods per round, whatever the pool's width, so the answer does not depend on it), to
   :data:`RESOLUTION` (1 ms). Inside that one grid step the search takes feasibility as monotone:
   it keeps the smallest holding period it has seen and the largest failing one below it, and
   reports what fails just below the answer.

Each trial is a whole line run (:func:`~kinetime.line.run.run_line`) at one period, in one
worker; two robots in one die at once at that period is a failing trial, not an error.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

from ..errors import KinetimeError
from .model import Line

#: The scan's grid step (a factor of 1 + this between periods).
SCAN_STEP = 0.05
#: The fastest period's resolution [s].
RESOLUTION = 1e-3
#: Without a period in the line file, the scan goes up to this times the slowest own period.
DEFAULT_SPAN = 1.5

Say = Callable[[str], None]


@dataclass(frozen=True)
class Trial:
    """The line at one period: holds, or the first thing that fails ("tender: II: clearance
    ..." or the die-area conflict)."""

    period: float
    holds: bool
    failure: str = ""


@dataclass(frozen=True)
class Fastest:
    """The search's findings.

    Attributes:
        period: the fastest period that holds [s].
        below: the trial just below it (what binds), or None when it is the slowest robot's
            own period.
        trials: every trial, in the order run.
        lower: the slowest robot's own period [s].
        upper: the scan's upper bound [s].
    """

    period: float
    below: Trial | None
    trials: tuple[Trial, ...]
    lower: float
    upper: float

    def as_dict(self) -> dict:
        """JSON-ready (line.json's ``fastest``)."""
        return {
            "period": self.period,
            "spm": 60.0 / self.period,
            "binding": self.binding,
            "below": None if self.below is None else asdict(self.below),
            "resolution": RESOLUTION,
            "lower": self.lower,
            "upper": self.upper,
            "trials": [asdict(t) for t in self.trials],
            "method": "own period of the slowest robot, then a 5% geometric scan upwards, then "
            "trisection to 1 ms of the first step where the line holds",
        }

    @property
    def binding(self) -> str:
        if self.below is None:
            return "the slowest robot's own period (retiming only stretches)"
        return f"{self.below.failure} at {self.below.period:.4f} s"


def trial(line: Line, period: float) -> Trial:
    """Run the line at ``period`` (the worker's task): holds, or the first failure."""
    from ..allocation.verdict import failed_figures
    from .run import run_line

    try:
        result = run_line(line, period)
    except KinetimeError as exc:  # two robots in one die at this period
        return Trial(period, False, exc.message)
    for name, r in result.robots.items():
        failed = failed_figures(r.standards)
        if failed:
            return Trial(period, False, f"{name}: {failed[0]}")
    return Trial(period, True)


def fastest_period(
    line: Line, pool, width: int = 1, upper: float | None = None, say: Say = lambda _m: None
) -> Fastest:
    """Search the fastest period (see the module's docstring).

    Args:
        line: the line.
        pool: a ``concurrent.futures`` executor for the trials.
        width: how many trials the pool runs at once (the scan's batch).
        upper: the scan's upper bound [s] (default: the line file's period, else 1.5 times the
            slowest robot's own period).

    Raises:
        KinetimeError: the line does not hold at any period up to ``upper``.
    """
    from .run import own_periods

    lower = max(own_periods(line).values())
    upper = max(float(upper or line.period or DEFAULT_SPAN * lower), lower)
    trials: list[Trial] = []

    def run(periods: list[float]) -> list[Trial]:
        found = [f.result() for f in [pool.submit(trial, line, p) for p in periods]]
        trials.extend(found)
        for t in found:
            say(f"period {t.period:.4f} s: {'holds' if t.holds else t.failure}")
        return found

    grid = [lower]
    while grid[-1] * (1 + SCAN_STEP) < upper:
        grid.append(grid[-1] * (1 + SCAN_STEP))
    if upper > grid[-1]:
        grid.append(upper)
    first = None
    for s in range(0, len(grid), max(1, width)):
        batch = run(grid[s : s + max(1, width)])
        holding = [t for t in batch if t.holds]
        if holding:
            first = holding[0]
            break
    if first is None:
        last = trials[-1]
        raise KinetimeError(
            f"the line holds at no period up to {upper:.4f} s (at {last.period:.4f} s: "
            f"{last.failure}); raise the line period or change the robots' offsets",
            str(line.path),
        )
    if first.period == lower:
        return Fastest(lower, None, tuple(trials), lower, upper)
    below = max((t for t in trials if not t.holds and t.period < first.period), key=_period)
    while first.period - below.period > RESOLUTION:
        step = (first.period - below.period) / 3.0
        for t in run([below.period + step, below.period + 2 * step]):
            if t.holds and t.period < first.period:
                first = t
                break
            below = t
    return Fastest(first.period, below, tuple(trials), lower, upper)


def _period(t: Trial) -> float:
    return t.period
