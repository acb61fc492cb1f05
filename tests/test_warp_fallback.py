"""One decision for warped districts that fail standard II (issue 25 item 3): ``retime`` judges
the normal curve's finalists alone; a line does the same for its robots, checked beside the
others, and keeps it where the robots that fell back pass and no robot that passed fails.
The cell's ``warp = false`` searches the normal curve only."""

from __future__ import annotations

import pickle
import re
from dataclasses import replace

import numpy as np
import pytest
from helpers import ROOT

import kinetime.line.run as line_run
from kinetime import retime
from kinetime.allocation.scoring import Window
from kinetime.allocation.search import Fallback
from kinetime.allocation.warp import WarpShape
from kinetime.cell.reader import parse_cell
from kinetime.cell.toml import tomllib
from kinetime.line import read_line
from kinetime.method.trajectory import read_trajectory

FEEDER = ROOT / "examples" / "feeder5"
LINE = ROOT / "examples" / "line" / "line.toml"


def _warped(result) -> bool:
    return any(isinstance(d.params.shape, WarpShape) for d in result.timing.districts)


def test_warp_false_searches_the_normal_curve_only():
    text = (FEEDER / "cell.toml").read_text()
    traj, robot = read_trajectory(FEEDER / "traj.csv"), ROOT / "robots/feeder5.urdf"
    cell = parse_cell(tomllib.loads(text), FEEDER / "cell.toml")
    warped = retime(traj, cell, robot=robot, allocation="normal")
    assert _warped(warped)  # the shipped example warps a district
    plain = parse_cell(tomllib.loads("warp = false\n" + text), FEEDER / "cell.toml")
    assert plain.warp is False
    normal = retime(traj, plain, robot=robot, allocation="normal")
    assert not _warped(normal) and normal.passed
    # the normal curve's finalists alone: what retime's own fallback would judge
    assert normal.search.report.candidates < warped.search.report.candidates


def test_a_line_robot_whose_warp_fails_in_the_line_falls_back(monkeypatch):
    """The line's first check made to fail the warped feeder's standard II (its clearance
    figure kept, its verdict turned): the line's own decision, on the checked results, sends
    the feeder (and only it) to its first search's fallback and checks the line again."""
    line = read_line(LINE)
    calls, said, checks = [], [], []
    real_retime, real_check = line_run.retime_robot, line_run.check_line

    def recorded(line_, name, period, warp=True, **given):
        calls.append((name, warp))
        if not warp:  # the fallback: the first search's, sent (not the normal curve searched)
            assert isinstance(given["fallback"], Fallback)
        return real_retime(line_, name, period, warp, **given)

    def first_fails(*args, **kwargs):
        choices, phases, checked, drawn, stages = real_check(*args, **kwargs)
        checks.append(dict(checked))
        feeder = checked["feeder"]
        if len(checks) == 1 and _warped(feeder):
            two = replace(feeder.standards["II"], passed=False)
            checked = {
                **checked,
                "feeder": replace(feeder, standards={**feeder.standards, "II": two}),
            }
        return choices, phases, checked, drawn, stages

    monkeypatch.setattr(line_run, "retime_robot", recorded)
    monkeypatch.setattr(line_run, "check_line", first_fails)
    result = line_run.finish_line(line_run.submit_line(line), said.append)
    if not _warped(checks[0]["feeder"]):
        pytest.skip("the example line's feeder chose no warp: nothing to fall back from")
    assert ("feeder", False) in calls and ("tender", False) not in calls
    assert len(checks) == 2  # checked again with the feeder's fallback
    assert any(
        re.match(r"feeder: the warped districts fail standard II in the line", s) for s in said
    )
    kept = "the warped districts kept" not in " ".join(said)
    assert kept == all(r.standards["II"].passed for r in checks[1].values())
    if kept:
        assert not _warped(result.robots["feeder"])
        assert "fallback" in result.seconds


def test_the_second_check_is_kept_only_when_it_is_no_worse():
    class R:
        def __init__(self, ok):
            self.standards = {"II": type("S", (), {"passed": ok})()}

    first = {"a": R(False), "b": R(True)}
    assert line_run._better(first, {"a": R(True), "b": R(True)}, ["a"])
    assert not line_run._better(first, {"a": R(False), "b": R(True)}, ["a"])
    assert not line_run._better(first, {"a": R(True), "b": R(False)}, ["a"])  # b passed before


def test_the_line_s_fallback_combines_the_first_search_s_finalists_again(monkeypatch):
    """What a line's worker sends back with a robot's retime is enough for its fallback in
    another worker: the choice retime's own fallback makes (the normal curve's finalists of
    the first search), no candidate scored again; and the same retime as the normal curve
    searched again (``warp`` False), which scores them all anew."""
    line = read_line(LINE)
    period = line_run.line_period(line, line_run.own_periods(line))
    first = line_run.retime_robot(line, "feeder", period)
    if not _warped(first):
        pytest.skip("the example line's feeder chose no warp: nothing to fall back from")
    here = first.search.without_warp()  # retime's own fallback, in the search's process
    sent = pickle.loads(pickle.dumps(first))  # as a process pool returns it
    scored = []
    real = Window.score

    def counted(self, *args, **kwargs):
        scored.append(self.district.start)
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Window, "score", counted)
    again = line_run.retime_robot(line, "feeder", period, False, fallback=sent.search.without_warp)
    assert scored == []
    assert tuple(d.params for d in again.timing.districts) == here.params
    assert not _warped(again)
    assert again.search.report.candidates == first.search.report.candidates  # the search's
    searched = line_run.retime_robot(line, "feeder", period, False)
    assert len(scored) == searched.search.report.candidates > 0
    assert tuple(d.params for d in searched.timing.districts) == here.params
    np.testing.assert_array_equal(again.output.values, searched.output.values)
