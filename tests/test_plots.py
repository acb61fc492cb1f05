"""The figures: the panel grid's mapping and labels, the PNG writer, and the shipped example's
four figures (what each panel shows, against the retime's own splines)."""

import io
import zlib

import numpy as np
import pytest
from helpers import ROOT
from PIL import Image

from kinetime.cell import read_cell
from kinetime.method.trajectory import read_trajectory
from kinetime.panels import GAP_X, GAP_Y, PAD, PanelGrid, value_range
from kinetime.plots import ORIGINAL, RETIMED, _figure, _motion_figure, png_bytes, write_plots
from kinetime.run.pipeline import retime

EXAMPLE = ROOT / "examples" / "feeder5"


@pytest.fixture(scope="module")
def result():
    cell = read_cell(EXAMPLE / "cell.toml")
    return retime(
        read_trajectory(EXAMPLE / "traj.csv"), cell, robot=ROOT / "robots" / "feeder5.urdf"
    )


def test_a_panel_maps_its_range_inside_its_frame_and_columns_share_the_time():
    fig = _figure(4, 3)
    grid = PanelGrid(fig.add_axes((0.1, 0.1, 0.8, 0.8)), [[(-2.0, 6.0), (0.0, 1.0)]] * 3, 5.0)
    assert grid.bottom(2) == 0.0 and grid.bottom(0) == pytest.approx(2 * (1 + GAP_Y))
    assert grid.y(1, 0, [-2.0, 2.0, 6.0]) == pytest.approx(
        [1 + GAP_Y + PAD, 1 + GAP_Y + 0.5, 2 + GAP_Y - PAD]
    )
    assert grid.x(1, 0.0) == pytest.approx(5.0 * (1 + GAP_X)) and grid.x(0, 2.5) == 2.5
    ticks = grid.value_ticks(0, 0)
    # of -3, 0, 3, 6: -3 is below the frame (which shows -2 - 8 * 0.07 / 0.86 = -2.65)
    assert [label for _, label in ticks] == ["0", "3", "6"]
    assert ticks[1][0] == pytest.approx(grid.y(0, 0, 3.0))
    assert grid.time_ticks()[-1] <= 5.0 and grid.time_ticks()[0] == 0.0
    assert value_range(np.array([3.0, 3.0, np.nan])) == (2.0, 4.0)  # a constant: +-1


def test_png_bytes_decode_to_the_same_pixels():
    rgb = np.random.default_rng(0).integers(0, 256, size=(7, 11, 3), dtype=np.uint8)
    data = png_bytes(rgb)
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    decoded = np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))
    assert np.array_equal(decoded, rgb)
    assert zlib.decompress(data[data.index(b"IDAT") + 4 : -16])[0] == 0  # row filter: none


def test_each_panel_shows_its_curves_over_its_whole_height(result):
    """Every panel's two curves (original, retimed) span exactly its padded height, and the
    retimed curve is the retimed spline: a panel's points map back to the spline's values."""
    names = list(result.roles.solved)
    fig = _motion_figure(result, result.joints, names, result.units, "joints")
    (ax,) = fig.axes
    red, blue = ax.lines
    assert red.get_color() == ORIGINAL and blue.get_color() == RETIMED
    n_panels = 4 * len(names)
    for line in (red, blue):
        y = np.asarray(line.get_ydata())
        assert np.isnan(y).sum() == n_panels  # one break after each panel's part
    ys = [
        np.split(np.asarray(ln.get_ydata()), np.flatnonzero(np.isnan(ln.get_ydata())))
        for ln in (red, blue)
    ]
    for k in range(n_panels):
        both = np.concatenate([ys[0][k], ys[1][k]])
        both = both[np.isfinite(both)]
        row = k // len(names)
        bottom = (3 - row) * (1 + GAP_Y)
        assert both.min() == pytest.approx(bottom + PAD, abs=1e-12)
        assert both.max() == pytest.approx(bottom + 1 - PAD, abs=1e-12)
    # row 0 (displacement), column 0: the retimed curve against the joint spline
    x = np.asarray(blue.get_xdata())[:900]
    q = result.joints.after(x, 0)[:, result.joints.names.index(names[0])]
    lo, hi = q.min(), q.max()
    first = ys[1][0][np.isfinite(ys[1][0])]
    red_q = result.joints.before(np.asarray(red.get_xdata())[:900], 0)
    lo = min(lo, red_q[:, result.joints.names.index(names[0])].min())
    hi = max(hi, red_q[:, result.joints.names.index(names[0])].max())
    expected = 3 * (1 + GAP_Y) + PAD + (1 - 2 * PAD) * (q - lo) / (hi - lo)
    assert np.abs(first - expected).max() < 1e-12


def test_the_example_writes_four_figures(result, tmp_path):
    files = write_plots(result, tmp_path / "plots")
    assert sorted(f.name for f in files) == [
        "interference.png",
        "joints.png",
        "redundant.png",
        "task.png",
    ]
    with Image.open(tmp_path / "plots" / "task.png") as im:
        pixels = np.asarray(im.convert("RGB")).reshape(-1, 3)
        assert im.size == (int(round((3.6 * 3 + 1) * 90)), 810)
    colours = {tuple(int(ORIGINAL[i : i + 2], 16) for i in (1, 3, 5))}
    colours.add(tuple(int(RETIMED[i : i + 2], 16) for i in (1, 3, 5)))
    for c in colours:  # both curves are drawn, in their colours
        assert np.sum(np.all(pixels == c, axis=1)) > 500
    assert np.sum(np.all(pixels == (230, 230, 230), axis=1)) > 50_000  # the die areas ("0.9")
