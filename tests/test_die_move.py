"""max_die_move: the die-area motion measured per channel and joint, by unit; untuned parameters
beyond it refused; the cell key checked."""

import json

import numpy as np
import pytest
from helpers import P_S_PAPER, PAPER_CELL, PARAMS_PAPER, WINDOWS_PAPER, smooth_cycle

from kinetime.allocation.die_move import DieAreaMove, die_area_moves
from kinetime.allocation.verdict import result_failures
from kinetime.cell.model import Cell
from kinetime.cell.reader import parse_cell
from kinetime.cli import main
from kinetime.errors import ConfigError
from kinetime.method.timing import DistrictParams
from kinetime.method.trajectory import Trajectory, write_trajectory
from kinetime.run.problem import prepare

NAMES = ("x", "yaw", "c")  # a position [m], an angle [rad], a column of unknown unit


def problem(limit=(0.01, 0.01)):
    t = smooth_cycle(channels=3)
    t = Trajectory(t.dt, NAMES, t.values)
    return prepare(
        t, Cell(line_period=P_S_PAPER, die_areas=tuple(WINDOWS_PAPER), max_die_move=limit)
    )


def test_only_the_ignored_samples_move_and_by_the_refits_displacement():
    p = problem()
    timing, fitted, _ = p.evaluate([DistrictParams(sigma=1.0)] * 2)
    still = die_area_moves(p, timing, fitted.spline)
    assert max(still.channels.values()) < 1e-12  # every die-area sample kept: none moves
    timing, fitted, _ = p.evaluate(PARAMS_PAPER)  # 200 ignored at each end of district 0
    moved = die_area_moves(p, timing, fitted.spline)
    # the ignored samples are die-area samples; the kept ones stay put: the same maxima
    assert set(fitted.ignored) <= set(timing.die_area_samples())
    expected = dict(zip(NAMES, fitted.ignored_displacement, strict=True))
    assert moved.channels == pytest.approx(expected, rel=1e-9)
    assert moved.units == {"x": "m", "yaw": "rad", "c": ""}
    assert moved.largest() == pytest.approx({"m": expected["x"], "rad": expected["yaw"]})
    assert moved.joints == {}


def test_moves_are_bounded_by_unit():
    move = DieAreaMove(
        {"x": 0.012, "z": 0.004, "pitch": 0.011, "c": 5.0},
        {"R2": 0.02},
        {"x": "m", "z": "m", "pitch": "rad", "c": "", "R2": "rad"},
        (0.01, 0.015),
    )
    assert move.largest() == {"m": 0.012, "rad": 0.02}
    # pitch is within its 0.015 rad; c has no unit to bound; the worst (relative) first
    assert move.exceeded() == ["joint R2 0.02 rad > 0.015 rad", "x 0.012 m > 0.01 m"]
    assert not move.within
    doc = move.as_dict()
    assert doc["channels"]["x"] == {"value": 0.012, "unit": "m"}
    assert doc["joints"]["R2"] == {"value": 0.02, "unit": "rad"}
    assert doc["limit"] == {"m": 0.01, "rad": 0.015}
    assert result_failures({}, move) == [
        "die-area move joint R2 0.02 rad > 0.015 rad (max_die_move)",
        "die-area move x 0.012 m > 0.01 m (max_die_move)",
    ]


CELL = PAPER_CELL


def test_no_tune_beyond_max_die_move_fails_its_check_with_the_outputs(tmp_path, capsys):
    t = smooth_cycle(channels=3)
    write_trajectory(tmp_path / "traj.csv", Trajectory(t.dt, NAMES, t.values))
    (tmp_path / "cell.toml").write_text("max_die_move = [0.001, 0.01]\n" + CELL)
    out = tmp_path / "out"
    argv = ["retime", str(tmp_path / "traj.csv"), "--out", str(out), "-q", "--no-plots"]
    assert main(argv) == 1  # a missed bound is a failed check, not bad input
    err = capsys.readouterr().err
    doc = json.loads((out / "report.json").read_text())
    assert (out / "retimed.csv").is_file() and not doc["passed"]
    moved = doc["die_area_move"]["channels"]["x"]["value"]
    assert 0.001 < moved and not doc["die_area_move"]["within"]
    expect = f"die-area move x {moved:.4g} m > 0.001 m (max_die_move)"
    assert expect in doc["failed"] and expect in err
    assert "BEYOND max_die_move" in (out / "report.txt").read_text()
    # within a looser limit the given parameters run exactly, and the report says how far
    (tmp_path / "cell.toml").write_text("max_die_move = [0.01, 0.01]\n" + CELL)
    assert main(argv) == 1
    doc = json.loads((out / "report.json").read_text())
    assert [d["ignored"] for d in doc["districts"]] == [200, 0]
    move = doc["die_area_move"]
    assert move["within"] and move["limit"] == {"m": 0.01, "rad": 0.01}
    assert 0.001 < move["channels"]["x"]["value"] < 0.01 and move["channels"]["x"]["unit"] == "m"
    assert move["channels"]["c"]["unit"] == ""
    assert "Die-area move     largest" in (out / "report.txt").read_text()


@pytest.mark.parametrize("value", ["[0.01]", "[0.0, 0.01]", "[0.01, -1]", '"0.01"', "[true, 1]"])
def test_max_die_move_must_be_two_positive_numbers(value):
    import tomllib

    with pytest.raises(ConfigError, match="max_die_move = .* must be \\[metres, radians\\]"):
        parse_cell(tomllib.loads(f"max_die_move = {value}"))
    assert parse_cell({}).max_die_move == (0.01, 0.01)
    assert parse_cell({"max_die_move": [0.02, 1]}).max_die_move == (0.02, 1.0)


def test_a_robot_free_column_is_metres_only_when_named_x_y_or_z():
    """Issue 14 item 7: ``n in "xyz"`` labelled the columns "xy" and "" as metres."""
    t = smooth_cycle(channels=4)
    p = prepare(
        Trajectory(t.dt, ("xy", "yz", "y", "pitch"), t.values),
        Cell(line_period=P_S_PAPER, die_areas=tuple(WINDOWS_PAPER)),
    )
    assert p.units == {"xy": "", "yz": "", "y": "m", "pitch": "rad"}
    from kinetime.run.problem import column_unit

    assert [column_unit(n) for n in ("", "x", "z", "roll", "xyz")] == ["", "m", "m", "rad", ""]
    assert np.all(p.drift == 0)
