"""What each figure of a retime shows, in plain arrays (no matplotlib): :func:`figure_specs`.

One motion figure per group (the task channels, the redundant joints, the joints IK solves;
robot-free runs: every channel), a column per channel that moves: a channel standard III finds
still in the original and still in the retimed cycle (:func:`~kinetime.method.limits.still`:
its range under ``STILL_RANGE``, or jerk that is noise) gets no four flat panels of round-off
but its value in the title, and a group with nothing that moves no figure (its channels and
values in the last motion figure's title). The torque figure the same way: a panel per joint
whose torque moves (:func:`torque_drawn`), the others named in its title with their value.
Then the interference diagram. :mod:`~kinetime.plots` draws them.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .run.result import RetimeResult

#: The rows of a motion figure: (name, derivative order, unit suffix).
ROWS = (
    ("displacement", 0, ""),
    ("velocity", 1, "/s"),
    ("acceleration", 2, "/s²"),
    ("jerk", 3, "/s³"),
)
#: Title characters a figure's inch holds (10 pt).
TITLE_CHARS_PER_INCH = 13
#: A joint's torque is drawn when it moves (its range, before and after) by more than this share
#: of its torque limit: its panel spans +-limit, so less is under a pixel of the panel's height.
TORQUE_SHARE = 0.01
#: The same for a joint without a torque limit [N m or N]: RNEA's round-off is ~1e-12.
TORQUE_RANGE = 1e-3
#: A joint whose |tau| comes within this share of its limit (or past it) is always drawn.
TORQUE_NEAR = 0.9
#: The torque figure's columns, at most (its panels in rows).
TORQUE_WIDEST = 8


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


@dataclass(frozen=True)
class TorqueSpec:
    """The joint torques against their limits: a panel per joint drawn (in rows of
    :data:`TORQUE_WIDEST` at most), the original (over P_M) in red, the retimed (over P_S) in
    blue, the torque limit +-effort dashed.

    Attributes:
        name: its file name; title: its title, wrapped; width: [in].
        labels: each drawn joint's label (name and unit).
        t_orig, t_new: the original's and the retimed cycle's times [s].
        before, after: the drawn joints' torques [N m or N], shape (len(t_orig | t_new),
            len(labels)).
        limits: each drawn joint's torque limit [N m or N], or None.
        shaded: the retimed die areas (start, end) [s].
        t_end: every panel's time range [s].
    """

    name: str
    title: str
    width: float
    labels: list[str]
    t_orig: np.ndarray
    t_new: np.ndarray
    before: np.ndarray
    after: np.ndarray
    limits: list[float | None]
    shaded: list[tuple[float, float]]
    t_end: float


Spec = MotionSpec | InterferenceSpec | TorqueSpec


def figure_specs(result: RetimeResult) -> list[Spec]:
    """What every figure of ``result`` shows, in plain arrays (nothing drawn yet)."""
    roles = result.roles
    groups = []
    if roles is None:
        groups.append(("channels", list(result.channels.names), result.channels))
    else:
        groups.append(("task", list(roles.task.channels), result.channels))
        if roles.redundant:
            groups.append(("redundant", list(roles.redundant), result.channels))
        groups.append(("joints", list(roles.solved), result.joints))
    still = still_columns(result)
    moving = [g for g in groups if not set(g[1]) <= still]
    # a group with nothing that moves: named in the last motion figure's title
    quiet = [
        f"{TITLES.get(tag, tag)}, all still (no figure): {_values(result, group, names)}"
        for tag, names, group in groups
        if set(names) <= still and names
    ]
    specs: list[Spec] = [
        _motion_spec(
            result,
            group,
            names,
            tag,
            [n for n in names if n in still],
            quiet if k == len(moving) - 1 else [],
        )
        for k, (tag, names, group) in enumerate(moving)
    ]
    torques = torque_spec(result) if result.dynamics is not None else None
    if torques is not None:
        specs.append(torques)
    inter = interference_spec(result)
    if inter is not None:
        specs.append(inter)
    return specs


def interference_spec(result: RetimeResult) -> InterferenceSpec | None:
    """The interference diagram's spec, where the check made one (its presses have upper
    dies)."""
    inter = result.collision.interference if result.collision is not None else None
    return InterferenceSpec("interference.png", list(inter.items())) if inter else None


def torque_spec(result: RetimeResult) -> TorqueSpec | None:
    """Each joint's torque over one cycle, before and after, against its limit: a panel per
    joint whose torque moves or comes near its limit (:func:`torque_drawn`), the others named
    in the title with their value (the middle of their range); None when no joint's moves."""
    dyn, t = result.dynamics, result.timing
    effort = np.array([dyn.effort[n] for n in dyn.names], dtype=float)
    drawn = torque_drawn(dyn.before.torque, dyn.after.torque, effort)
    cols = np.flatnonzero(drawn)
    if not len(cols):
        return None
    width = 3.6 * torque_columns(len(cols)) + 1
    _, new_w = _window_times(result)
    carried = "" if dyn.payload is None else f", a payload of {dyn.payload.mass:g} kg where carried"
    title = (
        f"Joint torques (RNEA{carried}): original (red, P_M = {t.robot_period:.4f} s) and "
        f"retimed (blue, P_S = {t.line_period:.4f} s); torque limits dashed; retimed die areas "
        "shaded"
    )
    held = np.flatnonzero(~drawn)
    if len(held):
        low, high = torque_range(dyn.before.torque[:, held], dyn.after.torque[:, held])
        middle = 0.5 * (low + high)
        values = ", ".join(
            f"{dyn.names[k]} = {_rounded(v):.3g} {dyn.units[k]}"
            for k, v in zip(held, middle, strict=True)
        )
        title += (
            f"\nnot drawn, their torque moving under {TORQUE_SHARE:.0%} of their limit "
            f"({TORQUE_RANGE:g} where none): {values}"
        )
    return TorqueSpec(
        name="torques.png",
        title=_wrapped(title, width),
        width=width,
        labels=[f"{dyn.names[k]} [{dyn.units[k]}]" for k in cols],
        t_orig=dyn.before.times,
        t_new=dyn.after.times,
        before=dyn.before.torque[:, cols],
        after=dyn.after.torque[:, cols],
        limits=[float(v) if np.isfinite(v) else None for v in torque_limits(effort)[cols]],
        shaded=new_w,
        t_end=max(t.robot_period, t.line_period),
    )


