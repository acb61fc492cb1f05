"""The figures of a retime, like the paper's Figs. 5-7, and the interference diagram.

Displacement, velocity, acceleration and jerk over time, the original in red and the retimed in
blue, over one cycle plus the return to the first die-area entry; die areas shaded. What each
figure shows (the channels that move; the still ones named in its title) is
:mod:`~kinetime.figure_specs`'s. Each figure is a grid of matplotlib Axes (a GridSpec's cells)
over one time range, on an Agg canvas (no pyplot state), saved with ``savefig``; PNG files
written atomically. matplotlib's Axes and ticks are most of the drawing time (an Axis makes a
Tick of five artists for each location; benchmarks/bench_figures.py), so: no layout engine (a
fixed grid, an Axes made only for a panel drawn), locators giving only the ticks in view, time
ticks under each column's lowest panel only and every panel's time grid lines as one
collection, titles and axis labels at fixed places (not measured from the tick labels at each
draw), one collection for a panel's shaded die areas, and zlib level 1 for the PNG files; an
Axes costs about the same whatever it draws, so a figure draws only what moves
(:mod:`~kinetime.figure_specs`).
"""

from __future__ import annotations

import io
import multiprocessing
import os
import signal
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib import rc_context, rcParams
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.figure import Figure
from matplotlib.ticker import FixedLocator, MaxNLocator, NullLocator, StrMethodFormatter
from matplotlib.transforms import ScaledTranslation

from .figure_specs import ROWS, MotionSpec, Spec, TorqueSpec, figure_specs, torque_columns
from .files import write_atomic
from .lifetime import end_with_parent

if TYPE_CHECKING:
    from .run.result import RetimeResult


def write_plots(result: RetimeResult, folder: Path) -> list[Path]:
    """Draw every figure into ``folder``; returns the files written."""
    return write_pngs(draw_plots(result), folder)


def write_pngs(files: dict[str, bytes], folder: Path) -> list[Path]:
    """Write drawn figures (name -> PNG content) into ``folder``, each atomically."""
    written = []
    for name, data in files.items():
        path = Path(folder) / name
        write_atomic(path, lambda tmp, data=data: Path(tmp).write_bytes(data))
        written.append(path)
    return written


def draw_plots(result: RetimeResult, processes: int = 1) -> dict[str, bytes]:
    """Every figure as PNG content, by file name ("task.png", "joints.png", ...). With
    ``processes`` 2, drawn in this process and in one forked worker at once, the figures
    shared out by their panels (an Axes costs about the same whatever it draws): the same
    figures, byte for byte, in the same order. Where the worker cannot start or dies, its
    figures are drawn here. A caller with threads of its own should keep ``processes`` 1 (a
    fork copies only the calling thread)."""
    specs = figure_specs(result)
    if processes < 2 or len(specs) < 2:
        return rendered(specs)
    drawn = _drawn_two_ways(*_shared_out(specs))
    return {spec.name: drawn[spec.name] for spec in specs}


def _drawn_two_ways(here: list[Spec], there: list[Spec]) -> dict[str, bytes]:
    """``here`` drawn in this process while one forked worker draws ``there`` (drawn here too
    where the worker cannot start or dies). Stopped (a signal, an error), this process does
    not wait for the worker, which ends with it (:func:`_figure_worker`)."""
    try:
        context = multiprocessing.get_context("fork")  # the worker starts with matplotlib
        pool = ProcessPoolExecutor(
            1, mp_context=context, initializer=_figure_worker, initargs=(os.getpid(),)
        )
        drawing = pool.submit(rendered, there)
    except (OSError, ValueError, BrokenProcessPool):  # no fork here, or none now
        return {**rendered(here), **rendered(there)}
    try:
        mine = rendered(here)
        try:
            theirs = drawing.result()
        except BrokenProcessPool:  # the worker died (killed, out of memory)
            theirs = rendered(there)
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()
    return {**mine, **theirs}


def _figure_worker(parent: int) -> None:
    """The figure worker's initializer: it ends with ``parent`` (:func:`end_with_parent`),
    leaves Ctrl-C to it (the terminal sends SIGINT to both) and takes SIGTERM and SIGHUP
    as a process does by default (not the command's handler: the parent writes the files)."""
    end_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for signum in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_DFL)


