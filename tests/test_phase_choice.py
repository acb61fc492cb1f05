"""``phase_deg = "auto"`` in a cell file: the press phase chosen for the retimed robot, no worse
than the phase the shipped example sets by hand, with its feasible range."""

from __future__ import annotations

import re

import numpy as np
import pytest
from helpers import ROOT

from kinetime import retime
from kinetime.cell.circle import _edge, _maximum, _run_around
from kinetime.cell.phase_choice import PressObjective, Visitor
from kinetime.cell.reader import parse_cell, read_cell
from kinetime.cell.toml import tomllib
from kinetime.method.trajectory import read_trajectory

FEEDER = ROOT / "examples" / "feeder5"


def test_auto_phases_beat_the_hand_set_ones():
    text = (FEEDER / "cell.toml").read_text()
    hand = {"press-1": 249.0, "press-2": 135.0}
    auto = re.sub(r"phase_deg = [0-9.]+", 'phase_deg = "auto"', text)
    cell = parse_cell(tomllib.loads(auto), FEEDER / "cell.toml")
    assert all(st.auto_phase for st in cell.stations)
    result = retime(read_trajectory(FEEDER / "traj.csv"), cell, robot=ROOT / "robots/feeder5.urdf")
    choices = {c.station: c for c in result.collision.phases}
    scene = result.collision.scene
    ids = scene.robot
    place = scene.placements(result.grid, set(ids))[ids]
    tracks = tuple(scene.tracks[i] for i in ids)
    visitor = Visitor(
        "",
        tracks,
        lambda t, o=None: scene.placements(t, set(ids))[ids],
        result.grid,
        place,
        0.0,
        cell.pairs,
    )
    for st in cell.stations:
        objective = PressObjective(st, [visitor], cell.line_period, cell.safety_margin)
        chosen = choices[st.name]
        assert chosen.clearance >= objective.value(hand[st.name])
        low, high = chosen.range_deg
        assert low < chosen.phase_deg < high
        assert objective.value(low + 0.2) >= 0 and objective.value(high - 0.2) >= 0
        assert objective.value(low - 0.5) < 0 and objective.value(high + 0.5) < 0
        # the die in the checked cell is at the chosen phase
        phased = next(s for s in result.collision.cell.stations if s.name == st.name)
        assert phased.press.phase_deg == pytest.approx(chosen.phase_deg)
    assert result.standards["II"].passed
    shipped = read_cell(FEEDER / "cell.toml")
    assert shipped.stations[0].auto_phase is False


def test_search_helpers_by_hand():
    f = lambda x: -((x - 1.234) ** 2)  # noqa: E731
    assert _maximum(f, -10.0, 10.0) == pytest.approx(1.234, abs=1e-6)  # a parabola: exact
    # a clearance-like kinked maximum: the lower of two tents, 1.0 at x = 12 (the first is 1.3)
    kinked = lambda x: min(3.0 - abs(x - 10.3), 1.0 - 0.1 * abs(x - 12.0))  # noqa: E731
    assert _maximum(kinked, -10.0, 30.0) == pytest.approx(12.0, abs=0.05)
    g = lambda x: 3.0 - abs(x - 10.0)  # noqa: E731  (>= 0 on [7, 13])
    assert _edge(g, 10.0, 12.0, +1.0) == pytest.approx(13.0, abs=0.05)
    assert _edge(g, 10.0, 20.0, +1.0) == pytest.approx(13.0, abs=0.05)
    assert _edge(g, 10.0, 8.0, -1.0) == pytest.approx(7.0, abs=0.05)
    everywhere = lambda x: 1.0  # noqa: E731  (every angle clear: the range short of a turn)
    low = _edge(everywhere, 10.0, 12.0, -1.0)
    assert low == pytest.approx(10.0 - 360.0 + 0.05)
    assert _edge(everywhere, 10.0, 12.0, +1.0, low + 360.0) == pytest.approx(low + 359.95)
    mask = np.zeros(8, dtype=bool)
    mask[[7, 0, 1]] = True  # a run across the wrap
    assert _run_around(mask, 0, 45.0) == (-45.0, 45.0)


