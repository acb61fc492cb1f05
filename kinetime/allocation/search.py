"""Step 7 as a search: per district, the normal-curve parameters that keep standards I and III
and the die-area motion within ``max_die_move``, and then have the least RMS jerk (f2), then the
least RMS acceleration (f1), over all channels and joints.

Each district is scored on its own window (:class:`~.scoring.Window`): a coordinate search with
the joints' samples refitted (cheap), the best few scored again with the joints from IK. The
combinations of the districts' finalists are ranked by the standard III they predict; the best
few are then judged whole by exactly the final run's standards (:func:`~.verdict.judge`), and so
are the given (e.g. the paper's) parameters unless a judged set already passes with a lower f2
score: the best verdict is kept, the least f2 score among equals, so the search never does worse
than the given parameters. Should no judged set keep the die areas within ``max_die_move``, the
given parameters without ignored samples are judged too.

``max_die_move`` (and the cell's ``min_speed``) is a constraint on the finalists, the
combinations and the verdict, not on the coordinate search's path (which follows a_max, j_max
and the sharpness): where the limit does not bind, the search visits and chooses what it would
without it.

The curve's shape depends only on t_i / sigma and mu / sigma, so t_i = t_j stay at the given
values (8, the paper's) and sigma and mu are searched, with the ignored samples.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import IKError, TimingError
from ..method.path_speed import slowness
from ..method.standards import SHARPNESS_LIMIT, SHARPNESS_SLACK
from ..method.timing import DistrictParams, NormalCurve
from ..run.problem import Problem
from .choice import Choice
from .combining import choose_combination
from .scoring import Window, die_move_excess, largest_ignore, moves_by_unit, totals, whole_score
from .verdict import Verdict, judge
from .warp import WarpShape, warped

#: Starting shapes of the coordinate search: sigma (t_i = t_j = 8) and ignored samples.
START_SIGMAS = (1.0, 2.0, 3.2)
START_IGNORES = (0, 100, 200)
#: Rounds of the coordinate search (steps halve each round).
ROUNDS = 3
#: Candidates a district's coordinate search may try (a count, not a time: the same input gives
#: the same choice on any machine).
MAX_CANDIDATES = 22
#: Candidates per district scored again with the joints from IK.
TOP = 2


@dataclass(frozen=True)
class _Scored:
    """A candidate's figures over its district's window."""

    violation: float  # 0 when feasible: sum of the excesses over a_max, j_max, sharpness
    rel_j2: float  # change of integral j^2 over the original totals, summed over columns
    rel_a2: float
    a2: np.ndarray | None
    j2: np.ndarray | None
    moved: dict[str, float] | None  # largest move of an ignored sample per unit
    worst: float = 0.0  # the largest change of integral j^2 of one column over its total
    die_excess: float = 0.0  # how far the moves exceed max_die_move (relative; 0 within)

    @property
    def key(self) -> tuple:
        return (
            self.violation > 0,
            self.violation if self.violation > 0 else self.rel_j2,
            self.rel_a2,
        )

    @property
    def final_key(self) -> tuple:
        """Within max_die_move first, then :attr:`key`."""
        return (self.die_excess > 0, self.die_excess, *self.key)

    @property
    def worst_key(self) -> tuple:
        return (
            self.die_excess > 0,
            self.die_excess,
            self.violation > 0,
            self.violation if self.violation > 0 else self.worst,
            self.rel_j2,
        )


_FAILED = _Scored(np.inf, np.inf, np.inf, None, None, None, np.inf)


class _Scorer:
    """Scores candidates on their windows against the limits; counts what it scored."""

    def __init__(self, problem: Problem, dt_out: float) -> None:
        m, cols = problem.metrics, problem.measured
        self.problem, self.dt_out = problem, dt_out
        self.totals = totals(problem)
        self.a_max = np.array([problem.limits.a_max[n] for n in problem.names])
        self.j_max = np.array([problem.limits.j_max[n] for n in problem.names])
        self.sharp = np.maximum(SHARPNESS_LIMIT, SHARPNESS_SLACK * m.sharpness[cols])
        self.units = [problem.units.get(n, "") for n in problem.names]
        self.solver = problem.ik_solver() if problem.robot is not None else None
        self.counts = {"refit": 0, "ik": 0, "judged": 0}
        #: the output step where finalists are scored with the joints from IK (robot runs)
        self.ik_step = dt_out if self.solver is not None else None

    def score(self, win: Window, p: DistrictParams, dt_out: float | None = None) -> _Scored:
        """The candidate's figures; with ``dt_out``, the joints from IK on that grid."""
        with_ik = dt_out is not None and self.solver is not None
        self.counts["ik" if with_ik else "refit"] += 1
        try:
            f = win.score(p, self.solver if with_ik else None, dt_out)
        except (IKError, ValueError):
            return _FAILED
        moved = moves_by_unit(f.moves, self.units)
        excess = (
            np.maximum(f.a_peak / self.a_max - 1, 0).sum()
            + np.maximum(f.j_peak / self.j_max - 1, 0).sum()
            + np.maximum(f.sharpness / self.sharp - 1, 0).sum()
        )
        die = die_move_excess(moved, self.problem.max_die_move)
        die += slowness(win.dt, win.district, p, self.problem.min_speed)
        change = (f.j2 - win.orig_j2) / self.totals[1]
        rel_a2 = float(np.sum((f.a2 - win.orig_a2) / self.totals[0]))
        return _Scored(
            float(excess),
            float(np.sum(change)),
            rel_a2,
            f.a2,
            f.j2,
            moved,
            float(change.max()),
            die,
        )

    def judge(self, params) -> Verdict | None:
        """The final run's verdict of whole parameters, None when they make no retime."""
        self.counts["judged"] += 1
        try:
            return judge(self.problem, params, self.dt_out, self.solver)
        except (IKError, TimingError, ValueError):
            return None


