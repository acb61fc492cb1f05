"""The line's check in two parts (kinetime.line.check_stage): a robot's sweep against the other
robots and its sweep against its dies, joined, are the one sweep of its whole check, and each
robot's die check is started once its presses are phased."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers import ROOT

from kinetime.cell.collision import PairResult, SweepResult
from kinetime.line import read_line
from kinetime.line.check import check_in_line, others_of, placed_robots
from kinetime.line.check_stage import joined, phase_presses, robot_pairs
from kinetime.line.run import run_line

EXAMPLE = ROOT / "examples" / "line" / "line.toml"


@pytest.fixture(scope="module")
def result():
    return run_line(read_line(EXAMPLE))


def test_the_two_parts_joined_are_the_whole_sweep(result):
    line, period, robots = result.line, result.period, result.robots
    feeder = robots["feeder"]  # the first robot: it measures the tender itself
    whole = check_in_line(feeder, line, "feeder", period, result.phases, robots)
    dies = check_in_line(feeder, line, "feeder", period, result.phases, {"feeder": feeder})
    others = others_of(line, "feeder", robots)
    pairs, seconds = robot_pairs(
        line, "feeder", period, feeder.robot, feeder.joints.after, feeder.grid, others
    )
    assert seconds > 0
    assert {p.b.partition("/")[0] for p in pairs.pairs} == {"tender"}
    assert not any(p.b.startswith("tender/") for p in dies.collision.sweep.pairs)
    both = joined(dies, pairs, seconds)
    a, b = whole.collision.sweep, both.collision.sweep
    assert len(a.pairs) == len(dies.collision.sweep.pairs) + len(pairs.pairs) > 50
    assert a.pairs == b.pairs  # every figure, and in the same order
    assert (a.exact_queries, a.mesh_queries) == (b.exact_queries, b.mesh_queries)
    assert list(a.geometry.items()) == list(b.geometry.items())
    assert a.worst == b.worst
    assert whole.standards["II"] == both.standards["II"]
    assert str(whole.collision.interference) == str(both.collision.interference)
    assert both.seconds["line.collision"] == pytest.approx(dies.seconds["line.collision"] + seconds)


def test_joined_keeps_the_scenes_order_among_equal_figures_and_judges_them_all(result):
    r = result.robots["tender"]
    near = PairResult("crossbar#1", "press-2.upper_die", 0.04, 1.0, 0.05, False, True)
    dies = SweepResult([replace(near, a="slider"), near], 10, 3, 0.05, geometry={})
    dies = replace(dies, geometry={"slider": "box", "crossbar#1": "box", "press-2.upper_die": "x"})
    theirs = replace(near, b="feeder/wrist")
    pairs = SweepResult(
        [theirs],
        10,
        2,
        0.05,
        mesh_queries=1,
        geometry={"slider": "box", "crossbar#1": "box", "feeder/wrist": "y"},
    )
    checked = replace(r, collision=replace(r.collision, sweep=dies))
    both = joined(checked, pairs).collision.sweep
    # equal figures: the robot's bodies in order, and the other robot's before the dies
    assert [(p.a, p.b) for p in both.pairs] == [
        ("slider", "press-2.upper_die"),
        ("crossbar#1", "feeder/wrist"),
        ("crossbar#1", "press-2.upper_die"),
    ]
    assert (both.exact_queries, both.mesh_queries) == (5, 1)
    assert not joined(checked, pairs).standards["II"].passed  # 0.04 m < 0.05 m
    assert joined(checked, None) is checked


def test_each_robot_is_ready_once_its_presses_are_phased(result):
    line = result.line
    placed = placed_robots(result.robots)
    calls, made = [], {}

    def ready(name, known, tops):
        calls.append((name, set(known), known))
        made[name] = tops

    choices, phases = phase_presses(line, result.period, placed, ready)
    assert set(choices) == {"press-1", "press-2", "press-3"}
    assert {n: c.phase_deg for n, c in choices.items()} == {n: result.phases[n] for n in choices}
    assert [name for name, _, _ in calls] == [r.name for r in line.robots]
    for name, _, known in calls:  # its presses at the phases chosen
        for press in line.robot(name).presses:
            assert known[press] == phases[press]
    # the feeder (press-1, press-2) is ready before press-3 is phased: its check starts early
    known = {n: k for n, _, k in calls}
    unchosen = line.press("press-3").press.phase_deg
    assert known["feeder"]["press-3"] == unchosen != phases["press-3"]
    assert known["tender"]["press-3"] == phases["press-3"]
    # the tops made for the phases are those a check's interference diagram makes itself
    for name, tops in made.items():
        dies = {f"{p}.upper_die" for p in line.robot(name).presses}
        assert set(tops) == dies
        alone = {name: result.robots[name]}
        own = check_in_line(alone[name], line, name, result.period, result.phases, alone)
        diagram = own.collision.interference
        for die, top in tops.items():
            assert np.array_equal(top, diagram[die]["robot_top"], equal_nan=True)
            assert np.isfinite(top).sum() > 100  # the robot goes under it
