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
    high``; -inf/inf when always open; NaN where the reference time is not open).

    On the grid: the last step at or before the sample's where the underside is below its
    height, and the first after it, for every sample at once by binary lifting on the range
    minima of the underside over three periods (log2 of the grid's steps per sample)."""
    step = period / GRID
    z = press.underside(np.arange(GRID) * step, period)
    reference, height = np.asarray(reference, dtype=float), np.asarray(clear_above, dtype=float)
    low = np.full(len(reference), np.nan)
    high = np.full(len(reference), np.nan)
    k = np.floor((reference % period) / step).astype(int) % GRID
    always = height <= z.min()
    low[always], high[always] = -np.inf, np.inf
    ask = ~always & (z[k] >= height) & (z[(k + 1) % GRID] >= height)
    tables = _range_minima(np.tile(z, 3))
    at, h = k[ask] + GRID, height[ask]
    right, left = at + 1, at.copy()  # the first shut step after, the last one at or before
    for level in range(len(tables) - 1, -1, -1):
        size, table = 1 << level, tables[level]
        forward = (right < len(table)) & (table[np.minimum(right, len(table) - 1)] >= h)
        right = np.where(forward, right + size, right)
        back = left - size
        backward = (back >= 0) & (table[np.maximum(back, 0)] >= h)
        left = np.where(backward, back, left)
    base = reference[ask] - reference[ask] % period
    low[ask] = base + (left - GRID) * step  # the step after the last shut one
    high[ask] = base + (right - GRID - 1) * step  # the step before the first shut one
    return low, high


def _range_minima(values: np.ndarray) -> list[np.ndarray]:
    """``tables[L][i]`` = the least of ``values[i : i + 2**L]`` (as far as ``values`` goes),
    for every L up to the longest run that fits."""
    tables = [values]
    while 2 * (1 << (len(tables) - 1)) <= len(values):
        prev, size = tables[-1], 1 << (len(tables) - 1)
        tables.append(np.minimum(prev[: len(prev) - size], prev[size:]))
    return tables
