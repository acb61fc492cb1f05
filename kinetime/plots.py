"""The figures of a retime, like the paper's Figs. 5-7, and the interference diagram.

Displacement, velocity, acceleration and jerk over time, the original in red and the retimed in
blue, over one cycle plus the return to the first die-area entry; die areas shaded. One figure
for the task channels, one for the redundant joints, one for the other joints (robot-free runs:
one for every channel). PNG files written atomically.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .files import write_atomic
from .result import RetimeResult

ROWS = (
    ("displacement", 0, ""),
    ("velocity", 1, "/s"),
    ("acceleration", 2, "/s²"),
    ("jerk", 3, "/s³"),
)


def write_plots(result: RetimeResult, folder: Path) -> list[Path]:
    """Draw every figure into ``folder``; returns the files written."""
    folder = Path(folder)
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
    written = []
    for tag, names, group in groups:
        fig = _motion_figure(result, group, names, units, tag)
        written.append(_save(fig, folder / f"{tag}.png"))
    inter = result.collision.interference if result.collision is not None else None
    if inter:
        written.append(_save(_interference_figure(inter), folder / "interference.png"))
    return written


def _figure(width: float, height: float):
    """A matplotlib Figure on its own Agg canvas (no pyplot state) [inches]."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    return fig


def _few_ticks(ax, x: bool = True) -> None:
    """Three or four ticks on y, five on x (none where the row has no time labels): making and
    drawing ticks is most of a figure's time."""
    from matplotlib.ticker import FormatStrFormatter, MaxNLocator, NullLocator

    ax.yaxis.set_major_locator(MaxNLocator(3))
    ax.yaxis.set_major_formatter(FormatStrFormatter("%.3g"))
    ax.xaxis.set_major_locator(MaxNLocator(5) if x else NullLocator())
    ax.tick_params(labelsize=7)


def _save(fig, path: Path) -> Path:
    write_atomic(path, lambda tmp: fig.savefig(tmp, dpi=90, format="png"))
    return path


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
    t = result.timing
    first_enter = t.die_areas[0].enter
    span_orig = t.robot_period + first_enter * t.dt
    span_new = t.line_period + float(np.append(t.times, t.line_period)[first_enter])
    t_orig = np.linspace(0, span_orig, 900)
    t_new = np.linspace(0, span_new, 900)
    cols = [group.names.index(n) for n in names]
    fig = _figure(3.6 * len(names) + 1, 9)
    axes = fig.subplots(4, len(names), squeeze=False)
    _, new_w = _window_times(result)
    before = [group.before(t_orig, order) for _, order, _ in ROWS]
    after = [group.after(t_new, order) for _, order, _ in ROWS]
    for c, (name, k) in enumerate(zip(names, cols, strict=True)):
        unit = units.get(name, "")
        for r, (label, _order, suffix) in enumerate(ROWS):
            ax = axes[r, c]
            for a, b in new_w:
                for shift in (0.0, t.line_period):
                    ax.axvspan(a + shift, b + shift, color="0.9", lw=0)
            ax.plot(t_orig, before[r][:, k], color="tab:red", lw=1.0, label="original")
            ax.plot(t_new, after[r][:, k], color="tab:blue", lw=1.0, label="retimed")
            ax.set_xlim(0, max(span_orig, span_new))
            ax.grid(alpha=0.3)
            _few_ticks(ax, x=r == 3)
            if c == 0:
                ax.set_ylabel(label)
            if r == 0:
                ax.set_title(f"{name} [{unit}]" if unit else name, fontsize=9)
            ax.text(
                0.99,
                0.95,
                f"{unit}{suffix}",
                transform=ax.transAxes,
                ha="right",
                va="top",
                fontsize=7,
                color="0.4",
            )
        axes[3, c].set_xlabel("t [s]")
    axes[0, 0].legend(loc="lower left", fontsize=7)
    titles = {
        "task": "Task channels",
        "redundant": "Redundant joints",
        "joints": "Non-redundant joints (IK)",
        "channels": "Channels",
    }
    fig.suptitle(
        f"{titles.get(tag, tag)}: original (red, P_M = {t.robot_period:.4f} s) and retimed "
        f"(blue, P_S = {t.line_period:.4f} s)\none cycle and on to the first die-area entry; "
        "retimed die areas shaded",
        fontsize=10,
    )
    return fig


def _interference_figure(inter):
    fig = _figure(10, 3.2 * len(inter))
    axes = fig.subplots(len(inter), 1, squeeze=False)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.08, top=0.88, hspace=0.45)
    for ax, (name, data) in zip(axes[:, 0], inter.items(), strict=True):
        ax.plot(
            data["time"], data["underside"], color="tab:gray", lw=1.5, label="upper die underside"
        )
        ax.plot(
            data["time"],
            data["robot_top"],
            color="tab:blue",
            lw=1.2,
            label="highest robot point in the footprint",
        )
        gap = data["underside"] - data["robot_top"]
        if np.any(np.isfinite(gap)):
            k = int(np.nanargmin(gap))
            ax.annotate(
                f"closest {gap[k]:.3f} m",
                (data["time"][k], data["robot_top"][k]),
                textcoords="offset points",
                xytext=(8, -14),
                fontsize=8,
            )
        ax.set_title(name)
        ax.set_ylabel("z [m]")
        ax.grid(alpha=0.3)
        _few_ticks(ax)
        ax.legend(loc="lower right", fontsize=8)
    axes[-1, 0].set_xlabel("line time t [s]")
    fig.suptitle(
        "Interference diagram: each upper die against the retimed robot over one line period"
    )
    return fig
