"""Step 5 of the method: keep every sample's value, give it its new time, refit the cycle.

The samples that :mod:`kinetime.method.timing` marks as ignored are left out of the fit and
re-created by it; how far they moved is part of the result.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spline import PeriodicSpline, fit_periodic
from .timing import Timing


@dataclass(frozen=True)
class Refit:
    """The retimed cycle of a set of channels.

    Attributes:
        spline: periodic over P_S, through the kept samples at their new times.
        ignored: indices of the samples left out, shape (n_ignored,).
        ignored_displacement: per channel, max |refit - original| over the ignored samples,
            shape (n_channels,) [unit of the channel]; zeros when none were ignored.
    """

    spline: PeriodicSpline
    ignored: np.ndarray
    ignored_displacement: np.ndarray


def original_spline(
    values: np.ndarray, dt: float, drift: np.ndarray | None = None
) -> PeriodicSpline:
    """The original cycle as the same kind of spline: samples at k * t_M, period n * t_M.

    Args:
        values: shape (n_samples, n_channels).
        dt: t_M [s].
        drift: per channel, the gain per cycle of winding angles (see ``spline.winding``).
    """
    n = values.shape[0]
    return fit_periodic(np.arange(n) * dt, values, n * dt, drift)


def refit(values: np.ndarray, timing: Timing, drift: np.ndarray | None = None) -> Refit:
    """Fit the periodic quintic B-spline through the kept samples at their new times.

    Args:
        values: the original samples, shape (n_samples, n_channels).
        timing: the new times and the districts' ignored samples.
        drift: per channel, the gain per cycle of winding angles.
    """
    values = np.asarray(values, dtype=float)
    ignored = timing.ignored_samples()
    keep = np.ones(timing.n_samples, dtype=bool)
    keep[ignored] = False
    spline = fit_periodic(timing.times[keep], values[keep], timing.line_period, drift)
    if len(ignored):
        moved = np.abs(spline(timing.times[ignored]) - values[ignored]).max(axis=0)
    else:
        moved = np.zeros(values.shape[1])
    return Refit(spline, ignored, moved)