def _shared_out(specs: Sequence[Spec]) -> tuple[list[Spec], list[Spec]]:
    """The figures in two groups of about as many panels each, largest first to the smaller
    group (the first group has the largest figure)."""
    groups: tuple[list[Spec], list[Spec]] = ([], [])
    load = [0, 0]
    for spec in sorted(specs, key=_axes_of, reverse=True):
        k = int(load[1] < load[0])
        groups[k].append(spec)
        load[k] += _axes_of(spec)
    return groups


def _axes_of(spec: Spec) -> int:
    """A figure's panels (its Axes), and one for the figure itself."""
    if isinstance(spec, MotionSpec):
        return 1 + len(spec.before) * len(spec.labels)
    if isinstance(spec, TorqueSpec):
        return 1 + len(spec.labels)
    return 1 + len(spec.dies)


def rendered(specs: Sequence[Spec]) -> dict[str, bytes]:
    """The figures of ``specs`` drawn: file name -> PNG content, in their order."""
    return {spec.name: render(spec) for spec in specs}


def render(spec: Spec) -> bytes:
    """One figure as PNG content (``savefig`` into memory)."""
    with rc_context(STYLE):
        buffer = io.BytesIO()
        figure(spec).savefig(
            buffer, format="png", dpi=DPI, pil_kwargs={"compress_level": COMPRESSION}
        )
    return buffer.getvalue()


def figure(spec: Spec):
    """One figure (a matplotlib Figure) in the figures' :data:`STYLE`."""
    with rc_context(STYLE):
        if isinstance(spec, MotionSpec):
            return _draw_motion(spec)
        if isinstance(spec, TorqueSpec):
            return _torque_figure(spec)
        return _interference_figure(spec.dies)


#: Colours of the original and the retimed curves, and of the shaded die areas.
ORIGINAL, RETIMED, SHADE = "#d62728", "#1f77b4", "0.9"
DPI = 90
#: zlib level of the PNG files (1 of 9: fast, the files about 10% larger than at 6).
COMPRESSION = 1
#: Left of the panels, for their value ticks and the row names [in].
MARGIN_LEFT = 0.9
#: Between rows, in panel heights; between columns, in panel widths.
GAP_Y, GAP_X = 0.16, 0.3
#: The time label's top under a panel, the row label's bottom (its right) left of it [pt].
LABEL_BELOW, LABEL_LEFT = 15, 33
#: A row of the torque figure, and its title's top below the figure's [in].
TORQUE_ROW, TORQUE_TITLE_TOP = 2.6, 0.07
#: Inside a panel, above and below its curves, in panel heights.
PAD = 0.07
#: Ticks per panel, at most (value, time).
VALUE_TICKS, TIME_TICKS = 3, 5
#: The figures' rcParams: small tick labels, light grid lines, curves filling a panel's height
#: but for :data:`PAD`.
STYLE = {
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "axes.grid": True,
    "grid.color": "0.5",
    "grid.alpha": 0.3,
    "grid.linewidth": 0.8,
    "axes.xmargin": 0.0,
    "axes.ymargin": PAD / (1 - 2 * PAD),
    "lines.linewidth": 1.0,
    "axes.titley": 1.0,  # a fixed title place: no tick-label bounding boxes measured for it
}


def _figure(width: float, height: float):
    """A matplotlib Figure on its own Agg canvas (no pyplot state, no layout engine) [inches]."""
    fig = Figure(figsize=(width, height), dpi=DPI, layout="none")
    FigureCanvasAgg(fig)
    return fig


