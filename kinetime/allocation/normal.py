"""The paper's allocation: each district's increments follow the normal curve, Eq. (4)-(7)
(:class:`~kinetime.method.timing.NormalCurve`); its parameters are searched (step 7,
:mod:`.search`), or run as given with ``--no-tune`` (a move beyond ``max_die_move`` then fails
the result's check: exit 1, the bound named)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..method.timing import DistrictParams
from .choice import Allocation, Choice
from .registry import register

if TYPE_CHECKING:
    from ..run.problem import Problem


def choose(problem: Problem, given: list[DistrictParams], dt_out: float, tune: bool) -> Choice:
    """The searched parameters, or the given ones when ``tune`` is False (with ignored
    samples, judged once: the final run takes that evaluation and reports their die-area move
    against ``max_die_move``)."""
    if tune:
        from .search import search

        return search(problem, given, dt_out, warp=problem.warp)
    if any(p.ignore for p in given):  # without ignored samples the die areas keep their samples
        from .verdict import judge

        return Choice(tuple(given), judged=judge(problem, given, dt_out).evaluation)
    return Choice(tuple(given))


NORMAL = register(
    Allocation(
        "normal",
        "the paper's normal curve per district (its sigma, mu, ignore searched unless --no-tune)",
        choose,
        falls_back=True,
    )
)
