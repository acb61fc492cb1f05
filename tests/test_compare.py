"""The comparison's baselines (benchmarks/compare_*.py): the warps keep the path and are C3 at
the district ends, the whole-cycle scaling has its closed-form ratios, the floor is below them,
and the toppra wrapper meets the requested duration."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from helpers import ROOT, smooth_cycle

sys.path.insert(0, str(ROOT / "benchmarks"))

import compare_methods as cm  # noqa: E402
from compare_measure import OriginalPath, floor_row, row  # noqa: E402
from compare_warp import (  # noqa: E402
    optimise_warp,
    warp_rates,
    warp_weights,
    warped_derivatives,
)

from kinetime.cell.reader import Cell  # noqa: E402
from kinetime.method.spline import fit_periodic  # noqa: E402
from kinetime.method.timing import DieArea, DistrictParams  # noqa: E402
from kinetime.run.problem import prepare  # noqa: E402

#: A small robot-free case: 800 samples over 3.75 s, two windows, P_S = 5.6881 s.
N_SMALL = 800
WINDOWS = (DieArea(100, 360), DieArea(450, 690))


@pytest.fixture(scope="module")
def small_case() -> cm.Case:
    traj = smooth_cycle(N_SMALL, 3.75, 3)
    problem = prepare(traj, Cell(line_period=5.6881, die_areas=WINDOWS))
    given = (DistrictParams(sigma=2.0), DistrictParams(sigma=2.0))
    return cm.Case("small", problem, given, None, OriginalPath.of(problem))


@pytest.mark.parametrize("order", [3, 4])
def test_closed_form_weights_are_the_blend(order):
    w = warp_weights(90, (), order)
    assert np.all(w >= 0) and abs(w.sum() - 1) < 1e-14
    # numerical quadrature of the same shape (coefficients that are all zero)
    assert np.allclose(warp_weights(90, np.zeros(5), order), w, rtol=0, atol=1e-14)
    # symmetric; the first slice's share is the smoothstep polynomial at 1/90 (by hand)
    assert np.allclose(w, w[::-1], atol=1e-15)
    x = 1 / 90
    smoothstep = {
        3: 35 * x**4 - 84 * x**5 + 70 * x**6 - 20 * x**7,
        4: 126 * x**5 - 420 * x**6 + 540 * x**7 - 315 * x**8 + 70 * x**9,
    }
    assert abs(w[0] - smoothstep[order]) < 1e-12 * smoothstep[order]


def test_warp_keeps_every_sample(small_case):
    p = small_case.problem
    for samples in (cm.warp(small_case, 3), cm.warp(small_case, 4)):
        assert np.array_equal(samples.values, p.samples)  # every value kept exactly
        spline = fit_periodic(samples.times, samples.values, p.line_period, p.drift)
        assert np.abs(spline(samples.times) - p.samples).max() < 1e-9
        # die-area intervals keep t_M; the cycle lasts P_S
        steps = np.diff(np.append(samples.times, p.line_period))
        for w in WINDOWS:
            assert np.allclose(steps[w.enter : w.exit], p.trajectory.dt, rtol=0, atol=1e-12)
        assert abs(steps.sum() - p.line_period) < 1e-12


@pytest.mark.parametrize("coefficients", [(), (0.7, -0.4, 0.2, 0.1, -0.05)])
def test_warp_is_c3_at_the_district_ends(small_case, coefficients):
    """One-sided velocity, acceleration and jerk at each district end: the die side is the
    original, the district side the warped motion (chain rule); jumps below 1e-9 relative."""
    p = small_case.problem
    timing = small_case.timing
    dt = timing.dt
    for d in timing.districts:
        length = d.intervals * dt
        for x, s in ((0.0, d.start * dt), (1.0, d.end * dt)):
            rates = warp_rates(np.array([x]), d.extra_time, length, coefficients, 3)
            die = [p.original(np.array([s]), k) for k in (1, 2, 3)]
            warped = warped_derivatives(*die, rates)
            for k, (orig, new) in enumerate(zip(die, warped, strict=True)):
                scale = np.abs(p.original(np.linspace(0, 3.75, 400), k + 1)).max(axis=0)
                assert np.max(np.abs(new - orig) / scale) < 1e-9
    # the test can fail: a C1 blend, x^2 (1 - x)^2, jumps in jerk at the ends
    d = timing.districts[0]
    rates = warp_rates(np.array([0.0]), d.extra_time, d.intervals * dt, (), 2)
    die = [p.original(np.array([d.start * dt]), k) for k in (1, 2, 3)]
    jerk = warped_derivatives(*die, rates)[2]
    assert np.max(np.abs(jerk - die[2])) > 1e-3 * np.abs(die[2]).max()


def test_chain_rule_matches_the_refit(small_case):
    """The warp's jerk from the chain rule agrees with the refit of the warped samples."""
    p = small_case.problem
    samples = cm.warp(small_case, 3)
    spline = fit_periodic(samples.times, samples.values, p.line_period, p.drift)
    d = small_case.timing.districts[0]
    dt = small_case.timing.dt
    inner = np.arange(d.start + 10, d.end - 10)
    x = (inner - d.start) / d.intervals
    rates = warp_rates(x, d.extra_time, d.intervals * dt, (), 3)
    derivs = [p.original(inner * dt, k) for k in (1, 2, 3)]
    _, _, jerk = warped_derivatives(*derivs, rates)
    refit_jerk = spline(samples.times[inner], 3)
    assert np.abs(refit_jerk - jerk).max() < 1e-3 * np.abs(jerk).max()


def test_optimised_warp_lowers_the_jerk(small_case):
    p = small_case.problem
    c3 = row(p, cm.warp(small_case, 3), small_case)
    opt = row(p, cm.warp(small_case, 3, optimised=True), small_case)
    floor = floor_row(p)
    assert floor["f2"] < opt["f2"] <= c3["f2"] + 1e-9
    assert opt["path_dev"] < 1e-6  # the path kept: only the refit between samples
    d = small_case.timing.districts[0]
    c = optimise_warp(p, d)
    w = warp_weights(d.intervals, c)
    assert np.all(w >= 0) and abs(w.sum() - 1) < 1e-12


def test_whole_cycle_ratios(small_case):
    """Stretched everywhere: f1 and f2 fall to (P_M / P_S)^2 and (P_M / P_S)^3."""
    p = small_case.problem
    r = 3.75 / 5.6881
    res = row(p, cm.whole(small_case), small_case)
    assert abs(res["f1"] - r**2) < 1e-6 and abs(res["f2"] - r**3) < 1e-6
    assert abs(r**2 - 0.435) < 1e-3 and abs(r**3 - 0.287) < 1e-3
    assert res["path_dev"] < 1e-6


@pytest.fixture(scope="module")
def cases():
    pytest.importorskip("toppra", reason="toppra is not installed: pip install -e '.[bench]'")
    return cm.cases()


def test_toppra_meets_the_duration(cases):
    from compare_peers import DURATION_TOL, toppra_retime

    assert DURATION_TOL <= 1e-9
    for case in cases:
        timing = case.timing
        for d in timing.districts:
            duration = d.intervals * timing.dt + d.extra_time
            traj = toppra_retime(case.problem, d, duration)
            assert abs(traj.duration - duration) <= 1e-9, (case.name, d.start)
