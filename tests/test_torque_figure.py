"""The torque figure draws the joints whose torque moves or comes near its limit, in rows; the
others are named in its title with their value (TIAGo's 48 joints, 40 of them held fingers,
wheels and head, once made a figure 15,642 px wide)."""

from dataclasses import replace

import numpy as np
import pytest
from helpers import ROOT
from matplotlib.figure import Figure

from kinetime.cell import read_cell
from kinetime.figure_specs import (
    TORQUE_NEAR,
    TORQUE_RANGE,
    TORQUE_SHARE,
    figure_specs,
    torque_columns,
    torque_drawn,
    torque_limits,
    torque_spec,
)
from kinetime.method.trajectory import read_trajectory
from kinetime.plots import GAP_X, GAP_Y, _figure, _panels, figure, time_ticks
from kinetime.run.pipeline import retime

EXAMPLE = ROOT / "examples" / "feeder5"


def test_a_torque_is_drawn_past_one_percent_of_its_limit_or_near_the_limit():
    """Limits 10, 10, 10, 10, none, none [N m]; ranges over both cycles 0.2 (2% of 10: drawn),
    0.05 (0.5%: held), 0.05 at 9.5 (near the limit: drawn), 0 at -12 (past it: drawn), 0.002
    and 0.0005 without a limit (over and under 1e-3: drawn, held)."""
    t = np.linspace(0.0, 1.0, 50)[:, None]
    wave = np.sin(2 * np.pi * t)  # -1 .. 1 (its ends 0)
    before = np.hstack([0.1 * wave, 3 + 0.025 * wave, 9.5 + 0.025 * wave, np.full_like(t, -12)])
    before = np.hstack([before, 0.001 * wave, 7 + 0.00025 * wave])
    after = before[::2]  # the same torques on a coarser grid: inside before's range
    effort = np.array([10, 10, 10, 10, np.inf, 0.0])
    assert (TORQUE_SHARE, TORQUE_RANGE, TORQUE_NEAR) == (0.01, 1e-3, 0.9)
    drawn = torque_drawn(before, after, effort)
    assert drawn.tolist() == [True, False, True, True, True, False]
    # the retimed cycle counts too: a held joint whose retimed torque moves is drawn
    moved = after.copy()
    moved[5, 1] += 0.2
    assert torque_drawn(before, moved, effort).tolist()[1] is True
    # no limit: inf, NaN, 0 or below alike (no dashed lines at +-0)
    limits = torque_limits(np.array([10.0, np.inf, np.nan, 0.0, -5.0]))
    assert limits.tolist() == [10.0, np.inf, np.inf, np.inf, np.inf]


@pytest.mark.parametrize(("n", "columns"), [(1, 1), (5, 5), (8, 8), (9, 5), (26, 7), (48, 8)])
def test_the_panels_go_in_rows_of_at_most_eight_as_even_as_they_go(n, columns):
    assert torque_columns(n) == columns


@pytest.fixture(scope="module")
def result():
    cell = read_cell(EXAMPLE / "cell.toml")
    traj = read_trajectory(EXAMPLE / "traj.csv")
    return retime(traj, cell, robot=ROOT / "robots" / "feeder5.urdf", tune=False)


def _held(result, joint: int, value: float, wiggle: float):
    """``result`` with ``joint``'s torque made ``value`` + ``wiggle`` * a sine [N m or N],
    before and after."""
    dyn = result.dynamics
    profiles = []
    for profile in (dyn.before, dyn.after):
        torque = profile.torque.copy()
        phase = 2 * np.pi * profile.times / profile.period
        torque[:, joint] = value + wiggle * np.sin(phase)
        profiles.append(replace(profile, torque=torque))
    return replace(result, dynamics=replace(dyn, before=profiles[0], after=profiles[1]))


def test_a_held_joint_is_named_with_its_value_and_the_moving_ones_drawn(result):
    """The example's five joints all move (each over 1% of its limit); D4 (limit 8000 N) made
    325 N with a wiggle of 16 N (0.4% of its limit, a range of 32 N) is named in the title as
    325 N, not drawn: four panels in one row, each holding its joint's own torques, the time
    ticks under every one."""
    dyn = result.dynamics
    effort = np.array([dyn.effort[n] for n in dyn.names])
    assert torque_drawn(dyn.before.torque, dyn.after.torque, effort).all()
    assert dyn.names[2] == "D4" and dyn.effort["D4"] == 8000.0 and dyn.units[2] == "N"
    spec = torque_spec(_held(result, 2, 325.0, 16.0))
    assert spec.labels == ["D1 [N]", "R2 [N m]", "R5 [N m]", "R6 [N m]"]
    assert spec.width == pytest.approx(3.6 * 4 + 1)
    title = spec.title.replace("\n", " ")
    assert "D4 = 325 N" in title and title.count(" = ") == 1 + 2  # D4, and P_M, P_S
    fig = figure(spec)
    assert [ax.get_title() for ax in fig.axes] == spec.labels
    for ax, k in zip(fig.axes, (0, 1, 3, 4), strict=True):
        red, blue, *_ = ax.get_lines()
        assert np.array_equal(red.get_ydata(), dyn.before.torque[:, k])
        assert np.array_equal(blue.get_ydata(), dyn.after.torque[:, k])
        assert np.array_equal(ax.get_xticks(), time_ticks(spec.t_end))


