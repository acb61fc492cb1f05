"""Judging candidate parameters by exactly the standards of the final run.

:func:`judge` retimes the whole cycle as the pipeline does (refit, IK at every output sample, the
joints refitted, the metrics on the output grid) and applies standards I and III with the run's
a_max and j_max, and ``max_die_move``: what it says of the chosen parameters is what the final
report says (standard II, the collision sweep, is left to the run). :func:`failed_figures` names
the figures that fail, e.g. ``"shoulder_pan |j| peak 1385 > j_max 1313"``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from ..method.spline import fit_periodic, uniform_grid
from ..method.standards import (
    Metrics,
    StandardResult,
    measure,
    standard_one,
    standard_three,
)
from ..method.timing import DistrictParams
from ..robot.ik import IKSolver
from ..run.problem import Problem
from .die_move import DieAreaMove, die_area_moves
from .scoring import f2_score


@dataclass(frozen=True)
class Verdict:
    """What the final run would say of some district parameters.

    Attributes:
        standards: "I" and "III" as the final run computes them.
        die_move: the largest die-area moves and ``max_die_move``.
        f2_score: sum over the measured names of f2 after / before (joints: the refit of their
            samples, the score the choosers compare).
    """

    standards: dict[str, StandardResult]
    die_move: DieAreaMove
    f2_score: float

    @property
    def passed(self) -> bool:
        """Standards I and III hold and the die areas move within ``max_die_move``."""
        return self.die_move.within and all(s.passed for s in self.standards.values())

    @property
    def failed(self) -> list[str]:
        """The failing figures, then the die-area moves beyond the limit."""
        moved = [f"die-area move {m}" for m in self.die_move.exceeded()]
        return failed_figures(self.standards) + moved

    def key(self) -> tuple:
        """Sort key: within ``max_die_move`` first, then passing, then the least f2 score."""
        return (not self.die_move.within, not self.passed, self.f2_score)


def judge(
    problem: Problem,
    params: list[DistrictParams] | tuple[DistrictParams, ...],
    dt_out: float,
    solver: IKSolver | None = None,
) -> Verdict:
    """Standards I and III and the die-area moves of a whole retime with these parameters.

    Args:
        problem: the prepared original cycle.
        params: per district, in cycle order.
        dt_out: the output grid step [s].
        solver: an IK solver to reuse (robot runs).

    Raises:
        TimingError: the parameters make no timing. IKError: IK fails on the output grid.
    """
    timing = problem.timing(params)
    fitted = problem.refit(timing)
    n_ch = problem.n_channels
    channels = fitted.spline.columns(0, n_ch)
    joints, joint_spline = None, None
    if problem.robot is not None:
        grid = uniform_grid(timing.line_period, dt_out)
        q = problem.solve_joints(fitted.spline(grid), grid, solver).values
        joint_spline = fit_periodic(grid, q, timing.line_period, problem.drift[n_ch:])
        redundant = problem.roles.redundant
        keep = [i for i, n in enumerate(problem.joint_names) if n not in redundant]
        joints = measure(joint_spline, dt_out).take(keep)
    moves = die_area_moves(problem, timing, channels, joint_spline)
    whole = measure(fitted.spline, dt_out)
    after = whole.take(slice(0, n_ch))
    if joints is not None:
        after = Metrics.concatenate([after, joints])
    before = problem.metrics.take(problem.measured)
    standards = {
        "I": standard_one(problem.names, before, after, problem.limits),
        "III": standard_three(problem.names, before, after, problem.limits),
    }
    return Verdict(standards, moves, f2_score(problem, whole.take(problem.measured)))


def failed_figures(standards: Mapping[str, StandardResult | dict]) -> list[str]:
    """The figures that make standards fail, one line each, e.g. ``"J4 f2 ratio 3.2 > 1.05"``.

    Args:
        standards: "I", "II", "III" -> a :class:`StandardResult` or its ``as_dict()``.
    """
    out = []
    for name, s in standards.items():
        doc = s.as_dict() if isinstance(s, StandardResult) else s
        if doc["pass"]:
            continue
        if name == "I":
            out += [_one(n, c) for n, c in doc["channels"].items() if not c["pass"]]
        elif name == "III":
            tol = doc["f_tolerance"]
            out += [_three(n, c, tol) for n, c in doc["channels"].items() if not c["pass"]]
        elif name == "II" and doc.get("min_clearance") is not None:
            out.append(
                f"II: clearance {doc['min_clearance']:.4g} m < margin {doc['margin']:.4g} m "
                f"({doc['pair'][0]} ~ {doc['pair'][1]} at t = {doc['time']:.4f} s)"
            )
    return out


def _one(name: str, c: dict) -> str:
    parts = []
    if c["sharpness_after"] > c["sharpness_allowed"]:
        parts.append(f"sharpness {c['sharpness_after']:.3g} > allowed {c['sharpness_allowed']:.3g}")
    if c["j_peak"] > c["j_max"]:
        parts.append(f"|j| peak {c['j_peak']:.4g} > j_max {c['j_max']:.4g}")
    return f"I: {name} " + ", ".join(parts)


def _three(name: str, c: dict, tolerance: float) -> str:
    parts = []
    for key in ("f1", "f2"):
        ratio = c[f"{key}_ratio"]
        if ratio is not None and ratio > 1 + tolerance:
            parts.append(f"{key} ratio {ratio:.4g} > {1 + tolerance:.4g}")
    if c["a_peak"] > c["a_max"]:
        parts.append(f"|a| peak {c['a_peak']:.4g} > a_max {c['a_max']:.4g}")
    if c["j_peak"] > c["j_max"]:
        parts.append(f"|j| peak {c['j_peak']:.4g} > j_max {c['j_max']:.4g}")
    if not parts:  # a ratio left out of the JSON as not finite: still before, moving after
        parts.append("moves though the original holds it still")
    return f"III: {name} " + ", ".join(parts)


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
):
    """The :class:`~.choice.Choice` of an allocation that sets every district itself (no
    search among candidates): its parameters judged whole by the final run's standards.

    Args:
        allocation: its name; chosen, given: the districts' parameters, in cycle order.
        rows: the per-district report rows (:class:`~.choice.DistrictChoice`).
        candidates: evaluations the allocation made; seconds: its time [s]; note: its shape.
    """
    from .choice import Choice, ChoiceReport
    from .scoring import whole_score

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
