"""Step 7 as a search: per district, the allocation that keeps standards I and III and then has
the least RMS jerk (f2), then the least RMS acceleration (f1), over all channels and joints.

The allocation of a district only changes the motion in and near that district, so the search
scores each district on its own: it refits a window around the district (plus a margin reaching
into the die areas on both sides) for each candidate, and integrates jerk and acceleration over
that window's interior; the rest of the cycle is the original motion, shifted in time. Scores are
relative: each channel's change of integral j^2 over its original total, summed over channels.
The winner is then evaluated whole, against the given (e.g. the paper's) parameters too, and the
given ones are kept should they do better on f2.

The curve's shape depends only on t_i / sigma and mu / sigma, so t_i = t_j stay at the given
values (8, the paper's) and sigma and mu are searched, with the ignored samples.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from scipy.interpolate import make_interp_spline

from ..errors import IKError, TimingError
from ..problem import Problem
from ..spline import DEGREE, gauss_nodes
from ..standards import F_TOLERANCE, SHARPNESS_LIMIT, SHARPNESS_SLACK, sharpness
from ..timing import District, DistrictParams, district_weights

#: Samples of the window beyond the largest ignored run on each side (inside the die areas).
MARGIN = 80
#: The most samples a district may ignore at each end.
MAX_IGNORE = 300
#: Starting shapes of the coordinate search: sigma (t_i = t_j = 8) and ignored samples.
START_SIGMAS = (1.0, 2.0, 3.2)
START_IGNORES = (0, 100, 200)
#: Rounds of the coordinate search (steps halve each round).
ROUNDS = 3
#: Candidates a district's coordinate search may try (a count, not a time: the same input gives
#: the same choice on any machine).
MAX_CANDIDATES = 22
#: Candidates per district scored again with the joints from IK.
TOP = 2
#: The largest move of an ignored sample that a candidate may make [m or rad].
MAX_IGNORED_MOVE = 0.08


@dataclass(frozen=True)
class Choice:
    """The parameters chosen and what the search saw.

    Attributes:
        params: per district, in cycle order.
        report: JSON-ready: candidates tried, seconds, chosen vs given scores per district.
    """

    params: tuple[DistrictParams, ...]
    report: dict


class _Window:
    """The refit of one district's neighbourhood for candidate parameters."""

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
        inner = MARGIN // 2
        self.inner = (lo + inner, hi - inner)  # sample indices bounding the scored region
        # the original's integrals over the same stretch of motion
        t0, t1 = self.inner[0] * self.dt, self.inner[1] * self.dt
        self.orig_a2, self.orig_j2 = _integrals(problem.original, t0, t1, self.cols)

    def times(self, params: DistrictParams) -> np.ndarray:
        """New times of the window's samples, 0 at the district's start [s]."""
        d, dt = self.district, self.dt
        w = district_weights(d.intervals, params)
        inside = np.concatenate([[0.0], np.cumsum(dt + d.extra_time * w)])
        before = (self.idx[self.idx < d.start] - d.start) * dt
        after = inside[-1] + (self.idx[self.idx > d.end] - d.end) * dt
        return np.concatenate([before, inside, after])

    def score(self, params: DistrictParams, solver=None, dt_out: float | None = None):
        """Figures of the measured columns over the scored region for candidate parameters:
        integral a^2, integral j^2, peak |a|, peak |j|, sharpness (each per column) and the
        largest move of an ignored sample (over the channels).

        With an IK ``solver``, the joints come from IK of the refitted channels on a grid of
        step ``dt_out`` (as the pipeline makes them) instead of the refit of their samples.
        """
        d, p = self.district, self.problem
        t = self.times(params)
        m = int(params.ignore)
        drop = ((self.idx > d.start - m) & (self.idx <= d.start)) | (
            (self.idx >= d.end) & (self.idx < d.end + m)
        )
        if m == 0:
            drop[:] = False
        # every column when IK needs the joints' samples as seeds, else the measured ones only
        cols = slice(None) if solver is not None else self.cols
        pick = self.cols if solver is not None else slice(None)
        spline = make_interp_spline(t[~drop], self.values[~drop][:, cols], k=DEGREE)
        n_ch = p.n_channels  # the channels come first in both column sets
        moved = (
            float(np.abs(spline(t[drop])[:, :n_ch] - self.values[drop, :n_ch]).max())
            if drop.any()
            else 0.0
        )
        t0, t1 = t[self.inner[0] - self.idx[0]], t[self.inner[1] - self.idx[0]]
        knots = t[~drop]
        inner = knots[(knots >= t0) & (knots <= t1)]
        nodes, weights = gauss_nodes(inner)
        # one evaluation per derivative: the Gauss nodes, then a uniform grid for the sharpness
        grid = np.arange(t0, t1, self.dt)
        where = np.concatenate([nodes, grid])
        acc = spline(where[: len(nodes)], 2)[:, pick]
        both = spline(where, 3)[:, pick]
        jerk, jerk_grid = both[: len(nodes)], both[len(nodes) :]
        if solver is not None:
            acc, jerk, jerk_grid = self._with_ik(
                spline, t, solver, dt_out, nodes, grid, acc, jerk, jerk_grid
            )
        return (
            weights @ acc**2,
            weights @ jerk**2,
            np.abs(acc).max(axis=0),
            np.abs(jerk).max(axis=0),
            sharpness(jerk_grid, self.dt),
            moved,
        )

    def _with_ik(self, spline, t, solver, dt_out, nodes, grid, acc, jerk, jerk_grid):
        """Replace the joint columns by those of IK along the refitted channels."""
        p = self.problem
        roles, robot = p.roles, p.robot
        n_ch = p.n_channels
        step = 2 * (dt_out or self.dt)  # every other output sample: enough for the figures
        g = np.arange(t[0], t[-1], step)
        on = spline(g)
        seeds = on[:, n_ch:].copy()
        for k, name in enumerate(roles.redundant):
            seeds[:, robot.joint_names.index(name)] = on[:, roles.task.dim + k]
        q = solver.solve(on[:, : roles.task.dim], seeds, g).values
        joints = make_interp_spline(g, q, k=DEGREE)
        measured_joints = [c - n_ch for c in self.cols if c >= n_ch]
        j_cols = [k for k, c in enumerate(self.cols) if c >= n_ch]
        acc, jerk, jerk_grid = acc.copy(), jerk.copy(), jerk_grid.copy()
        acc[:, j_cols] = joints(nodes, 2)[:, measured_joints]
        jerk[:, j_cols] = joints(nodes, 3)[:, measured_joints]
        jerk_grid[:, j_cols] = joints(grid, 3)[:, measured_joints]
        return acc, jerk, jerk_grid