def search(
    problem: Problem,
    given: list[DistrictParams],
    dt_out: float,
    warp: bool = True,
    extra: tuple[DistrictParams, ...] = (),
    name: str = "normal",
) -> Choice:
    """Choose each district's parameters (see the module's description).

    Args:
        problem: the prepared original cycle.
        given: the cell's per-district parameters (the paper's, say), or none.
        dt_out: the output grid step [s].
        warp: weigh each district's path-exact warp (:mod:`.warp`) against the normal curve;
            the choice's ``without_warp`` then judges the normal-curve finalists alone (what
            ``warp=False`` chooses, with no district searched again).
        extra: per district, one more finalist of another allocation (say the convex
            stretch), weighed with the others; ``without_warp`` leaves it out too.
        name: the allocation reported.
    """
    start = time.perf_counter()
    windows, scorer = _windows_and_scorer(problem, given, dt_out)
    given_params = tuple(w.district.params for w in windows)
    per_district = []
    for k, p in enumerate(given_params):
        found = _normal_finalists(windows[k], p, scorer, dt_out)
        if warp:
            warped_p, warped_score = _warp_finalist(windows[k], scorer, dt_out)
            found[warped_p] = warped_score
        if extra:
            found[extra[k]] = scorer.score(windows[k], extra[k], scorer.ik_step)
        per_district.append((p, found))
    given_f2 = whole_score(problem, given_params, dt_out)
    choice = choose_combination(per_district, windows, scorer, given_f2, start, name, extra)
    # the fallbacks where standard II fails: without the warps (which know nothing of the
    # presses), then without the other allocation's finalists too: the normal curve's alone
    levels = [lambda p: isinstance(p.shape, WarpShape)] if warp else []
    levels += [lambda p: isinstance(p.shape, WarpShape) or p in extra] if extra else []
    fall = _fallback(per_district, levels, given_f2, name, (windows, scorer))
    return choice if fall is None else replace(choice, without_warp=fall)


def _windows_and_scorer(
    problem: Problem, given: list[DistrictParams], dt_out: float
) -> tuple[list[Window], _Scorer]:
    """Every district's window (sized for the most samples it may ignore) and a scorer."""
    base = problem.timing(given)  # the districts, their extra time, the given parameters
    windows = [
        Window(problem, d, largest_ignore(problem, base, k)) for k, d in enumerate(base.districts)
    ]
    return windows, _Scorer(problem, dt_out)


def _fallback(per_district, levels: list, given_f2: float, name: str, context: tuple):
    """The :class:`Fallback` without the finalists ``levels[0]`` drops (a predicate), itself
    falling back on the next level; None without levels."""
    if not levels:
        return None
    drop = levels[0]
    kept = tuple(
        (g, {p: f for p, f in scored.items() if not drop(p)}) for g, scored in per_district
    )
    then = _fallback(kept, levels[1:], given_f2, name, context)
    return Fallback(kept, given_f2, name, then, context, dict(context[1].counts))


