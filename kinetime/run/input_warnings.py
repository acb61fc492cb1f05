"""What the input already does, said beside the retime's verdict: a CSV rounded too coarsely
(:mod:`~kinetime.method.rounding`), the joints it takes outside their URDF range (allowed by
``limits_outside = "report"``) and the names whose original |v| is above their v_max (the
retime keeps the die areas' motion, so the output cannot fix them there)."""

from __future__ import annotations

from ..method.rounding import rounding_warnings
from ..method.trajectory import Trajectory
from .problem import Problem


def input_warnings(trajectory: Trajectory, problem: Problem) -> tuple[str, ...]:
    """The rounding warnings, then the limits' (:func:`limit_warnings`), one line each."""
    return tuple(rounding_warnings(trajectory, problem) + limit_warnings(problem))


def limit_warnings(problem: Problem) -> list[str]:
    """One line per joint outside its range in the input, and per name over its v_max."""
    out = [
        f'the input: {found.text()} (limits_outside = "report": retimed, not clamped)'
        for found in problem.outside_range
    ]
    m = problem.metrics.take(problem.measured)
    for i, name in enumerate(problem.names):
        v_max = problem.limits.v_max.get(name)
        if v_max is not None and m.v_peak[i] > v_max:
            out.append(
                f"the input: {name} reaches |v| = {m.v_peak[i]:.4g} {problem.units.get(name, '')}"
                f"/s, above its v_max {v_max:.4g} (from the {problem.limits.v_source[name]})"
            )
    return out
