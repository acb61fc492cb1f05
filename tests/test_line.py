"""The whole line (issue 12): examples/line with its two robots of different kinds, phases chosen
for every robot of a press, real neighbours, the fastest period, bad line files."""

from __future__ import annotations

import json
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT

from kinetime.cli import main
from kinetime.line import read_line
from kinetime.line.check import placed_robot
from kinetime.line.plan import Visit, separation
from kinetime.line.run import retime_robot, run_line

EXAMPLE = ROOT / "examples" / "line" / "line.toml"


@pytest.fixture(scope="module")
def line():
    return read_line(EXAMPLE)


@pytest.fixture(scope="module")
def result(line):
    return run_line(line)


def test_every_robot_runs_at_the_line_period_and_keeps_its_die_areas(result, line):
    assert result.passed
    assert set(result.robots) == {"feeder", "tender"}
    for name, r in result.robots.items():
        assert abs(r.timing.line_period - result.period) < 1e-9
        assert abs(r.joints.after.period - result.period) < 1e-9
        dt = r.timing.dt
        for w in r.timing.die_areas:
            steps = np.diff(r.timing.times[w.enter : w.exit + 1])
            assert np.allclose(steps, dt, rtol=0, atol=1e-12), name
    # the two robots' own periods differ; the slowest sets the shortest period
    assert result.own_periods["feeder"] == pytest.approx(3.75)
    assert result.own_periods["tender"] == pytest.approx(7.0)
    assert result.bottleneck == "tender"


def test_visits_in_line_time_follow_the_offsets(result, line):
    by = {(v.robot, v.press): v for v in result.visits}
    tender = line.robot("tender")
    own = result.robots["tender"].press_phases[0]
    assert own.station == "press-2"
    assert by["tender", "press-2"].start == pytest.approx((own.enter_time + tender.offset) % 9.0)
    # the example is made so that the tender leaves press-2 0.3 s before the feeder comes in
    gap = by["feeder", "press-2"].start - (
        by["tender", "press-2"].start + by["tender", "press-2"].duration
    )
    assert gap == pytest.approx(0.3, abs=1e-4)  # the offset is written to 0.1 ms


def test_separation_by_hand():
    a, b = Visit("a", "p", 1.0, 2.0), Visit("b", "p", 3.5, 1.0)
    assert separation(a, b, 10.0) == pytest.approx(0.5)
    assert separation(a, Visit("b", "p", 2.5, 1.0), 10.0) == pytest.approx(-0.5)
    # across the end of the cycle: 9.5 .. 10.5 = 0.5 against 0.2 .. 0.7 overlaps 0.3
    assert separation(Visit("a", "p", 9.5, 1.0), Visit("b", "p", 0.2, 0.5), 10.0) == (
        pytest.approx(-0.3)
    )


def test_chosen_phases_beat_a_brute_force_grid(result, line):
    """press-2 is served by both robots: its choice is the best of a grid evaluated by brute
    force (within the resolution), and the range agrees with the grid."""
    from kinetime.cell.phase_choice import PressObjective, Visitor

    choice = result.choices["press-2"]
    visitors = []
    for robot in line.served_by("press-2"):
        r = result.robots[robot.name]
        p = placed_robot(r)
        offset = 360.0 * robot.offset / result.period
        visitors.append(
            Visitor(robot.name, p.tracks, p.placements, r.grid, p.place, offset, robot.cell.pairs)
        )
    objective = PressObjective(line.press("press-2"), visitors, result.period, 0.05)
    grid = np.concatenate([np.arange(0.0, 360.0, 10.0), np.arange(150.0, 195.0, 1.0)])
    values = np.array([objective.value(p) for p in grid])
    # the die moves at most pi * stroke / P per second: 0.05 deg is under 1 mm
    assert choice.clearance >= values.max() - 1e-3
    low, high = choice.range_deg
    inside = (grid > low + 0.1) & (grid < high - 0.1)
    outside = (grid < low - 0.1) | (grid > high + 0.1)
    assert inside.sum() >= 5 and np.all(values[inside] >= 0)
    assert np.all(values[outside & (np.abs(grid - choice.phase_deg) < 60)] < 0)
    # the final, refined sweep at the chosen phase agrees with the choice's figure
    worst = min(
        (r.collision.sweep.worst for r in result.robots.values()),
        key=lambda w: w.clearance - w.margin,
    )
    assert worst.clearance - worst.margin == pytest.approx(choice.clearance, abs=2e-3)