@dataclass(frozen=True)
class Fallback:
    """A search's choice among fewer of its finalists (without the warps, say), made when
    called: where the districts it chose fail standard II. Called, it combines the finalists
    on the search's own windows; sent to another process (a line's worker), it keeps the
    finalists' figures and what the search counted, not the windows, and :meth:`again` makes
    the same choice there from the problem, with no district scored again.

    Attributes:
        kept: per district, the given parameters and the finalists kept, with their figures.
        given_f2: the given parameters' whole f2 score (:func:`~.scoring.whole_score`).
        name: the allocation reported.
        then: the next level's fallback (fewer finalists still), or None.
    """

    kept: tuple
    given_f2: float
    name: str
    then: Fallback | None
    _context: tuple | None = field(default=None, repr=False)  # (windows, scorer)
    _counts: dict = field(default_factory=dict, repr=False)  # the search's scorer's, at its end

    def __call__(self) -> Choice:
        if self._context is None:
            raise RuntimeError("a fallback sent from its search's process: call again(problem)")
        windows, scorer = self._context
        found = choose_combination(
            self.kept, windows, scorer, self.given_f2, time.perf_counter(), self.name
        )
        if self.then is None:
            return found
        return replace(found, without_warp=replace(self.then, _context=self._context))

    def again(self, problem: Problem, dt_out: float) -> Choice:
        """The same choice as a call in the search's process, made from ``problem`` (the
        same prepared cycle): the windows and scorer made again, the scorer's counts the
        search's."""
        windows, scorer = _windows_and_scorer(problem, [g for g, _ in self.kept], dt_out)
        scorer.counts.update(self._counts)
        return replace(self, _context=(windows, scorer))()

    def __getstate__(self) -> dict:
        """Pickled without the windows and the scorer."""
        return {**self.__dict__, "_context": None}


def _normal_finalists(
    win: Window, given_p: DistrictParams, scorer: _Scorer, dt_out: float
) -> dict[DistrictParams, _Scored]:
    """A district's normal-curve finalists and their scores: the least f2 overall, the least
    rise of the worst column (standard III is per column: a joint that hardly moves elsewhere
    rises most) and the given parameters; scored again with IK on robot runs."""
    scored = _district_search(win, given_p, scorer)
    by_sum = sorted(scored, key=lambda p: scored[p].final_key)[:TOP]
    by_worst = sorted(scored, key=lambda p: scored[p].worst_key)[:1]
    finalists = list(dict.fromkeys([*by_sum, *by_worst, given_p]))
    if scorer.solver is None:
        return {p: scored[p] for p in finalists}
    return {p: scorer.score(win, p, dt_out) for p in finalists}


def _warp_finalist(win: Window, scorer: _Scorer, dt_out: float) -> tuple[DistrictParams, _Scored]:
    """The district's path-exact warp (:mod:`.warp`) and its score (with IK on robot runs)."""
    p = warped(win.problem, win.district)
    return p, scorer.score(win, p, scorer.ik_step)


def _district_search(win: Window, given_p: DistrictParams, scorer: _Scorer) -> dict:
    """Coordinate search of one district's parameters; every candidate's score."""
    scored: dict[DistrictParams, _Scored] = {}

    def add(p: DistrictParams) -> None:
        c = p.shape
        if p.ignore > win.ig_max or p.ignore < 0 or abs(c.mu) >= 0.8 * min(c.t_i, c.t_j):
            return
        if p not in scored and len(scored) < MAX_CANDIDATES:
            scored[p] = scorer.score(win, p)

    def curve(p: DistrictParams, **change) -> DistrictParams:
        return replace(p, shape=replace(p.shape, **change))

    scored[given_p] = scorer.score(win, given_p)  # whatever the budget
    # the search varies the normal curve; another shape given starts from the default curve
    start = given_p if isinstance(given_p.shape, NormalCurve) else DistrictParams()
    for sigma in START_SIGMAS:
        for ignore in START_IGNORES:
            add(replace(curve(start, mu=0.0, sigma=sigma), ignore=min(ignore, win.ig_max)))
    factor, ig_step, mu_step = 1.4, 50, 1.0
    for _ in range(ROUNDS):
        best = min(scored, key=lambda p: scored[p].key)
        if not isinstance(best.shape, NormalCurve):
            best = start
        s = best.shape
        for cand in (
            curve(best, sigma=s.sigma / factor),
            curve(best, sigma=s.sigma * factor),
            replace(best, ignore=best.ignore - ig_step),
            replace(best, ignore=best.ignore + ig_step),
            curve(best, mu=s.mu - mu_step),
            curve(best, mu=s.mu + mu_step),
        ):
            add(cand)
        factor, ig_step, mu_step = np.sqrt(factor), max(ig_step // 2, 10), mu_step / 2
    return scored