def _panels(fig, rows: int, cols: int, t_end: float, count: int | None = None, **box):
    """A grid of Axes (rows, cols) over the time range [0, ``t_end``] [s], placed by ``box``
    (the grid's left, right, bottom, top), the first ``count`` of them (row by row; default
    all: the other cells None, no Axes made); each with at most :data:`VALUE_TICKS` value
    ticks, the time ticks (at most :data:`TIME_TICKS` bins) under each column's lowest panel
    only and every panel's vertical grid lines at them as one collection (an Axis makes a Tick,
    five artists, for each location: the panels above need none)."""
    grid = fig.add_gridspec(rows, cols, wspace=GAP_X, hspace=GAP_Y, **box)
    count = rows * cols if count is None else count
    axes = np.full((rows, cols), None, dtype=object)
    for k in range(count):  # only the panels drawn: an Axes costs as much made as drawn
        axes.flat[k] = fig.add_subplot(grid[divmod(k, cols)])
    times = time_ticks(t_end)
    below, left = _shifted(fig, 0, -LABEL_BELOW), _shifted(fig, -LABEL_LEFT, 0)
    for k, ax in enumerate(axes.flat[:count]):
        ax.set_xlim(0.0, t_end)
        ax.grid(False, axis="x")
        ax.add_collection(_verticals(ax, times), autolim=False)
        if k + cols < count:  # a panel below it
            ax.xaxis.set_major_locator(NullLocator())
        else:
            ax.xaxis.set_major_locator(FixedLocator(times))
            ax.xaxis.set_major_formatter(StrMethodFormatter("{x:.3g}"))
        ax.yaxis.set_major_locator(_InView(VALUE_TICKS, PAD))
        ax.yaxis.set_major_formatter(StrMethodFormatter("{x:.3g}"))
        # fixed label places: none measured from the tick labels' boxes at each draw
        ax.xaxis.set_label_coords(0.5, 0.0, ax.transAxes + below)
        ax.yaxis.set_label_coords(0.0, 0.5, ax.transAxes + left)
    return axes


def time_ticks(t_end: float) -> np.ndarray:
    """The time ticks [s] of a panel over [0, ``t_end``]: MaxNLocator's for at most
    :data:`TIME_TICKS` bins, those in the range."""
    ticks = MaxNLocator(TIME_TICKS).tick_values(0.0, t_end)
    slack = 1e-10 * t_end
    return ticks[(ticks >= -slack) & (ticks <= t_end + slack)]


def _verticals(ax, times: np.ndarray) -> LineCollection:
    """Grid lines at ``times`` [s] over ``ax``'s whole height, in the grid's style."""
    segments = [[(t, 0.0), (t, 1.0)] for t in times]
    return LineCollection(
        segments,
        colors=rcParams["grid.color"],
        alpha=rcParams["grid.alpha"],
        linewidths=rcParams["grid.linewidth"],
        zorder=1.5,  # the value grid's (axes.axisbelow 'line'): over the shading, under curves
        transform=ax.get_xaxis_transform(),
    )


def _shifted(fig, dx: float, dy: float):
    """A shift by (``dx``, ``dy``) [pt] on ``fig``."""
    return ScaledTranslation(dx / 72, dy / 72, fig.dpi_scale_trans)


class _InView(MaxNLocator):
    """A :class:`~matplotlib.ticker.MaxNLocator` for the view less ``pad`` (a share of it) at
    either end (the curves' own range), giving only the ticks inside the view: an Axis makes a
    Tick (five artists) for every location its locator gives, and MaxNLocator's run past it."""

    def __init__(self, nbins: int, pad: float = 0.0) -> None:
        super().__init__(nbins)
        self.pad = pad

    def __call__(self):
        lo, hi = sorted(self.axis.get_view_interval())
        inset, slack = self.pad * (hi - lo), 1e-10 * (hi - lo)
        ticks = self.tick_values(lo + inset, hi - inset)
        return ticks[(ticks >= lo - slack) & (ticks <= hi + slack)]


def _shade(ax, spans: list[tuple[float, float]]) -> None:
    """The time ``spans`` [s] shaded over ``ax``'s whole height (one collection)."""
    boxes = [[(a, 0.0), (b, 0.0), (b, 1.0), (a, 1.0)] for a, b in spans]
    shade = PolyCollection(
        boxes, facecolors=SHADE, edgecolors="none", zorder=0, transform=ax.get_xaxis_transform()
    )
    ax.add_collection(shade, autolim=False)


def _corner(ax, text: str) -> None:
    """``text`` (a unit, a name) in the top right of ``ax``."""
    if text:
        ax.annotate(
            text,
            (1.0, 1.0),
            xycoords="axes fraction",
            xytext=(-3, -3),
            textcoords="offset points",
            ha="right",
            va="top",
            color="0.4",
            fontsize=7,
            zorder=4,
        )


