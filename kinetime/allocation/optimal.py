"""A jerk-optimal time allocation, beyond the paper's normal curve (``--allocation optimal``).

Each district's increments follow a :class:`SmoothShape`: a smooth positive shape with a few
coefficients that starts and ends at zero with zero slope, so the district joins the die-area
timing smoothly and no sample needs to be ignored; the increments sum to the district's extra
time by construction. The coefficients minimise the district's integral of squared jerk over all
channels and joints (each relative to its original total), scored on the same window refit as the
search of step 7 (:mod:`.scoring`). Every sample keeps its value, like the paper.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ..method.timing import DistrictParams
from .choice import Allocation, Choice, DistrictChoice
from .registry import register

if TYPE_CHECKING:
    from ..run.problem import Problem

#: Coefficients of the smooth shape (Legendre degrees 0 .. N-1; degree 0 only scales).
COEFFICIENTS = 5
#: Iterations of the optimiser per district.
MAX_EVALUATIONS = 220


@dataclass(frozen=True)
class SmoothShape:
    """``w(x) ~ sin^2(pi x) exp(sum c_k P_k(2x - 1))`` at the interval midpoints
    ``x = (I - 1/2) / n_k``, with Legendre polynomials P_k.

    It is positive, starts and ends at zero with zero slope (so the district joins the die-area
    timing without a jump in the intervals or their rate), and sums to 1.

    Attributes:
        coefficients: the c_k (none, or all zero: a raised-cosine bell).
    """

    kind: ClassVar[str] = "optimal"

    coefficients: tuple[float, ...] = ()

    def weights(self, n_intervals: int) -> np.ndarray:
        """w_I, shape (n_intervals,), positive, summing to 1."""
        x = (np.arange(n_intervals) + 0.5) / n_intervals
        c = np.asarray(self.coefficients, dtype=float)
        log = np.polynomial.legendre.legval(2 * x - 1, c) if len(c) else 0 * x
        w = np.sin(np.pi * x) ** 2 * np.exp(log - np.max(log))
        return w / w.sum()

    def check(self, label: str) -> None:
        from ..errors import TimingError

        if not np.all(np.isfinite(self.coefficients)):
            raise TimingError(f"{label}: shape coefficients {self.coefficients} must be finite")

    def report(self) -> dict:
        return {"shape": list(self.coefficients)}

    def text(self) -> str:
        return "smooth shape c " + ", ".join(f"{c:.3f}" for c in self.coefficients[1:])


def optimise(
    problem: Problem, given: list[DistrictParams], dt_out: float, tune: bool = True
) -> Choice:
    """The optimal allocation of every district (see the module's description); ``tune`` is
    not used: the shape is always optimised."""
    from scipy.optimize import minimize

    from .choice import judged_choice
    from .scoring import Window, largest_ignore, totals

    start = time.perf_counter()
    base = problem.timing(given)
    total_a2, total_j2 = totals(problem)
    chosen, rows, evaluations = [], [], 0
    for k, d in enumerate(base.districts):
        win = Window(problem, d, largest_ignore(problem, base, k))

        def objective(c, win=win, d=d):
            nonlocal evaluations
            evaluations += 1
            f = win.score(_smooth(d.params, c))
            return float(
                np.sum((f.j2 - win.orig_j2) / total_j2)
                + 1e-3 * np.sum((f.a2 - win.orig_a2) / total_a2)
            )

        res = minimize(
            objective,
            np.zeros(COEFFICIENTS - 1),
            method="Powell",
            options={"maxfev": MAX_EVALUATIONS, "xtol": 1e-3, "ftol": 1e-6},
        )
        chosen.append(_smooth(d.params, res.x))
        rows.append(DistrictChoice(k, chosen[-1], d.params, float(res.fun), None, None))
    choice = judged_choice(
        problem,
        "optimal",
        tuple(chosen),
        tuple(d.params for d in base.districts),
        dt_out,
        tuple(rows),
        evaluations,
        time.perf_counter() - start,
        "increments w ~ sin^2(pi x) exp(sum c_k P_k(2x - 1)), minimising the relative "
        "integral of squared jerk over channels and joints; no ignored samples",
    )
    return choice


def choose(problem: Problem, given: list[DistrictParams], dt_out: float, tune: bool) -> Choice:
    """``--allocation optimal``: the optimal shape (:func:`optimise`), or where it is predicted
    to fail, the best passing shape (:func:`_fallback`)."""
    choice = optimise(problem, given, dt_out, tune)
    return choice if choice.report.verdict.passed else _fallback(problem, given, dt_out, choice)


def _fallback(
    problem: Problem, given: list[DistrictParams], dt_out: float, optimal: Choice
) -> Choice:
    """Where the optimal shape is predicted to fail (standards I, III or ``max_die_move``):
    the normal curve's search (which weighs the warp per district), when its choice is
    predicted to pass; else the optimal shape, kept, and saying so."""
    from .search import search

    failed = "; ".join(optimal.report.verdict.failed[:2])
    searched = search(problem, given, dt_out)
    if searched.report.verdict is not None and searched.report.verdict.passed:
        kept = f"the normal search's choice: the optimal shape is predicted to fail ({failed})"
        return replace(searched, report=replace(searched.report, allocation="optimal", kept=kept))
    kept = (
        f"optimal, predicted to fail ({failed}): kept, as the normal search found no passing "
        "shape either"
    )
    return replace(optimal, report=replace(optimal.report, kept=kept))


def _smooth(params: DistrictParams, c) -> DistrictParams:
    return replace(params, ignore=0, shape=SmoothShape((0.0, *map(float, c))))


OPTIMAL = register(
    Allocation(
        "optimal",
        "a jerk-optimal smooth allocation per district (the normal search's choice where it is "
        "predicted to fail and that passes)",
        choose,
    )
)
