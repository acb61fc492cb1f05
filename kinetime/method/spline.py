"""The periodic quintic B-spline refit (METHOD.md steps 5-6): values and derivatives anywhere.

The spline passes through samples at given times and repeats with a given period; being quintic
and periodic it is C4 everywhere, the wrap included. Its RMS acceleration and jerk over a period are
integrated exactly (Gauss-Legendre on every knot span), not estimated from a grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline
from scipy.linalg import solve, solve_banded

from ..errors import TimingError

DEGREE = 5

#: Gauss-Legendre nodes per knot span: exact for a^2 (degree 6) and j^2 (degree 4).
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(4)


@dataclass(frozen=True)
class PeriodicSpline:
    """A periodic quintic B-spline of several channels.

    A channel may wind: an unbounded angle that gains ``drift`` (a multiple of 2 pi) every
    cycle, like a continuous joint turning once per cycle. Its spline is the periodic part; the
    ramp ``drift * t / period`` is added back on evaluation.

    Attributes:
        period: P [s].
        spline: the B-spline (``scipy.interpolate.BSpline``, extrapolated periodically),
            values of shape (n_channels,).
        drift: gain per cycle of each channel, shape (n_channels,), or None for none.
    """

    period: float
    spline: BSpline
    drift: np.ndarray | None = None

    def __call__(self, t: np.ndarray | float, order: int = 0) -> np.ndarray:
        """Derivative ``order`` (0 position, 1 velocity, 2 acceleration, 3 jerk) at times ``t`` [s].

        Returns:
            shape (len(t), n_channels) for an array ``t``, (n_channels,) for a scalar.
        """
        return self.derivatives(t, (order,))[0]

    def derivatives(self, t: np.ndarray | float, orders: tuple[int, ...]) -> list[np.ndarray]:
        """The derivatives ``orders`` at ``t``, each as :meth:`__call__` gives it, for less
        than a call each."""
        t = np.asarray(t, dtype=float)
        within = t % self.period
        out = [self.spline(within, nu) for nu in orders]
        if self.drift is not None:
            ramp = self.drift / self.period
            for i, order in enumerate(orders):
                if order <= 1:
                    out[i] = out[i] + (np.multiply.outer(t, ramp) if order == 0 else ramp)
        return out

    def columns(self, start: int, stop: int) -> PeriodicSpline:
        """The spline of channels ``start:stop``."""
        drift = None if self.drift is None else self.drift[start:stop]
        return PeriodicSpline(self.period, columns(self.spline, slice(start, stop)), drift)

    def breakpoints(self) -> np.ndarray:
        """The distinct knots within one period, with both ends, shape (n_spans + 1,)."""
        knots = np.unique(self.spline.t)
        t0 = self.spline.t[DEGREE]
        return knots[(knots >= t0 - 1e-12) & (knots <= t0 + self.period + 1e-12)]


def columns(spline: BSpline, which: slice | np.ndarray) -> BSpline:
    """The B-spline of the coefficient columns ``which`` of ``spline`` (a slice or indices)."""
    return BSpline(spline.t, spline.c[:, which], spline.k, extrapolate=spline.extrapolate)


def winding(values: np.ndarray, angular: np.ndarray) -> np.ndarray:
    """The gain per cycle of angle channels that wind (whole turns), 0 for the others.

    Args:
        values: one cycle's samples, shape (n, n_channels).
        angular: which channels are angles [rad], shape (n_channels,).

    Returns:
        shape (n_channels,): 2 pi k where the sample after the last (extrapolated) is k turns
        from the first.
    """
    values = np.asarray(values, dtype=float)
    after_last = 2 * values[-1] - values[-2]
    turns = np.round((after_last - values[0]) / (2 * np.pi))
    return np.where(np.asarray(angular, dtype=bool), turns * 2 * np.pi, 0.0)


def _hermite(d: int) -> np.ndarray:
    """The coefficients (of u^0 .. u^(2d + 1)) of the polynomial on [0, 1] whose derivatives
    0 .. d at 0 and at 1 are given: a matrix (2 (d + 1), 2 (d + 1)) to apply to those
    derivatives (orders 0 .. d at 0, then at 1)."""
    powers = np.arange(2 * d + 2)
    ends = [
        [math.perm(p, nu) * end ** (p - nu) if p >= nu else 0.0 for p in powers]
        for end in (0.0, 1.0)
        for nu in range(d + 1)
    ]
    return np.linalg.inv(np.array(ends))


def _hermite_at(d: int, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The values and the slopes at ``u`` of that polynomial: matrices (len(u), 2 (d + 1))
    to apply to the derivatives at the ends."""
    powers = np.arange(2 * d + 2)
    values = u[:, None] ** powers
    slopes = powers * u[:, None] ** np.maximum(powers - 1, 0)
    return values @ _hermite(d), slopes @ _hermite(d)


