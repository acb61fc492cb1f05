"""One-dimensional maximisation on a cycle: a press's phase, or a robot's time shift as an angle
of the line period (``360 deg * shift / P_S``), chosen to keep every pair furthest clear.

:func:`maximise_on_circle` takes the objective (clearance minus margin [m] at an angle [deg],
expensive: exact FCL sweeps) and a coarse estimate on a grid of angles (a surrogate, or the
objective itself on a sparse grid); it refines the best coarse region by scipy's bounded scalar
minimiser (Brent's method: golden sections and parabolic steps) to :data:`RESOLUTION_DEG` and
brackets, then bisects, the ends of the feasible range (the angles where the objective stays
>= 0).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.optimize import minimize_scalar

#: The optimum and the range's ends are found to this [deg].
RESOLUTION_DEG = 0.05
#: The first outward step that brackets a range's end [deg] (then doubled).
BRACKET_STEP_DEG = 2.0


def maximise_on_circle(
    value: Callable[[float], float],
    grid: np.ndarray,
    coarse: np.ndarray,
    pad: float,
    clears: Callable[[float], float] | None = None,
) -> tuple[float, tuple[float, float] | None]:
    """The angle [deg] where ``value`` is largest, and the feasible range around it.

    Args:
        value: the objective at an angle [deg] (cyclic in 360).
        grid: the coarse grid's angles [deg], evenly spaced over [0, 360).
        coarse: the coarse estimate at them.
        pad: how far beyond the coarse feasible run the search looks [deg].
        clears: a cheaper figure of an angle, >= 0 exactly where ``value`` is, on which the
            range's ends are bracketed and bisected (default ``value``).

    Returns:
        The best angle (not wrapped), and (low, high) with low <= best <= high where ``value``
        stays >= 0 (high - low < 360, at most a turn less the resolution where every angle
        probed keeps clear; None when the best is below 0).
    """
    step = float(grid[1] - grid[0])
    best = int(np.argmax(coarse))
    low, high = _run_around(coarse >= 0, best, step)
    if not np.isfinite(coarse[best]) or coarse[best] < 0:
        low, high = grid[best] - max(20.0, step), grid[best] + max(20.0, step)
    angle = _maximum(value, low - pad, high + pad)
    if value(angle) < 0:
        return angle, None
    edge = clears or value
    first = _edge(edge, angle, min(low, angle), -1.0)
    return angle, (first, _edge(edge, angle, max(high, angle), +1.0, first + 360.0))


def _run_around(mask: np.ndarray, i: int, step: float) -> tuple[float, float]:
    """The cyclic run of True around index ``i`` as angles [deg] (low may be < 0)."""
    n = len(mask)
    if not mask[i]:
        return i * step, i * step
    lo = hi = i
    while mask[(lo - 1) % n] and i - lo < n - 1:
        lo -= 1
    while mask[(hi + 1) % n] and hi - lo < n - 1:
        hi += 1
    return lo * step, hi * step


def _maximum(f: Callable[[float], float], lo: float, hi: float) -> float:
    """The angle [deg] of the largest ``f`` in [lo, hi], to about RESOLUTION_DEG:
    ``scipy.optimize.minimize_scalar(method="bounded")`` on ``-f``, which stops once its
    bracket around the best angle seen is at most ``4 / 3 * xatol`` wide."""
    found = minimize_scalar(
        lambda x: -f(x), bounds=(lo, hi), method="bounded", options={"xatol": RESOLUTION_DEG}
    )
    return float(found.x)


def farthest_end(
    inside: float, direction: float, turn: float, step: float, other: float | None = None
) -> float:
    """The farthest a range end may lie from ``inside`` in ``direction`` (+1 or -1): one
    ``step`` short of a whole ``turn`` and, where given, of ``other`` (the range's other end
    moved a turn on), so that a range never spans a whole turn (angles [deg] or indices)."""
    stop = inside + direction * turn if other is None else other
    if (stop - inside) * direction > turn:
        stop = inside + direction * turn
    return stop - direction * step


def _edge(
    f: Callable[[float], float],
    inside: float,
    guess: float,
    direction: float,
    other: float | None = None,
) -> float:
    """The last angle from ``inside`` (f >= 0) in ``direction`` where f >= 0, to RESOLUTION_DEG:
    bracketed from ``guess`` in steps that start at BRACKET_STEP_DEG and double, then bisected.
    It stops short of a whole turn from ``inside`` and, where given, of ``other`` (the range's
    other end moved a turn on), by RESOLUTION_DEG: a range never spans a whole turn."""
    stop = farthest_end(inside, direction, 360.0, RESOLUTION_DEG, other)
    guess = min(guess, stop) if direction > 0 else max(guess, stop)
    good = inside
    bad = guess if f(guess) < 0 else None
    if bad is None:
        good, step = guess, BRACKET_STEP_DEG
        while bad is None:
            if (good - stop) * direction >= 0:
                return float(good)
            probe = good + direction * step
            probe = min(probe, stop) if direction > 0 else max(probe, stop)
            if f(probe) < 0:
                bad = probe
            else:
                good, step = probe, 2.0 * step
    while abs(bad - good) > RESOLUTION_DEG:
        mid = 0.5 * (good + bad)
        if f(mid) >= 0:
            good = mid
        else:
            bad = mid
    return float(good)
