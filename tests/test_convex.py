"""The convex allocation (--allocation convex, issue 27): its shape, its model of the jerk, its
line times and the presses' bounds it keeps."""

from dataclasses import replace

import numpy as np
import pytest
from helpers import (
    N_PAPER,
    P_M_PAPER,
    P_S_PAPER,
    PARAMS_PAPER,
    WINDOWS_PAPER,
    feeder5_problem,
    smooth_cycle,
)

from kinetime.allocation import convex
from kinetime.allocation.convex import StretchShape
from kinetime.allocation.convex_model import CycleModel, DistrictModel, basis
from kinetime.allocation.line_times import line_time_rows, open_bounds
from kinetime.allocation.scoring import Window, largest_ignore, totals
from kinetime.cell.press import CrankPress
from kinetime.cell.reader import Cell
from kinetime.run.press_windows import die_visits
from kinetime.run.problem import prepare

DT = P_M_PAPER / N_PAPER
FREE = convex.COEFFICIENTS - 8


@pytest.fixture(scope="module")
def robot_free():
    traj = smooth_cycle(channels=3)
    cell = Cell(line_period=P_S_PAPER, die_areas=tuple(WINDOWS_PAPER))
    return prepare(traj, cell)


def test_the_stretch_is_positive_sums_to_one_and_joins_c3():
    rng = np.random.default_rng(3)
    for c in (np.ones(FREE), rng.uniform(0.1, 2.0, FREE)):
        # many intervals a knot span: the first two midpoints lie where u's x^4 term leads
        w = StretchShape(tuple(c)).weights(100 * convex.COEFFICIENTS)
        assert np.all(w >= 0) and abs(w.sum() - 1) < 1e-14
        # u and its first three derivatives vanish at the ends: u ~ x^4 there
        assert w[1] / w[0] == pytest.approx(3.0**4, rel=0.02)
        assert w[-2] / w[-1] == pytest.approx(3.0**4, rel=0.02)


def test_the_model_jerk_is_the_refit_jerk(robot_free):
    """The district model's integral of j^2 (the chain rule in u) against the window refit's
    (the quintic spline through the samples at their new times), for the same stretch."""
    base = robot_free.timing(list(PARAMS_PAPER))
    _, j2_total = totals(robot_free)
    for k, d in enumerate(base.districts):
        model = DistrictModel(robot_free, d, j2_total)
        c = model.start()
        win = Window(robot_free, d, largest_ignore(robot_free, base, k))
        params = replace(d.params, ignore=0, shape=StretchShape(tuple(c)))
        refit = win.score(params)
        # the window's interior reaches MARGIN // 2 samples into the die areas on both sides,
        # where j is the original's: the model's district integral is the refit's less those
        assert model.cost(c) == pytest.approx(
            float(np.sum(refit.j2 / j2_total)) - _die_area_part(robot_free, win, j2_total),
            rel=0.02,
        )


def _die_area_part(problem, win, j2_total) -> float:
    """The original's integral of j^2 over the window's interior outside its district."""
    from kinetime.allocation.scoring import integrals

    d, dt = win.district, problem.trajectory.dt
    before = integrals(problem.original, win.inner[0] * dt, d.start * dt, win.cols)[1]
    after = integrals(problem.original, d.end * dt, win.inner[1] * dt, win.cols)[1]
    return float(np.sum((before + after) / j2_total))


def test_convex_keeps_every_sample_the_period_and_the_die_areas_and_beats_the_given_curve(
    robot_free,
):
    choice = convex.choose(robot_free, list(PARAMS_PAPER), DT, True)
    timing, fitted, after = robot_free.evaluate(list(choice.params))
    assert len(fitted.ignored) == 0  # every sample keeps its value
    assert abs(timing.intervals.sum() - P_S_PAPER) < 1e-9
    die = np.r_[531:1846, 2306:3552]
    assert np.array_equal(timing.intervals[die], np.full(len(die), DT))
    _, _, normal = robot_free.evaluate(list(PARAMS_PAPER))
    before = robot_free.metrics.f2
    assert np.sum(after.f2 / before) < 0.7 * np.sum(normal.f2 / before)


