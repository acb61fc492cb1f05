"""The allocation that takes the best (``--allocation best``, the default): per district,
among the normal curve's finalists of step 7's search and the convex stretch
(:mod:`.convex`), the combination with the lowest f2 score that holds standards I and III and
``max_die_move``, judged whole by exactly the final run's standards (:mod:`.search`'s judging,
with the convex stretch as one more finalist per district).

The path-exact warp (:mod:`.warp`) is not weighed here: the convex stretch is the same kind of
retime (every sample kept, only its time changed, C3 at the die areas), optimised with the
presses' line-time bounds and the columns' limits that the warp ignores. Measured on the shipped
examples, weighing the warp too gained 0.0045 of f2 score on feeder5 (6.5951 against 6.5996)
and nothing on press7, where the warped choice failed standard II and cost a second final run.

Where the chosen districts are not all the normal curve's and the final run fails standard II,
the run falls back on the normal curve's finalists alone (the choice's ``without_warp``). With
``--no-tune`` the given parameters run as they are, as ``--allocation normal`` runs them.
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

    found = stretches(problem, given)
    return search(problem, given, dt_out, warp=False, extra=found.params, name="best")


BEST = register(
    Allocation(
        "best",
        "per district the lowest f2 among the normal curve's finalists and the convex stretch "
        "that holds standards I and III (the default)",
        choose,
        needs_visits=True,
    )
)
