"""One measurement for every row of the comparison: refit, figures, path deviation, standards.

A method's result is a :class:`Samples`: every column of ``problem.samples`` at new times over one
line period. Every row is refitted with the same periodic quintic spline and measured the same way:

- f1, f2: the mean over the measured columns of after / before (each RMS over its own cycle);
- j_peak: the largest after / before peak jerk;
- path_dev (m) and path_dev_angle (rad): the largest distance from the refit's task point at each
  output sample (uniform grid of t_M over P_S) to the original task path: the nearest point of
  the path (on the chords of the original path densified PATH_DENSITY times from the original
  spline; angles weighed ANGLE_SCALE m/rad in the search), its position part's norm and its
  angle part's largest component. Robot-free cases measure all their columns as positions (in
  the columns' unit);
- velocity_jump, acceleration_jump: the largest one-sided finite-difference jump at a district
  end from the method's own samples, relative to the column's peak;
- standards I and III (:mod:`kinetime.method.standards`) on the measured columns; standard II (the
  collision sweep of the cell) where the case has a robot and a cell with bodies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from kinetime.method.spline import PeriodicSpline, fit_periodic, gauss_nodes, uniform_grid
from kinetime.method.standards import measure, standard_one, standard_three, standard_two

#: A column whose original figure is below this fraction of the largest column's is still: it
#: has no after / before ratio and is left out of the means.
STILL = 1e-6
#: Points of the original path per original interval for the nearest-point search.
PATH_DENSITY = 8
#: Nearest vertices of the densified path whose chords are searched.
NEAREST = 8
#: Length per radian [m/rad] weighing angles in the nearest-point search.
ANGLE_SCALE = 1.0


@dataclass(frozen=True)
class Samples:
    """A retimed cycle as samples: every column at new times [s].

    Attributes:
        times: shape (n,), increasing, in [0, P_S).
        values: shape (n, n_columns).
        boundaries: indices into ``times`` of the district ends.
    """

    times: np.ndarray
    values: np.ndarray
    boundaries: tuple[int, ...]


def mean_ratio(after: np.ndarray, before: np.ndarray) -> float:
    """The mean of after / before over the moving columns (a column whose ``before`` is below
    STILL of the largest is still, and left out: it has no ratio)."""
    moving = before > STILL * before.max()
    return float(np.mean(after[moving] / before[moving]))


def max_ratio(after: np.ndarray, before: np.ndarray) -> float:
    """The largest after / before over the moving columns."""
    moving = before > STILL * before.max()
    return float(np.max(after[moving] / before[moving]))


def row(problem, result: Samples, case) -> dict:
    """The figures of one method's result (see the module's docstring)."""
    spline = fit_periodic(result.times, result.values, problem.line_period, problem.drift)
    cols = problem.measured
    after = measure(spline, problem.trajectory.dt).take(cols)
    before = problem.metrics.take(cols)
    out = {
        "f1": mean_ratio(after.f1, before.f1),
        "f2": mean_ratio(after.f2, before.f2),
        "j_peak": max_ratio(after.j_peak, before.j_peak),
        "district_jerk": district_jerk(problem, spline, result),
        **path_deviation(problem, spline, case.path),
        **jumps(problem, result),
        "I": standard_one(problem.names, before, after, problem.limits).passed,
        "III": standard_three(problem.names, before, after, problem.limits).passed,
    }
    if case.cell is not None:
        out["II"] = clearance(problem, spline, case.cell).passed
    return out


def clearance(problem, spline: PeriodicSpline, cell):
    """Standard II of a refit of every column: the sweep of the cell over one line period."""
    from kinetime.cell.collision import sweep
    from kinetime.cell.scene import build_scene

    n_ch = problem.n_channels
    joints = spline.columns(n_ch, n_ch + len(problem.joint_names))
    grid = uniform_grid(problem.line_period, problem.trajectory.dt)
    scene = build_scene(problem.robot, joints, cell, problem.line_period)
    return standard_two(sweep(scene, grid, cell.safety_margin, cell.pairs, problem.line_period))


@dataclass(frozen=True)
class OriginalPath:
    """The original task path, densified PATH_DENSITY times from the original spline.

    Attributes:
        columns: the task columns, positions first, shape (k,).
        scale: per task column, 1 for a position, ANGLE_SCALE [m/rad] for an angle, (k,).
        n_positions: how many of the columns are positions.
        points: the scaled path points, shape (m, k); tree: their KD-tree.
    """

    columns: np.ndarray
    scale: np.ndarray
    n_positions: int
    points: np.ndarray
    tree: cKDTree

    @staticmethod
    def of(problem) -> OriginalPath:
        n, dt = problem.trajectory.n_samples, problem.trajectory.dt
        t = np.arange(n * PATH_DENSITY) * dt / PATH_DENSITY
        if problem.roles is None:
            pos, ang = list(range(problem.n_channels)), []
        else:
            names, units = list(problem.channels), problem.units
            task = problem.roles.task.channels
            pos = [names.index(c) for c in task if units.get(c) == "m"]
            ang = [names.index(c) for c in task if units.get(c) == "rad"]
        cols = np.array(pos + ang)
        scale = np.array([1.0] * len(pos) + [ANGLE_SCALE] * len(ang))
        points = problem.original(t)[:, cols] * scale
        return OriginalPath(cols, scale, len(pos), points, cKDTree(points))


def path_deviation(problem, spline: PeriodicSpline, path: OriginalPath) -> dict:
    """Largest nearest-point distance of the refit's task points to the original path.

    The nearest point is sought in the task space with angles scaled by ANGLE_SCALE, on the
    chords of the densified original path around the NEAREST nearest vertices; the distance is
    then split: the position part's norm [m] and the angle part's largest component [rad].

    Returns:
        {"path_dev": [m], "path_dev_angle": [rad]} (the second only with angle channels).
    """
    grid = uniform_grid(problem.line_period, problem.trajectory.dt)
    q = spline(grid)[:, path.columns] * path.scale
    pts = path.points
    _, near = path.tree.query(q, k=NEAREST)
    best = np.full(len(q), np.inf)
    offset = np.zeros_like(q)  # task point minus its nearest path point (scaled)
    for k in near.T:
        for a in (k - 1, k):
            pa, pb = pts[a % len(pts)], pts[(a + 1) % len(pts)]
            d, u = _chord_distance(q, pa, pb)
            better = d < best
            best[better] = d[better]
            offset[better] = (q - pa - u[:, None] * (pb - pa))[better]
    m = path.n_positions
    out = {"path_dev": float(np.linalg.norm(offset[:, :m], axis=1).max())}
    if m < len(path.columns):
        out["path_dev_angle"] = float(np.abs(offset[:, m:]).max() / ANGLE_SCALE)
    return out


def _chord_distance(q: np.ndarray, pa: np.ndarray, pb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance of each point ``q[i]`` to the chord ``pa[i] .. pb[i]``, and the chord's parameter
    (0 .. 1) of the nearest point; shapes (m, k) -> (m,), (m,)."""
    seg = pb - pa
    u = np.sum((q - pa) * seg, axis=1) / np.maximum(np.sum(seg**2, axis=1), 1e-300)
    u = np.clip(u, 0.0, 1.0)
    return np.linalg.norm(q - pa - u[:, None] * seg, axis=1), u


