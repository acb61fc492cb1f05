"""The figures of the shipped example: each a grid of matplotlib Axes (what each panel shows,
against the retime's own splines; the die areas shaded where the timing puts them), and the
PNG files they are saved as."""

import matplotlib.image
import numpy as np
import pytest
from helpers import P_S_PAPER, ROOT, WINDOWS_PAPER, smooth_cycle
from matplotlib.collections import LineCollection, PolyCollection

from kinetime.cell import read_cell
from kinetime.cell.model import Cell
from kinetime.figure_specs import still_columns
from kinetime.method.trajectory import Trajectory, read_trajectory
from kinetime.plots import (
    DPI,
    ORIGINAL,
    PAD,
    RETIMED,
    ROWS,
    VALUE_TICKS,
    MotionSpec,
    figure,
    figure_specs,
    render,
    time_ticks,
    write_plots,
)
from kinetime.run.pipeline import retime

EXAMPLE = ROOT / "examples" / "feeder5"


@pytest.fixture(scope="module")
def result():
    cell = read_cell(EXAMPLE / "cell.toml")
    return retime(
        read_trajectory(EXAMPLE / "traj.csv"), cell, robot=ROOT / "robots" / "feeder5.urdf"
    )


@pytest.fixture(scope="module")
def specs(result):
    return {spec.name: spec for spec in figure_specs(result)}


def test_a_panel_shows_its_curves_range_padded_and_ticks_from_that_range():
    """One channel whose displacement runs -2 .. 6 (both curves): the panel shows
    -2 - 8 * 0.07 / 0.86 = -2.651 .. 6.651; of MaxNLocator(3)'s ticks for -2 .. 6 (-3, 0, 3,
    6) those in view; time ticks 0 .. 5 in steps of 1 (at most 5 bins)."""
    t = np.linspace(0.0, 5.0, 11)
    ramp = np.linspace(-2.0, 6.0, 11)[:, None]
    rows = [ramp, 0.5 * ramp, np.ones_like(ramp), np.zeros_like(ramp)]
    spec = MotionSpec(
        name="x.png",
        title="x",
        width=4.6,
        labels=["x [m]"],
        units=["m"],
        t_orig=t,
        t_new=t,
        before=rows,
        after=rows,
        shaded=[(1.0, 2.0), (6.0, 7.0)],
        t_end=5.0,
    )
    fig = figure(spec)
    top, bottom = fig.axes[0], fig.axes[-1]
    assert top.get_ylim() == pytest.approx((-2 - 8 * PAD / (1 - 2 * PAD), 6 + 8 * PAD / 0.86))
    assert list(top.get_yticks()) == [0.0, 3.0, 6.0]
    assert list(bottom.get_xticks()) == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    assert [len(ax.get_xticks()) for ax in fig.axes[:-1]] == [0, 0, 0]  # under the bottom only
    for ax in fig.axes:  # every panel's time grid: one collection of lines at those ticks
        (grid,) = [c for c in ax.collections if isinstance(c, LineCollection)]
        assert [seg[:, 0].tolist() for seg in grid.get_segments()] == [[t, t] for t in range(6)]
        assert grid.get_transform() == ax.get_xaxis_transform()
    assert [ax.get_ylabel() for ax in fig.axes] == [row for row, _, _ in ROWS]
    assert [ax.texts[0].get_text() for ax in fig.axes] == ["m", "m/s", "m/s²", "m/s³"]
    lo, hi = fig.axes[2].get_ylim()  # a constant 1: matplotlib's own range around it
    assert lo < 1.0 < hi


