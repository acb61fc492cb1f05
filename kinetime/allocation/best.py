"""The allocation that takes the best (``--allocation best``, the default): per district,
among the registered allocations' candidates (the normal curve's finalists of step 7's search,
the path-exact warp and the convex stretch of :mod:`.convex`), the combination with the lowest
f2 score that holds standards I and III and ``max_die_move`` and whose timing keeps the upper
dies above the robot (as the die visits predict standard II), judged whole by exactly the final
run's standards (:mod:`.search`'s judging, with the convex stretch as one more finalist per
district, and the best-predicted combinations without it and with it everywhere both judged).

Neither path-exact candidate wins everywhere: on example-robot-data's UR10 the convex stretch's
f2 score is 6.194 against the warp's 6.219, and the warp in one district with the convex
stretch in the other 6.238; on press7 the warps bring the upper dies down on the robot and the
convex stretch (7.320) wins. Where the chosen districts are not all the normal curve's and the
final run fails standard II, the run falls back on the same without the warps, then on the
normal curve's finalists alone (the choice's ``without_warp``). With ``--no-tune`` the given
parameters run as they are, as ``--allocation normal`` runs them.

Where a press with an upper die has ``phase_deg = "auto"``, its phase is chosen for the retimed
motion afterwards, so the convex stretch would have no bound from it; there the default weighs
the normal curve and the warp only (``--allocation normal``'s search), and costs what it does.
On example-robot-data's TIAGo cell (one pair of runs, alternating) that was 5.7 s of compute
against 8.0 s with the convex stretch, for an f2 score 1% higher (9.133 against 9.041).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..method.timing import DistrictParams
from .choice import Allocation, Choice
from .normal import choose as normal_choose
from .registry import register

if TYPE_CHECKING:
    from ..run.problem import Problem


def choose(problem: Problem, given: list[DistrictParams], dt_out: float, tune: bool) -> Choice:
    """The best-judged combination of every allocation's candidates per district (the given
    parameters as they are when ``tune`` is False)."""
    if not tune:
        return normal_choose(problem, given, dt_out, tune)
    from .convex import stretches
    from .search import search

    if problem.auto_phased:  # the presses phased afterwards: the convex stretch is blind
        return search(problem, given, dt_out, warp=problem.warp, name="best")
    found = stretches(problem, given)
    return search(problem, given, dt_out, warp=problem.warp, extra=found.params, name="best")


BEST = register(
    Allocation(
        "best",
        "per district the lowest f2 among the normal curve's finalists, the warp and the "
        "convex stretch that holds standards I and III (the default)",
        choose,
        needs_visits=True,
        falls_back=True,
    )
)
