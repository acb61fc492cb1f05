"""The die visits (:mod:`kinetime.run.press_windows`) on the shipped feeder5 cell: the exact
heights traced down and the spheres' bands in closed form against the scans of levels they
replace, the spheres' least bound over a band of heights, and standard II as the visits
predict it against the collision sweep."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers import feeder5_problem

from kinetime.cell.die_heights import TRACED
from kinetime.run.pipeline import finish
from kinetime.run.press_windows import die_clearance, die_visits


@pytest.fixture(scope="module")
def feeder5():
    problem, cell = feeder5_problem()
    return problem, cell, die_visits(problem, cell)


def test_the_spheres_bands_in_closed_form_are_the_levels_scan(feeder5):
    """Where the stroke moves one box axis, each sphere's band of too-near heights in closed
    form gives the same samples as the scan of 64 levels and 16 bisections, the same heights
    (to the bisection's 0.4 um), and band bottoms the levels round down by under a step."""
    _, _, visits = feeder5
    for visit in visits:
        samples, high, low = visit._levels()
        assert np.array_equal(samples, visit.samples) and len(samples) > 500
        assert np.all(np.abs(visit.clear_above - high) < 1e-6)
        step = (visit.top - visit.bottom) / 64
        assert np.all((visit._floor >= low) & (visit._floor < low + step))


def test_traced_heights_are_the_scanned_ones_and_err_safe(feeder5):
    """Newton's steps from the clear side (the pairs are convex) give the height the scan of
    64 levels and 16 bisections gives, to TRACED, never below it (the bisection's own
    resolution aside), and never above the spheres' safe bound."""
    _, _, visits = feeder5
    hits = 0
    for visit in visits:
        which = np.arange(0, len(visit.samples), 5)
        spheres = visit.clear_above[which].copy()
        visit.refine(which)
        traced = visit.clear_above[which].copy()
        visit.clear_above[which] = spheres
        visit._scanned(which)
        scanned = visit.clear_above[which].copy()
        visit.clear_above[which] = traced
        assert np.array_equal(np.isfinite(traced), np.isfinite(scanned))
        hit = np.isfinite(traced)
        assert np.all(traced[hit] >= scanned[hit] - 1e-6)
        assert np.all(traced[hit] <= scanned[hit] + 2 * TRACED)
        assert np.all(traced[hit] <= spheres[hit])
        hits += int(hit.sum())
    assert hits > 50


def test_least_bounds_are_the_spheres_least_over_the_band(feeder5):
    _, _, visits = feeder5
    visit = visits[0]
    rng = np.random.default_rng(11)
    samples = visit.samples[::3]
    low = rng.uniform(visit.bottom, visit.top, len(samples))
    high = low + rng.uniform(0.0, 0.6, len(samples))
    least = visit.sweep.least_bounds(low, high, samples)
    steps = np.linspace(0.0, 1.0, 61)
    seen = np.min([visit.sweep.bounds(low + f * (high - low), samples) for f in steps], axis=0)
    assert np.all(least <= seen + 1e-12)
    # the bound moves no faster than the die: the grid's least is within a step of the least
    assert np.all(seen - least <= (high - low) / 60 + 1e-12)
    assert np.mean(seen - least < 1e-3) > 0.5


@pytest.mark.parametrize("shift", [0.0, 20.0])
def test_the_visits_predict_standard_two_under_the_upper_dies(feeder5, shift):
    """The shipped phases keep feeder5's tool clear and the prediction says so; press-2 20
    degrees later brings its die down on the tool: both the prediction and the collision
    sweep of the final run say press-2."""
    problem, cell, _ = feeder5
    stations = tuple(
        replace(s, press=replace(s.press, phase_deg=s.press.phase_deg + shift))
        if s.name == "press-2"
        else s
        for s in cell.stations
    )
    moved = replace(cell, stations=stations)
    problem = replace(problem, visits=die_visits(problem, moved))
    timing = problem.timing(list(cell.districts))
    predicted = die_clearance(problem.visits, timing.times, problem.line_period)
    two = finish(problem, list(cell.districts), problem.trajectory.dt, moved).standards["II"]
    assert two.passed == (not predicted)
    if shift:
        assert len(predicted) == 1 and predicted[0].startswith("II (predicted): press-2's")
        assert two.figures["pair"][1] == "press-2.upper_die"