def test_a_motion_figure_is_a_grid_of_axes_over_one_time_range(result, specs):
    """joints.png: a row per derivative, a column per solved joint; every panel over the same
    time range (its ticks under the bottom row), its two curves filling its height but for PAD
    above and below, its value ticks inside the view; the labels on the outer panels."""
    names = list(result.roles.solved)
    spec = specs["joints.png"]
    fig = figure(spec)
    assert len(fig.axes) == len(ROWS) * len(names) == 12
    grid = np.array(fig.axes).reshape(len(ROWS), len(names))
    t = result.timing
    first_enter = t.die_areas[0].enter
    t_end = max(t.robot_period + first_enter * t.dt, t.line_period + t.time_of(first_enter))
    for r, (row, _, suffix) in enumerate(ROWS):
        assert grid[r, 0].get_ylabel() == row
        for c, ax in enumerate(grid[r]):
            assert ax.get_xlim() == pytest.approx((0.0, t_end), abs=1e-12)
            bottom = r == len(ROWS) - 1
            assert np.array_equal(ax.get_xticks(), time_ticks(t_end) if bottom else [])
            red, blue = ax.get_lines()
            assert (red.get_color(), blue.get_color()) == (ORIGINAL, RETIMED)
            both = np.concatenate([red.get_ydata(), blue.get_ydata()])
            lo, hi = ax.get_ylim()
            assert (both.min() - lo) / (hi - lo) == pytest.approx(PAD, abs=1e-9)
            assert (hi - both.max()) / (hi - lo) == pytest.approx(PAD, abs=1e-9)
            ticks = ax.get_yticks()
            assert 2 <= len(ticks) <= VALUE_TICKS + 1 and lo <= ticks.min() < ticks.max() <= hi
            corner = [text.get_text() for text in ax.texts]
            assert corner == [f"{spec.units[c]}{suffix}"]
            assert ax.get_xlabel() == ("t [s]" if r == len(ROWS) - 1 else "")
    assert [ax.get_title() for ax in grid[0]] == [f"{n} [{result.units[n]}]" for n in names]
    assert fig.get_size_inches() == pytest.approx((3.6 * 3 + 1, 9))
    legend = grid[0, 0].get_legend()
    assert [text.get_text() for text in legend.get_texts()] == ["original", "retimed"]
    assert "P_S = " + f"{t.line_period:.4f} s" in fig.get_suptitle()


def test_each_curve_is_the_retimes_spline(result, specs):
    """The velocity panel of the second joint: the red curve is the original joint spline's
    first derivative on the original's times, the blue the retimed one's on the retimed."""
    names = list(result.roles.solved)
    fig = figure(specs["joints.png"])
    ax = fig.axes[1 * len(names) + 1]  # row 1 (velocity), column 1
    red, blue = ax.get_lines()
    k = result.joints.names.index(names[1])
    t_orig, t_new = red.get_xdata(), blue.get_xdata()
    assert t_orig[0] == 0.0 and t_new[0] == 0.0 and len(t_new) == 900
    t = result.timing  # one cycle and on to the first die-area entry
    assert t_new[-1] == pytest.approx(t.line_period + t.time_of(t.die_areas[0].enter))
    assert t_orig[-1] == pytest.approx(t.robot_period + t.die_areas[0].enter * t.dt)
    assert np.array_equal(red.get_ydata(), result.joints.before(t_orig, 1)[:, k])
    assert np.array_equal(blue.get_ydata(), result.joints.after(t_new, 1)[:, k])


def test_the_die_areas_are_shaded_where_the_retimed_cycle_has_them(result, specs):
    """Every motion panel shades each retimed die area, and again one line period later, over
    its whole height; nothing else is shaded."""
    t = result.timing
    spans = []
    for w in t.die_areas:
        start, end = t.time_of(w.enter), t.time_of(w.unwrapped_exit(t.n_samples))
        spans += [(start, end), (start + t.line_period, end + t.line_period)]
    assert len(spans) == 2 * len(t.die_areas) == 4
    fig = figure(specs["task.png"])
    for ax in fig.axes:
        (shade,) = [c for c in ax.collections if isinstance(c, PolyCollection)]
        assert shade.get_transform() == ax.get_xaxis_transform()  # x in time, y the height
        boxes = [p.vertices for p in shade.get_paths()]
        got = sorted((box[:, 0].min(), box[:, 0].max()) for box in boxes)
        assert np.allclose(got, sorted(spans), rtol=0, atol=1e-12)
        assert all(box[:, 1].min() == 0.0 and box[:, 1].max() == 1.0 for box in boxes)


def test_the_interference_diagram_has_a_panel_a_die(result, specs):
    inter = result.collision.interference
    fig = figure(specs["interference.png"])
    assert len(fig.axes) == len(inter) == 2
    for ax, (name, d) in zip(fig.axes, inter.items(), strict=True):
        assert ax.get_ylabel() == "z [m]"
        assert ax.get_xlim() == pytest.approx(
            (0.0, max(float(x["time"][-1]) for x in inter.values()))
        )
        under, top = ax.get_lines()
        assert np.array_equal(under.get_ydata(), d["underside"])
        assert np.array_equal(top.get_ydata(), d["robot_top"], equal_nan=True)  # NaN: none under
        gap = np.nanmin(d["underside"] - d["robot_top"])
        texts = [text.get_text() for text in ax.texts]
        assert texts == [f"vertical gap {gap:.3f} m", name]
    assert [t.get_text() for t in fig.texts] == [fig.get_suptitle()]
    assert fig.axes[-1].get_xlabel() == "t [s] (the retimed cycle's time)"
    assert fig.axes[0].get_xlabel() == ""


