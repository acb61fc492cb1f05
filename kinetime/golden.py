"""Golden-section search of a function's minimum on an interval: the sweep's refinement in
continuous time (:mod:`~kinetime.cell.collision`) and the press phase's optimum
(:mod:`~kinetime.cell.phase_choice`)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

#: The golden ratio's conjugate: each step keeps this share of the bracket.
G = (np.sqrt(5.0) - 1.0) / 2.0


def golden_minimum(
    f: Callable[[float], float], lo: float, hi: float, steps: int
) -> tuple[float, float]:
    """The smallest of ``f``'s values seen in ``steps`` golden-section steps on [lo, hi], and
    where: (x, f(x)). The bracket shrinks to ``(hi - lo) * G**steps``."""
    x1, x2 = hi - G * (hi - lo), lo + G * (hi - lo)
    f1, f2 = f(x1), f(x2)
    for _ in range(steps):
        if f1 < f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - G * (hi - lo)
            f1 = f(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + G * (hi - lo)
            f2 = f(x2)
    return (x1, f1) if f1 < f2 else (x2, f2)


def steps_to(width: float, resolution: float) -> int:
    """Golden-section steps that shrink a bracket of ``width`` to ``resolution``."""
    return max(0, int(np.ceil(np.log(resolution / width) / np.log(G)))) if width > 0 else 0