def test_a_held_joint_near_its_limit_is_drawn(result):
    """The third joint held at 95% of its limit (its wiggle 0.1%): drawn, not named."""
    dyn = result.dynamics
    limit = dyn.effort[dyn.names[2]]
    spec = torque_spec(_held(result, 2, 0.95 * limit, 0.001 * limit))
    assert len(spec.labels) == 5 and "not drawn" not in spec.title


def test_nine_panels_go_in_two_rows_time_ticks_under_each_columns_lowest(result):
    """The example's five joints repeated to nine (cut at 9): two rows of five, the last with
    four; the first row's fifth panel has none below it and carries the time ticks."""
    dyn = result.dynamics
    names = tuple(f"{n}.{k}" for k in range(2) for n in dyn.names)[:9]
    cols = [k % 5 for k in range(9)]
    profiles = [
        replace(p, torque=p.torque[:, cols], power=p.power[:, cols])
        for p in (dyn.before, dyn.after)
    ]
    wide = replace(
        dyn,
        names=names,
        before=profiles[0],
        after=profiles[1],
        effort={n: dyn.effort[n.rpartition(".")[0]] for n in names},
        units=tuple(dyn.units[c] for c in cols),
    )
    spec = torque_spec(replace(result, dynamics=wide))
    fig = figure(spec)
    assert len(fig.axes) == 9 and spec.width == pytest.approx(3.6 * 5 + 1)
    ticked = [len(ax.get_xticks()) > 0 for ax in fig.axes]
    assert ticked == [False, False, False, False, True, True, True, True, True]
    assert [ax.get_ylabel() for ax in fig.axes] == ["torque", *[""] * 4, "torque", *[""] * 3]
    rows = sorted({round(ax.get_position().y0, 6) for ax in fig.axes})
    assert len(rows) == 2


def test_no_torque_moves_no_torque_figure(result):
    held = result
    for k in range(len(result.dynamics.names)):
        held = _held(held, k, 1.0 + k, 0.0)
    assert torque_spec(held) is None
    assert "torques.png" not in [s.name for s in figure_specs(held)]


def test_a_joint_without_a_limit_is_drawn_without_dashed_lines(result):
    """R6's effort made 0 (no limit, as an URDF's effort="0" reads): its torque moves by far
    more than 1e-3 N m, so it is drawn, its panel the two curves alone."""
    dyn = result.dynamics
    spec = torque_spec(replace(result, dynamics=replace(dyn, effort={**dyn.effort, "R6": 0.0})))
    assert spec.labels[-1] == "R6 [N m]" and spec.limits[-1] is None
    assert spec.limits[:-1] == [dyn.effort[n] for n in dyn.names[:-1]]
    assert [len(ax.get_lines()) for ax in figure(spec).axes] == [4, 4, 4, 4, 2]


def test_a_partial_row_makes_only_its_panels_where_a_full_grid_places_them():
    """Five panels in rows of three: five Axes made (none made and removed), each where
    ``Figure.subplots`` with ``subplots_adjust`` puts the same cell."""
    box = {"left": 0.1, "right": 0.95, "bottom": 0.08, "top": 0.9}
    fig = _figure(9.0, 6.0)
    axes = _panels(fig, 2, 3, 4.0, count=5, **box)
    assert len(fig.axes) == 5 and axes[1, 2] is None
    full = Figure(figsize=(9.0, 6.0))
    grid = full.subplots(2, 3, squeeze=False)
    full.subplots_adjust(wspace=GAP_X, hspace=GAP_Y, **box)
    for k in range(5):
        made, expected = axes.flat[k].get_position(), grid.flat[k].get_position()
        np.testing.assert_allclose(made.bounds, expected.bounds, rtol=0, atol=1e-12)
    assert axes[0, 0].get_position().x0 == pytest.approx(0.1)
    assert axes[1, 1].get_position().y0 == pytest.approx(0.08)