def _draw_motion(spec: MotionSpec):
    """A motion figure: a grid of Axes, rows displacement .. jerk, a column per channel."""
    fig = _figure(spec.width, 9)
    top = 0.94 - 0.03 * (spec.title.count("\n") + 1)  # below the title's lines
    left = MARGIN_LEFT / spec.width  # room for the value ticks and the row names [in]
    box = {"left": left, "right": 0.98, "bottom": 0.06, "top": top}
    axes = _panels(fig, len(ROWS), len(spec.labels), spec.t_end, **box)
    for r, (row, _, suffix) in enumerate(ROWS):
        for c, ax in enumerate(axes[r]):
            _shade(ax, spec.shaded)
            ax.plot(spec.t_orig, spec.before[r][:, c], color=ORIGINAL, label="original")
            ax.plot(spec.t_new, spec.after[r][:, c], color=RETIMED, label="retimed")
            _corner(ax, f"{spec.units[c]}{suffix}")
        axes[r, 0].set_ylabel(row, fontsize=10)
    for c, label in enumerate(spec.labels):
        axes[0, c].set_title(label, fontsize=9)
        axes[-1, c].set_xlabel("t [s]", fontsize=9)
    axes[0, 0].legend(loc="lower left", fontsize=7)
    fig.suptitle(spec.title, fontsize=10)
    return fig


def _interference_figure(items: list[tuple[str, dict]]):
    """Each upper die's underside and the highest robot point under it (one row a die)."""
    t_end = max(float(d["time"][-1]) for _, d in items)
    fig = _figure(10, 3.2 * len(items))
    axes = _panels(fig, len(items), 1, t_end, left=0.08, right=0.98, bottom=0.1, top=0.88)[:, 0]
    for ax, (name, d) in zip(axes, items, strict=True):
        ax.plot(d["time"], d["underside"], color="tab:gray", lw=1.5, label="upper die underside")
        ax.plot(
            d["time"],
            d["robot_top"],
            color="tab:blue",
            lw=1.2,
            label="highest robot point in the footprint",
        )
        gap = d["underside"] - d["robot_top"]
        if np.any(np.isfinite(gap)):
            k = int(np.nanargmin(gap))
            ax.annotate(
                f"vertical gap {gap[k]:.3f} m",
                (d["time"][k], d["robot_top"][k]),
                textcoords="offset points",
                xytext=(8, -14),
                fontsize=8,
            )
        ax.set_ylabel("z [m]", fontsize=10)
        _corner(ax, name)
    axes[-1].set_xlabel("t [s] (the retimed cycle's time)", fontsize=9)
    axes[-1].legend(loc="lower right", fontsize=8)
    fig.suptitle(
        "Interference diagram: each upper die against the retimed robot over one line period"
    )
    return fig


def _torque_figure(spec: TorqueSpec):
    """A panel per drawn joint, in rows of :func:`~kinetime.figure_specs.torque_columns`: its
    torque before and after, and its limit +-effort dashed."""
    n = len(spec.labels)
    cols = torque_columns(n)
    rows = -(-n // cols)
    lines = spec.title.count("\n") + 1
    title_in = TORQUE_TITLE_TOP + 0.17 * lines + 0.3  # above the panels: the title, theirs [in]
    height = title_in + TORQUE_ROW * rows + 0.4
    fig = _figure(spec.width, height)
    box = {"left": MARGIN_LEFT / spec.width, "right": 0.98}
    box.update(bottom=0.5 / height, top=1 - title_in / height)
    axes = _panels(fig, rows, cols, spec.t_end, count=n, **box).flat[:n]
    for c, ax in enumerate(axes):
        _shade(ax, spec.shaded)
        ax.plot(spec.t_orig, spec.before[:, c], color=ORIGINAL, label="original")
        ax.plot(spec.t_new, spec.after[:, c], color=RETIMED, label="retimed")
        if spec.limits[c] is not None:
            for sign in (1.0, -1.0):
                ax.axhline(sign * spec.limits[c], color="0.3", ls="--", lw=0.9)
        ax.set_title(spec.labels[c], fontsize=9)
        if c + cols >= n:  # the lowest in its column
            ax.set_xlabel("t [s]", fontsize=9)
    for ax in axes[::cols]:
        ax.set_ylabel("torque", fontsize=10)
    axes[0].legend(loc="lower left", fontsize=7)
    fig.suptitle(spec.title, fontsize=10, y=1 - TORQUE_TITLE_TOP / height)
    return fig