def torque_drawn(before: np.ndarray, after: np.ndarray, effort: np.ndarray) -> np.ndarray:
    """Which joints the torque figure draws, shape (n_joints,) bool: those whose torque moves
    over both cycles by more than :data:`TORQUE_SHARE` of their limit (:data:`TORQUE_RANGE`
    [N m or N] where none is finite), and those whose |tau| comes within :data:`TORQUE_NEAR`
    of it.

    Args:
        before, after: the original's and the retimed cycle's torques [N m or N], shapes
            (m, n_joints) and (m', n_joints).
        effort: each joint's torque limit [N m or N] (inf, NaN or 0: none), shape (n_joints,).
    """
    low, high = torque_range(before, after)
    spread, peak = high - low, np.maximum(np.abs(low), np.abs(high))
    limit = torque_limits(effort)
    tolerance = np.where(np.isfinite(limit), TORQUE_SHARE * limit, TORQUE_RANGE)
    return (spread > tolerance) | (peak >= TORQUE_NEAR * limit)


def torque_range(before: np.ndarray, after: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each joint's least and greatest torque over both cycles [N m or N], (n_joints,) each
    (``before``, ``after``: (m, n_joints) and (m', n_joints))."""
    both = np.vstack([before, after])
    return both.min(axis=0), both.max(axis=0)


def torque_limits(effort: np.ndarray) -> np.ndarray:
    """Each joint's torque limit [N m or N], inf where it has none (an effort that is inf, NaN,
    0 or below), shape (n_joints,)."""
    effort = np.asarray(effort, dtype=float)
    return np.where(np.isfinite(effort) & (effort > 0), effort, np.inf)


def torque_columns(n: int) -> int:
    """The torque figure's columns for ``n`` panels: rows of at most :data:`TORQUE_WIDEST`,
    as even as they go (26 panels: 4 rows of 7, the last with 5)."""
    rows = max(1, -(-n // TORQUE_WIDEST))
    return max(1, -(-n // rows))


def _rounded(value: float) -> float:
    """``value`` with RNEA's round-off (under 1e-9) shown as 0."""
    return 0.0 if abs(value) < 1e-9 else float(value)


def still_columns(result: RetimeResult) -> set[str]:
    """The channels and joints standard III finds still in the original and still after the
    retime (its own verdict: a still channel that moved is drawn)."""
    three = result.standards.get("III")
    per = three.figures.get("channels", {}) if three is not None else {}
    return {name for name, c in per.items() if c.get("still") and c.get("pass")}


def _window_times(result: RetimeResult) -> tuple[list, list]:
    """Die areas as (start, end) times in the original and in the retimed cycle [s]."""
    t = result.timing
    orig, new = [], []
    for w in t.die_areas:
        exit_ = w.unwrapped_exit(t.n_samples)
        orig.append((w.enter * t.dt, exit_ * t.dt))
        new.append((t.time_of(w.enter), t.time_of(exit_)))
    return orig, new


def _motion_spec(result, group, names, tag, still=(), more=()) -> MotionSpec:
    """Displacement .. jerk (rows) of each name but the ``still`` ones (columns), original and
    retimed; the still ones and their values in the title, and the lines ``more``."""
    t = result.timing
    first_enter = t.die_areas[0].enter
    span_orig = t.robot_period + first_enter * t.dt
    span_new = t.line_period + float(np.append(t.times, t.line_period)[first_enter])
    t_orig = np.linspace(0, span_orig, 900)
    t_new = np.linspace(0, span_new, 900)
    drawn = [n for n in names if n not in still]
    cols = [group.names.index(n) for n in drawn]
    unit = [result.units.get(n, "") for n in drawn]
    width = 3.6 * len(drawn) + 1
    _, new_w = _window_times(result)
    title = _motion_title(tag, t)
    if still:
        title += f"\nstill (not drawn): {_values(result, group, still)}"
    title += "".join(f"\n{line}" for line in more)
    return MotionSpec(
        name=f"{tag}.png",
        title=_wrapped(title, width),
        width=width,
        labels=[f"{n} [{u}]" if u else n for n, u in zip(drawn, unit, strict=True)],
        units=unit,
        t_orig=t_orig,
        t_new=t_new,
        before=[group.before(t_orig, order)[:, cols] for _, order, _ in ROWS],
        after=[group.after(t_new, order)[:, cols] for _, order, _ in ROWS],
        shaded=[(a + s, b + s) for a, b in new_w for s in (0.0, t.line_period)],
        t_end=max(span_orig, span_new),
    )


def _values(result, group, names) -> str:
    """``"name = value unit, ..."``: the original's values of ``names`` of ``group`` at t = 0."""
    values = group.before(np.zeros(1), 0)[0]
    return ", ".join(
        f"{n} = {values[group.names.index(n)]:.4g} {result.units.get(n, '')}".strip() for n in names
    )


#: What each motion figure shows, by its tag.
TITLES = {
    "task": "Task channels",
    "redundant": "Redundant joints",
    "joints": "Non-redundant joints (IK)",
    "channels": "Channels",
}


def _motion_title(tag: str, t) -> str:
    """A motion figure's title: what it shows, both periods [s]."""
    return (
        f"{TITLES.get(tag, tag)}: original (red, P_M = {t.robot_period:.4f} s) and retimed "
        f"(blue, P_S = {t.line_period:.4f} s)\none cycle and on to the first die-area entry; "
        "retimed die areas shaded"
    )


def _wrapped(text: str, width: float) -> str:
    """``text``'s lines wrapped to a figure ``width`` [in] wide (a one-column figure)."""
    chars = int(width * TITLE_CHARS_PER_INCH)
    return "\n".join(textwrap.fill(line, chars) for line in text.split("\n"))