def test_the_torque_figure_has_a_panel_a_joint_with_its_limits(result, specs):
    dyn = result.dynamics
    fig = figure(specs["torques.png"])
    assert len(fig.axes) == len(dyn.names) == 5
    for c, ax in enumerate(fig.axes):
        before, after, *limits = ax.get_lines()
        assert np.array_equal(before.get_ydata(), dyn.before.torque[:, c])
        assert np.array_equal(after.get_xdata(), dyn.after.times)
        assert np.array_equal(after.get_ydata(), dyn.after.torque[:, c])
        effort = dyn.effort[dyn.names[c]]
        assert [line.get_ydata()[0] for line in limits] == [effort, -effort]
        assert ax.get_title() == f"{dyn.names[c]} [{dyn.units[c]}]"


def test_the_example_writes_five_readable_pngs(result, specs, tmp_path):
    files = write_plots(result, tmp_path / "plots")
    assert [f.name for f in files] == [
        "task.png",
        "redundant.png",
        "joints.png",
        "torques.png",
        "interference.png",
    ]
    for f in files:  # the same content as each figure's render, byte for byte
        assert f.read_bytes() == render(specs[f.name])
    image = matplotlib.image.imread(tmp_path / "plots" / "task.png")
    assert image.shape == (9 * DPI, round((3.6 * 3 + 1) * DPI), 4)  # 810 x 1062, RGBA
    pixels = np.round(image[:, :, :3] * 255).astype(int).reshape(-1, 3)
    for colour in (ORIGINAL, RETIMED):  # both curves are drawn, in their colours
        rgb = [int(colour[i : i + 2], 16) for i in (1, 3, 5)]
        assert np.sum(np.all(pixels == rgb, axis=1)) > 500
    assert np.sum(np.all(pixels == 230, axis=1)) > 50_000  # the die areas ("0.9")
    # in the pixels: the second panel's column of pixels half way through the first die area
    # is grey over most of its height (but for curves and grid lines), half way between the
    # first two die areas over none (the first panel holds the legend)
    fig = figure(specs["task.png"])
    ax, (a, b), (c, _) = fig.axes[1], *specs["task.png"].shaded[::2][:2]
    fig.canvas.draw()  # the Axes placed as saved
    grey = (np.asarray(image[:, :, :3]) * 255).round().astype(int) == 230
    for t, share in ((0.5 * (a + b), 0.8), (0.5 * (b + c), 0.0)):
        x0, y0 = ax.transData.transform((t, ax.get_ylim()[0]))
        _, y1 = ax.transData.transform((t, ax.get_ylim()[1]))
        rows = slice(image.shape[0] - int(y1) + 2, image.shape[0] - int(y0) - 2)
        column = grey[rows, int(x0)].all(axis=1)
        assert column.mean() >= share if share else column.mean() == 0.0
    image = matplotlib.image.imread(tmp_path / "plots" / "interference.png")
    assert image.shape == (round(3.2 * 2 * DPI), 10 * DPI, 4)


def test_figures_drawn_on_two_processes_are_the_same_bytes_in_the_same_order(
    result, specs, tmp_path, monkeypatch
):
    """``processes=2``: some figures drawn in a forked worker, the same PNG content as each
    figure's render in this process, in the figures' order. Shared out by their panels (its
    Axes, and one for the figure), largest first to the group with fewer: by hand, task 13
    (3 channels x 4 rows + 1), joints 13, redundant 9 (2 x 4 + 1), torques 6 (5 joints + 1),
    interference 3 (2 dies + 1): task | joints, redundant to the first (a tie), torques and
    interference to the second, 22 panels each."""
    from kinetime.plots import _axes_of, _shared_out, draw_plots

    two = draw_plots(result, processes=2)
    assert list(two) == list(specs)
    assert all(two[name] == render(spec) for name, spec in specs.items())
    assert len(_drawing_pids(result, tmp_path, monkeypatch)) == 2  # this process and one more
    panels = {name: _axes_of(spec) for name, spec in specs.items()}
    assert panels == {
        "task.png": 13, "redundant.png": 9, "joints.png": 13, "torques.png": 6,
        "interference.png": 3,
    }  # fmt: skip
    here, there = _shared_out(list(specs.values()))
    assert [s.name for s in here] == ["task.png", "redundant.png"]
    assert [s.name for s in there] == ["joints.png", "torques.png", "interference.png"]


