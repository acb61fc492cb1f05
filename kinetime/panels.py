"""A grid of plot panels drawn in one matplotlib Axes (the figures of :mod:`~kinetime.plots`).

Each panel has its own value range; all share one time range. A value ``v`` of the panel in row
``r``, column ``c`` is drawn at ``y = bottom(r) + PAD + (1 - 2 PAD) (v - lo) / (hi - lo)`` (panels
1 high, ``GAP_Y`` apart) and a time ``t`` at ``x = c (1 + GAP_X) T + t`` (panels ``T`` wide,
``GAP_X T`` apart); the tick labels carry the values and times. Frames, grid lines, shading and
labels are plain artists (a few collections and texts): matplotlib's own Axes and ticks, each
tick two lines and two texts laid out at every draw, were most of the figures' time (the shipped
example's four figures had 34 Axes and about 440 ticks: 1.5 s).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: Between rows, in panel heights; between columns, in panel widths.
GAP_Y, GAP_X = 0.16, 0.3
#: Inside a panel, above and below its curves, in panel heights.
PAD = 0.07
#: Tick labels' font size [pt]; ticks per panel, at most (value, time).
TICK_FONT = 7
VALUE_TICKS, TIME_TICKS = 3, 5


def value_range(values: np.ndarray) -> tuple[float, float]:
    """The range a panel shows for ``values`` (NaN ignored; a constant gets +-1 around it)."""
    finite = np.asarray(values)[np.isfinite(values)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 0.0)
    return (lo - 1, hi + 1) if hi - lo <= 1e-12 * max(1.0, abs(hi)) else (lo, hi)


class PanelGrid:
    """Panels in rows and columns of one Axes, which it sets up (limits, no axis of its own).

    Args:
        ax: a matplotlib Axes.
        ranges: per row, per column, the (lo, hi) values the panel shows.
        t_end: every panel's time range is [0, t_end] [s].
    """

    def __init__(self, ax, ranges: Sequence[Sequence[tuple[float, float]]], t_end: float) -> None:
        self.ax, self.ranges, self.t_end = ax, [list(r) for r in ranges], float(t_end)
        self.rows, self.cols = len(self.ranges), len(self.ranges[0])
        self._shifted: dict[tuple[float, float], object] = {}  # offset transforms, by shift
        ax.set_axis_off()
        ax.set_xlim(0, self.x(self.cols - 1, self.t_end))
        ax.set_ylim(0, self.bottom(0) + 1)

    def bottom(self, row: int) -> float:
        """The bottom of row ``row`` (0: the top one)."""
        return (self.rows - 1 - row) * (1 + GAP_Y)

    def x(self, col: int, t) -> np.ndarray:
        """Times [s] in column ``col``."""
        return col * (1 + GAP_X) * self.t_end + np.asarray(t, dtype=float)

    def y(self, row: int, col: int, values) -> np.ndarray:
        """Values of the panel at ``row``, ``col``."""
        lo, hi = self.ranges[row][col]
        return self.bottom(row) + PAD + (1 - 2 * PAD) * (np.asarray(values) - lo) / (hi - lo)

    def value_ticks(self, row: int, col: int) -> list[tuple[float, str]]:
        """A panel's value ticks, those inside its frame: (y, label)."""
        from matplotlib.ticker import MaxNLocator

        lo, hi = self.ranges[row][col]
        margin = PAD / (1 - 2 * PAD) * (hi - lo)  # the panel shows its range and these margins
        values = MaxNLocator(VALUE_TICKS).tick_values(lo, hi)
        values = values[(values >= lo - margin) & (values <= hi + margin)]
        labels = [f"{v:.3g}" for v in values]
        return list(zip(self.y(row, col, values).tolist(), labels, strict=True))

    def time_ticks(self) -> list[float]:
        """The time ticks of every column [s]."""
        from matplotlib.ticker import MaxNLocator

        ticks = MaxNLocator(TIME_TICKS).tick_values(0, self.t_end)
        return [float(t) for t in ticks if 0 <= t <= self.t_end]

    def plot(self, parts: Sequence[tuple[int, int, np.ndarray, np.ndarray]], **style) -> None:
        """One line through several panels: parts of (row, col, times [s], values)."""
        gap = np.array([np.nan])
        xs = [p for r, c, t, v in parts for p in (self.x(c, t), gap)]
        ys = [p for r, c, t, v in parts for p in (self.y(r, c, v), gap)]
        self.ax.plot(np.concatenate(xs), np.concatenate(ys), **style)

    def frame(self, shaded: Sequence[tuple[float, float]] = (), shade: str = "0.9") -> None:
        """Every panel's frame and grid lines, and the time spans ``shaded`` [s] shaded."""
        from matplotlib.collections import LineCollection, PolyCollection

        boxes, shades, grid = [], [], []
        times = self.time_ticks()
        for r in range(self.rows):
            lo, hi = self.bottom(r), self.bottom(r) + 1
            for c in range(self.cols):
                x0, x1 = self.x(c, 0.0), self.x(c, self.t_end)
                boxes.append([(x0, lo), (x1, lo), (x1, hi), (x0, hi)])
                for a, b in shaded:
                    a, b = self.x(c, max(a, 0.0)), self.x(c, min(b, self.t_end))
                    if b > a:
                        shades.append([(a, lo), (b, lo), (b, hi), (a, hi)])
                grid += [[(x0, y), (x1, y)] for y, _ in self.value_ticks(r, c)]
                grid += [[(self.x(c, t), lo), (self.x(c, t), hi)] for t in times]
        ax = self.ax
        ax.add_collection(PolyCollection(shades, facecolors=shade, edgecolors="none", zorder=0))
        ax.add_collection(LineCollection(grid, colors="0.5", alpha=0.3, lw=0.8, zorder=1))
        ax.add_collection(
            PolyCollection(boxes, facecolors="none", edgecolors="k", lw=0.8, zorder=3)
        )

    def label(
        self,
        titles: Sequence[str],
        row_labels: Sequence[str],
        corner: Sequence[Sequence[str]] | None = None,
        time_label: str = "t [s]",
    ) -> None:
        """Value ticks on every panel, time ticks and ``time_label`` under the bottom row,
        a title over each column, row labels left of the first, and ``corner[row][col]``
        (a unit, say) in each panel's top right."""
        small = {"fontsize": TICK_FONT}
        bottom, top = self.bottom(self.rows - 1), self.bottom(0) + 1
        for c in range(self.cols):
            x0, x1 = self.x(c, 0.0), self.x(c, self.t_end)
            for r in range(self.rows):
                for y, text in self.value_ticks(r, c):
                    self.text(x0, y, text, (-3, 0), ha="right", va="center", **small)
                if corner is not None and corner[r][c]:
                    self.text(
                        x1,
                        self.bottom(r) + 1,
                        corner[r][c],
                        (-3, -3),
                        ha="right",
                        va="top",
                        color="0.4",
                        zorder=4,
                        **small,
                    )
            for t in self.time_ticks():
                self.text(self.x(c, t), bottom, f"{t:.3g}", (0, -3), ha="center", va="top", **small)
            middle = 0.5 * (x0 + x1)
            self.text(middle, bottom, time_label, (0, -13), ha="center", va="top", fontsize=9)
            self.text(middle, top, titles[c], (0, 4), ha="center", va="bottom", fontsize=9)
        for r, text in enumerate(row_labels):
            self.text(
                0.0,
                self.bottom(r) + 0.5,
                text,
                (-38, 0),
                rotation=90,
                ha="center",
                va="center",
                fontsize=10,
            )

    def text(self, x: float, y: float, text: str, shift: tuple[float, float], **style) -> None:
        """A text at (x, y) of the grid, shifted by ``shift`` (dx, dy) [pt]."""
        if shift not in self._shifted:
            from matplotlib.transforms import offset_copy

            ax = self.ax
            self._shifted[shift] = offset_copy(
                ax.transData, fig=ax.figure, x=shift[0], y=shift[1], units="points"
            )
        self.ax.text(x, y, text, transform=self._shifted[shift], **style)
