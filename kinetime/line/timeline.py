"""The line's timetable as one figure (``plots/timeline.png``), in line time 0 .. P_S.

One row per press, in line order: where its upper die's underside is above the clearance height
(shaded open), its stroke curve drawn across the row, and each robot's die-area occupancy of it
as a bar in the robot's colour. Then one row per robot: its die areas (solid) and its districts
(light), each district the stretch between two die areas that takes the extra time.

The clearance height of a press is the largest :class:`~kinetime.cell.phases.OpenWindow` height
among the robots that go under its upper die; the open window is computed from the press's
stroke curve at its line phase (``LineResult.phases``). A press no robot goes under has no
clearance height: its row shows the stroke curve only.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from ..method.timing import Timing
from ..report.angles import angle_text
from .model import Line
from .plan import Visit
from .run import LineResult

#: One colour per robot, in file order (matplotlib's tab10).
ROBOT_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2")
OPEN_COLOUR = "#cdebc5"
CLOSED_COLOUR = "#ececec"
#: Samples of the stroke curve over one period, before the crossings are refined.
CURVE_SAMPLES = 720

Interval = tuple[float, float]


@dataclass(frozen=True)
class RobotTimes:
    """What the timeline draws of one robot: its retimed timing (die areas, districts) and its
    presses' phases and open windows (``RetimeResult.press_phases``)."""

    timing: Timing
    press_phases: tuple


@dataclass(frozen=True)
class Timetable:
    """What the timeline draws of a line run (a :class:`~kinetime.line.run.LineResult`'s
    ``line``, ``period`` [s], ``phases`` [deg], ``visits``, and its robots' times): a few
    hundred kB, where the run holds every robot's whole retime, so a worker can draw it."""

    line: Line
    period: float
    phases: dict[str, float]
    visits: list[Visit]
    robots: dict[str, RobotTimes]


def timetable(result: LineResult) -> Timetable:
    """The run's :class:`Timetable`."""
    robots = {n: RobotTimes(r.timing, r.press_phases) for n, r in result.robots.items()}
    return Timetable(result.line, result.period, result.phases, result.visits, robots)


def timeline_png(table: Timetable) -> bytes:
    """The timeline drawn, as PNG content (a worker's task: :func:`draw_timeline`)."""
    out = io.BytesIO()
    draw_timeline(table, out)
    return out.getvalue()


def wrapped(start: float, duration: float, period: float) -> list[Interval]:
    """The cycle's interval ``[start, start + duration)`` as pieces inside ``[0, period]`` [s].

    Args:
        start: line time it begins, any value (taken modulo ``period``) [s].
        duration: its length, >= 0 [s]; a whole period or more covers the cycle.
        period: P_S [s].

    Returns:
        One piece, or two when it crosses P_S (the later one first).
    """
    if duration >= period:
        return [(0.0, float(period))]
    a = float(start) % period
    b = a + float(duration)
    if b <= period:
        return [(a, b)]
    return [(a, float(period)), (0.0, b - period)]


def open_intervals(press, period: float, height: float) -> list[Interval]:
    """The line times where the press's upper die's underside is above ``height``.

    Args:
        press: a :class:`~kinetime.cell.press.CrankPress` or ``TablePress`` at its line phase.
        period: P_S [s].
        height: the clearance height [m].

    Returns:
        Sorted, disjoint pieces inside ``[0, period]`` [s]; a window that spans t = 0 is two
        pieces, one ending at P_S and one starting at 0. The crossings are exact to ~1e-12 s
        (bracketed on a grid of :data:`CURVE_SAMPLES`, then Brent's method).
    """

    def gap(t: float) -> float:
        return float(press.underside(np.asarray(t), period)) - height

    t = np.linspace(0.0, period, CURVE_SAMPLES + 1)
    above = press.underside(t, period) > height
    pieces: list[Interval] = []
    start = 0.0 if above[0] else None
    for k in np.nonzero(above[:-1] != above[1:])[0]:
        root = brentq(gap, t[k], t[k + 1], xtol=1e-13)
        if above[k + 1]:
            start = root
        elif start is not None:
            pieces.append((start, root))
            start = None
    if start is not None:
        pieces.append((start, float(period)))
    return [(float(a), float(b)) for a, b in pieces if b > a]


def clearance_height(result: Timetable | LineResult, press: str) -> float | None:
    """The largest open-window height [m] among the robots that go under ``press``'s upper die,
    or None when none does."""
    heights = [
        phase.open.height
        for robot in result.robots.values()
        for phase in robot.press_phases
        if phase.station == press and phase.open is not None
    ]
    return max(heights) if heights else None


def district_intervals(result: Timetable | LineResult, name: str) -> list[list[Interval]]:
    """Robot ``name``'s districts in line time: per district, its pieces inside [0, P_S] [s]."""
    timing = result.robots[name].timing
    offset = result.line.robot(name).offset
    out = []
    for d in timing.districts:
        start, end = timing.time_of(d.start), timing.time_of(d.end)
        out.append(wrapped(start + offset, end - start, result.period))
    return out


