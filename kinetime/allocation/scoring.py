"""Scoring candidate allocations cheaply: the shared measures of every chooser (step 7).

The allocation of a district only changes the motion in and near that district, so a candidate is
scored on a :class:`Window`: a refit of the district's neighbourhood (plus a margin reaching into
the die areas on both sides), integrating jerk and acceleration over the window's interior; the
rest of the cycle is the original motion, shifted in time. Scores are relative: each column's
change of integral j^2 over its original total (:func:`totals`), summed over columns. The
whole-cycle f2 score (:func:`f2_score`) compares candidates over the full refit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline

from ..errors import TimingError
from ..method.spline import DEGREE, PeriodicSpline, Pieces, columns, gauss_nodes
from ..method.standards import Metrics, sharpness
from ..method.timing import District, DistrictParams, Timing
from ..robot.ik import IKSolver
from ..run.problem import Problem

#: Samples of the window beyond the largest ignored run on each side (inside the die areas).
MARGIN = 80
#: The most samples a district may ignore at each end.
MAX_IGNORE = 300
#: The units that ``max_die_move`` bounds, in its order: positions [m], angles [rad].
DIE_MOVE_UNITS = ("m", "rad")


@dataclass(frozen=True)
class WindowFigures:
    """A candidate's figures over its window's scored region, each shape (n_measured,).

    Attributes:
        a2: integral of a^2 per measured column [unit^2/s^3].
        j2: integral of j^2 [unit^2/s^5].
        a_peak: max |a| [unit/s^2].
        j_peak: max |j| [unit/s^3].
        sharpness: max |j| / local RMS of j on the uniform grid.
        moves: max |refit - original| over the ignored samples [unit] (0 when none).
    """

    a2: np.ndarray
    j2: np.ndarray
    a_peak: np.ndarray
    j_peak: np.ndarray
    sharpness: np.ndarray
    moves: np.ndarray


class Window:
    """The refit of one district's neighbourhood for candidate parameters.

    Args:
        problem: the prepared original cycle.
        district: the district (its extra time and intervals).
        ig_max: the most samples a candidate ignores at each end (sizes the window).
    """

    def __init__(self, problem: Problem, district: District, ig_max: int) -> None:
        self.problem, self.district = problem, district
        n = problem.trajectory.n_samples
        self.n, self.dt = n, problem.trajectory.dt
        self.ig_max = ig_max
        lo = district.start - ig_max - MARGIN
        hi = district.end + ig_max + MARGIN
        self.idx = np.arange(lo, hi + 1)
        turns = np.floor_divide(self.idx, n)
        self.values = problem.samples[self.idx % n] + turns[:, None] * problem.drift[None, :]
        self.cols = problem.measured
        # a column constant over the whole cycle (a held joint) stays so under any retime:
        # scored as the original, not through the refit's rounding (whose jerk, over a limit
        # made from the original's rounding, would be an excess)
        self.live = np.flatnonzero(problem.moving)
        # the moving columns' samples, as a refit-only score fits them
        self.measured_values = self.values[:, self.cols[self.live]]
        inner = MARGIN // 2
        self.inner = (lo + inner, hi - inner)  # sample indices bounding the scored region
        # the original's integrals over the same stretch of motion
        t0, t1 = self.inner[0] * self.dt, self.inner[1] * self.dt
        self.orig_a2, self.orig_j2 = integrals(problem.original, t0, t1, self.cols)

    def times(self, params: DistrictParams) -> np.ndarray:
        """New times of the window's samples, 0 at the district's start [s], shape (m,)."""
        d, dt = self.district, self.dt
        w = params.shape.weights(d.intervals)
        inside = np.concatenate([[0.0], np.cumsum(dt + d.extra_time * w)])
        before = (self.idx[self.idx < d.start] - d.start) * dt
        after = inside[-1] + (self.idx[self.idx > d.end] - d.end) * dt
        return np.concatenate([before, inside, after])

    def dropped(self, params: DistrictParams) -> np.ndarray:
        """Which of the window's samples the candidate ignores, shape (m,) of bool."""
        d, m = self.district, int(params.ignore)
        if m == 0:
            return np.zeros(len(self.idx), dtype=bool)
        return ((self.idx > d.start - m) & (self.idx <= d.start)) | (
            (self.idx >= d.end) & (self.idx < d.end + m)
        )

    def score(
        self,
        params: DistrictParams,
        solver: IKSolver | None = None,
        dt_out: float | None = None,
    ) -> WindowFigures:
        """The measured columns' figures over the scored region for candidate parameters.

        With an IK ``solver``, the joints come from IK of the refitted channels on a grid of
        step ``dt_out`` [s] (as the pipeline makes them) instead of the refit of their samples.
        """
        if not len(self.live):  # nothing moves: every figure the original's
            return self._figures(None, None, None, None, None)
        t, drop = self.times(params), self.dropped(params)
        t0, t1 = t[self.inner[0] - self.idx[0]], t[self.inner[1] - self.idx[0]]
        kept = ~drop
        knots = t[kept]
        breaks = knots[(knots >= t0) & (knots <= t1)]
        nodes, weights = gauss_nodes(breaks)
        grid = np.arange(t0, t1, self.dt)  # a uniform grid for the sharpness
        if solver is None:
            spline = make_interp_spline(knots, self.measured_values[kept], DEGREE)
            parts = [(np.arange(len(self.live)), spline, None)]
            measured = _Columns([(where, s) for where, s, _ in parts])
        else:  # every column: IK needs the joints' samples as seeds
            spline = make_interp_spline(knots, self.values[kept], DEGREE)
            g = np.arange(t[0], t[-1], 2 * (dt_out or self.dt))  # every other output sample
            q = self.problem.solve_joints(spline(g), g, solver).values
            parts = self._parts(spline, make_interp_spline(g, q, DEGREE), g)
            measured = _Columns([(where, s) for where, s, _ in parts])
        # a candidate's figures only rank it: its acceleration and jerk come from the derivative
        # splines' pieces (see BSpline.derivative), the verdict's are evaluated as the final run's
        acc, jerk, jerk_grid = _motion(parts, breaks, nodes, grid, len(self.live))
        at_drop = measured(t[drop])
        moves = np.zeros(len(self.live))
        if drop.any():
            moves = np.abs(at_drop - self.measured_values[drop]).max(axis=0)
        return self._figures(
            (weights @ acc**2, weights @ jerk**2),
            np.abs(acc).max(axis=0),
            np.abs(jerk).max(axis=0),
            sharpness(jerk_grid, self.dt),
            moves,
        )

    def _figures(self, integrals_, a_peak, j_peak, sharp, moves) -> WindowFigures:
        """Every measured column's figures from the moving columns' (None: none moves): a
        constant column's integrals the original's, its peaks and moves 0."""
        a2, j2 = self.orig_a2.copy(), self.orig_j2.copy()
        full = [np.zeros(len(self.cols)) for _ in range(4)]
        if integrals_ is not None:
            a2[self.live], j2[self.live] = integrals_
            for out, part in zip(full, (a_peak, j_peak, sharp, moves), strict=True):
                out[self.live] = part
        return WindowFigures(a2, j2, *full)

    def _parts(self, spline: BSpline, joints: BSpline, at: np.ndarray) -> list[tuple]:
        """The moving measured columns as ``(where, spline, its breaks)`` parts: the channels'
        of the refit (None: the candidate's times), the joints' of the joints' fit through
        ``at``."""
        n_ch, cols = self.problem.n_channels, self.cols[self.live]
        is_joint = cols >= n_ch
        parts = [
            (np.flatnonzero(~is_joint), columns(spline, cols[~is_joint]), None),
            (np.flatnonzero(is_joint), columns(joints, cols[is_joint] - n_ch), at),
        ]
        return [part for part in parts if len(part[0])]