class Pieces:
    """A spline's polynomial pieces between breaks among which are all its knots, each from
    the spline's derivatives at the breaks (Hermite's form): the values and slopes at the
    spans' Gauss-Legendre nodes (:func:`gauss_nodes`) or anywhere, without evaluating the
    spline there. Exact for the pieces' degree; the rounding is that of a few products.

    Args:
        breaks: increasing, shape (n_spans + 1,).
        ends: the derivatives of orders 0 .. d at the breaks, each (n_spans + 1, n_columns):
            pieces of degree 2d + 1 (d = 1 gives a quintic's acceleration from its
            acceleration and jerk, d = 2 the quintic from its position, velocity and
            acceleration).
    """

    def __init__(self, breaks: np.ndarray, ends: list[np.ndarray]) -> None:
        self.breaks, self.d = breaks, len(ends) - 1
        self.h = np.diff(breaks)
        # the pieces' coefficients and their derivatives', made on first use
        self._value: np.ndarray | None = None
        self._slope: np.ndarray | None = None
        scale = [self.h[:, None] ** nu for nu in range(self.d + 1)]
        # (2 (d + 1), n_spans, n_columns): each derivative in the span's own variable
        self.data = np.stack(
            [e[:-1] * f for e, f in zip(ends, scale, strict=True)]
            + [e[1:] * f for e, f in zip(ends, scale, strict=True)]
        )

    def at_nodes(self, slopes: bool = False) -> np.ndarray:
        """The values at the nodes, or their derivative, shape (4 n_spans, n_columns)."""
        values, derivative = _HERMITE_NODES[self.d]
        m, spans, width = self.data.shape
        out = ((derivative if slopes else values) @ self.data.reshape(m, -1)).reshape(
            len(values), spans, width
        )
        if slopes:
            out /= self.h[:, None]
        return out.transpose(1, 0, 2).reshape(-1, width)

    def values(self, x: np.ndarray) -> np.ndarray:
        """The values at ``x`` (within the breaks), shape (len(x), n_columns)."""
        return self._horner(self._coefficients(), x)

    def slopes(self, x: np.ndarray) -> np.ndarray:
        """The derivative at ``x`` (within the breaks), shape (len(x), n_columns)."""
        if self._slope is None:  # each span's derivative, coefficients of u^0 .. u^(2d)
            value = self._coefficients()
            self._slope = np.arange(1, len(value))[:, None, None] * value[1:] / self.h[:, None]
        return self._horner(self._slope, x)

    def _coefficients(self) -> np.ndarray:
        """Each span's coefficients of u^0 .. u^(2d + 1), (2 (d + 1), n_spans, n_columns)."""
        if self._value is None:
            m, spans, width = self.data.shape
            self._value = (_HERMITE_COEFFICIENTS[self.d] @ self.data.reshape(m, -1)).reshape(
                m, spans, width
            )
        return self._value

    def _horner(self, coefficients: np.ndarray, x: np.ndarray) -> np.ndarray:
        """The polynomials of ``coefficients`` (of u^0 .. u^p, (p + 1, n_spans, n_columns))
        at ``x``, each in its span's variable u."""
        span = np.clip(np.searchsorted(self.breaks, x, side="right") - 1, 0, len(self.h) - 1)
        u = ((x - self.breaks[span]) / self.h[span])[:, None]
        c = coefficients[:, span]  # (p + 1, len(x), n_columns)
        out = c[-1]
        for below in c[-2::-1]:
            out = out * u + below
        return out


#: The Hermite matrices at the Gauss-Legendre nodes on [0, 1], and to the coefficients, by d.
_HERMITE_NODES = {d: _hermite_at(d, 0.5 * (1 + _GL_NODES)) for d in (1, 2)}
_HERMITE_COEFFICIENTS = {d: _hermite(d) for d in (1, 2)}