def _integrals(spline, t0: float, t1: float, cols: np.ndarray):
    knots = np.unique(spline.spline.t)
    inside = knots[(knots > t0) & (knots < t1)]
    nodes, weights = gauss_nodes(np.concatenate([[t0], inside, [t1]]))
    return weights @ spline(nodes, 2)[:, cols] ** 2, weights @ spline(nodes, 3)[:, cols] ** 2


def search(problem: Problem, given: list[DistrictParams], dt_out: float) -> Choice:
    """Choose each district's parameters (see the module's description).

    Per district: a coordinate search from a few starting shapes (sigma, then the ignored
    samples, then mu, in shrinking steps), scored with the joints' samples refitted (cheap);
    the best few scored again with the joints from IK, as the pipeline makes them. Then the
    combination of districts that keeps f1 and f2 within standard III with the least f2, and a
    whole-cycle check against the given parameters: the better of the two is kept.

    Args:
        problem: the prepared original cycle.
        given: the cell's per-district parameters (the paper's, say), or none.
        dt_out: the output grid step [s].
    """
    start = time.perf_counter()
    base = problem.timing(given)  # the districts, their extra time, the given parameters
    m = problem.metrics
    cols = problem.measured
    period_s = problem.line_period
    totals = _totals(problem)
    limits = (
        np.array([problem.limits.a_max[n] for n in problem.names]),
        np.array([problem.limits.j_max[n] for n in problem.names]),
        np.maximum(SHARPNESS_LIMIT, SHARPNESS_SLACK * m.sharpness[cols]),
    )
    solver = None
    if problem.robot is not None:
        from ..robot.ik import IKSolver

        solver = IKSolver(problem.robot, problem.roles.task, problem.roles.solved)
    counts = {"refit": 0, "ik": 0}
    per_district, windows = [], []
    for k, d in enumerate(base.districts):
        win = _Window(problem, d, _largest_ignore(problem, base, k))
        windows.append(win)
        scored = _district_search(win, d.params, totals, limits, counts)
        # the least f2 overall, and the least rise of the worst channel (standard III is per
        # channel: a joint that hardly moves elsewhere rises most)
        by_sum = sorted(scored, key=lambda p: scored[p].key)[:TOP]
        by_worst = sorted(scored, key=lambda p: scored[p].worst_key)[:1]
        finalists = list(dict.fromkeys([*by_sum, *by_worst, d.params]))
        if solver is not None:
            scored = {p: _score(win, p, totals, limits, counts, solver, dt_out) for p in finalists}
        else:
            scored = {p: scored[p] for p in finalists}
        per_district.append((d.params, scored))
    chosen, predicted = _best_combination(per_district, windows, totals, m, cols, period_s)
    given_params = [g for g, _ in per_district]
    score_chosen = _whole_score(problem, chosen, dt_out)
    score_given = _whole_score(problem, given_params, dt_out)
    kept = "chosen"
    if score_given < score_chosen:
        chosen, kept = given_params, "given (they did better on f2)"
    rows = []
    for k, ((given_p, scored), p) in enumerate(zip(per_district, chosen, strict=True)):
        rows.append(
            {
                "district": k,
                "chosen": _params_dict(p),
                "given": _params_dict(given_p),
                "f2_change_chosen": scored[p].rel_j2 if p in scored else None,
                "f2_change_given": scored[given_p].rel_j2,
                "ignored_move_chosen": scored[p].moved if p in scored else None,
            }
        )
    return Choice(
        tuple(chosen),
        {
            "candidates": counts["refit"] + counts["ik"],
            "candidates_with_ik": counts["ik"],
            "seconds": time.perf_counter() - start,
            "kept": kept,
            "predicted_standards_I_III": predicted,
            "f2_score_chosen": score_chosen,
            "f2_score_given": score_given,
            "districts": rows,
            "note": "t_i = t_j are kept (only t_i/sigma and mu/sigma shape the curve); f2 scores "
            "are sums over channels and joints of f2 after / f2 before (joints from the refit of "
            "their samples)",
        },
    )


