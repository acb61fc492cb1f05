"""Line times of samples as linear functions of the convex allocation's coefficients, and the
bounds the presses set on them (:mod:`.convex`).

With every district's extra time spent as ``u(x_I) ds`` on its interval I (``ds`` = t_M), the
line time of sample ``i`` is ``i * t_M`` plus the extra time of every interval before it in the
cycle (line time 0 is sample 0, which may lie inside the district that wraps): a row ``G_i``
over all districts' coefficients, ``t_i = i t_M + G_i @ c``.

A sample at which the robot is under an upper die (a :class:`~kinetime.run.press_windows.DieVisit`)
must come while the underside is above the robot's top plus the margin: in the press's open run
that holds the sample's time in a reference timing that is known to be open there (the given
parameters'). The run is found on a grid of :data:`GRID` steps a period and taken a step
inside its ends, so the bound errs on the safe side.
"""

from __future__ import annotations

import numpy as np

from ..method.timing import Timing

#: Steps of one line period on which a press's underside is compared with a height.
GRID = 3600


def line_time_rows(
    timing: Timing, bases: list[np.ndarray], samples: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``(const, G)`` with ``t_i = const_i + G_i @ c`` for the ``samples``.

    Args:
        timing: the cycle's timing (its districts, in order, as ``bases``).
        bases: per district, ``u``'s basis at its intervals' midpoints, (n_k, m_k).
        samples: sample indices in [0, n), shape (s,).
    """
    n, dt = timing.n_samples, timing.dt
    blocks = []
    for d, basis in zip(timing.districts, bases, strict=True):
        starts = (d.start + np.arange(d.intervals)) % n  # each interval's first sample
        order = np.argsort(starts, kind="stable")
        running = np.vstack([np.zeros(basis.shape[1]), np.cumsum(basis[order], axis=0)])
        before = np.searchsorted(starts[order], samples, side="left")
        blocks.append(running[before] * dt)
    return samples * dt, np.hstack(blocks)


def open_bounds(
    press, period: float, reference: np.ndarray, clear_above: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per sample, the run of line time ``(low, high)`` [s] around its ``reference`` time in
    which the press's underside stays above ``clear_above`` (unwrapped: ``low <= reference <=
    high``; -inf/inf when always open; NaN where the reference time is not open)."""
    step = period / GRID
    z = press.underside(np.arange(GRID) * step, period)
    low = np.full(len(reference), np.nan)
    high = np.full(len(reference), np.nan)
    for j, (t, height) in enumerate(zip(reference, clear_above, strict=True)):
        k = int(np.floor((t % period) / step)) % GRID
        shut = np.nonzero(z < height)[0]
        if not len(shut):
            low[j], high[j] = -np.inf, np.inf
            continue
        if z[k] < height or z[(k + 1) % GRID] < height:
            continue
        after = np.searchsorted(shut, k + 1)
        right = shut[after] if after < len(shut) else shut[0] + GRID
        left = shut[after - 1] if after > 0 else shut[-1] - GRID
        base = t - (t % period)
        low[j], high[j] = base + (left + 1) * step, base + (right - 1) * step
    return low, high