def _motion(parts, breaks: np.ndarray, nodes: np.ndarray, grid: np.ndarray, width: int):
    """The acceleration and jerk at ``nodes`` (the Gauss nodes of ``breaks``) and the jerk on
    ``grid``, shapes (len(nodes), width) and (len(grid), width), of the columns of the
    ``(where, spline, its breaks)`` parts. The acceleration is cubic between a spline's knots:
    its pieces (:class:`~kinetime.method.spline.Pieces`) come from its values and slopes at breaks
    among which are all its knots, ``breaks`` (None: the refit's, whose nodes are the pieces'
    own) or the spline's own (a joints' fit)."""
    spans = len(breaks) - 1
    acc, jerk, jerk_grid = (np.empty((rows, width)) for rows in (4 * spans, 4 * spans, len(grid)))
    for measured, spline, own in parts:
        where = _span(measured)
        at = breaks if own is None else own
        acceleration = spline.derivative(2)
        motion = Pieces(at, [acceleration(at), acceleration(at, 1)])
        if own is None:
            acc[:, where], jerk[:, where] = motion.at_nodes(), motion.at_nodes(True)
        else:
            acc[:, where], jerk[:, where] = motion.values(nodes), motion.slopes(nodes)
        jerk_grid[:, where] = motion.slopes(grid)
    return acc, jerk, jerk_grid