@dataclass(frozen=True)
class _Scored:
    """A candidate's figures over its district's window."""

    violation: float  # 0 when feasible: sum of the excesses over the limits (relative)
    rel_j2: float  # change of integral j^2 over the original totals, summed over columns
    rel_a2: float
    a2: np.ndarray
    j2: np.ndarray
    moved: float
    worst: float = 0.0  # the largest change of integral j^2 of one column over its total

    @property
    def key(self) -> tuple:
        return (
            self.violation > 0,
            self.violation if self.violation > 0 else self.rel_j2,
            self.rel_a2,
        )

    @property
    def worst_key(self) -> tuple:
        return (
            self.violation > 0,
            self.violation if self.violation > 0 else self.worst,
            self.rel_j2,
        )


def _score(win, p, totals, limits, counts, solver=None, dt_out=None) -> _Scored:
    counts["ik" if solver is not None else "refit"] += 1
    try:
        a2, j2, ap, jp, sh, moved = win.score(p, solver, dt_out)
    except (IKError, ValueError):
        return _Scored(np.inf, np.inf, np.inf, None, None, np.inf, np.inf)
    lim_a, lim_j, allowed = limits
    change = (j2 - win.orig_j2) / totals[1]
    excess = (
        np.maximum(ap / lim_a - 1, 0).sum()
        + np.maximum(jp / lim_j - 1, 0).sum()
        + np.maximum(sh / allowed - 1, 0).sum()
        + max(moved / MAX_IGNORED_MOVE - 1, 0)
    )
    rel_a2 = float(np.sum((a2 - win.orig_a2) / totals[0]))
    return _Scored(float(excess), float(np.sum(change)), rel_a2, a2, j2, moved, float(change.max()))


