"""The line's timeline figure and its interval arithmetic: wrap-around, open windows of a crank
press by hand, districts and die areas filling the line period."""

from dataclasses import replace

import numpy as np
import pytest
from helpers import ROOT

from kinetime.cell.press import CrankPress
from kinetime.line import read_line
from kinetime.line.run import run_line
from kinetime.line.timeline import (
    clearance_height,
    district_intervals,
    draw_timeline,
    open_intervals,
    timeline_png,
    timetable,
    wrapped,
)

LINE = ROOT / "examples" / "line" / "line.toml"


@pytest.fixture(scope="module")
def result():
    return run_line(read_line(LINE))


def length(pieces):
    return sum(b - a for a, b in pieces)


def test_the_figure_is_a_png_of_the_expected_size(result, tmp_path):
    from PIL import Image

    path = tmp_path / "timeline.png"
    draw_timeline(result, path)
    with Image.open(path) as img:
        assert img.format == "PNG"
        rows = 3 + 2  # three presses, two robots
        assert img.size == (900, round((1.2 + 0.5 * rows) * 100))
        grey = np.asarray(img.convert("L"), dtype=float)
    assert path.stat().st_size > 20_000
    assert grey.std() > 20  # drawn, not blank


def test_the_timetable_a_worker_draws_is_the_runs_figure_byte_for_byte(result, tmp_path):
    import pickle

    path = tmp_path / "timeline.png"
    draw_timeline(result, path)
    table = timetable(result)
    sent = pickle.dumps(table)
    assert len(sent) < len(pickle.dumps(result)) / 10  # the retimes stay behind
    assert timeline_png(pickle.loads(sent)) == path.read_bytes()
    for press in ("press-1", "press-2", "press-3"):
        assert clearance_height(table, press) == clearance_height(result, press)


def same(pieces, expected):
    return len(pieces) == len(expected) and np.allclose(pieces, expected, atol=1e-12, rtol=0)


def test_an_interval_crossing_the_period_wraps_into_two_pieces():
    assert same(wrapped(8.5, 1.4, 9.0), [(8.5, 9.0), (0.0, 0.9)])
    assert same(wrapped(-0.5, 1.0, 9.0), [(8.5, 9.0), (0.0, 0.5)])
    assert same(wrapped(19.0, 2.0, 9.0), [(1.0, 3.0)])
    assert same(wrapped(3.0, 9.0, 9.0), [(0.0, 9.0)])
    assert same(wrapped(7.0, 2.0, 9.0), [(7.0, 9.0)])


def crank_window(press, period, height):
    """The open window by hand: ``s(theta) = top - h`` solved for cos(theta) in closed form
    (square ``sqrt(l^2 - r^2 sin^2) = r (1 - cos) + l - s``), the window is |theta| < theta*
    around top dead centre: start and duration [s]."""
    r = press.stroke / 2
    rod = r / press.rod_ratio
    s = press.top - height
    k = r + rod - s
    theta = np.arccos((k**2 - rod**2 + r**2) / (2 * k * r))
    phi = np.radians(press.phase_deg)
    return (-theta - phi) / (2 * np.pi) * period, 2 * theta / (2 * np.pi) * period


@pytest.mark.parametrize("phase", [10.0, 100.0, 200.0, 350.0])
def test_the_open_window_of_a_crank_press_is_where_the_hand_computation_puts_it(phase):
    press = CrankPress(stroke=2.0, rod_ratio=0.2, top=3.6, phase_deg=phase)
    period, height = 9.0, 3.0
    start, duration = crank_window(press, period, height)
    expected = sorted(wrapped(start, duration, period))
    got = open_intervals(press, period, height)
    assert len(got) == len(expected)
    assert np.abs(np.array(got) - np.array(expected)).max() < 1e-6
    inner = [t for piece in got for t in piece if 0 < t < period]
    assert np.allclose(press.underside(np.array(inner), period), height, atol=1e-9)
    assert length(got) == pytest.approx(duration, abs=1e-6)


def test_a_press_always_or_never_open():
    press = CrankPress(stroke=2.0, rod_ratio=0.2, top=3.6, phase_deg=40.0)
    assert open_intervals(press, 9.0, 3.7) == []  # above top dead centre
    assert open_intervals(press, 9.0, 1.5) == [(0.0, 9.0)]  # below bottom dead centre


def test_the_clearance_window_is_the_one_the_press_phases_found(result):
    """Computed from the stroke curve at the line phase, the open window of the highest robot
    under each press is that robot's own OpenWindow moved by its offset."""
    for station in result.line.presses:
        height = clearance_height(result, station.name)
        press = replace(station.press, phase_deg=result.phases[station.name])
        got = open_intervals(press, result.period, height)
        window = next(
            p.open
            for name, r in result.robots.items()
            for p in r.press_phases
            if p.station == station.name and p.open is not None and p.open.height == height
        )
        owner = next(
            n for n, r in result.robots.items() if any(p.open is window for p in r.press_phases)
        )
        offset = result.line.robot(owner).offset
        span = (window.end - window.start) % result.period
        expected = sorted(wrapped(window.start + offset, span, result.period))
        assert len(got) == len(expected)
        assert np.abs(np.array(got) - np.array(expected)).max() < 1e-6


def test_districts_and_die_areas_fill_each_robots_period(result):
    for robot in result.line.robots:
        districts = district_intervals(result, robot.name)
        visits = [v for v in result.visits if v.robot == robot.name]
        total = sum(length(d) for d in districts) + sum(v.duration for v in visits)
        assert total == pytest.approx(result.period, abs=1e-9)
        ends = sorted((v.start + v.duration) % result.period for v in visits)
        starts = sorted(d[0][0] for d in districts)
        assert starts == pytest.approx(ends, abs=1e-9)  # a district starts as a die area ends
