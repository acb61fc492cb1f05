"""The fastest line period: the smallest P_S, at or above the slowest robot's own period, at
which every robot meets standards I-III with the presses at their optimal phases.

How it searches:

1. The slowest robot's own period first: if the line holds there, that robot is the bottleneck
   and nothing faster is possible (retiming only stretches).
2. A scan upwards on a geometric grid of :data:`SCAN_STEP` (5%) steps up to the upper bound (the
   line file's period, else :data:`DEFAULT_SPAN` times the slowest own period), in batches as
   wide as the pool; it stops at the first period where the line holds.
3. The bracket between the last failing and the first holding grid period is narrowed to
   :data:`RESOLUTION` (1 ms), two periods per round whatever the pool's width (so the answer
   does not depend on it): half a resolution either side of the root of the failing figure's
   slack (the smallest separation of two robots' visits to one press [s], or the smallest
   clearance minus margin [m]) by a secant between the bracket's ends, kept 2% inside it; the
   bracket's thirds when the failing figure is a smoothness standard. Inside that one grid step
   the search takes feasibility as monotone: it keeps the smallest holding period it has seen and
   the largest failing one below it, and reports what fails just below the answer.

Each trial is a whole line run (:func:`~kinetime.line.run.run_line`) at one period, in one
worker; two robots in one die at once at that period is a failing trial, not an error.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, wait
from dataclasses import asdict, dataclass

from ..errors import KinetimeError
from .model import Line

#: The scan's grid step (a factor of 1 + this between periods).
SCAN_STEP = 0.05
#: The fastest period's resolution [s].
RESOLUTION = 1e-3
#: Without a period in the line file, the scan goes up to this times the slowest own period.
DEFAULT_SPAN = 1.5
#: Seconds between two progress lines while a batch of trials runs and none ends.
HEARTBEAT = 5.0

Say = Callable[[str], None]


@dataclass(frozen=True)
class Trial:
    """The line at one period: holds, or the first thing that fails ("tender: II: clearance
    ..." or the die-area conflict).

    Attributes:
        period: the line period [s].
        holds: every robot meets standards I-III.
        failure: the first failure, or "".
        kind: what failed: "separation" (two robots in one die), "clearance" (standard II),
            "smoothness" (I or III), or "".
        separation: the smallest time between two robots' visits to one press, less the line's
            ``min_separation`` [s] (< 0: too close), or None.
        clearance: the line's smallest clearance minus margin [m], or None when not swept.
    """

    period: float
    holds: bool
    failure: str = ""
    kind: str = ""
    separation: float | None = None
    clearance: float | None = None

    def slack(self, kind: str) -> float | None:
        """The continuous figure behind ``kind`` (> 0 on the holding side), or None."""
        return {"separation": self.separation, "clearance": self.clearance}.get(kind)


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
            "the first holding step narrowed to 1 ms (secant on the failing figure's slack, "
            "else trisection)",
        }

    @property
    def binding(self) -> str:
        if self.below is None:
            return "the slowest robot's own period: retiming only stretches"
        return f"{self.below.failure} at {self.below.period:.4f} s"


def trial(line: Line, period: float) -> Trial:
    """Run the line at ``period`` (the worker's task): holds, or the first failure."""
    from ..allocation.verdict import failed_figures
    from .plan import smallest_separation, visits
    from .run import finish_line, submit_line

    pending = submit_line(line, period)
    results = {name: f.result() for name, f in pending.futures.items()}
    gap = smallest_separation(visits(line, period, results), period)
    gap = None if gap is None else gap - line.min_separation
    try:
        result = finish_line(pending)
    except KinetimeError as exc:  # two robots in one die at this period
        return Trial(period, False, exc.message, "separation", gap)
    worst = [r.collision.sweep.worst for r in result.robots.values() if r.collision is not None]
    slack = min((w.clearance - w.margin for w in worst if w is not None), default=None)
    for name, r in result.robots.items():
        failed = failed_figures(r.standards)
        if failed:
            kind = "clearance" if not r.standards["II"].passed else "smoothness"
            return Trial(period, False, f"{name}: {failed[0]}", kind, gap, slack)
    return Trial(period, True, "", "", gap, slack)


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
        say(f"trying {', '.join(f'{p:.4f}' for p in periods)} s (robots retimed and checked)")
        found = _collected([pool.submit(trial, line, p) for p in periods], say)
        trials.extend(found)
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
        for t in run(_probes(below, first)):
            if t.holds and t.period < first.period:
                first = t
                break
            below = t
    return Fastest(first.period, below, tuple(trials), lower, upper)


def _collected(futures: list, say: Say) -> list[Trial]:
    """The trials of ``futures``, in their order, each said as it ends, and how many have
    ended every :data:`HEARTBEAT` seconds while none does."""
    start, pending = time.perf_counter(), set(futures)
    while pending:
        ended, pending = wait(pending, timeout=HEARTBEAT, return_when=FIRST_COMPLETED)
        for t in sorted((f.result() for f in ended), key=lambda t: t.period):
            say(f"period {t.period:.4f} s: {'holds' if t.holds else t.failure}")
        if pending and not ended:
            elapsed = time.perf_counter() - start
            say(f"trials: {len(futures) - len(pending)} of {len(futures)} done, {elapsed:.0f} s")
    return [f.result() for f in futures]


def _probes(below: Trial, first: Trial) -> list[float]:
    """Two periods to try inside the bracket: around the root of the failing figure's slack
    (a secant between the bracket's ends, half a resolution either side) when both ends have
    that figure, else the bracket's thirds."""
    lo, hi = below.period, first.period
    a, b = below.slack(below.kind), first.slack(below.kind)
    if a is not None and b is not None and b > a:
        root = lo + (hi - lo) * (-a) / (b - a)
        margin = 0.02 * (hi - lo)
        root = min(max(root, lo + margin), hi - margin)
        half = 0.5 * RESOLUTION
        if hi - lo > 4 * RESOLUTION:
            return [max(lo + half, root - half), min(hi - half, root + half)]
    step = (hi - lo) / 3.0
    return [lo + step, lo + 2 * step]


def _period(t: Trial) -> float:
    return t.period