def gauss_nodes(breaks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights [s] on every span between increasing ``breaks``: exact
    for integrals of a^2 and j^2 of a quintic spline whose knots are among the breaks."""
    half = 0.5 * np.diff(breaks)
    mid = 0.5 * (breaks[1:] + breaks[:-1])
    nodes = (mid[:, None] + half[:, None] * _GL_NODES[None, :]).ravel()
    return nodes, (half[:, None] * _GL_WEIGHTS[None, :]).ravel()


def fit_periodic(
    times: np.ndarray, values: np.ndarray, period: float, drift: np.ndarray | None = None
) -> PeriodicSpline:
    """Fit the periodic quintic B-spline through samples at increasing times.

    Args:
        times: sample times [s], shape (n,), strictly increasing, spanning less than ``period``.
        values: shape (n, n_channels) or (n,).
        period: P [s]; the sample after the last is the first one again at ``times[0] + period``
            (plus ``drift``).
        drift: per channel, the gain over one cycle of a winding angle (see :func:`winding`).
    """
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    if values.ndim == 1:
        values = values[:, None]
    if len(times) <= DEGREE + 1:
        raise TimingError(f"{len(times)} kept samples are too few for a quintic refit; keep more")
    if not times[-1] < times[0] + period:
        raise TimingError("the kept samples span more than one period")
    drift = None if drift is None or not np.any(drift) else np.array(drift, dtype=float)
    if drift is not None:
        values = values - np.multiply.outer(times, drift / period)
    knots = periodic_knots(np.append(times, times[0] + period))
    coef = solve_periodic(knots, values)
    spline = BSpline(knots, coef, DEGREE, extrapolate="periodic")
    return PeriodicSpline(float(period), spline, drift)


def periodic_knots(x: np.ndarray) -> np.ndarray:
    """The knots of the periodic spline through ``x`` (the last one ``x[0] + period``): ``x``
    with DEGREE knots on either side continued periodically, shape (len(x) + 2 DEGREE,) (as
    scipy's ``make_interp_spline(..., bc_type="periodic")`` places them for an odd degree)."""
    k, dx = DEGREE, np.diff(x)
    m = len(dx)
    left = x[0] - np.cumsum(dx[::-1][np.arange(k) % m])
    right = x[-1] + np.cumsum(dx[np.arange(k) % m])
    return np.concatenate([left[::-1], x, right])


def solve_periodic(knots: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Coefficients of the periodic quintic interpolant of every column, one banded solve.

    scipy's ``make_interp_spline(..., bc_type="periodic")`` solves column by column; here the
    m = n_samples unknowns repeat with period m, so the collocation matrix at the samples
    (``BSpline.design_matrix``, folded) is cyclic with half-bandwidth 2: a banded part and two
    2x2 corners, a rank-4 correction (Sherman-Morrison-Woodbury). One banded solve
    (``scipy.linalg.solve_banded``) takes the correction's 4 columns and all the value columns
    together; the 4x4 capacitance system is solved after.

    Args:
        knots: from :func:`periodic_knots`, shape (m + 1 + 2 DEGREE,).
        values: the samples at ``knots[DEGREE:-DEGREE-1]``, shape (m, n_channels).

    Returns:
        B-spline coefficients, shape (m + DEGREE, n_channels): periodic, ``c[j] = c[j mod m]``.
    """
    k, m = DEGREE, len(values)
    design = BSpline.design_matrix(knots[k : k + m], knots, k).tocoo()
    rows, cols, vals = design.row, design.col - 2, design.data  # unknown p: coefficient p + 2
    offset = cols - rows
    inside = (np.abs(offset) <= 2) & (vals != 0.0)
    rows, cols, offset, vals = rows[inside], cols[inside], offset[inside], vals[inside]
    band = np.zeros((5, m))
    direct = (cols >= 0) & (cols < m)
    band[2 - offset[direct], cols[direct]] = vals[direct]
    corner_cols = np.array([m - 2, m - 1, 0, 1])
    u = np.zeros((m, 4))
    wrapped = cols[~direct] % m  # the column of corner_cols each wrapped entry is in
    u[rows[~direct], np.where(wrapped >= m - 2, wrapped - (m - 2), wrapped + 2)] = vals[~direct]
    solved = solve_banded((2, 2), band, np.hstack([u, values]), check_finite=False)
    z, y = solved[:, :4], solved[:, 4:]
    capacitance = np.eye(4) + z[corner_cols]
    shifted = y - z @ solve(capacitance, y[corner_cols], check_finite=False)
    return shifted[(np.arange(m + k) - 2) % m]


def uniform_grid(period: float, dt: float) -> np.ndarray:
    """Times ``k * dt`` in ``[0, period)`` [s]: one cycle, its end (the next start) left out."""
    return np.arange(int(np.ceil(period / dt - 1e-9))) * dt