def test_the_chosen_stretch_joins_the_die_areas_c3(robot_free):
    """The stretch the steps choose: u and its first three derivatives in x are zero at both
    ends of every district (below 1e-9 of their largest inside), its fourth is not (C3, the
    die areas' timing joined exactly)."""
    choice = convex.choose(robot_free, list(PARAMS_PAPER), DT, True)
    inside = np.linspace(0.0, 1.0, 2001)
    for params in choice.params:
        c = np.asarray(params.shape.coefficients)
        ends = [B @ c for B in basis(np.array([0.0, 1.0]), (0, 1, 2, 3, 4))]
        scale = [np.abs(B @ c).max() for B in basis(inside, (0, 1, 2, 3, 4))]
        for m in range(4):
            assert np.all(np.abs(ends[m]) <= 1e-9 * scale[m]), m
        assert np.all(np.abs(ends[4]) > 1e-6 * scale[4])  # not numerically zero


def test_line_times_are_linear_in_the_coefficients(robot_free):
    base = robot_free.timing(list(PARAMS_PAPER))
    model = CycleModel(robot_free, base, totals(robot_free)[1])
    c = np.random.default_rng(5).uniform(0.2, 1.5, int(model.blocks[-1]))
    for k, m in enumerate(model.districts):  # each district's extra time spent exactly
        part = model.split(c)[k]
        part *= m.extra / float(m.area @ part)
    params = [
        replace(d.params, ignore=0, shape=StretchShape(tuple(x)))
        for d, x in zip(base.districts, model.split(c), strict=True)
    ]
    timing = robot_free.timing(params)
    samples = np.array([0, 5, 530, 531, 1846, 2000, 2306, 3552, 3600, N_PAPER - 1])
    const, G = line_time_rows(base, [m.B[0] for m in model.districts], samples)
    assert np.allclose(const + G @ c, timing.times[samples], atol=1e-12)


def test_open_bounds_against_the_crank_by_hand():
    """A crank press over a 2 s period: the open run at a height against the underside on a
    grid 55 times finer (a run found to one step, inside its true ends)."""
    press = CrankPress(stroke=1.0, rod_ratio=0.25, top=2.0, phase_deg=0.0)
    period, height = 2.0, 1.75
    low, high = open_bounds(press, period, np.array([1.9, 0.1, 1.0]), np.full(3, height))
    grid = np.linspace(-1.0, 1.0, 200001)  # the run around t = 0 (top dead centre), unwrapped
    above = grid[press.underside(grid % period, period) >= height]
    step = period / 3600
    assert low[1] == pytest.approx(above.min(), abs=2 * step) and low[1] >= above.min()
    assert high[1] == pytest.approx(above.max(), abs=2 * step) and high[1] <= above.max()
    # t = 1.9 s lies in the same run, a period on: unwrapped beside its own time
    assert low[0] == pytest.approx(low[1] + period) and high[0] == pytest.approx(high[1] + period)
    assert np.isnan(low[2])  # bottom dead centre: the press is shut then


def _open_bounds_by_scan(press, period, reference, clear_above):
    """The open runs found sample by sample, as open_bounds did before its binary lifting: the
    shut steps of the underside's grid, the last one before each sample's step and the first
    after it."""
    from kinetime.allocation.line_times import GRID

    step = period / GRID
    z = press.underside(np.arange(GRID) * step, period)
    low, high = np.full(len(reference), np.nan), np.full(len(reference), np.nan)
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


