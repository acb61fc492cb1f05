"""Each pair of a line's robots measured once (kinetime.line.shared_pairs): the later robot's
check takes the earlier's figures, and gives the same figures as measuring the pair again."""

from __future__ import annotations

from dataclasses import fields, replace

import pytest
from helpers import ROOT

from kinetime.cell.collision import NEAR, PairResult, SweepResult
from kinetime.cell.model import PairRule
from kinetime.line import read_line
from kinetime.line.check import CHECKED_FIELDS, check_in_line
from kinetime.line.run import run_line
from kinetime.line.shared_pairs import measured_by, mirrored, needs_own_sweep

EXAMPLE = ROOT / "examples" / "line" / "line.toml"


@pytest.fixture(scope="module")
def result():
    return run_line(read_line(EXAMPLE))


def _pairs(r):
    return {(p.a, p.b): p for p in r.collision.sweep.pairs}


def test_the_tender_takes_the_feeders_figures_and_they_are_the_ones_it_measures(result):
    line = result.line
    assert measured_by(line, result.robots) == {"feeder": (), "tender": ("feeder",)}
    # measured twice: the tender's own sweep with the feeder in its scene
    again = check_in_line(
        result.robots["tender"], line, "tender", result.period, result.phases, result.robots
    )
    # a check replaces only its fields: a worker sends back those alone
    for f in fields(again):
        if f.name not in CHECKED_FIELDS:
            assert getattr(again, f.name) is getattr(result.robots["tender"], f.name), f.name
    once, twice = _pairs(result.robots["tender"]), _pairs(again)
    assert once.keys() == twice.keys()
    robot_pairs = [k for k in once if k[1].startswith("feeder/")]
    assert len(robot_pairs) > 50
    for key in robot_pairs:
        a, b = once[key], twice[key]
        assert (a.margin, a.excluded, a.exact, a.measured) == (
            b.margin,
            b.excluded,
            b.exact,
            b.measured,
        )
        if a.exact:  # refined: the same closest approach, at the same time of the tender's
            assert a.clearance == pytest.approx(b.clearance, abs=1e-6), key
            gap = abs(a.time - b.time) % result.period
            assert min(gap, result.period - gap) < 1e-3, key
        else:  # never near: a distance at the closest screened sample of either robot's grid
            assert min(a.clearance, b.clearance) > a.margin + NEAR, key
    assert result.robots["tender"].standards["II"].figures == again.standards["II"].figures
    # and the feeder's own figure of each of those pairs is the tender's
    feeder = _pairs(result.robots["feeder"])
    for a, b in robot_pairs:
        assert feeder[b.partition("/")[2], f"tender/{a}"].clearance == once[a, b].clearance


def test_a_figure_moves_into_the_other_robots_time_frame():
    line = read_line(EXAMPLE)  # the feeder at 0.0 s, the tender at 2.2426 s
    p = PairResult("wrist", "tender/crossbar#1", 0.31, 8.5, 0.05, False, True)
    sweep = SweepResult([p, replace(p, b="press-2.upper_die")], 100, 0, 0.05)
    seen = mirrored(line, "tender", "feeder", sweep, 9.0)
    assert len(seen) == 1  # the die's pair is the feeder's own
    q = seen[0]
    assert (q.a, q.b, q.clearance, q.margin) == ("crossbar#1", "feeder/wrist", 0.31, 0.05)
    # the tender at the feeder's own 8.5 s is at its own 8.5 + 0 - 2.2426 s
    assert q.time == pytest.approx(8.5 - 2.2426)
    late = mirrored(
        line, "tender", "feeder", SweepResult([replace(p, time=1.0)], 100, 0, 0.05), 9.0
    )
    assert late[0].time == pytest.approx(1.0 - 2.2426 + 9.0)


def test_a_pair_given_another_margin_by_one_side_is_measured_by_both(result):
    line = result.line
    tender = line.robot("tender")
    rule = PairRule("*", "feeder/*", 0.1, False, "a wider berth")
    cell = replace(tender.cell, pairs=(*tender.cell.pairs, rule))
    other = replace(line, robots=(line.robots[0], replace(tender, cell=cell)))
    assert measured_by(other, result.robots) == {"feeder": (), "tender": ()}


def test_a_worst_figure_on_a_hull_from_the_other_robot_is_measured_again(result):
    r = result.robots["tender"]
    worst = PairResult("crossbar#1", "feeder/wrist", 0.01, 1.0, 0.05, False, True, "hull")
    sweep = replace(r.collision.sweep, pairs=[worst, *r.collision.sweep.pairs])
    hulled = replace(r, collision=replace(r.collision, sweep=sweep))
    assert needs_own_sweep(hulled, ("feeder",))
    exact = replace(sweep, pairs=[replace(worst, measured="exact"), *sweep.pairs[1:]])
    assert not needs_own_sweep(replace(r, collision=replace(r.collision, sweep=exact)), ("feeder",))
    assert not needs_own_sweep(hulled, ())
    # an overlap from the other robot, measured on its exact meshes: taken as it is (one depth
    # per pair), whether or not it is the worst
    deep = replace(worst, clearance=-0.001, measured="exact")
    lowest = replace(worst, b="press-2.upper_die", clearance=-0.5, measured="exact")
    for pairs in ([lowest, deep], [deep]):  # below a die's overlap, and the worst itself
        overlap = replace(sweep, pairs=[*pairs, *sweep.pairs[1:]])
        taken = replace(r, collision=replace(r.collision, sweep=overlap))
        assert not needs_own_sweep(taken, ("feeder",))
    assert taken.collision.sweep.worst == deep
    # the worst, and on a hull: measured again
    hulled = replace(deep, clearance=-1.0, measured="hull")
    hull = replace(sweep, pairs=[hulled, lowest, *sweep.pairs[1:]])
    assert needs_own_sweep(replace(r, collision=replace(r.collision, sweep=hull)), ("feeder",))
