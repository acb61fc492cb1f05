"""The figures of a retime, like the paper's Figs. 5-7, and the interference diagram.

Displacement, velocity, acceleration and jerk over time, the original in red and the retimed in
blue, over one cycle plus the return to the first die-area entry; die areas shaded. One figure
for the task channels, one for the redundant joints, one for the other joints (robot-free runs:
one for every channel). Each figure is one Axes holding a :class:`~kinetime.panels.PanelGrid`
(no pyplot state); PNG files (RGB, zlib level 1, no row filters) written atomically.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .files import write_atomic

if TYPE_CHECKING:  # the figure worker draws without the retime's modules (scipy)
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
    """What a motion figure shows, in plain arrays (picklable: a worker process draws it).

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

    @property
    def panels(self) -> int:
        return len(ROWS) * len(self.labels)


@dataclass(frozen=True)
class InterferenceSpec:
    """The interference diagram's data: per upper die, "time", "underside", "robot_top"."""

    name: str
    dies: list[tuple[str, dict]]

    @property
    def panels(self) -> int:
        return len(self.dies)


def figure_specs(result: RetimeResult) -> list[MotionSpec | InterferenceSpec]:
    """What every figure of ``result`` shows (numpy only: no matplotlib here)."""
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
    """One figure as PNG content."""
    if isinstance(spec, MotionSpec):
        return _png(_draw_motion(spec))
    return _png(_interference_figure(spec.dies))


#: Colours of the original and the retimed curves, and of the shaded die areas.
ORIGINAL, RETIMED, SHADE = "#d62728", "#1f77b4", "0.9"
#: zlib level of the PNG files (1 of 9: fast, the files about 10% larger than at 6).
COMPRESSION = 1
DPI = 90
#: Left of the panels, for their value ticks and the row names [in]; title characters a
#: figure's inch holds (10 pt).
MARGIN_LEFT, TITLE_CHARS_PER_INCH = 0.9, 13


def _figure(width: float, height: float):
    """A matplotlib Figure on its own Agg canvas (no pyplot state) [inches]."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def _png(fig) -> bytes:
    """Draw ``fig`` as RGB PNG content (zlib level :data:`COMPRESSION`, no row filters:
    encoding took longer than drawing with Pillow's adaptive filters)."""
    fig.canvas.draw()
    return png_bytes(np.asarray(fig.canvas.buffer_rgba())[:, :, :3])


def png_bytes(rgb: np.ndarray) -> bytes:
    """An 8-bit RGB image (height, width, 3) as PNG file content."""
    height, width, _ = rgb.shape
    rows = np.zeros((height, 1 + 3 * width), dtype=np.uint8)  # filter byte 0: none
    rows[:, 1:] = rgb.reshape(height, -1)

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)  # 8 bits, RGB
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(rows.tobytes(), COMPRESSION))
        + chunk(b"IEND", b"")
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
    return _draw_motion(_motion_spec(result, group, names, units, tag))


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
    """A motion figure: one :class:`~kinetime.panels.PanelGrid`, rows displacement .. jerk."""
    from .panels import PanelGrid, value_range

    before, after, n_cols = spec.before, spec.after, len(spec.labels)
    ranges = [
        [value_range(np.concatenate([b[:, c], a[:, c]])) for c in range(n_cols)]
        for b, a in zip(before, after, strict=True)
    ]
    fig = _figure(spec.width, 9)
    left = MARGIN_LEFT / spec.width  # room for the value ticks and the row names [in]
    top = 0.94 - 0.03 * (spec.title.count("\n") + 1)  # below the title's lines
    axes = fig.add_axes((left, 0.06, 0.98 - left, top - 0.06))
    grid = PanelGrid(axes, ranges, spec.t_end)
    grid.frame(spec.shaded, SHADE)
    every = [(r, c) for r in range(len(ROWS)) for c in range(n_cols)]
    grid.plot(
        [(r, c, spec.t_orig, before[r][:, c]) for r, c in every],
        color=ORIGINAL,
        lw=1.0,
        label="original",
    )
    grid.plot(
        [(r, c, spec.t_new, after[r][:, c]) for r, c in every],
        color=RETIMED,
        lw=1.0,
        label="retimed",
    )
    grid.label(
        spec.labels,
        [label for label, _, _ in ROWS],
        [[f"{u}{suffix}" for u in spec.units] for _, _, suffix in ROWS],
    )
    grid.ax.legend(
        loc="lower left",
        bbox_to_anchor=(0.0, grid.bottom(0)),
        bbox_transform=grid.ax.transData,
        fontsize=7,
    )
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
    import textwrap

    chars = int(width * TITLE_CHARS_PER_INCH)
    return "\n".join(textwrap.fill(line, chars) for line in text.split("\n"))


def _interference_figure(items: list[tuple[str, dict]]):
    """Each upper die's underside and the highest robot point under it (one row a die)."""
    from .panels import PanelGrid, value_range

    t_end = max(float(d["time"][-1]) for _, d in items)
    ranges = [[value_range(np.concatenate([d["underside"], d["robot_top"]]))] for _, d in items]
    fig = _figure(10, 3.2 * len(items))
    grid = PanelGrid(fig.add_axes((0.08, 0.1, 0.9, 0.78)), ranges, t_end)
    grid.frame()
    rows = list(enumerate(items))
    grid.plot(
        [(r, 0, d["time"], d["underside"]) for r, (_, d) in rows],
        color="tab:gray",
        lw=1.5,
        label="upper die underside",
    )
    grid.plot(
        [(r, 0, d["time"], d["robot_top"]) for r, (_, d) in rows],
        color="tab:blue",
        lw=1.2,
        label="highest robot point in the footprint",
    )
    for r, (_, d) in rows:
        gap = d["underside"] - d["robot_top"]
        if np.any(np.isfinite(gap)):
            k = int(np.nanargmin(gap))
            grid.ax.annotate(
                f"vertical gap {gap[k]:.3f} m",
                (grid.x(0, d["time"][k]), grid.y(r, 0, d["robot_top"][k])),
                textcoords="offset points",
                xytext=(8, -14),
                fontsize=8,
            )
    grid.label(
        [""],
        ["z [m]"] * len(items),
        [[name] for name, _ in items],
        "t [s] (the retimed cycle's time)",
    )
    grid.ax.legend(loc="lower right", fontsize=8)
    fig.suptitle(
        "Interference diagram: each upper die against the retimed robot over one line period"
    )
    return fig
