"""The path speed a retime leaves and the cell's ``min_speed`` (issue 27): the slowest speed by
hand and by two methods, the key refused when it is no fraction, held as a constraint by the
convex stretch, and a result below it a failed check (exit 1, outputs written)."""

from __future__ import annotations

import json

import pytest
from helpers import (
    P_S_PAPER,
    PARAMS_PAPER,
    ROOT,
    WINDOWS_PAPER,
    feeder5_problem,
    smooth_cycle,
)

from kinetime.allocation import convex
from kinetime.cell.reader import Cell, parse_cell
from kinetime.cli import main
from kinetime.errors import ConfigError
from kinetime.method.path_speed import PathSpeed, path_speed, slowness
from kinetime.run.problem import prepare

FEEDER5 = ROOT / "examples" / "feeder5"


def test_the_slowest_speed_by_hand_and_by_each_districts_widest_interval():
    """A timing's slowest speed is t_M over its longest interval; each district's, from its
    shape's largest weight, gives the same."""
    problem = prepare(
        smooth_cycle(channels=2), Cell(line_period=P_S_PAPER, die_areas=WINDOWS_PAPER)
    )
    timing = problem.timing(list(PARAMS_PAPER))
    found = path_speed(timing)
    dt = timing.dt
    assert found.slowest == pytest.approx(dt / timing.intervals.max(), rel=1e-15)
    by_district = [
        dt / (dt + d.extra_time * d.params.shape.weights(d.intervals).max())
        for d in timing.districts
    ]
    assert found.slowest == pytest.approx(min(by_district), rel=1e-12)
    assert 0 < found.slowest < 1 and found.within  # no bound: within
    # slowness: the relative shortfall of each district below a bound
    bound = 1.5 * found.slowest
    worst = max(slowness(dt, d, d.params, bound) for d in timing.districts)
    assert worst == pytest.approx((bound - found.slowest) / bound, rel=1e-9)
    assert all(slowness(dt, d, d.params, None) == 0.0 for d in timing.districts)


def test_a_speed_at_its_bound_holds_and_below_names_it():
    assert PathSpeed(0.2, 1.0, 0.2).within and PathSpeed(0.2 * (1 - 1e-12), 1.0, 0.2).within
    below = PathSpeed(0.1234, 2.5, 0.2)
    assert not below.within
    assert below.failure() == "path speed 0.1234 of the original's at t = 2.5000 s < min_speed 0.2"


@pytest.mark.parametrize("value", ["0", "1", "1.5", "-0.2", '"fast"', "true", "[0.2]"])
def test_a_min_speed_that_is_no_fraction_is_refused(value):
    import tomllib

    text = f"line_period = 6.0\ndie_areas = [[10, 40], [60, 90]]\nmin_speed = {value}\n"
    with pytest.raises(ConfigError, match="min_speed") as err:
        parse_cell(tomllib.loads(text))
    assert "between 0 and 1" in str(err.value) and "\n" not in str(err.value)


def test_the_convex_stretch_holds_min_speed_as_a_constraint():
    """feeder5's free stretch slows the tool to under 7% of its speed; with min_speed = 0.2
    the stretch keeps at or above it, and still passes."""
    from dataclasses import replace

    problem, cell = feeder5_problem()
    free = convex.choose(problem, list(cell.districts), problem.trajectory.dt, True)
    slow_free = path_speed(problem.timing(list(free.params))).slowest
    assert slow_free < 0.1
    bounded = replace(problem, min_speed=0.2)
    held = convex.choose(bounded, list(cell.districts), problem.trajectory.dt, True)
    slowest = path_speed(bounded.timing(list(held.params)), 0.2)
    assert slowest.within and slowest.slowest < 0.21  # the bound binds
    assert "could not be kept" not in held.report.note


def test_a_result_below_min_speed_fails_with_its_outputs_written(tmp_path, capsys):
    """The given curve (not tuned) slows feeder5's tool below a min_speed of 0.5: exit 1, the
    outputs written, the report naming the bound."""
    text = (FEEDER5 / "cell.toml").read_text()
    cell = tmp_path / "cell.toml"
    cell.write_text("min_speed = 0.5\n" + text.replace('limits = "', f'limits = "{FEEDER5}/'))
    out = tmp_path / "out"
    argv = ["retime", str(ROOT / "robots" / "feeder5.urdf"), str(FEEDER5 / "traj.csv")]
    code = main([*argv, "--cell", str(cell), "--no-tune", "--allocation", "normal", "--out",
                 str(out), "--no-plots", "-q"])  # fmt: skip
    assert code == 1 and (out / "retimed.csv").exists()
    report = json.loads((out / "report.json").read_text())
    assert not report["path_speed"]["within"] and report["path_speed"]["min_speed"] == 0.5
    assert any("< min_speed 0.5" in f for f in report["failed"])
    assert "BELOW min_speed 0.5" in (out / "report.txt").read_text()
    assert "kinetime: bound: path speed 0.1021 of the original's" in capsys.readouterr().err
    problem, given = feeder5_problem()  # the given curve's timing: the same slowest speed
    expect = path_speed(problem.timing(list(given.districts))).slowest
    assert report["path_speed"]["slowest"] == pytest.approx(expect, rel=1e-12) and expect < 0.5