def test_a_neighbour_on_its_own_trajectory_fails_where_a_copy_does_not(result, line):
    """A second feeder 6 m downstream on its own trajectory, the first one's mirrored (its boom
    swung to the other side, R2 -> pi - R2): it reaches into press-2 while the first places
    there, and standard II fails naming the pair and the line time. The same robot as a copy of
    the first (its joints, no time shift: the cell file's neighbours) stays clear."""
    from kinetime.cell.model import Neighbour, Pose
    from kinetime.cell.scene import RunningRobot
    from kinetime.line.check import check_again
    from kinetime.method.spline import fit_periodic

    feeder = result.robots["feeder"]
    cell = line.cell_for("feeder", result.period, result.phases)
    names = feeder.robot.joint_names
    values = feeder.joints.after(feeder.grid)
    mirror = values.copy()
    mirror[:, names.index("R2")] = np.pi - values[:, names.index("R2")]
    for joint in ("R5", "R6"):
        mirror[:, names.index(joint)] = -values[:, names.index(joint)]
    spline = fit_periodic(feeder.grid, mirror, result.period)
    downstream = feeder.robot.with_base(Pose((6.0, 0.0, 0.0)).matrix())
    own = check_again(feeder, cell, (RunningRobot("mirror", downstream, spline, 0.0),))
    met = [p for p in own.collision.sweep.pairs if p.b.startswith("mirror/") and not p.ok]
    assert not own.standards["II"].passed and met
    worst = min(met, key=lambda p: p.clearance - p.margin)
    assert own.standards["II"].figures["pair"] == [worst.a, worst.b]
    visit = next(v for v in result.visits if (v.robot, v.press) == ("feeder", "press-2"))
    assert visit.start - 1.0 < worst.time < visit.start + visit.duration + 1.0
    copy = replace(cell, neighbours=(Neighbour("copy", None, Pose((6.0, 0.0, 0.0)), 0.0),))
    same = check_again(feeder, copy)
    mutual = [p for p in same.collision.sweep.pairs if p.b.startswith("copy/")]
    assert mutual and all(p.ok for p in mutual)
    assert same.standards["II"].passed


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda t: t.replace("safety_margin = 0.05", "safety_margin = 0.05\nspeed = 3"), "speed"),
        (lambda t: t.replace('loads = "press-3"', 'loads = "press-9"'), "press-9"),
        (lambda t: t.replace('loads = "press-3"', 'loads = "press-1"'), "press-3"),
        (lambda t: t.replace('unloads = "press-2"', 'unloads = "press-1"'), "both unload"),
        (
            lambda t: t.replace("min_separation = 0.25", "min_separation = 0.5"),
            "only 0.3000 s apart",
        ),
        (
            lambda t: re.sub(r"offset = [0-9.]+\n(die_areas = \[\[550)", "offset = 3.5\n\\1", t),
            "both in press-2",
        ),
        (
            lambda t: t.replace("robots/press7.urdf", "robots/nope.urdf"),
            "no such file",
        ),
    ],
)
def test_bad_line_files_exit_2_with_one_line(tmp_path, capsys, edit, message):
    path = _write_line(tmp_path, edit(EXAMPLE.read_text()))
    out = tmp_path / "out"
    assert main(["line", str(path), "--out", str(out), "--workers", "1", "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert "no such file" not in err or "fix the path (absolute, or relative to the line" in err
    assert not out.exists()


def test_a_robot_at_the_line_period_keeps_its_trajectory(line):
    from kinetime.method.trajectory import read_trajectory

    r = retime_robot(line, "tender", 7.0)
    original = read_trajectory(line.robot("tender").trajectory)
    joints = [r.output.names.index(n) for n in original.names]
    assert r.output.values.shape[0] == original.values.shape[0]
    assert np.abs(r.output.values[:, joints] - original.values).max() < 1e-9


def test_each_robot_sees_the_line_phase_in_its_own_time(result, line):
    """A press's phase in a robot's own frame is the line's plus 360 o / P_S: the tender
    (offset 2.24 s) checks press-2 and press-3 at their line phases shifted by its offset, the
    feeder (offset 0) at the line phases themselves."""
    for name in ("feeder", "tender"):
        offset = line.robot(name).offset
        for st in result.robots[name].collision.cell.stations:
            own = (result.phases[st.name] + 360.0 * offset / result.period) % 360.0
            assert st.press.phase_deg == pytest.approx(own, abs=1e-9), (name, st.name)
    assert line.robot("tender").offset > 1.0


def _write_line(tmp_path: Path, text: str) -> Path:
    """The example's line file rewritten into tmp_path, its relative paths made absolute."""
    base = EXAMPLE.parent
    text = re.sub(
        r'(urdf|trajectory|limits) = "(\.\./[^"]+)"',
        lambda m: f'{m.group(1)} = "{(base / m.group(2)).resolve()}"',
        text,
    )
    path = tmp_path / "line.toml"
    path.write_text(text)
    return path


def _run_cli(path: Path, out: Path, expected: int) -> Path:
    assert main(["line", str(path), "--out", str(out), "--workers", "1", "-q", "--no-plots"]) == (
        expected
    )
    return out / "line.json"


def test_an_auto_offset_is_no_worse_than_the_hand_set_one(tmp_path, line, result):
    """The tender's offset = "auto": the chosen offset's objective is at least that of the
    example's hand-set offset (the tender out of press-2 0.3 s before the feeder comes in), and
    the line holds with it."""
    from kinetime.line.offsets import OffsetObjective

    text = EXAMPLE.read_text()
    text = re.sub(r"offset = [0-9.]+\n(die_areas = \[\[550)", 'offset = "auto"\n\\1', text)
    auto = read_line(_write_line(tmp_path, text))
    assert auto.robot("tender").auto_offset
    r = run_line(auto)
    choice = r.offsets["tender"]
    hand = line.robot("tender").offset
    objective = OffsetObjective(auto, "tender", r.period, result.robots)
    assert choice.clearance >= objective(360.0 * hand / r.period) - 1e-6
    low, high = choice.range
    assert low - 1e-9 <= choice.time_shift <= high + 1e-9
    assert r.line.robot("tender").offset == pytest.approx(choice.time_shift)
    assert r.passed


def test_every_offset_auto_is_refused(tmp_path):
    text = re.sub(r"offset = [0-9.]+", 'offset = "auto"', EXAMPLE.read_text())
    with pytest.raises(Exception, match="fixed offset"):
        read_line(_write_line(tmp_path, text))


def test_visits_are_matched_to_presses_by_the_tool_not_by_order(tmp_path):
    """A robot whose first die area is at the press it loads (its windows in the other order
    than unloads, loads): each visit is at the press its tool is in."""
    text = EXAMPLE.read_text()
    head, _, robots = text.partition("[[robots]]")
    feeder = "[[robots]]" + robots.split("[[robots]]")[0]
    feeder = feeder.replace(
        'unloads = "press-1"\nloads = "press-2"', 'unloads = "press-2"\nloads = "press-1"'
    )
    head = head[: head.index("[[presses]]", head.index('name = "press-2"'))]  # no press-3
    line = read_line(_write_line(tmp_path, head + feeder))
    result = retime_robot(line, "feeder", 9.0)
    assert [p.station for p in result.press_phases] == ["press-1", "press-2"]
    assert [p.matched_by for p in result.press_phases] == ["tool x", "tool x"]


@pytest.mark.parametrize("name", ["..", ".", "a/b", "feeder\nx", ".hidden"])
def test_a_robot_name_is_a_safe_folder_name(tmp_path, name):
    text = EXAMPLE.read_text().replace('name = "feeder"', f"name = {json.dumps(name)}", 1)
    with pytest.raises(Exception, match="output folder"):
        read_line(_write_line(tmp_path, text))


def test_line_txt_gives_each_pair_one_labelled_figure(result):
    """Issue 25 item 6: a press's worst pair is given by its clearance and margin, the same
    figure as the table of machine pairs, not by an unlabelled clearance minus margin."""
    from kinetime.cell.pair_search import NEAR
    from kinetime.line.report import line_dict, line_text

    doc = line_dict(result)
    text = line_text(doc)
    near = {n: p for n, p in doc["presses"].items() if p["clearance_minus_margin"] < NEAR}
    assert near  # press-2 and press-3 in the example (press-1's die never comes that near)
    for name, press in doc["presses"].items():
        pair = [e for e in doc["pairs"] if set(e["bodies"]) == set(press["pair"])]
        if name not in near:
            # beyond margin + NEAR the sweep's table gives a pair at a screened sample, not
            # its minimum, and the phase search's exact pair may be another: its own figure
            figure = f"clearance minus margin {press['clearance_minus_margin']:+.4f} m"
            assert f"{' ~ '.join(press['pair'])}: {figure}" in text
            continue
        assert len(pair) == 1, name  # the phase choice's worst pair is one of the table's
        e = pair[0]
        figure = f"clearance {e['clearance']:.4f} m (margin {e['margin']:.3f} m)"
        assert f"{' ~ '.join(press['pair'])}: {figure}" in text
        assert f"  {e['clearance']:8.4f} (margin {e['margin']:.3f})" in text  # the table's row
    assert not re.search(r"upper_die [+-]\d", text)  # no bare signed figure left


def test_a_line_robots_retime_makes_no_sweep_the_check_judges_standard_two(monkeypatch):
    """The line's retime of a robot sweeps nothing (its presses come without dies: the line's
    check measures it beside the others); standard II absent, nothing falls back there; the
    line's result judges it for every robot."""
    import kinetime.run.pipeline as pipeline
    from kinetime.line import read_line
    from kinetime.line.run import LINE, retime_robot, run_line

    def no_sweep(*_args, **_kwargs):
        raise AssertionError("the line's retime ran standard II's sweep")

    line = read_line(EXAMPLE)
    monkeypatch.setattr(pipeline, "check_clearance", no_sweep)
    result = retime_robot(line, "feeder", 9.0)
    assert result.collision is None and set(result.standards) == {"I", "III"}
    assert not pipeline.warp_failed_clearance(result, LINE, line.cell_for("feeder", 9.0))
    assert {p.station for p in result.press_phases} == {"press-1", "press-2"}
    checked = run_line(line, 9.0)
    assert all(r.collision is not None and "II" in r.standards for r in checked.robots.values())


def test_line_txt_says_a_range_of_the_whole_turn_is_every_phase():
    """A press range across 0 is given in [0, 360) and says so; one that reaches a whole turn
    (less its resolution: every phase keeps clear) says that, not a range that ends where it
    starts."""
    from kinetime.report.angles import angle_text, range_text

    assert range_text(-20.0, 30.5) == "340.00 .. 30.50 deg (across 0)"
    assert range_text(10.0, 250.0) == "10.00 .. 250.00 deg"
    assert range_text(-42.855, 317.095) == "every phase (the whole turn)"
    assert range_text(298.0, 422.0, 1) == "298.0 .. 62.0 deg (across 0)"
    assert range_text(-0.004, 3.5) == "0.00 .. 3.50 deg"  # rounds to 0: not across it
    assert angle_text(359.99999998) == "0.00" and angle_text(-0.25, 1) == "359.8"
    assert angle_text(720.5, 1) == "0.5"
    assert range_text(10.0, 360.0) == range_text(10.0, 359.996) == "10.00 .. 360.00 deg"
    assert range_text(370.0, 380.0) == "10.00 .. 20.00 deg"
    with pytest.raises(ValueError):
        range_text(20.0, 10.0)


def test_each_line_robot_passes_alone_where_it_passes_in_the_line(tmp_path, result, line):
    """The issue's promise: retimed alone in the line's cell (``--cell line.toml --robot``) at
    the line's chosen phases and offsets, with the line's allocation, each robot gets the
    line's standard II: the same verdict and the same closest approach of the same pair."""
    text = EXAMPLE.read_text().replace('"../', f'"{EXAMPLE.parent}/../')
    for press in line.presses:  # the phases the line chose, written in, in file order
        text = text.replace('phase_deg = "auto"', f"phase_deg = {result.phases[press.name]!r}", 1)
    assert '"auto"' not in text
    fixed = tmp_path / "line.toml"
    fixed.write_text(text)
    for robot in line.robots:
        out = tmp_path / robot.name
        args = ["retime", str(robot.trajectory), "--cell", str(fixed), "--robot", robot.name]
        main([*args, "--allocation", "normal", "--out", str(out), "-q", "--no-plots"])
        alone = json.loads((out / "report.json").read_text())["standards"]["II"]
        two = result.robots[robot.name].standards["II"]
        assert alone["pass"] == two.passed
        assert alone["pair"] == two.figures["pair"]
        assert alone["min_clearance"] == pytest.approx(two.figures["min_clearance"], abs=1e-6)
