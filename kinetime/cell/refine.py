"""The sweep's refinement in continuous time: a pair's distance between the samples around its
closest ones, by golden-section search (:mod:`~kinetime.cell.collision`)."""

from __future__ import annotations

import numpy as np

from ..golden import golden_minimum

#: Golden-section steps of the continuous-time refinement around a pair's closest samples.
REFINE_STEPS = 10
#: Local minima of a pair's sampled distance that are refined in continuous time.
REFINE_MINIMA = 2


def local_minima(
    evaluated: dict[int, float], ceiling: float, most: int = REFINE_MINIMA
) -> list[int]:
    """The samples (at most ``most``, lowest first) whose distance is below ``ceiling`` and not
    above that of an evaluated neighbour; of a flat run, its first sample."""
    picks = []
    for k in sorted(evaluated, key=evaluated.get):
        d = evaluated[k]
        if d > ceiling or len(picks) >= most:
            break
        left, right = evaluated.get(k - 1, np.inf), evaluated.get(k + 1, np.inf)
        if d <= left and d <= right and all(abs(k - p) > 2 for p in picks):
            picks.append(k)
    return picks


def refine_between(f, times, k, d_k, period) -> tuple[float, float]:
    """Golden-section search of ``f(t)`` (the pair's distance at a line time) for the pair's
    minimum between the samples around ``k``."""
    n = len(times)
    lo = times[k - 1] if k > 0 else (times[-1] - period if period else times[0])
    hi = times[k + 1] if k + 1 < n else (times[0] + period if period else times[-1])
    wrap = (lambda t: f(t % period)) if period else f

    t_best, d_best = golden_minimum(wrap, lo, hi, REFINE_STEPS)
    if d_k <= d_best:
        return float(times[k]), d_k
    return float(t_best % period if period else t_best), d_best
