"""The figures of a retime, like the paper's Figs. 5-7, and the interference diagram.

Displacement, velocity, acceleration and jerk over time, the original in red and the retimed in
blue, over one cycle plus the return to the first die-area entry; die areas shaded. One figure
for the task channels, one for the redundant joints, one for the other joints (robot-free runs:
one for every channel). Each figure is a grid of matplotlib Axes (``Figure.subplots``) sharing
the time axis, on an Agg canvas (no pyplot state), saved with ``savefig``; PNG files written
atomically. matplotlib's Axes and ticks are most of the drawing time (the shipped example's
four figures have 34 Axes; benchmarks/bench_figures.py), so: no layout engine (fixed
``subplots_adjust``), locators giving only the ticks in view, titles and axis labels at fixed
places (not measured from the tick labels at each draw), one collection for a panel's shaded
die areas, and zlib level 1 for the PNG files.
"""

from __future__ import annotations

import io
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator, StrMethodFormatter
from matplotlib.transforms import ScaledTranslation

from .files import write_atomic

if TYPE_CHECKING:
    from .run.result import RetimeResult

ROWS = (
    ("displacement", 0, ""),
    ("velocity", 1, "/s"),
    ("acceleration", 2, "/s²"),
    ("jerk", 3, "/s³"),
)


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


def draw_plots(result: RetimeResult) -> dict[str, bytes]:
    """Every figure as PNG content, by file name ("task.png", "joints.png", ...)."""
    return {spec.name: render(spec) for spec in figure_specs(result)}


@dataclass(frozen=True)
class MotionSpec:
    """What a motion figure shows, in plain arrays.

    Attributes:
        name: its file name.
        title: the title's text, wrapped.
        width: its width [in].
        labels: each column's label (name and unit); units: each column's unit.
        t_orig, t_new: the original's and the retimed curve's times [s], shape (m,).
        before, after: per row (displacement .. jerk), shape (m, n_columns).
        shaded: the retimed die areas (start, end) [s].
        t_end: every panel's time range [s].
    """

    name: str
    title: str
    width: float
    labels: list[str]
    units: list[str]
    t_orig: np.ndarray
    t_new: np.ndarray
    before: list[np.ndarray]
    after: list[np.ndarray]
    shaded: list[tuple[float, float]]
    t_end: float


@dataclass(frozen=True)
class InterferenceSpec:
    """The interference diagram's data: per upper die, "time", "underside", "robot_top"."""

    name: str
    dies: list[tuple[str, dict]]


def figure_specs(result: RetimeResult) -> list[MotionSpec | InterferenceSpec]:
    """What every figure of ``result`` shows, in plain arrays (nothing drawn yet)."""
    units = result.units
    roles = result.roles
    groups = []
    if roles is None:
        groups.append(("channels", list(result.channels.names), result.channels))
    else:
        groups.append(("task", list(roles.task.channels), result.channels))
        if roles.redundant:
            groups.append(("redundant", list(roles.redundant), result.channels))
        groups.append(("joints", list(roles.solved), result.joints))
    specs: list[MotionSpec | InterferenceSpec] = [
        _motion_spec(result, group, names, units, tag) for tag, names, group in groups
    ]
    inter = result.collision.interference if result.collision is not None else None
    if inter:
        specs.append(InterferenceSpec("interference.png", list(inter.items())))
    return specs


def render(spec: MotionSpec | InterferenceSpec) -> bytes:
    """One figure as PNG content (``savefig`` into memory)."""
    with rc_context(STYLE):
        buffer = io.BytesIO()
        figure(spec).savefig(
            buffer, format="png", dpi=DPI, pil_kwargs={"compress_level": COMPRESSION}
        )
    return buffer.getvalue()


def figure(spec: MotionSpec | InterferenceSpec):
    """One figure (a matplotlib Figure) in the figures' :data:`STYLE`."""
    with rc_context(STYLE):
        if isinstance(spec, MotionSpec):
            return _draw_motion(spec)
        return _interference_figure(spec.dies)


#: Colours of the original and the retimed curves, and of the shaded die areas.
ORIGINAL, RETIMED, SHADE = "#d62728", "#1f77b4", "0.9"
DPI = 90
#: zlib level of the PNG files (1 of 9: fast, the files about 10% larger than at 6).
COMPRESSION = 1
#: Left of the panels, for their value ticks and the row names [in]; title characters a
#: figure's inch holds (10 pt).
MARGIN_LEFT, TITLE_CHARS_PER_INCH = 0.9, 13
#: Between rows, in panel heights; between columns, in panel widths.
GAP_Y, GAP_X = 0.16, 0.3
#: The time label's top under a panel, the row label's bottom (its right) left of it [pt].
LABEL_BELOW, LABEL_LEFT = 15, 33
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


