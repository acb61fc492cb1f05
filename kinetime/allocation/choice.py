"""What a chooser returns: the districts' parameters and what it saw (:class:`Choice`), and the
interface every allocation implements (:class:`Allocation`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..method.timing import DistrictParams
from .scoring import whole_score
from .verdict import Verdict, judge

if TYPE_CHECKING:
    from ..run.evaluation import Evaluation
    from ..run.problem import Problem


@dataclass(frozen=True)
class DistrictChoice:
    """One district's chosen and given parameters, and their scores on its window.

    Attributes:
        district: its index, in cycle order.
        chosen: the parameters chosen.
        given: the parameters given (the cell's, or the defaults).
        f2_change_chosen: change of integral j^2 over the original totals, summed over the
            measured columns, of the chosen parameters (None when not scored).
        f2_change_given: the same of the given ones.
        die_move_chosen: the chosen parameters' largest move of an ignored sample on the window,
            per unit {"m": .., "rad": ..} (None when not scored).
    """

    district: int
    chosen: DistrictParams
    given: DistrictParams
    f2_change_chosen: float | None = None
    f2_change_given: float | None = None
    die_move_chosen: dict[str, float] | None = None

    def as_dict(self) -> dict:
        return {
            "district": self.district,
            "chosen": self.chosen.report(),
            "given": self.given.report(),
            "chosen_text": _text(self.chosen),
            "given_text": _text(self.given),
            "f2_change_chosen": self.f2_change_chosen,
            "f2_change_given": self.f2_change_given,
            "die_move_chosen": self.die_move_chosen,
        }


def _text(p: DistrictParams) -> str:
    return f"{p.shape.text()}, ignore {int(p.ignore)}"


@dataclass(frozen=True)
class ChoiceReport:
    """What a chooser saw.

    Attributes:
        allocation: its name.
        candidates: parameter sets scored (window refits, and those with IK).
        candidates_with_ik: of those, scored with the joints from IK.
        candidates_judged: whole retimes judged by the final run's standards.
        seconds: time taken [s].
        kept: "chosen", or why another set was kept.
        f2_score_chosen: sum over the measured names of f2 after / before, chosen parameters.
        f2_score_given: the same of the given parameters.
        verdict: the chosen parameters' verdict by the final run's standards I and III and
            ``max_die_move`` (None when not judged).
        districts: per district.
        note: how the scores are made.
    """

    allocation: str
    candidates: int
    candidates_with_ik: int
    candidates_judged: int
    seconds: float
    kept: str
    f2_score_chosen: float
    f2_score_given: float
    verdict: Verdict | None
    districts: tuple[DistrictChoice, ...]
    note: str

    def as_dict(self) -> dict:
        """JSON-ready (the report's ``tuning`` section; its time is the report's
        ``timing.search``, so the rest of the report is the same on every run)."""
        v = self.verdict
        return {
            "allocation": self.allocation,
            "candidates": self.candidates,
            "candidates_with_ik": self.candidates_with_ik,
            "candidates_judged": self.candidates_judged,
            "kept": self.kept,
            "predicted_standards_I_III": None if v is None else v.passed,
            "predicted_failures": None if v is None else v.failed,
            "predicted_die_move": None if v is None else v.die_move.largest(),
            "predicted_upper_dies_clear": None if v is None or v.presses is None else not v.presses,
            "f2_score_chosen": self.f2_score_chosen,
            "f2_score_given": self.f2_score_given,
            "districts": [d.as_dict() for d in self.districts],
            "note": self.note,
        }


@dataclass(frozen=True)
class Choice:
    """The parameters chosen, and the chooser's report (None when nothing was chosen, e.g.
    the given parameters run as they are with ``--no-tune``).

    Attributes:
        params: per district, in cycle order.
        report: what the chooser saw, or None.
        without_warp: the chooser's choice among its normal-curve candidates alone, made when
            called (a run whose warped districts fail standard II falls back on it; a
            :class:`~.search.Fallback`, which a line's worker sends with its result); None
            when the chooser weighed no warp.
        judged: the given parameters' whole retime where the chooser judged them without a
            report (``--no-tune`` with ignored samples: their die-area move is checked).
    """

    params: tuple[DistrictParams, ...]
    report: ChoiceReport | None = None
    without_warp: Callable[[], Choice] | None = field(default=None, repr=False, compare=False)
    judged: Evaluation | None = field(default=None, repr=False, compare=False)

    @property
    def evaluation(self) -> Evaluation | None:
        """The chosen parameters' whole retime as the chooser evaluated it (None when nothing
        was judged)."""
        verdict = self.report.verdict if self.report is not None else None
        return self.judged if verdict is None else verdict.evaluation

    def __getstate__(self) -> dict:
        """Pickled without ``judged``: a result sent between processes (say, a line's robots)
        keeps the choice and its fallback's finalists (not the search's windows), not the
        judged arrays."""
        return {**self.__dict__, "judged": None}


#: A chooser: (problem, given parameters per district, output step [s], tune) -> Choice.
Chooser = Callable[["Problem", list[DistrictParams], float, bool], Choice]


@dataclass(frozen=True)
class Allocation:
    """A way of sharing each district's extra time among its intervals, as ``--allocation``
    offers it: its districts' :class:`~kinetime.method.timing.Shape` and the chooser of their
    parameters.

    Attributes:
        name: the ``--allocation`` choice (and each of its shapes' ``kind``).
        help: one line for ``kinetime retime --help``.
        choose: the chooser (see :data:`Chooser`); ``tune`` is the cell's ``tune``
            (``--no-tune`` makes it False).
        needs_visits: the chooser reads the problem's ``visits`` (the presses' open windows
            at the die areas), which the run then finds first.
        falls_back: a searched choice off the normal curve that fails standard II is judged
            again on the normal curve's finalists (the choice's ``without_warp``).
    """

    name: str
    help: str
    choose: Chooser
    needs_visits: bool = False
    falls_back: bool = False


def judged_choice(
    problem: Problem,
    allocation: str,
    chosen: tuple[DistrictParams, ...],
    given: tuple[DistrictParams, ...],
    dt_out: float,
    rows: tuple,
    candidates: int,
    seconds: float,
    note: str,
) -> Choice:
    """The choice of an allocation that sets every district itself (no search among
    candidates): its parameters judged whole by the final run's standards.

    Args:
        allocation: its name; chosen, given: the districts' parameters, in cycle order.
        rows: the per-district report rows (:class:`DistrictChoice`).
        candidates: evaluations the allocation made; seconds: its time [s]; note: its shape.
    """
    verdict = judge(problem, chosen, dt_out)
    report = ChoiceReport(
        allocation=allocation,
        candidates=candidates,
        candidates_with_ik=0,
        candidates_judged=1,
        seconds=seconds,
        kept=allocation,
        f2_score_chosen=verdict.f2_score,
        f2_score_given=whole_score(problem, list(given), dt_out),
        verdict=verdict,
        districts=tuple(rows),
        note=note,
    )
    return Choice(tuple(chosen), report)
