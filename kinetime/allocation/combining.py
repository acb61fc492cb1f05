"""Step 7's last stage: the combinations of the districts' finalists ranked by what their
windows predict, the best few judged whole by exactly the final run's standards
(:func:`~.verdict.judge`), and the best verdict kept (:func:`choose_combination`).

A combination whose timing brings an upper die down on the robot (the die visits' prediction of
standard II, :func:`~kinetime.run.press_windows.die_clearance`) is judged only when none clears.
With another allocation's finalists (the default's convex stretch), the best-predicted
combinations without them, with them in every district and with them in some are all judged.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ..errors import TimingError
from ..method.limits import still as still_channels
from ..method.standards import F_TOLERANCE
from ..run.press_windows import die_clearance
from ..run.problem import Problem
from .choice import Choice, ChoiceReport, DistrictChoice
from .verdict import Verdict

#: Combinations of the districts' finalists judged whole, best predicted first, until one passes.
MAX_JUDGED = 3


def choose_combination(
    per_district, windows, scorer, given_f2: float, start: float, name: str, extra=()
) -> Choice:
    """The best-judged combination of the districts' finalists (``per_district``: the given
    parameters and the scored finalists, per district; ``scorer``: the search's, which judges);
    ``start`` is when the search began (perf_counter [s]). With ``extra`` (another
    allocation's finalists), the best-predicted combinations are judged until one without them,
    one with them in every district and one with them in some pass (the windows' prediction
    may rank any first, and each district's prediction misses how the whole refit joins them:
    on example-robot-data's UR10 the convex stretch in both districts is best, in one of them
    worse than in none; on its TIAGo, with the phases written in, the mix is best)."""
    problem = scorer.problem
    given_params = tuple(g for g, _ in per_district)
    verdicts: dict[tuple, Verdict | None] = {}
    kinds = {"none"}  # of each kind, the best-predicted combination that passes
    if extra:
        kinds |= {"all", "some"} if len(given_params) > 1 else {"all"}
    passing: set[str] = set()
    shut = []  # combinations whose timing brings an upper die down on the robot
    for combo in _ranked_combinations(per_district, windows, scorer.totals, problem):
        kind = _kind(combo, extra)
        if len(verdicts) >= MAX_JUDGED * len(kinds) or kind in passing:
            continue
        if not _dies_clear(problem, combo):
            shut.append(combo)
            continue
        verdicts[combo] = scorer.judge(combo)
        if verdicts[combo] is not None and verdicts[combo].passed:
            passing.add(kind)
            if kinds <= passing:
                break
    for combo in shut[: MAX_JUDGED * len(kinds)] if not passing else ():
        verdicts[combo] = scorer.judge(combo)  # none clears: the least bad of them all
    if _given_may_win(verdicts, given_params, given_f2):
        verdicts.setdefault(given_params, scorer.judge(given_params))
    if not any(v is not None and v.die_move.within for v in verdicts.values()):
        # the last resort keeps every die-area sample: the die areas keep their motion
        kept_all = tuple(replace(g, ignore=0) for g in given_params)
        verdicts.setdefault(kept_all, scorer.judge(kept_all))
    judged = {c: v for c, v in verdicts.items() if v is not None}
    if not judged:
        raise TimingError("no candidate parameters make a retime; check the die areas", "search")
    chosen = min(judged, key=lambda c: judged[c].key())
    return Choice(
        chosen,
        _report(per_district, chosen, judged, given_f2, scorer, time.perf_counter() - start, name),
    )


def _kind(combo: tuple, extra: tuple) -> str:
    """Whether ``combo`` takes the other allocation's finalist in "none", "all" or "some" of
    its districts."""
    taken = sum(p in extra for p in combo)
    return "none" if not taken else "all" if taken == len(combo) else "some"


def _dies_clear(problem: Problem, combo: tuple) -> bool:
    """Whether the combination's timing keeps every upper die of the problem's visits above
    the robot at every sample (:func:`~kinetime.run.press_windows.die_clearance`; True where
    it makes no timing: judging says so)."""
    if not problem.visits:
        return True
    try:
        times = problem.timing(list(combo)).times
    except TimingError:
        return True
    return not die_clearance(problem.visits, times, problem.line_period)


def _ranked_combinations(per_district, windows, totals_, problem: Problem) -> list[tuple]:
    """The combinations of the districts' finalists, best first by the standard III they predict
    (f1 and f2 within F_TOLERANCE, the windows' violations), then by the least f2, f1."""
    m, cols, period_s = problem.metrics, problem.measured, problem.line_period
    orig_a2 = sum(w.orig_a2 for w in windows)
    orig_j2 = sum(w.orig_j2 for w in windows)
    still = still_channels(m.span[cols], m.f2[cols])
    keyed = []
    for combo in _combinations([list(scored) for _, scored in per_district]):
        parts = [per_district[k][1][p] for k, p in enumerate(combo)]
        if any(part.a2 is None for part in parts):
            continue
        a2 = totals_[0] - orig_a2 + sum(part.a2 for part in parts)
        j2 = totals_[1] - orig_j2 + sum(part.j2 for part in parts)
        f1 = np.sqrt(np.maximum(a2, 0) / period_s) / np.maximum(m.f1[cols], 1e-300)
        f2 = np.sqrt(np.maximum(j2, 0) / period_s) / np.maximum(m.f2[cols], 1e-300)
        excess = float(
            np.sum(np.maximum(f1[~still] - 1 - F_TOLERANCE, 0))
            + np.sum(np.maximum(f2[~still] - 1 - F_TOLERANCE, 0))
            + sum(part.violation + part.die_excess for part in parts)
        )
        key = (excess > 0, excess, float(np.sum(f2[~still])), float(np.sum(f1[~still])))
        keyed.append((key, combo))
    return [combo for _, combo in sorted(keyed, key=lambda kc: kc[0])]


def _combinations(options: list[list]) -> list[tuple]:
    out = [()]
    for opts in options:
        out = [c + (o,) for c in out for o in opts]
    return out


def _given_may_win(verdicts: dict, given: tuple, given_f2: float) -> bool:
    """Whether the given parameters need judging: unless a judged set already passes everything
    with an f2 score at most theirs (the score needs no IK; the verdict does)."""
    passing = [v.f2_score for v in verdicts.values() if v is not None and v.passed]
    return given not in verdicts and not (passing and min(passing) <= given_f2)


def _kept(chosen: tuple, given: tuple, judged: dict) -> str:
    """Which parameters were kept, and why the given ones when they were."""
    others = [v for c, v in judged.items() if c != given]
    if chosen != given:
        return "chosen"
    if not others:
        return "given"
    if judged[given].key()[:2] < min(v.key() for v in others)[:2]:
        return "given (a better verdict)"
    return "given (they did better on f2)"


def _report(per_district, chosen, judged, given_f2, scorer, seconds, name: str) -> ChoiceReport:
    given_params = tuple(g for g, _ in per_district)
    rows = []
    for k, ((given_p, scored), p) in enumerate(zip(per_district, chosen, strict=True)):
        mine = scored.get(p)
        rows.append(
            DistrictChoice(
                k,
                p,
                given_p,
                mine.rel_j2 if mine else None,
                scored[given_p].rel_j2,
                mine.moved if mine else None,
            )
        )
    c = scorer.counts
    return ChoiceReport(
        allocation=name,
        candidates=c["refit"] + c["ik"],
        candidates_with_ik=c["ik"],
        candidates_judged=c["judged"],
        seconds=seconds,
        kept=_kept(chosen, given_params, judged),
        f2_score_chosen=judged[chosen].f2_score,
        f2_score_given=given_f2,
        verdict=judged[chosen],
        districts=tuple(rows),
        note="t_i = t_j are kept (only t_i/sigma and mu/sigma shape the curve); f2 scores "
        "are sums over channels and joints of f2 after / f2 before (joints from the refit of "
        "their samples); the verdict is the final run's standards I, III and max_die_move",
    )