def _panels(fig, rows: int, cols: int, t_end: float, **box):
    """A grid of Axes (rows, cols) sharing the time axis [0, ``t_end``] [s], placed by ``box``
    (``subplots_adjust``'s left, right, bottom, top); each with at most :data:`VALUE_TICKS`
    value ticks, the time ticks under the bottom row."""
    axes = fig.subplots(rows, cols, sharex=True, squeeze=False)
    fig.subplots_adjust(wspace=GAP_X, hspace=GAP_Y, **box)
    axes[0, 0].set_xlim(0.0, t_end)
    axes[0, 0].xaxis.set_major_locator(_InView(TIME_TICKS))  # shared by every panel
    axes[0, 0].xaxis.set_major_formatter(StrMethodFormatter("{x:.3g}"))
    below, left = _shifted(fig, 0, -LABEL_BELOW), _shifted(fig, -LABEL_LEFT, 0)
    for ax in axes.flat:
        ax.yaxis.set_major_locator(_InView(VALUE_TICKS, PAD))
        ax.yaxis.set_major_formatter(StrMethodFormatter("{x:.3g}"))
        # fixed label places: none measured from the tick labels' boxes at each draw
        ax.xaxis.set_label_coords(0.5, 0.0, ax.transAxes + below)
        ax.yaxis.set_label_coords(0.0, 0.5, ax.transAxes + left)
    return axes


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


def _window_times(result: RetimeResult) -> tuple[list, list]:
    """Die areas as (start, end) times in the original and in the retimed cycle [s]."""
    t = result.timing
    orig, new = [], []
    for w in t.die_areas:
        exit_ = w.unwrapped_exit(t.n_samples)
        orig.append((w.enter * t.dt, exit_ * t.dt))
        new.append((t.time_of(w.enter), t.time_of(exit_)))
    return orig, new


def _motion_figure(result, group, names, units, tag):
    """The motion figure of ``names`` of ``group`` (a matplotlib Figure)."""
    return figure(_motion_spec(result, group, names, units, tag))


def _motion_spec(result, group, names, units, tag) -> MotionSpec:
    """Displacement .. jerk (rows) of each name (columns), original and retimed."""
    t = result.timing
    first_enter = t.die_areas[0].enter
    span_orig = t.robot_period + first_enter * t.dt
    span_new = t.line_period + float(np.append(t.times, t.line_period)[first_enter])
    t_orig = np.linspace(0, span_orig, 900)
    t_new = np.linspace(0, span_new, 900)
    cols = [group.names.index(n) for n in names]
    unit = [units.get(n, "") for n in names]
    width = 3.6 * len(names) + 1
    _, new_w = _window_times(result)
    return MotionSpec(
        name=f"{tag}.png",
        title=_wrapped(_motion_title(tag, t), width),
        width=width,
        labels=[f"{n} [{u}]" if u else n for n, u in zip(names, unit, strict=True)],
        units=unit,
        t_orig=t_orig,
        t_new=t_new,
        before=[group.before(t_orig, order)[:, cols] for _, order, _ in ROWS],
        after=[group.after(t_new, order)[:, cols] for _, order, _ in ROWS],
        shaded=[(a + s, b + s) for a, b in new_w for s in (0.0, t.line_period)],
        t_end=max(span_orig, span_new),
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


def _motion_title(tag: str, t) -> str:
    """A motion figure's title: what it shows, both periods [s]."""
    titles = {
        "task": "Task channels",
        "redundant": "Redundant joints",
        "joints": "Non-redundant joints (IK)",
        "channels": "Channels",
    }
    return (
        f"{titles.get(tag, tag)}: original (red, P_M = {t.robot_period:.4f} s) and retimed "
        f"(blue, P_S = {t.line_period:.4f} s)\none cycle and on to the first die-area entry; "
        "retimed die areas shaded"
    )


def _wrapped(text: str, width: float) -> str:
    """``text``'s lines wrapped to a figure ``width`` [in] wide (a one-column figure)."""
    chars = int(width * TITLE_CHARS_PER_INCH)
    return "\n".join(textwrap.fill(line, chars) for line in text.split("\n"))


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
