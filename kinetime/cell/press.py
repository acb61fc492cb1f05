"""Press stroke curves: the height of an upper die's underside over the line period (DOMAIN.md).

A crank press is a slider-crank: crank angle ``theta`` from top dead centre, crank radius
``r = stroke / 2``, rod ``l = r / rod_ratio``; the slide is ``s(theta) = r (1 - cos theta) + l -
sqrt(l^2 - r^2 sin^2 theta)`` below the top, and ``theta(t) = phase + 360 deg * t / P_S``. A servo
press is a periodic table of (crank angle or time, height), splined.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CrankPress:
    """A slider-crank press.

    Attributes:
        stroke: S = 2 r [m].
        rod_ratio: r / l, in (0, 1).
        top: height of the upper die's underside at top dead centre [m].
        phase_deg: crank angle at t = 0 of the retimed cycle [deg].
    """

    stroke: float
    rod_ratio: float
    top: float
    phase_deg: float = 0.0

    def crank_angle(self, t: np.ndarray, line_period: float) -> np.ndarray:
        """theta(t) [rad] for times ``t`` [s]."""
        return np.radians(self.phase_deg) + 2 * np.pi * np.asarray(t, dtype=float) / line_period

    def slide(self, theta: np.ndarray) -> np.ndarray:
        """s(theta): the slide's travel below the top [m]."""
        r = 0.5 * self.stroke
        rod = r / self.rod_ratio
        return r * (1 - np.cos(theta)) + rod - np.sqrt(rod**2 - (r * np.sin(theta)) ** 2)

    def underside(self, t: np.ndarray, line_period: float) -> np.ndarray:
        """z_ud(t) = top - s(theta(t)) [m]."""
        return self.top - self.slide(self.crank_angle(t, line_period))

    def deepest(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """The most the slide travels at any crank angle in [lo, hi] [m] (``lo <= hi`` [rad],
        the intervals shorter than a turn): s rises from top dead centre to bottom dead centre
        (theta = pi) and falls back, so its greatest value is at an end or, where the interval
        holds a bottom dead centre, the stroke."""
        bottom = np.pi + 2 * np.pi * np.floor((hi - np.pi) / (2 * np.pi))  # the last BDC <= hi
        ends = np.maximum(self.slide(lo), self.slide(hi))
        return np.where(bottom >= lo, self.stroke, ends)


@dataclass(frozen=True)
class TablePress:
    """A servo press: the underside height sampled over one cycle, periodic cubic spline.

    Attributes:
        angles_deg: crank angles of the samples [deg] (or None when ``times`` is given).
        times: times of the samples [s] within one line period (or None).
        heights: underside heights at the samples [m].
        phase_deg: added to the crank angle (angle tables only) [deg].
    """

    angles_deg: tuple[float, ...] | None
    times: tuple[float, ...] | None
    heights: tuple[float, ...]
    phase_deg: float = 0.0

    def underside(self, t: np.ndarray, line_period: float) -> np.ndarray:
        """z_ud(t) [m], from the periodic spline of the table."""
        from scipy.interpolate import CubicSpline

        t = np.asarray(t, dtype=float)
        if self.angles_deg is not None:
            x = np.asarray(self.angles_deg, dtype=float)
            period = 360.0
            query = self.phase_deg + 360.0 * t / line_period
        else:
            x = np.asarray(self.times, dtype=float)
            period = line_period
            query = t
        y = np.asarray(self.heights, dtype=float)
        x0 = x[0]
        spline = CubicSpline(np.append(x, x0 + period), np.append(y, y[0]), bc_type="periodic")
        return spline(x0 + (query - x0) % period)


Press = CrankPress | TablePress
