"""The sweep's refinement in continuous time: a pair's distance between the samples around its
closest ones, by golden-section search (:mod:`~kinetime.cell.collision`); the searches of many
pairs step together, so each step places the scene once for all of them."""

from __future__ import annotations

import numpy as np

#: The golden ratio's conjugate: each golden-section step keeps this share of the bracket.
G = (np.sqrt(5.0) - 1.0) / 2.0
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


def refine_all(f, times, tasks, period) -> list[tuple[float, float]]:
    """Golden-section searches of each task's pair distance for its minimum between the samples
    around the task's sample k (across the wrap with a period), all tasks stepping together.

    Args:
        f: ``f(t) -> distances``: task i's distance at line time ``t[i]`` [s], shapes (m,).
        times: the sweep's samples [s], shape (n,).
        tasks: (sample k, its distance [m]) per task, m of them.
        period: the line period [s] (None: no wrap).

    Returns:
        (time [s], distance [m]) per task: the sample's own unless the search found less.
    """
    if not tasks:
        return []
    n = len(times)
    ks = np.array([k for k, _ in tasks])
    lo = np.array(
        [times[k - 1] if k > 0 else (times[-1] - period if period else times[0]) for k in ks]
    )
    hi = np.array(
        [times[k + 1] if k + 1 < n else (times[0] + period if period else times[-1]) for k in ks]
    )
    wrap = (lambda t: f(t % period)) if period else f
    t_best, d_best = golden_minima(wrap, lo, hi, REFINE_STEPS)
    out = []
    for (k, d_k), t, d in zip(tasks, t_best, d_best, strict=True):
        if d_k <= d:
            out.append((float(times[k]), d_k))
        else:
            out.append((float(t % period if period else t), float(d)))
    return out


def golden_minima(f, lo: np.ndarray, hi: np.ndarray, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Golden-section searches of many brackets at once, stepping together: ``f(x) -> values``
    takes one point per bracket, shapes (m,). Each of ``steps`` steps shrinks every bracket
    [lo, hi] by :data:`G` about the lower of its two inner points (to ``(hi - lo) * G**steps``).

    Returns:
        (x, f(x)) per bracket: the smallest value seen and where, shapes (m,).
    """
    lo, hi = np.array(lo, dtype=float), np.array(hi, dtype=float)
    x1, x2 = hi - G * (hi - lo), lo + G * (hi - lo)
    f1, f2 = np.asarray(f(x1), dtype=float), np.asarray(f(x2), dtype=float)
    for _ in range(steps):
        left = f1 < f2  # keep [lo, x2]: x1 becomes x2; else keep [x1, hi]: x2 becomes x1
        hi = np.where(left, x2, hi)
        lo = np.where(left, lo, x1)
        new = np.where(left, hi - G * (hi - lo), lo + G * (hi - lo))
        values = np.asarray(f(new), dtype=float)
        x1, x2 = np.where(left, new, x2), np.where(left, x1, new)
        f1, f2 = np.where(left, values, f2), np.where(left, f1, values)
    first = f1 < f2
    return np.where(first, x1, x2), np.where(first, f1, f2)