def test_auto_needs_an_upper_die():
    with pytest.raises(Exception, match="upper die"):
        parse_cell(
            {"stations": [{"name": "p", "press": {"stroke": 1.0, "top": 3.0, "phase_deg": "auto"}}]}
        )


def test_an_auto_time_shift_is_no_worse_than_the_hand_set_one():
    """The upstream neighbour's time_shift = "auto" in the shipped cell: the chosen shift keeps
    it at least as far from the robot as the hand-set 1.8 s, inside the reported range."""
    from kinetime.cell.shift_choice import ShiftObjective

    text = (FEEDER / "cell.toml").read_text().replace("time_shift = 1.8", 'time_shift = "auto"')
    cell = parse_cell(tomllib.loads(text), FEEDER / "cell.toml")
    assert cell.neighbours[0].auto_shift and not cell.neighbours[1].auto_shift
    result = retime(read_trajectory(FEEDER / "traj.csv"), cell, robot=ROOT / "robots/feeder5.urdf")
    (choice,) = result.collision.shifts
    scene, ids = result.collision.scene, result.collision.scene.robot
    objective = ShiftObjective(
        tuple(scene.tracks[i] for i in ids), scene.placements(result.grid, set(ids))[ids],
        lambda t, o=None: scene.placements(t, set(ids))[ids], result.grid, choice.name,
        result.robot.with_base(cell.neighbours[0].base.matrix()), result.joints.after,
        cell.line_period, cell.safety_margin, cell.pairs,
    )  # fmt: skip
    assert choice.clearance >= objective.value(360.0 * 1.8 / cell.line_period) - 1e-9
    low, high = choice.range
    assert low <= choice.time_shift <= high or low <= choice.time_shift - cell.line_period <= high
    upstream = next(n for n in result.collision.cell.neighbours if n.name == choice.name)
    assert upstream.time_shift == pytest.approx(choice.time_shift)
    assert result.standards["II"].passed


def test_robot_tops_are_the_diagrams_at_any_phase():
    """The robot's highest points under a level die's footprint do not depend on the die's
    phase, so the phase stage's serve the diagram too: made once, they equal what the diagram
    makes itself at the chosen phases and with the dies elsewhere on their stroke."""
    from kinetime.cell.interference import interference, robot_tops
    from kinetime.cell.scene import Scene

    result = retime(
        read_trajectory(FEEDER / "traj.csv"),
        read_cell(FEEDER / "cell.toml"),
        robot=ROOT / "robots/feeder5.urdf",
    )
    scene, grid = result.collision.scene, result.grid
    place = scene.placements(grid)
    tops = robot_tops(scene, place, grid)
    assert set(tops) == {"press-1.upper_die", "press-2.upper_die"}
    before = interference(scene, grid, place)
    undersides = {name: data["underside"].copy() for name, data in before.items()}
    for name, data in before.items():
        assert np.array_equal(tops[name], data["robot_top"], equal_nan=True)
        assert np.isfinite(tops[name]).sum() > 100  # the robot goes under every die
    # the dies 0.1 m higher (another phase): other undersides, the same tops
    tracks = list(scene.tracks)
    for i in scene.upper_dies:
        moved = place[i].copy()
        moved[:, 2, 3] += 0.1
        place[i] = moved
    again = interference(Scene(tracks, None), grid, place, known=tops)
    fresh = interference(Scene(tracks, None), grid, place)
    for name in tops:
        assert np.array_equal(again[name]["robot_top"], fresh[name]["robot_top"], equal_nan=True)
        assert np.array_equal(again[name]["underside"], fresh[name]["underside"])
        # the diagram that took the tops still follows the die: its undersides moved 0.1 m
        assert np.allclose(again[name]["underside"], undersides[name] + 0.1, atol=1e-12)
