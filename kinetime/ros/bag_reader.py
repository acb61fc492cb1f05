"""A cycle from a ROS 2 bag (a rosbag2 folder, or one ``.mcap`` file) in place of a CSV: a
``sensor_msgs/msg/JointState`` or ``trajectory_msgs/msg/JointTrajectory`` topic, read with
``rosbags``' ``AnyReader`` and made a :class:`~kinetime.method.trajectory.Trajectory` of one
cycle on a uniform grid.

- JointState: one sample per message at its header stamp, the joints of the first message (every
  message must name the same). A last sample equal to the first is the next cycle's start and
  dropped, as for a CSV.
- JointTrajectory: the topic's one message, a sample per point at its ``time_from_start``; a
  last point equal to the first closes the cycle (its time is the period) and is dropped.

Stamps within 1% of a step of a uniform grid (as for a CSV) are taken as they are; others are
resampled by the periodic quintic spline through the samples onto the grid nearest theirs (the
least-squares fit to every stamp) that divides the period: the closing sample's time, else as
many steps of the fitted grid as there are samples. A stream that does not come back to its
start (part of a cycle), or that comes back and repeats itself (more than one cycle), is
refused.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import TrajectoryError
from ..method.spline import fit_periodic, uniform_grid
from ..method.trajectory import (
    MIN_SAMPLES,
    REPEAT_TOLERANCE,
    UNIFORM_TOLERANCE,
    Trajectory,
    grid_fit,
    repeats_the_start,
)
from .bag import STATE_TYPE, TRAJECTORY_TYPE
from .motion import NS

#: A joint whose position ranges over no more than this [rad or m] is still.
STILL = 1e-9

#: The message types a cycle is read from.
CYCLE_TYPES = (STATE_TYPE, TRAJECTORY_TYPE)
#: The sample after the last may be this many of the largest steps from the first (it closes).
CLOSING_STEPS = 4.0
#: One turn [rad].
TURN = 2 * np.pi


def read_bag(path: str | Path, topic: str | None = None, max_samples: int = 250_000) -> Trajectory:
    """The cycle on ``topic`` (default the bag's only JointState or JointTrajectory topic).

    Raises:
        TrajectoryError: naming the bag: not a bag, no such topic or several candidates, too
            many or too few samples, not one whole cycle.
    """
    from .requirements import require_rosbags, ros_modules

    src, path = str(path), Path(path)
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise TrajectoryError(
            "is a folder without metadata.yaml, not a rosbag2 folder; give a bag (its folder "
            "or its .mcap file) or a CSV",
            src,
        )
    if not path.exists():
        raise TrajectoryError("no such bag; give a rosbag2 folder, an .mcap file or a CSV", src)
    require_rosbags(src)
    from rosbags.highlevel import AnyReader

    try:
        reader = AnyReader([path], default_typestore=ros_modules()[2])
        reader.open()
    except Exception as exc:  # rosbags' own errors: no metadata, a bad file, an unknown version
        raise TrajectoryError(
            f"is not a readable rosbag2 folder or .mcap file ({exc}); give a bag or a CSV", src
        ) from None
    try:
        connections = _topic(reader.connections, topic, src)
        count = sum(c.msgcount for c in connections)
        if count > max_samples:
            raise TrajectoryError(
                f"{count} messages on {connections[0].topic}, more than the {max_samples} "
                "samples accepted; cut the bag or raise --max-samples",
                src,
            )
        messages = [
            reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections)
        ]
    finally:
        reader.close()
    where = f"{src} ({connections[0].topic})"
    if connections[0].msgtype == STATE_TYPE:
        names, ns, values = _states(messages, where)
        closed = False
    else:
        names, ns, values = _trajectory(messages, where, max_samples)
        gap = values[-1] - values[0]  # whole turns of a winding joint close it too
        closed = bool(np.all(np.abs(gap - TURN * np.round(gap / TURN)) <= REPEAT_TOLERANCE))
    return cycle_of(names, ns, values, where, closed, max_samples)


def _topic(connections, topic: str | None, src: str) -> list:
    """The connections of the cycle's topic."""
    fits = sorted({c.topic for c in connections if c.msgtype in CYCLE_TYPES})
    if topic is None:
        if len(fits) != 1:
            seen = ", ".join(f"{c.topic} ({c.msgtype})" for c in connections) or "none"
            what = "no JointState or JointTrajectory topic" if not fits else "several candidates"
            raise TrajectoryError(
                f"holds {what} ({seen}); "
                + ("name one with --topic NAME" if fits else "record one, or give a CSV"),
                src,
            )
        topic = fits[0]
    chosen = [c for c in connections if c.topic == topic]
    if not chosen:
        raise TrajectoryError(
            f"has no topic {topic!r}; its JointState/JointTrajectory topics: "
            f"{', '.join(fits) or 'none'} (--topic)",
            src,
        )
    if chosen[0].msgtype not in CYCLE_TYPES:
        raise TrajectoryError(
            f"topic {topic!r} carries {chosen[0].msgtype}, not a JointState or JointTrajectory; "
            f"choose one of: {', '.join(fits) or 'none'} (--topic)",
            src,
        )
    return chosen


def _states(messages: list, where: str) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """Names, stamps [ns] and positions of a JointState stream, in stamp order."""
    if not messages:
        raise TrajectoryError("has no messages; record one cycle", where)
    names = tuple(messages[0].name)
    for i, m in enumerate(messages):
        if tuple(m.name) != names or len(m.position) != len(names):
            raise TrajectoryError(
                f"message {i} names joints {list(m.name)} with {len(m.position)} positions, the "
                f"first {list(names)}; every message must give the same joints",
                where,
            )
    ns = np.array([m.header.stamp.sec * NS + m.header.stamp.nanosec for m in messages], np.int64)
    order = np.argsort(ns, kind="stable")
    values = np.array([m.position for m in messages], dtype=float).reshape(len(messages), -1)
    return names, ns[order], values[order]


def _trajectory(messages: list, where: str, max_samples: int):
    """Names, times from start [ns] and positions of the one JointTrajectory."""
    if len(messages) != 1:
        raise TrajectoryError(
            f"holds {len(messages)} JointTrajectory messages, expected one (the cycle)", where
        )
    msg = messages[0]
    names, points = tuple(msg.joint_names), msg.points
    if len(points) > max_samples:
        raise TrajectoryError(
            f"{len(points)} points, more than the {max_samples} accepted; raise --max-samples",
            where,
        )
    if any(len(p.positions) != len(names) for p in points):
        raise TrajectoryError(f"a point does not give one position per joint {names}", where)
    ns = np.array(
        [p.time_from_start.sec * NS + p.time_from_start.nanosec for p in points], np.int64
    )
    values = np.array([p.positions for p in points], dtype=float).reshape(len(points), -1)
    return names, ns, values


def cycle_of(
    names: tuple[str, ...],
    ns: np.ndarray,
    values: np.ndarray,
    where: str,
    closed: bool = False,
    max_samples: int = 250_000,
) -> Trajectory:
    """One cycle on a uniform grid from samples at stamps ``ns`` [ns] (see the module).

    Args:
        closed: the last sample is the next cycle's start (its stamp ends the period).
    """
    if not names:
        raise TrajectoryError("names no joints; record the joints' positions", where)
    if len(ns) > 1 and np.any(np.diff(ns) <= 0):
        raise TrajectoryError(
            "two samples have the same stamp; give each sample its own time", where
        )
    if not closed and repeats_the_start(values):
        closed = True
    t = (ns - ns[0]) / NS
    period = t[-1] if closed else None
    t, values = (t[:-1], values[:-1]) if closed else (t, values)
    if len(t) < MIN_SAMPLES:
        raise TrajectoryError(
            f"{len(t)} samples in one cycle, expected at least {MIN_SAMPLES} (about 4000 suit)",
            where,
        )
    drift = turns(values)
    span = t[-1] + (t[-1] - t[-2]) if period is None else period
    check_one_cycle(t, values - np.multiply.outer(t / span, drift), where)
    dt, _, off = grid_fit(t)
    if np.all(off <= UNIFORM_TOLERANCE * dt):
        return Trajectory(dt, names, values)
    period = len(t) * dt if period is None else period  # the grid's, fitted to every stamp
    n = max(round(period / dt), MIN_SAMPLES)
    if n > max_samples:
        raise TrajectoryError(f"resamples to {n} samples, more than {max_samples}", where)
    grid = uniform_grid(period, period / n)
    return Trajectory(period / n, names, fit_periodic(t, values, period, drift)(grid))


def turns(values: np.ndarray) -> np.ndarray:
    """Per joint, the whole turns 2 pi k [rad] it gains over the cycle where the sample after
    the last (extrapolated) is that many turns from the first within a few steps (a continuous
    joint turning once a cycle), else 0; shape (n_joints,)."""
    gap = 2 * values[-1] - values[-2] - values[0]
    k = np.round(gap / TURN)
    step = np.max(np.abs(np.diff(values, axis=0)), axis=0)
    closes = np.abs(gap - TURN * k) <= CLOSING_STEPS * step + 1e-12
    return np.where(closes, TURN * k, 0.0)


def check_one_cycle(t: np.ndarray, values: np.ndarray, where: str) -> None:
    """Refuse samples that are not one whole cycle: the last far from the first (part of a
    cycle), or a return to the start followed by the same motion again (more than one).

    Distances are per joint in units of its range over the samples, the largest over joints.
    """
    span = np.ptp(values, axis=0)
    scale = np.where(span > STILL, span, np.inf)  # a still joint is no measure
    away = np.max(np.abs(values - values[0]) / scale, axis=1)
    step = float(np.max(np.abs(np.diff(values, axis=0)) / scale)) if len(values) > 1 else 0.0
    near = CLOSING_STEPS * step + 1e-12
    if away[-1] > near:
        raise TrajectoryError(
            f"is not one whole cycle: its last sample (t = {t[-1]:.6g} s) is "
            f"{away[-1]:.1%} of a joint's range from its first, more than a step; record "
            "exactly one cycle (or cut the bag to one)",
            where,
        )
    left = np.flatnonzero(away > 0.5)
    if not left.size:
        return
    close = away <= near
    close[: left[0]] = False
    edges = np.flatnonzero(np.diff(close.astype(np.int8))) + 1  # each run of returns, bounded
    rises, falls = edges[::2].tolist(), [*edges[1::2].tolist(), len(close)]
    for start, stop in zip(rises, falls[: len(rises)], strict=True):
        b = start + int(np.argmin(away[start:stop]))  # the closest return in the run
        rest = len(values) - b
        again = np.max(np.abs(values[b:] - values[:rest]) / scale) if rest else np.inf
        if rest >= MIN_SAMPLES and away[b:].max() > 0.5 and again <= near:
            raise TrajectoryError(
                f"holds more than one cycle: it is back at its first sample at t = {t[b]:.6g} s "
                "and repeats its motion; cut the bag to one cycle",
                where,
            )
