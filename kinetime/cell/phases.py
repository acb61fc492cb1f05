"""Press phases at the die areas: when the retimed robot enters and leaves each die area, in line
time, and where the station's press is at those moments, with the press's open window.

Line time ``t`` runs from 0 at sample 0 of the retimed cycle to P_S; a crank press's angle is
``theta(t) = phase_deg + 360 deg * t / P_S`` (DOMAIN's slider-crank), an angle table's the same,
a table of times is read at ``t`` itself. The die-area intervals keep t_M, so a die area's exit
time is its entry time plus ``(exit - enter) * t_M``.

The station of a die area is the one whose ``die_area_x`` found it; for windows given as samples,
the station whose ``die_area_x`` holds the tool's x at the window's middle sample, else the one
whose die is nearest that x; without the tool's x, the stations in order.

The open window (where the robot goes under an upper die): the run of line time in which the
underside stays above the robot's highest point under the die's footprint plus the safety
margin; the phase range is every ``phase_deg`` that keeps the robot's time under the die inside
that window (a vertical check: the sweep of standard II measures the real clearance).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import brentq

from ..method.timing import DieArea, Timing
from .model import Station
from .press import CrankPress, Press

#: Samples of one line period on which a press's open window is searched (then refined).
WINDOW_SAMPLES = 3600


@dataclass(frozen=True)
class PressState:
    """A press at one line time.

    Attributes:
        angle_deg: crank angle in [0, 360) [deg]; None for a table of times.
        underside: the upper die's underside height [m].
    """

    angle_deg: float | None
    underside: float


@dataclass(frozen=True)
class OpenWindow:
    """When a press is open enough for the robot under its upper die.

    Attributes:
        height: the underside must stay above this [m]: ``robot_top + margin``.
        robot_top: the highest point of the robot under the die's footprint [m].
        margin: the safety margin [m].
        start, end: the line times [s] the underside rises above and falls below ``height``
            around the robot's visit; ``end < start`` when the window crosses t = 0.
        robot_start, robot_end: the first and last line time [s] a robot body is under the
            die's footprint (``robot_end < robot_start`` across t = 0).
        phase_range_deg: (low, high) ``phase_deg`` values that keep the visit inside the window
            (low > high: none does); None for a table of times or a press always open.
        centred_phase_deg: the middle of ``phase_range_deg``, in [0, 360); None likewise.
    """

    height: float
    robot_top: float
    margin: float
    start: float
    end: float
    robot_start: float
    robot_end: float
    phase_range_deg: tuple[float, float] | None
    centred_phase_deg: float | None


@dataclass(frozen=True)
class DieAreaPhase:
    """One die area in line time, and its station's press then.

    Attributes:
        enter, exit: the window's sample indices (0-based, inclusive).
        enter_time, exit_time: their retimed times in line time, in [0, P_S) [s].
        station: the station's name, or None when no station goes with it.
        matched_by: "die_area_x", "tool x" or "order" (see the module's docstring).
        phase_deg: the press's phase [deg], or None without a press.
        at_enter, at_exit: the press at ``enter_time`` and ``exit_time``, or None.
        open: the press's open window, when the robot goes under its upper die.
    """

    enter: int
    exit: int
    enter_time: float
    exit_time: float
    station: str | None
    matched_by: str
    phase_deg: float | None
    at_enter: PressState | None
    at_exit: PressState | None
    open: OpenWindow | None

    def as_dict(self) -> dict:
        """JSON-ready."""
        return asdict(self)


def press_phases(
    timing: Timing,
    stations: tuple[Station, ...],
    tool_x: np.ndarray | None,
    found_from_x: bool,
    interference: dict[str, dict] | None = None,
    margin: float = 0.0,
) -> list[DieAreaPhase]:
    """Every die area's line times and its press's state at them.

    Args:
        timing: the retimed cycle's timing (``times``: the new time of every sample [s]).
        stations: the cell's stations, in file order.
        tool_x: the tool's x at every sample of the original cycle [m], shape (n_samples,),
            or None.
        found_from_x: the windows were found from the stations' ``die_area_x``.
        interference: upper die name -> {"time", "underside", "robot_top"} (see
            :func:`~kinetime.cell.collision.interference`), for the open windows.
        margin: the safety margin [m] above the robot's highest point.
    """
    out = []
    period = timing.line_period
    matches = match_stations(timing.die_areas, stations, tool_x, found_from_x)
    for w, (station, how) in zip(timing.die_areas, matches, strict=True):
        enter_time = float(timing.times[w.enter])
        span = (w.exit - w.enter) % timing.n_samples * timing.dt
        exit_time = float(timing.times[w.exit % timing.n_samples])
        press = station.press if station is not None else None
        window = None
        if press is not None and station.upper_die is not None and interference:
            visit = interference.get(station.upper_die.name)
            if visit is not None:
                window = open_window(press, visit, (enter_time, enter_time + span), margin, period)
        out.append(
            DieAreaPhase(
                w.enter,
                w.exit,
                enter_time,
                exit_time,
                station.name if station is not None else None,
                how,
                None if press is None else float(press.phase_deg),
                None if press is None else press_state(press, enter_time, period),
                None if press is None else press_state(press, exit_time, period),
                window,
            )
        )
    return out


def match_stations(
    die_areas: tuple[DieArea, ...],
    stations: tuple[Station, ...],
    tool_x: np.ndarray | None,
    found_from_x: bool,
) -> list[tuple[Station | None, str]]:
    """The station of each die area and how it was chosen (see the module's docstring)."""
    ranged = [s for s in stations if s.die_area_x is not None]
    if found_from_x:
        return [(s, "die_area_x") for s in ranged]
    if tool_x is None or not stations:
        return [
            (stations[i] if i < len(stations) else None, "order") for i in range(len(die_areas))
        ]
    n = len(tool_x)
    placed = [(s, _die_x(s)) for s in stations if _die_x(s) is not None]
    out = []
    for k, w in enumerate(die_areas):
        middle = (w.enter + ((w.exit - w.enter) % n) // 2) % n
        x = float(tool_x[middle])
        inside = [s for s in ranged if s.die_area_x[0] <= x <= s.die_area_x[1]]
        if inside:
            out.append((inside[0], "tool x"))
        elif placed:
            out.append((min(placed, key=lambda sx: abs(sx[1] - x))[0], "tool x"))
        else:  # no station has a range or a die to compare with
            out.append((stations[k] if k < len(stations) else None, "order"))
    return out


def _die_x(station: Station) -> float | None:
    """The x of the station's lower die (else upper die) placement [m]."""
    die = station.lower_die or station.upper_die
    return None if die is None else float(die.pose.xyz[0])


def tool_x_of(robot, channels: tuple[str, ...], samples: np.ndarray) -> np.ndarray | None:
    """The tool's x at every sample of the original [m], shape (n,): FK of the joints (the
    columns after the channels) with a robot, else the ``x`` channel, else None."""
    if robot is not None:
        return robot.tool_poses(samples[:, len(channels) :])[0][:, 0]
    return samples[:, channels.index("x")] if "x" in channels else None


def crank_angle_deg(press: Press, t: float, line_period: float) -> float | None:
    """theta(t) in [0, 360) [deg]; None for a table of times."""
    if not isinstance(press, CrankPress) and press.angles_deg is None:
        return None
    return float((press.phase_deg + 360.0 * t / line_period) % 360.0)


def press_state(press: Press, t: float, line_period: float) -> PressState:
    """The press at line time ``t`` [s]."""
    z = float(press.underside(np.array([t]), line_period)[0])
    return PressState(crank_angle_deg(press, t, line_period), z)


def open_window(
    press: Press,
    visit: dict,
    die_span: tuple[float, float],
    margin: float,
    line_period: float,
) -> OpenWindow | None:
    """The press's open window around the robot's time under its upper die, or None when the
    robot does not go under it during the die area.

    Args:
        press: the station's press.
        visit: {"time": [s] (n,), "robot_top": [m] (n,), NaN where no robot body is under}.
        die_span: the die area's (enter, exit) line times [s], exit >= enter (unwrapped).
        margin: safety margin [m].
        line_period: P_S [s].
    """
    runs = _runs_in(
        np.asarray(visit["time"]), np.asarray(visit["robot_top"]), die_span, line_period
    )
    if not runs:
        return None
    t_a, t_b = min(r[0] for r in runs), max(r[1] for r in runs)
    top = max(r[2] for r in runs)
    height = top + margin
    opens = _open_runs(press, height, line_period)
    phase_range = centred = None
    if opens is None:  # always open
        start, end = 0.0, line_period
    elif not opens:  # never open
        start = end = float("nan")
        if _angled(press):
            phase_range = (float("nan"), float("nan"))
    else:
        centre = 0.5 * (t_a + t_b)
        start, end = min(
            opens, key=lambda r: abs(_cyclic(0.5 * (r[0] + r[1]) - centre, line_period))
        )
        shift = line_period * np.round((centre - 0.5 * (start + end)) / line_period)
        start, end = start + shift, end + shift
        if _angled(press):
            deg = 360.0 / line_period
            low, high = (start - t_a) * deg, (end - t_b) * deg
            phase_range = (press.phase_deg + low, press.phase_deg + high)
            centred = float((press.phase_deg + 0.5 * (low + high)) % 360.0)
    return OpenWindow(
        float(height),
        float(top),
        float(margin),
        float(start % line_period),
        float(end % line_period) if end != line_period else float(line_period),
        float(t_a % line_period),
        float(t_b % line_period),
        None if phase_range is None else tuple(float(v) for v in phase_range),
        centred,
    )


def _angled(press: Press) -> bool:
    return isinstance(press, CrankPress) or press.angles_deg is not None


def _cyclic(dt: float, period: float) -> float:
    """``dt`` wrapped into [-period/2, period/2)."""
    return (dt + 0.5 * period) % period - 0.5 * period


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Runs of True in a cyclic mask: (first, last) indices, last >= first (may pass n)."""
    n = len(mask)
    if mask.all():
        return [(0, n - 1)]
    if not mask.any():
        return []
    starts = np.nonzero(mask & ~np.roll(mask, 1))[0]
    ends = np.nonzero(mask & ~np.roll(mask, -1))[0]
    if ends[0] < starts[0]:  # the first end closes the run that wraps
        ends = np.roll(ends, -1)
    return [(int(s), int(e if e >= s else e + n)) for s, e in zip(starts, ends, strict=True)]


def _runs_in(times, top, die_span, period) -> list[tuple[float, float, float]]:
    """Runs of the robot under a die that overlap the die area: (start, end, highest point),
    times unwrapped beside ``die_span``."""
    inside = np.isfinite(top)
    n = len(times)
    out = []
    for first, last in _runs(inside):
        idx = np.arange(first, last + 1) % n
        t0 = times[first % n]
        t1 = times[last % n] + period * (last // n)
        for k in (-1, 0, 1):
            a, b = t0 + k * period, t1 + k * period
            if a <= die_span[1] and b >= die_span[0]:
                out.append((float(a), float(b), float(np.max(top[idx]))))
                break
    return out


def _open_runs(press: Press, height: float, period: float) -> list[tuple[float, float]] | None:
    """The runs of line time [s] in which the underside is above ``height``: (start, end) with
    end > start (may pass P_S); None when it always is."""
    t = np.arange(WINDOW_SAMPLES) * (period / WINDOW_SAMPLES)
    above = press.underside(t, period) >= height
    if above.all():
        return None
    out = []
    step = period / WINDOW_SAMPLES

    def f(x: float) -> float:
        return float(press.underside(np.array([x % period]), period)[0]) - height

    for first, last in _runs(above):
        up = brentq(f, t[first % WINDOW_SAMPLES] - step, t[first % WINDOW_SAMPLES])
        down_at = t[first % WINDOW_SAMPLES] + (last - first) * step
        down = brentq(f, down_at, down_at + step)
        out.append((float(up), float(down)))
    return out
