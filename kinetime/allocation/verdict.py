"""Judging candidate parameters by exactly the standards of the final run.

:func:`judge` retimes the whole cycle as the pipeline does (refit, IK at every output sample, the
joints refitted, the metrics on the output grid) and applies standards I and III with the run's
a_max and j_max, and ``max_die_move``: what it says of the chosen parameters is what the final
report says. Standard II, the collision sweep, is left to the run; where the problem has die
visits (:mod:`~kinetime.run.press_windows`), the verdict predicts its part under the upper dies
at the cycle's samples. :func:`failed_figures` names
the figures that fail, e.g. ``"shoulder_pan |j| peak 1385 > j_max 1313"``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from ..method.path_speed import PathSpeed
from ..method.standards import Metrics, StandardResult, standard_one, standard_three
from ..method.timing import DistrictParams
from ..robot.ik import IKSolver
from ..run.evaluation import Evaluation, evaluate
from ..run.press_windows import die_clearance
from ..run.problem import Problem
from .die_move import DieAreaMove
from .scoring import f2_score


@dataclass(frozen=True)
class Verdict:
    """What the final run would say of some district parameters.

    Attributes:
        standards: "I" and "III" as the final run computes them.
        die_move: the largest die-area moves and ``max_die_move``.
        path_speed: the slowest path speed and ``min_speed`` (None: not measured).
        presses: standard II as the die visits predict it (:func:`~.press_windows.die_clearance`):
            a line per upper die that comes down too near the robot (empty: they clear it;
            None: the problem has no visits, nothing predicted).
        f2_score: sum over the measured names of f2 after / before (joints: the refit of their
            samples, the score the choosers compare).
        evaluation: the whole retime judged (the final run of the chosen parameters takes it).
    """

    standards: dict[str, StandardResult]
    die_move: DieAreaMove
    f2_score: float
    evaluation: Evaluation | None = field(default=None, repr=False, compare=False)
    path_speed: PathSpeed | None = None
    presses: tuple[str, ...] | None = None

    @property
    def bounded(self) -> bool:
        """The die areas move within ``max_die_move`` and the path within ``min_speed``."""
        speed = self.path_speed is None or self.path_speed.within
        return self.die_move.within and speed

    @property
    def passed(self) -> bool:
        """Standards I and III hold, the die areas move within ``max_die_move``, the path
        within ``min_speed``, and the upper dies clear the robot at every sample."""
        passed = self.bounded and not self.presses
        return passed and all(s.passed for s in self.standards.values())

    @property
    def failed(self) -> list[str]:
        """The die-area moves beyond the limit, the path below ``min_speed``, the upper dies
        too low, then the failing figures."""
        bounds = result_failures({}, self.die_move, self.path_speed)
        return bounds + list(self.presses or ()) + failed_figures(self.standards)

    def __getstate__(self) -> dict:
        """Pickled without ``evaluation`` (a result sent between processes, say a line's
        robots, keeps the verdict, not the arrays of the retime it judged)."""
        return {**self.__dict__, "evaluation": None}

    def key(self) -> tuple:
        """Sort key: within ``max_die_move`` and ``min_speed`` first, then passing, then the
        least f2 score."""
        return (not self.bounded, not self.passed, self.f2_score)


def judge(
    problem: Problem,
    params: list[DistrictParams] | tuple[DistrictParams, ...],
    dt_out: float,
    solver: IKSolver | None = None,
) -> Verdict:
    """Standards I and III and the die-area moves of a whole retime with these parameters
    (:func:`~kinetime.run.evaluation.evaluate`), the evaluation kept in the verdict.

    Args:
        problem: the prepared original cycle.
        params: per district, in cycle order.
        dt_out: the output grid step [s].
        solver: an IK solver to reuse (robot runs).

    Raises:
        TimingError: the parameters make no timing. IKError: IK fails on the output grid.
    """
    done = evaluate(problem, params, dt_out, solver)
    after = done.whole.take(slice(0, problem.n_channels))
    if done.joint_metrics is not None:
        redundant = problem.roles.redundant
        keep = [i for i, n in enumerate(problem.joint_names) if n not in redundant]
        after = Metrics.concatenate([after, done.joint_metrics.take(keep)])
    before = problem.metrics.take(problem.measured)
    standards = {
        "I": standard_one(problem.names, before, after, problem.limits),
        "III": standard_three(problem.names, before, after, problem.limits),
    }
    score = f2_score(problem, done.whole.take(problem.measured))
    times, period = done.timing.times, problem.line_period
    presses = tuple(die_clearance(problem.visits, times, period)) if problem.visits else None
    return Verdict(standards, done.die_move, score, done, done.path_speed, presses)


def result_failures(
    standards: Mapping[str, StandardResult | dict],
    die_move: DieAreaMove | None,
    path_speed: PathSpeed | None = None,
) -> list[str]:
    """Every die-area move beyond ``max_die_move`` (e.g. ``"die-area move x 0.01244 m > 0.01 m
    (max_die_move)"``), the path below ``min_speed``, then the figures that make standards fail
    (:func:`failed_figures`): a result that misses a bound fails its check, it is not bad
    input."""
    moved = [] if die_move is None else die_move.exceeded()
    slow = [] if path_speed is None or path_speed.within else [path_speed.failure()]
    return [f"die-area move {m} (max_die_move)" for m in moved] + slow + failed_figures(standards)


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
            out += [_effort(n, e) for n, e in doc.get("effort", {}).items() if not e["pass"]]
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
    if c.get("v_max") is not None and c["v_peak"] > c["v_max"]:
        parts.append(f"|v| peak {c['v_peak']:.4g} > v_max {c['v_max']:.4g}")
    if c["a_peak"] > c["a_max"]:
        parts.append(f"|a| peak {c['a_peak']:.4g} > a_max {c['a_max']:.4g}")
    if c["j_peak"] > c["j_max"]:
        parts.append(f"|j| peak {c['j_peak']:.4g} > j_max {c['j_max']:.4g}")
    if c.get("range") is not None and c["outside_range"] > 0 and not c["pass"]:
        lo, hi = c["range"]
        parts.append(
            f"spans {c['low']:.6g} .. {c['high']:.6g} outside its range [{lo:.6g}, {hi:.6g}]"
        )
    if not parts:  # a ratio left out of the JSON as not finite: still before, moving after
        parts.append("moves though the original holds it still")
    return f"III: {name} " + ", ".join(parts)


def _effort(name: str, e: dict) -> str:
    """A joint whose retimed peak |tau| exceeds its torque limit, e.g. ``"III: J1 |tau| peak
    21030 N m at t = 6.977 s > effort 20000 (URDF)"``."""
    was = "; the original's already exceeds it" if e["original_exceeds"] else ""
    return (
        f"III: {name} |tau| peak {e['tau_peak']:.5g} {e['unit']} at t = {e['tau_peak_time']:.4f} s "
        f"> effort {e['effort']:.5g} {e['unit']} ({e['effort_from']}){was}"
    )
