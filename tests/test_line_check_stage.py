"""The line's check in two parts (kinetime.line.check_stage): a robot's sweep against its lower
dies and the other robots and its sweep against its upper dies, assembled, are its whole check,
and each robot's second part is started once its presses are phased."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers import ROOT

from kinetime.cell.collision import PairResult, SweepResult
from kinetime.line import read_line
from kinetime.line.check import check_in_line, others_of, placed_robots
from kinetime.line.check_stage import assembled, die_part, phase_presses, robot_part
from kinetime.line.figures import check_figures
from kinetime.line.run import run_line
from kinetime.run.result import CollisionCheck

EXAMPLE = ROOT / "examples" / "line" / "line.toml"


@pytest.fixture(scope="module")
def result():
    return run_line(read_line(EXAMPLE))


def test_the_two_parts_assembled_are_the_whole_check(result):
    line, period, robots = result.line, result.period, result.robots
    feeder = robots["feeder"]  # the first robot: it measures the tender itself
    whole = check_in_line(feeder, line, "feeder", period, result.phases, robots)
    others = others_of(line, "feeder", robots)
    robots_ = robot_part(
        line, "feeder", period, feeder.robot, feeder.joints.after, feeder.grid, others
    )
    dies, seconds, png = die_part(line, "feeder", period, result.phases, feeder, None, True)
    assert robots_[1] > 0 and seconds["collision"] > 0
    assert {p.b.partition("/")[0] for p in robots_[0].pairs} == {"tender"}
    assert {p.b.partition(".")[2] for p in dies.sweep.pairs} == {"lower_die", "upper_die"}
    both = assembled(feeder, dies, seconds, robots_)
    a, b = whole.collision.sweep, both.collision.sweep
    assert len(a.pairs) == len(robots_[0].pairs) + len(dies.sweep.pairs) > 50
    assert a.pairs == b.pairs  # every figure, and in the same order
    assert (a.samples, a.margin, a.rules) == (b.samples, b.margin, b.rules)
    assert (a.exact_queries, a.mesh_queries) == (b.exact_queries, b.mesh_queries)
    assert list(a.geometry.items()) == list(b.geometry.items())
    assert whole.standards["II"] == both.standards["II"]
    assert whole.press_phases == both.press_phases
    assert whole.collision.cell == both.collision.cell
    assert str(whole.collision.interference) == str(both.collision.interference)
    assert png == check_figures(whole)
    assert both.seconds["line.collision"] == pytest.approx(seconds["collision"] + robots_[1])


def test_the_order_of_equal_figures_is_the_scenes(result):
    r = result.robots["tender"]
    near = PairResult("crossbar#1", "press-2.upper_die", 0.04, 1.0, 0.05, False, True)
    lower = replace(near, b="press-2.lower_die")
    geometry = {"slider": "box", "crossbar#1": "box"}
    dies = SweepResult(
        [replace(near, a="slider"), near, lower], 10, 3, 0.05,
        geometry={**geometry, lower.b: "box", near.b: "box"},
    )  # fmt: skip
    theirs = SweepResult(
        [replace(near, b="feeder/wrist")], 10, 2, 0.05, mesh_queries=1,
        geometry={**geometry, "feeder/wrist": "y"},
    )  # fmt: skip
    checked = CollisionCheck(None, dies, {}, r.collision.cell)
    both = assembled(r, checked, {"scene": 0.1, "collision": 0.2}, (theirs, 0.3))
    swept = both.collision.sweep
    # equal figures: the robot's bodies in order, then the other robot's, each press's lower
    # die before its upper die
    assert [(p.a, p.b) for p in swept.pairs] == [
        ("slider", "press-2.upper_die"),
        ("crossbar#1", "feeder/wrist"),
        ("crossbar#1", "press-2.lower_die"),
        ("crossbar#1", "press-2.upper_die"),
    ]
    assert list(swept.geometry)[2:] == ["feeder/wrist", "press-2.lower_die", "press-2.upper_die"]
    assert (swept.exact_queries, swept.mesh_queries) == (5, 1)
    assert not both.standards["II"].passed  # 0.04 m < 0.05 m
    assert both.seconds["line.total"] == pytest.approx(0.6)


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


def test_each_robots_tops_are_made_once_for_the_offsets_and_the_phases(tmp_path, monkeypatch):
    """With an ``"auto"`` offset, the offset search's press objectives and the phase stage take
    one set of tops per robot (both robots serve press-2): each made once, not per stage."""
    import kinetime.cell.phase_choice as phase_choice
    import kinetime.line.check as check

    text = EXAMPLE.read_text().replace("offset = 2.2426", 'offset = "auto"')
    path = tmp_path / "line.toml"
    path.write_text(text.replace('"../', f'"{EXAMPLE.parent}/../'))
    made = []
    real = check.tops_under_presses

    def counted(line, period, name, p):
        made.append(name)
        return real(line, period, name, p)

    def own(*args, **kwargs):
        raise AssertionError("a press objective made its own tops")

    monkeypatch.setattr(check, "tops_under_presses", counted)
    monkeypatch.setattr(phase_choice, "interference", own)
    result = run_line(read_line(path))
    assert result.offsets  # the offset was chosen
    assert sorted(made) == ["feeder", "tender"]