def test_open_bounds_are_the_sample_by_sample_scan():
    """Every sample's open run, for a crank and for a servo table with two openings a cycle,
    at random times over three periods and heights over the whole stroke: the scan's, exactly
    (NaN where shut, +-inf where never shut)."""
    from kinetime.cell.press import TablePress

    rng = np.random.default_rng(7)
    crank = CrankPress(stroke=1.0, rod_ratio=0.25, top=2.0, phase_deg=30.0)
    angles = (0.0, 60.0, 120.0, 180.0, 240.0, 300.0)
    table = TablePress(angles, None, (2.0, 1.2, 1.9, 1.0, 1.8, 1.3))
    for press in (crank, table):
        reference = rng.uniform(-2.0, 4.0, 4000)
        heights = rng.uniform(0.9, 2.05, 4000)
        fast = open_bounds(press, 2.0, reference, heights)
        slow = _open_bounds_by_scan(press, 2.0, reference, heights)
        for a, b in zip(fast, slow, strict=True):
            assert np.array_equal(a, b, equal_nan=True)
        assert np.isnan(fast[0]).sum() > 100 and np.isfinite(fast[0]).sum() > 100
        assert np.isinf(fast[0]).sum() > 10


def test_feeder5_convex_keeps_the_presses_above_the_robot_and_passes():
    from kinetime.run.pipeline import finish

    problem, cell = feeder5_problem()
    problem = replace(problem, visits=die_visits(problem, cell))
    choice = convex.choose(problem, list(cell.districts), problem.trajectory.dt, True)
    timing = problem.timing(list(choice.params))
    given = problem.timing(list(cell.districts))
    for visit in problem.visits:  # the bounds' invariant: open where the given timing is open
        z_given = visit.press.underside(given.times[visit.samples], given.line_period)
        kept = z_given >= visit.clear_above
        z = visit.press.underside(timing.times[visit.samples], timing.line_period)
        assert kept.sum() > 100 and np.all(z[kept] >= visit.clear_above[kept])
    result = finish(problem, choice, problem.trajectory.dt, cell)
    assert all(s.passed for s in result.standards.values())
    _, _, normal = problem.evaluate(list(cell.districts))
    before = problem.metrics.f2[problem.measured]
    assert choice.report.f2_score_chosen < np.sum(normal.f2 / before)


def test_the_stretch_keeps_the_velocity_limits():
    """A |v| limit met by the original everywhere but inside the districts (near a die area
    the stretch vanishes, C3): the stretch at every node is at least what the limit needs
    (|v| = |r'| / (1 + u)), at hundreds of nodes. Without the limit's rows the free optimum
    stretches less than that near the district ends (checked)."""
    traj = smooth_cycle(channels=3)
    speed = np.abs(np.gradient(traj.values, traj.dt, axis=0))
    cell = Cell(line_period=P_S_PAPER, die_areas=tuple(WINDOWS_PAPER))
    inner = np.zeros(N_PAPER, dtype=bool)  # each district but its first and last 5%
    for d in prepare(traj, cell).timing(list(PARAMS_PAPER)).districts:
        idx = (d.start + np.arange(int(0.05 * d.intervals), int(0.95 * d.intervals))) % N_PAPER
        inner[idx] = True
    v_max = speed[~inner].max(axis=0)
    limits = {
        name: {"a_max": 1e6, "j_max": 1e6, "v_max": float(v)}
        for name, v in zip(traj.names, v_max, strict=True)
    }
    problem = prepare(traj, cell, limits=limits)
    choice = convex.choose(problem, list(PARAMS_PAPER), DT, True)
    assert "could not be kept" not in choice.report.note
    model = CycleModel(problem, problem.timing(list(PARAMS_PAPER)), totals(problem)[1])
    needed = 0
    for m, params in zip(model.districts, choice.params, strict=True):
        u = m.B[0] @ np.asarray(params.shape.coefficients)
        needed += int(np.sum(m.u_min > 0))
        assert np.all(u >= m.u_min - 1e-6)
    assert needed > 100