def draw_timeline(result: Timetable | LineResult, path: Path | io.BytesIO) -> None:
    """Draw the line's timeline into the PNG file ``path`` (written directly; the caller makes
    it atomic), or into a buffer."""
    from matplotlib.patches import Patch

    from ..plots import _figure

    presses = [p for p in result.line.presses if p.press is not None]
    names = [r.name for r in result.line.robots]
    colour = {n: ROBOT_COLOURS[i % len(ROBOT_COLOURS)] for i, n in enumerate(names)}
    rows = len(presses) + len(names)
    height_in = 1.2 + 0.5 * rows  # title 0.35 in, x axis and legend 0.85 in [inches]
    fig = _figure(9.0, height_in)
    ax = fig.add_axes((0.13, 0.85 / height_in, 0.84, 1.0 - 1.2 / height_in))
    period = result.period
    labels = []
    for i, station in enumerate(presses):
        base = rows - 1 - i
        _press_row(ax, result, station, base, colour)
        labels.append(
            (base + 0.4, f"{station.name}\n{angle_text(result.phases[station.name], 1)}°")
        )
    for j, name in enumerate(names):
        base = rows - 1 - len(presses) - j
        _robot_row(ax, result, name, base, colour[name])
        labels.append((base + 0.4, f"{name}\n(offset {result.line.robot(name).offset:.3g} s)"))
    ax.set_xlim(0.0, period)
    ax.set_ylim(-0.15, rows)
    ax.set_yticks([y for y, _ in labels], [s for _, s in labels], fontsize=7)
    ax.tick_params(axis="y", length=0)
    ax.tick_params(axis="x", labelsize=7)
    ax.set_xlabel("line time [s]", fontsize=8)
    ax.axhline(len(names) - 0.1, color="0.3", lw=0.6)
    ax.set_title(
        f"line period P_S = {period:.4g} s ({60.0 / period:.2f} SPM): presses open, "
        "die areas and districts",
        fontsize=9,
    )
    handles = [
        Patch(color=OPEN_COLOUR, label="open: underside above the clearance height"),
        Patch(color=CLOSED_COLOUR, label="closed"),
        *[Patch(color=colour[n], label=f"{n} in a die area") for n in names],
        Patch(color="0.75", label="district (robot row, light)"),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=7, frameon=False)
    fig.savefig(path, dpi=100, format="png")


def _bars(ax, pieces: list[Interval], y: float, height: float, **style) -> None:
    ax.broken_barh([(a, b - a) for a, b in pieces], (y, height), **style)


def _press_row(
    ax, result: Timetable | LineResult, station, base: float, colour: dict[str, str]
) -> None:
    """A press's row: open/closed shading, its stroke curve, the robots' occupancy bars."""
    period = result.period
    press = replace(station.press, phase_deg=result.phases[station.name])
    t = np.linspace(0.0, period, CURVE_SAMPLES + 1)
    z = press.underside(t, period)
    height = clearance_height(result, station.name)
    _bars(ax, [(0.0, period)], base, 0.8, color=CLOSED_COLOUR, lw=0)
    if height is not None:
        _bars(ax, open_intervals(press, period, height), base, 0.8, color=OPEN_COLOUR, lw=0)
    low, high = float(z.min()), float(z.max())
    scale = 0.7 / max(high - low, 1e-9)
    ax.plot(t, base + 0.05 + (z - low) * scale, color="0.35", lw=0.8)
    if height is not None and low <= height <= high:
        ax.axhline(base + 0.05 + (height - low) * scale, color="0.35", lw=0.6, ls="--")
    for visit in result.visits:
        if visit.press != station.name:
            continue
        pieces = wrapped(visit.start, visit.duration, period)
        _bars(ax, pieces, base + 0.25, 0.3, color=colour[visit.robot], alpha=0.85, lw=0)
        _label(ax, pieces[0], base + 0.4, visit.robot, color="white")


def _robot_row(ax, result: Timetable | LineResult, name: str, base: float, colour: str) -> None:
    """A robot's row: its districts (light, numbered) and its die areas (solid, by press)."""
    districts = result.robots[name].timing.districts
    for k, pieces in enumerate(district_intervals(result, name)):
        _bars(ax, pieces, base + 0.1, 0.6, color=colour, alpha=0.3, lw=0)
        a, b = max(pieces, key=lambda p: p[1] - p[0])
        label = f"d{k + 1} (+{districts[k].extra_time:.2f} s)"
        ax.text(0.5 * (a + b), base + 0.4, label, ha="center", va="center", fontsize=6)
    for visit in result.visits:
        if visit.robot != name:
            continue
        pieces = wrapped(visit.start, visit.duration, result.period)
        _bars(ax, pieces, base + 0.1, 0.6, color=colour, lw=0)
        _label(ax, max(pieces, key=lambda p: p[1] - p[0]), base + 0.4, visit.press, color="white")


def _label(ax, piece: tuple[float, float], y: float, text: str, **style) -> None:
    """A small label centred on a bar's piece (a, b)."""
    a, b = piece
    ax.text(0.5 * (a + b), y, text, ha="center", va="center", fontsize=6, clip_on=True, **style)