def _district_search(win, given_p, totals, limits, counts) -> dict:
    """Coordinate search of one district's parameters; every candidate's score."""
    scored: dict[DistrictParams, _Scored] = {}

    def add(p: DistrictParams) -> None:
        if p.ignore > win.ig_max or p.ignore < 0 or abs(p.mu) >= 0.8 * min(p.t_i, p.t_j):
            return
        if p not in scored and len(scored) < MAX_CANDIDATES:
            scored[p] = _score(win, p, totals, limits, counts)

    scored[given_p] = _score(win, given_p, totals, limits, counts)  # whatever the budget
    for sigma in START_SIGMAS:
        for ignore in START_IGNORES:
            add(replace(given_p, mu=0.0, sigma=sigma, ignore=min(ignore, win.ig_max)))
    factor, ig_step, mu_step = 1.4, 50, 1.0
    for _ in range(ROUNDS):
        best = min(scored, key=lambda p: scored[p].key)
        for cand in (
            replace(best, sigma=best.sigma / factor),
            replace(best, sigma=best.sigma * factor),
            replace(best, ignore=best.ignore - ig_step),
            replace(best, ignore=best.ignore + ig_step),
            replace(best, mu=best.mu - mu_step),
            replace(best, mu=best.mu + mu_step),
        ):
            add(cand)
        factor, ig_step, mu_step = np.sqrt(factor), max(ig_step // 2, 10), mu_step / 2
    return scored


def _best_combination(per_district, windows, totals, m, cols, period_s):
    """The districts' candidates that together keep f1, f2 within standard III, least f2."""
    orig_a2 = sum(w.orig_a2 for w in windows)
    orig_j2 = sum(w.orig_j2 for w in windows)
    still = m.f2[cols] <= 1e-6 * m.f2[cols].max()
    best, best_key = None, None
    for combo in _combinations([list(scored) for _, scored in per_district]):
        parts = [per_district[k][1][p] for k, p in enumerate(combo)]
        if any(part.a2 is None for part in parts):
            continue
        a2 = totals[0] - orig_a2 + sum(part.a2 for part in parts)
        j2 = totals[1] - orig_j2 + sum(part.j2 for part in parts)
        f1 = np.sqrt(np.maximum(a2, 0) / period_s) / np.maximum(m.f1[cols], 1e-300)
        f2 = np.sqrt(np.maximum(j2, 0) / period_s) / np.maximum(m.f2[cols], 1e-300)
        excess = float(
            np.sum(np.maximum(f1[~still] - 1 - F_TOLERANCE, 0))
            + np.sum(np.maximum(f2[~still] - 1 - F_TOLERANCE, 0))
            + sum(part.violation for part in parts)
        )
        key = (excess > 0, excess, float(np.sum(f2[~still])), float(np.sum(f1[~still])))
        if best_key is None or key < best_key:
            best, best_key = combo, key
    if best is None:
        return [g for g, _ in per_district], False
    return list(best), not best_key[0]


def _totals(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """Integral a^2 and j^2 of each measured column over the original cycle (1 for a column
    that never moves, so relative changes stay finite)."""
    m, cols, period = problem.metrics, problem.measured, problem.trajectory.period
    a2, j2 = m.f1[cols] ** 2 * period, m.f2[cols] ** 2 * period
    return np.where(a2 > 0, a2, 1.0), np.where(j2 > 0, j2, 1.0)


def _combinations(options: list[list]) -> list[tuple]:
    out = [()]
    for opts in options:
        out = [c + (o,) for c in out for o in opts]
    return out


def _whole_score(problem: Problem, params, dt_out: float) -> float:
    """Sum over the measured names of f2 after / f2 before, from the whole refit."""
    try:
        _, _, after = problem.evaluate(params, dt_out)
    except TimingError:
        return float("inf")
    before = problem.metrics.f2[problem.measured]
    scale = np.where(before > 1e-12, before, 1.0)
    return float(np.sum(after.f2 / scale))


def _largest_ignore(problem: Problem, timing, k: int) -> int:
    """The most samples district k may ignore at each end: half of the shorter neighbouring die
    area, less the window's margin, so windows and ignored runs of two districts never meet."""
    n = problem.trajectory.n_samples
    lengths = []
    d = timing.districts[k]
    for w in timing.die_areas:
        exit_ = w.exit % n
        if exit_ == d.start % n or w.enter % n == d.end % n:
            length = (exit_ - w.enter) % n
            lengths.append(length)
    shortest = min(lengths) if lengths else n
    return int(max(0, min(MAX_IGNORE, shortest // 2 - MARGIN - 1)))


def _params_dict(p: DistrictParams) -> dict:
    return {"mu": p.mu, "sigma": p.sigma, "t_i": p.t_i, "t_j": p.t_j, "ignore": int(p.ignore)}