#: What :func:`_recorded` reads: the test's process, the file of pids, whether a worker dies.
_RECORD: dict = {}


def _recorded(specs):
    """``kinetime.plots.rendered`` that logs the process drawing (a module's function: the
    forked worker is handed it by name)."""
    import os

    from kinetime.plots import render

    if _RECORD["die"] and os.getpid() != _RECORD["parent"]:
        os._exit(1)
    with open(_RECORD["log"], "a") as f:
        f.write(f"{os.getpid()}\n")
    return {spec.name: render(spec) for spec in specs}


def _drawing_pids(result, tmp_path, monkeypatch, die: bool = False) -> set[str]:
    """The processes that drew ``draw_plots(result, 2)``'s figures (with ``die``, a worker
    that dies as it starts drawing)."""
    import os

    from kinetime import plots

    log = tmp_path / f"pids-{die}"
    monkeypatch.setitem(_RECORD, "parent", os.getpid())
    monkeypatch.setitem(_RECORD, "log", log)
    monkeypatch.setitem(_RECORD, "die", die)
    monkeypatch.setattr(plots, "rendered", _recorded)
    drawn = plots.draw_plots(result, processes=2)
    assert drawn == {s.name: render(s) for s in figure_specs(result)}
    return set(log.read_text().split())


def test_a_figure_worker_that_dies_or_cannot_start_leaves_its_figures_to_this_process(
    result, tmp_path, monkeypatch
):
    """The worker killed (here it exits as it starts), or no process to be had: every figure
    drawn all the same, here, byte for byte."""
    from kinetime import plots

    assert len(_drawing_pids(result, tmp_path, monkeypatch, die=True)) == 1

    class NoFork:
        def __init__(self, *args, **kwargs):
            raise OSError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(plots, "ProcessPoolExecutor", NoFork)
    drawn = plots.draw_plots(result, processes=2)
    assert drawn == {s.name: render(s) for s in figure_specs(result)}


def test_a_still_channel_is_named_in_the_title_not_drawn_and_a_still_group_not_at_all():
    """Robot-free, three channels, the middle one held at 0.25: channels.png draws c0 and c2
    (8 panels, 3.6 in a column), its title names c1 = 0.25; the other two channels moving as
    the cycle's do. With every channel still there is no motion figure."""
    traj = smooth_cycle(channels=3)
    values = traj.values.copy()
    values[:, 1] = 0.25
    cell = Cell(line_period=P_S_PAPER, die_areas=tuple(WINDOWS_PAPER))
    res = retime(Trajectory(traj.dt, traj.names, values), cell)
    assert still_columns(res) == {"c1"}
    (spec,) = figure_specs(res)
    assert spec.labels == ["c0", "c2"] and spec.width == pytest.approx(3.6 * 2 + 1)
    assert "still (not drawn): c1 = 0.25" in spec.title.replace("\n", " ")
    assert len(figure(spec).axes) == 8
    assert np.array_equal(spec.before[0], res.channels.before(spec.t_orig, 0)[:, [0, 2]])
    flat = Trajectory(traj.dt, traj.names, np.full_like(values, 0.5))
    assert figure_specs(retime(flat, cell)) == []


def test_a_group_all_still_gets_no_figure_but_a_line_in_the_last_ones_title(result):
    """The example with its redundant joints and its first solved joint taken as still (standard
    III's verdict replaced): no redundant.png; joints.png draws the other two solved joints,
    names the first with its value, and carries a line naming the redundant ones."""
    from dataclasses import replace

    from kinetime.method.standards import StandardResult

    roles = result.roles
    three = result.standards["III"]
    per = {n: dict(c) for n, c in three.figures["channels"].items()}
    for name in (*roles.redundant, roles.solved[0]):
        per[name].update(still=True, **{"pass": True})
    standards = {
        **result.standards,
        "III": StandardResult(True, {**three.figures, "channels": per}),
    }
    specs = {s.name: s for s in figure_specs(replace(result, standards=standards))}
    assert list(specs) == ["task.png", "joints.png", "torques.png", "interference.png"]
    joints = specs["joints.png"]
    assert joints.labels == [f"{n} [{result.units[n]}]" for n in roles.solved[1:]]
    title = joints.title.replace("\n", " ")
    first = result.joints.before(np.zeros(1), 0)[0, result.joints.names.index(roles.solved[0])]
    unit = result.units[roles.solved[0]]
    assert f"still (not drawn): {roles.solved[0]} = {first:.4g} {unit}" in title
    assert "Redundant joints, all still (no figure): " + roles.redundant[0] in title
    assert "still" not in specs["task.png"].title