def test_the_normal_matrix_from_local_blocks_is_the_dense_one(robot_free):
    """The Gauss-Newton normal matrix summed from each node's (6 x 6) block equals J'WJ with
    the whole (nodes x columns x coefficients) Jacobian, and the gradient is the cost's own
    (the weight phi's share included): half of central differences of :meth:`cost`."""
    base = robot_free.timing(list(PARAMS_PAPER))
    model = DistrictModel(robot_free, base.districts[1], totals(robot_free)[1])
    c = model.start() * np.random.default_rng(5).uniform(0.5, 1.5, FREE)
    gram, gradient, j, jac = model.gauss_newton(c)
    _, phi, slopes = model.jerk(c)
    J = np.einsum("knc,knm->ncm", np.asarray(slopes), model.B)  # (nodes, columns, FREE)
    w = (phi[:, None] * model.weight * model.ds)[:, :, None]
    dense = np.einsum("ncm,ncp->mp", w * J, J)
    assert np.allclose(gram, dense, rtol=1e-12, atol=1e-12 * np.abs(dense).max())
    assert np.array_equal(jac.dense(), J.reshape(-1, FREE))
    h = 1e-6
    for k in (0, FREE // 3, FREE - 1):
        e = np.eye(FREE)[k] * h
        slope = (model.cost(c + e) - model.cost(c - e)) / (2 * h)
        assert gradient[k] == pytest.approx(0.5 * slope, rel=1e-5)
    assert np.count_nonzero(np.abs(gram) > 0) < 11 * FREE  # banded: |i - k| <= 5


def test_the_model_acceleration_and_its_jacobian(robot_free):
    """Unstretched, a is the original's r''; stretched, its Jacobian is the central difference
    of a in each coefficient."""
    base = robot_free.timing(list(PARAMS_PAPER))
    model = DistrictModel(robot_free, base.districts[0], totals(robot_free)[1])
    a0, _ = model.acceleration(np.zeros(FREE))
    assert np.array_equal(a0, model.r[1])
    c = model.start()
    a, J = model.acceleration(c)
    h = 1e-6
    for k in (0, FREE // 2, FREE - 1):
        e = np.eye(FREE)[k] * h
        diff = (model.acceleration(c + e)[0] - model.acceleration(c - e)[0]).ravel() / (2 * h)
        assert np.allclose(J.dense()[:, k], diff, rtol=1e-5, atol=1e-8 * np.abs(a).max())


def test_the_stretch_keeps_the_acceleration_limits():
    """An |a| limit the free stretch exceeds (but the die areas' own motion keeps): with the
    limit's rows, every node's |a| is within it and nothing is reported unkept."""
    traj = smooth_cycle(channels=3)
    cell = Cell(line_period=P_S_PAPER, die_areas=tuple(WINDOWS_PAPER))
    loose = {n: {"a_max": 1e6, "j_max": 1e6} for n in traj.names}
    free = prepare(traj, cell, limits=loose)
    model = CycleModel(free, free.timing(list(PARAMS_PAPER)), totals(free)[1])
    c_free = np.concatenate(
        [p.shape.coefficients for p in convex.choose(free, list(PARAMS_PAPER), DT, True).params]
    )
    peak_free = np.abs(model.accelerations(c_free)[0].reshape(-1, 3)).max(axis=0)
    accel = np.abs(np.gradient(np.gradient(traj.values, traj.dt, axis=0), traj.dt, axis=0))
    in_areas = np.concatenate([accel[w.enter : w.exit] for w in WINDOWS_PAPER]).max(axis=0)
    a_max = np.maximum(0.85 * peak_free, 1.05 * in_areas)
    assert np.any(peak_free > a_max * 1.02)  # the limit binds somewhere
    tight = {n: {"a_max": float(a), "j_max": 1e6} for n, a in zip(traj.names, a_max, strict=True)}
    problem = prepare(traj, cell, limits=tight)
    choice = convex.choose(problem, list(PARAMS_PAPER), DT, True)
    assert "could not be kept" not in choice.report.note
    c = np.concatenate([p.shape.coefficients for p in choice.params])
    held = CycleModel(problem, problem.timing(list(PARAMS_PAPER)), totals(problem)[1])
    peak = np.abs(held.accelerations(c)[0].reshape(-1, 3)).max(axis=0)
    assert np.all(peak <= a_max * (1 + 1e-6))