def _span(columns: np.ndarray) -> slice | np.ndarray:
    """Column indices as a slice where they run on one by one (a copy into a slice of columns
    is several times faster than into listed ones), else as they are."""
    if len(columns) and np.array_equal(columns, np.arange(columns[0], columns[0] + len(columns))):
        return slice(int(columns[0]), int(columns[0]) + len(columns))
    return columns


class _Columns:
    """Columns of a motion from several splines: ``(where, spline)`` pairs, each spline's
    values in columns ``where`` of the whole."""

    def __init__(self, parts: list[tuple[np.ndarray, BSpline]]) -> None:
        self.parts = [(_span(where), s) for where, s in parts if len(where)]
        self.width = sum(len(where) for where, _ in parts)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        if len(self.parts) == 1:
            return self.parts[0][1](x)
        out = np.empty((*np.shape(x), self.width))
        for where, s in self.parts:
            out[..., where] = s(x)
        return out


def integrals(
    spline: PeriodicSpline, t0: float, t1: float, cols: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Integral of a^2 and of j^2 of columns ``cols`` over ``[t0, t1]`` [s], each (len(cols),)."""
    knots = np.unique(spline.spline.t)
    inside = knots[(knots > t0) & (knots < t1)]
    nodes, weights = gauss_nodes(np.concatenate([[t0], inside, [t1]]))
    acc, jerk = (v[:, cols] for v in spline.derivatives(nodes, (2, 3)))
    return weights @ acc**2, weights @ jerk**2


def totals(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """Integral a^2 and j^2 of each measured column over the original cycle (1 for a column
    that never moves, so relative changes stay finite: one constant over the cycle, whose
    figures are the fit's rounding, :attr:`~kinetime.run.problem.Problem.moving`), each shape
    (n_measured,)."""
    m, cols, period = problem.metrics, problem.measured, problem.trajectory.period
    a2, j2 = m.f1[cols] ** 2 * period, m.f2[cols] ** 2 * period
    moving = problem.moving
    return np.where(moving & (a2 > 0), a2, 1.0), np.where(moving & (j2 > 0), j2, 1.0)


def f2_score(problem: Problem, after: Metrics) -> float:
    """The f2 score: sum over the measured names that move of f2 after / f2 before (a name
    constant over the cycle has the fit's rounding for f2, before and after)."""
    before = problem.metrics.f2[problem.measured]
    scale = np.where(before > 1e-12, before, 1.0)
    return float(np.sum((after.f2 / scale)[problem.moving]))


def whole_score(problem: Problem, params, dt_out: float) -> float:
    """The f2 score of the whole refit (joints: the refit of their samples); inf when the
    parameters do not make a timing."""
    try:
        _, _, after = problem.evaluate(params, dt_out)
    except TimingError:
        return float("inf")
    return f2_score(problem, after)


def largest_ignore(problem: Problem, timing: Timing, k: int) -> int:
    """The most samples district ``k`` may ignore at each end: half of the shorter neighbouring
    die area, less the window's margin, so windows and ignored runs of two districts never meet."""
    n = problem.trajectory.n_samples
    d = timing.districts[k]
    lengths = [w.length(n) for w in timing.die_areas if w.borders(d.start, d.end, n)]
    shortest = min(lengths) if lengths else n
    return int(max(0, min(MAX_IGNORE, shortest // 2 - MARGIN - 1)))


def moves_by_unit(moves: np.ndarray, units: list[str]) -> dict[str, float]:
    """The largest of ``moves`` per bounded unit ("m", "rad"), 0 for a unit not present."""
    units_a = np.array(units)
    return {u: float(np.max(moves[units_a == u], initial=0.0)) for u in DIE_MOVE_UNITS}


def die_move_excess(by_unit: dict[str, float], limit: tuple[float, float]) -> float:
    """How far moves exceed ``max_die_move``, relative (0 within it)."""
    return float(
        sum(max(by_unit[u] / lim - 1, 0.0) for u, lim in zip(DIE_MOVE_UNITS, limit, strict=True))
    )
