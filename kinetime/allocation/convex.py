"""A jerk-optimal time scaling of each district by sequential convex programming
(``--allocation convex``).

The district's path is kept: every sample keeps its value, only its time changes. Take the
original time ``s`` as the path parameter and write the time stretch ``u(s) = dt/ds - 1 >= 0``
(``u = 0``: the original timing, as in the die areas). Then

- the district's duration is ``L + integral u ds``: **linear in u**, so its extra time is one
  linear equality and the period is exact;
- with ``phi = 1 + u`` and ``'`` for d/ds, the jerk is
  ``j = r'''/phi^3 - 3 r'' phi'/phi^4 - r' phi''/phi^4 + 3 r' phi'^2/phi^5``, and the
  integral of ``j^2 dt`` is ``integral j^2 phi ds``.

``u`` is a clamped quintic B-spline on the district whose first and last four coefficients are
zero, so ``u`` and its first three derivatives vanish at both ends: the district joins the die
areas' timing C3. Each step linearises ``j`` in the coefficients around the last iterate (the
weight ``phi`` frozen: a Gauss-Newton step) and solves the quadratic program (the extra time as
an equality, ``0 <= u <= u_max`` at the intervals' midpoints, a damping term) with DAQP;
a step is kept when the model's integral of squared jerk falls, and the damping adapts as
Levenberg-Marquardt's does. The squared-path-speed form of the same problem (``b = 1/phi^2``;
Verscheure et al. 2009, Lipp and Boyd 2014) is what ``CONVEX.md`` describes; in ``u`` the period
constraint is linear rather than convex, which keeps every step a plain QP.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from .choice import Allocation, Choice, DistrictChoice
from .convex_model import COEFFICIENTS, CycleModel, basis
from .convex_steps import solve
from .registry import register
from .scoring import totals

if TYPE_CHECKING:
    from ..run.problem import Problem


@dataclass(frozen=True)
class StretchShape:
    """Increments ``w_I ~ u(x_I)`` at the interval midpoints ``x_I = (I - 1/2) / n_k``, with
    ``u`` the B-spline of :func:`basis` with these coefficients.

    Attributes:
        coefficients: ``u``'s free coefficients, in units of the district's mean stretch.
    """

    kind: ClassVar[str] = "convex"

    coefficients: tuple[float, ...] = ()

    def weights(self, n_intervals: int) -> np.ndarray:
        """w_I, shape (n_intervals,), >= 0, summing to 1."""
        x = (np.arange(n_intervals) + 0.5) / n_intervals
        u = np.maximum(basis(x)[0] @ np.asarray(self.coefficients, dtype=float), 0.0)
        return u / u.sum()

    def check(self, label: str) -> None:
        from ..errors import TimingError

        c = np.asarray(self.coefficients, dtype=float)
        if len(c) != COEFFICIENTS - 8 or not np.all(np.isfinite(c)):
            raise TimingError(
                f"{label}: a convex shape needs {COEFFICIENTS - 8} finite coefficients"
            )
        if not np.any(c > 0):
            raise TimingError(f"{label}: a convex shape's coefficients must not all be <= 0")

    def report(self) -> dict:
        return {"shape": list(self.coefficients)}

    def text(self) -> str:
        return f"convex time stretch ({COEFFICIENTS - 8} coefficients)"


@dataclass(frozen=True)
class Stretches:
    """Every district's optimised stretch (see the module's description).

    Attributes:
        params: per district, in cycle order: the given parameters with the stretch as their
            shape and no ignored samples.
        given: the given parameters, per district.
        steps: the QP steps taken.
        kept: what the steps kept, in words (the presses' bounds, the columns' limits, and
            what could not be kept).
    """

    params: tuple
    given: tuple
    steps: int
    kept: str


def stretches(problem: Problem, given: list) -> Stretches:
    """Every district's stretch, optimised at once over the cycle."""
    base = problem.timing(given)
    model = CycleModel(problem, base, totals(problem)[1])
    c, steps, unmet = solve(model)
    params = tuple(
        replace(d.params, ignore=0, shape=StretchShape(tuple(map(float, x))))
        for d, x in zip(base.districts, model.split(c), strict=True)
    )
    kept = f"{len(model.low)} line times where the presses are open above the robot"
    torque = {
        "strict": " and the joints' torque limits",
        "relaxed": " and the joints' torque limits (no worse than the original where it is not)",
    }.get(model.limit_torque, "")
    kept += f", every column's |v|, |a| and |j| limits{torque}" if model.limit_columns else ""
    kept += "".join(f"; {what} could not be kept" for what in unmet)
    return Stretches(params, tuple(d.params for d in base.districts), steps, kept)


def choose(problem: Problem, given: list, dt_out: float, tune: bool) -> Choice:
    """``--allocation convex``: every district's stretch optimised (see the module's
    description); ``tune`` is not used."""
    from .choice import judged_choice
    from .scoring import Window, largest_ignore

    start = time.perf_counter()
    found = stretches(problem, given)
    base, total_j2 = problem.timing(given), totals(problem)[1]
    rows = []
    for k, (d, params) in enumerate(zip(base.districts, found.params, strict=True)):
        win = Window(problem, d, largest_ignore(problem, base, k))
        change = float(np.sum((win.score(params).j2 - win.orig_j2) / total_j2))
        rows.append(DistrictChoice(k, params, d.params, change, None, None))
    return judged_choice(
        problem,
        "convex",
        found.params,
        found.given,
        dt_out,
        tuple(rows),
        found.steps,
        time.perf_counter() - start,
        "time stretch u = dt/ds - 1 a C3 quintic B-spline per district, minimising the "
        f"relative integral of squared jerk by Gauss-Newton QP steps (DAQP); {found.kept}; "
        "no ignored samples",
    )


CONVEX = register(
    Allocation(
        "convex",
        "a jerk-optimal time stretch per district by sequential convex programming (DAQP)",
        choose,
        needs_visits=True,
    )
)