def district_jerk(problem, spline: PeriodicSpline, result: Samples) -> list[float]:
    """Each district's share of the squared f2 ratio: the mean over the moving measured columns
    of ``int_district j^2 dt / (P_S f2_before^2)`` (district k from the time of sample
    ``boundaries[k]`` to that of ``boundaries[k + n_districts]``)."""
    cols = problem.measured
    before = problem.metrics.take(cols).f2
    moving = before > STILL * before.max()
    period = spline.period
    bp = spline.breakpoints()
    breaks_all = np.concatenate([bp, bp[1:] + period])
    half = len(result.boundaries) // 2
    out = []
    for k in range(half):
        t0 = result.times[result.boundaries[k]]
        t1 = result.times[result.boundaries[k + half]]
        t1 = t1 + period if t1 <= t0 else t1
        inner = breaks_all[(breaks_all > t0) & (breaks_all < t1)]
        nodes, weights = gauss_nodes(np.concatenate([[t0], inner, [t1]]))
        j2 = weights @ spline(nodes, 3)[:, cols] ** 2
        out.append(float(np.mean(j2[moving] / (period * before[moving] ** 2))))
    return out


def jumps(problem, result: Samples) -> dict:
    """Velocity and acceleration jumps at the district ends, from the samples (relative)."""
    times, values, period = result.times, result.values, problem.line_period
    vpk = np.abs(np.gradient(problem.samples, problem.trajectory.dt, axis=0)).max(axis=0)
    vpk = np.maximum(vpk, 1e-3 * vpk.max())  # a still column: relative to the moving ones
    apk = np.maximum(problem.metrics.a_peak, 1e-3 * problem.metrics.a_peak.max())
    jv = ja = 0.0
    for k in result.boundaries:
        i = np.arange(k - 2, k + 3) % len(times)
        tt = np.unwrap(times[i], period=period)
        v = np.diff(values[i], axis=0) / np.diff(tt)[:, None]
        jv = max(jv, float(np.max(np.abs(v[2] - v[1]) / vpk)))
        a = np.diff(v, axis=0) / (0.5 * (tt[2:] - tt[:-2]))[:, None]
        ja = max(ja, float(np.max(np.abs(a[2] - a[1]) / apk)))
    return {"velocity_jump": jv, "acceleration_jump": ja}


def floor_row(problem) -> dict:
    """The floor: a lower bound on f1 and f2 for any retime that keeps the die-area timing.

    Such a retime keeps the original's acceleration and jerk inside the die areas (same samples,
    same times) and can at best take them to zero in the districts. So per column

        f1_floor = sqrt(int_die a^2 dt / P_S) / f1_before,  f2_floor likewise with j,

    the integrals over the die-area windows of the original spline (exact, Gauss-Legendre on its
    knot spans); the row gives the mean over the measured columns, as the other rows do, and
    the die areas' peak jerk over the original's. No motion achieves it (a district must still
    move the robot between the windows); every other row is at or above it (the kinetime rows can
    dip below by what their ignored samples change inside the die areas).
    """
    n, dt = problem.trajectory.n_samples, problem.trajectory.dt
    cols = problem.measured
    acc2 = np.zeros(len(cols))
    jerk2 = np.zeros(len(cols))
    jpk = np.zeros(len(cols))
    for w in problem.die_areas:
        end = w.exit if w.exit > w.enter else w.exit + n
        nodes, weights = gauss_nodes(np.arange(w.enter, end + 1) * dt)
        a, j = problem.original(nodes, 2)[:, cols], problem.original(nodes, 3)[:, cols]
        acc2 += weights @ a**2
        jerk2 += weights @ j**2
        jpk = np.maximum(jpk, np.abs(j).max(axis=0))
    before = problem.metrics.take(cols)
    period = problem.line_period
    return {
        "f1": mean_ratio(np.sqrt(acc2 / period), before.f1),
        "f2": mean_ratio(np.sqrt(jerk2 / period), before.f2),
        "j_peak": max_ratio(jpk, before.j_peak),
    }
