"""Sampled cyclic trajectories: the CSV format in and out, validated.

A trajectory CSV has a header row, a first column ``t`` [s] on a uniform grid, and one column per
channel (URDF joint names in [m] or [rad], task channels ``x y z`` [m], ``roll pitch yaw`` [rad]).
It holds one cycle; a last row that repeats the first is the start of the next cycle and is dropped
(unless the robot dwells there: then it is a sample of the cycle).
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import TrajectoryError
from ..files import write_text_atomic
from ..reading import MAX_MAGNITUDE

#: Each ``t`` may be off the fitted uniform grid by at most this fraction of one interval
#: (room for CSV rounding, far below any real irregularity).
UNIFORM_TOLERANCE = 0.01

#: Fewest samples a cycle may have (the quintic refit needs more than its degree, the method ~4000).
MIN_SAMPLES = 16

#: A last row equal to the first within this (absolute, per value) is the repeated start.
REPEAT_TOLERANCE = 1e-9

#: The most samples a trajectory (input or output) may have unless the user raises it
#: (``--max-samples``): about 3 GB of working memory on the largest runs.
MAX_SAMPLES = 250_000
#: The most channels (columns after ``t``) of a trajectory: a robot's joints and task channels.
MAX_COLUMNS = 100
#: The most values (rows x columns) of a trajectory, per sample of ``--max-samples``.
MAX_VALUES_PER_SAMPLE = 16
#: The bytes one CSV value may take on average (17 digits, sign, point, exponent, comma).
MAX_CELL_BYTES = 40
#: The header row's most bytes.
MAX_HEADER_BYTES = 65536


@dataclass(frozen=True)
class Trajectory:
    """One cycle of a uniformly sampled trajectory.

    Attributes:
        dt: sampling interval t_M [s].
        names: channel names, in column order.
        values: samples, shape (n_samples, n_channels); read-only.
    """

    dt: float
    names: tuple[str, ...]
    values: np.ndarray

    def __post_init__(self) -> None:
        values = np.array(self.values, dtype=float, copy=True)
        if values.ndim != 2 or values.shape[1] != len(self.names):
            raise TrajectoryError(
                f"values have shape {values.shape}, expected (n_samples, {len(self.names)})"
            )
        values.setflags(write=False)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "names", tuple(self.names))

    @property
    def n_samples(self) -> int:
        """n_M, the samples (and intervals) of one cycle."""
        return self.values.shape[0]

    @property
    def period(self) -> float:
        """P_M = n_M * t_M [s], Eq. (1)."""
        return self.n_samples * self.dt

    @property
    def times(self) -> np.ndarray:
        """Sample times k * t_M [s], shape (n_samples,)."""
        return np.arange(self.n_samples) * self.dt

    def column(self, name: str) -> np.ndarray:
        """The samples of one channel, shape (n_samples,)."""
        return self.values[:, self.names.index(name)]

    def select(self, names: list[str] | tuple[str, ...]) -> Trajectory:
        """A trajectory with only the named channels, in that order."""
        idx = [self.names.index(n) for n in names]
        return Trajectory(self.dt, tuple(names), self.values[:, idx])


def read_trajectory(path: str | Path, max_samples: int = MAX_SAMPLES) -> Trajectory:
    """Read and validate a trajectory CSV.

    Args:
        path: a regular file (not a folder, a FIFO or a device).
        max_samples: the most samples accepted (see :data:`MAX_SAMPLES`).

    Raises:
        TrajectoryError: naming the file and what is wrong with it.
    """
    path = Path(path)
    src = str(path)
    text = _read_text(path, max_samples, src)
    _check_shape(text, max_samples, src)
    try:
        rows = [r for r in csv.reader(io.StringIO(text)) if any(c.strip() for c in r)]
    except csv.Error as exc:
        raise TrajectoryError(f"is not a valid CSV ({exc}); check the quotes", src) from None
    if not rows:
        raise TrajectoryError(
            "the file is empty; expected a header row 't,<channels>' and samples", src
        )
    if len(rows) - 1 > max_samples:
        raise TrajectoryError(
            f"{len(rows) - 1} samples, more than the {max_samples} accepted; resample the cycle "
            "or raise --max-samples",
            src,
        )
    header = [c.strip() for c in rows[0]]
    if header[0] != "t":
        raise TrajectoryError(
            f"the first column is {header[0]!r}, expected 't' (time [s]); put the times first "
            "under a header 't'",
            src,
        )
    if len(header) < 2:
        raise TrajectoryError("there is only the 't' column; add at least one channel column", src)
    seen = set()
    for name in header:
        if not name:
            raise TrajectoryError(
                "a column has an empty name in the header; name every column", src
            )
        if name in seen:
            raise TrajectoryError(f"the column name {name!r} appears twice; name each once", src)
        seen.add(name)
    data = _parse_numbers(rows[1:], len(header), src)
    t = data[:, 0]
    values = data[:, 1:]
    if repeats_the_start(values):
        t, values = t[:-1], values[:-1]
    n = len(t)
    if n < MIN_SAMPLES:
        raise TrajectoryError(
            f"{n} samples in one cycle, expected at least {MIN_SAMPLES} (about 4000 suit)",
            src,
        )
    dt = _uniform_interval(t, src)
    return Trajectory(dt, tuple(header[1:]), values)


def repeats_the_start(values: np.ndarray) -> bool:
    """The last row is the next cycle's first: equal to the first row, and not the end of a
    dwell (a robot that stands still across the cycle's end has its last rows equal too: that
    row is a sample of the cycle, and dropping it would shorten P_M by one interval)."""
    if len(values) < 3:
        return False
    same = np.all(np.abs(values[-1] - values[0]) <= REPEAT_TOLERANCE)
    dwell = np.all(np.abs(values[-2] - values[-1]) <= REPEAT_TOLERANCE)
    return bool(same and not dwell)


def _check_shape(text: str, max_samples: int, src: str) -> None:
    """At most MAX_COLUMNS channels and MAX_VALUES_PER_SAMPLE x ``max_samples`` values, counted
    on the text before it is parsed."""
    first = text[: text.find("\n") if "\n" in text[:MAX_HEADER_BYTES] else MAX_HEADER_BYTES]
    try:
        columns = len(next(csv.reader([first]), [""])) - 1
    except csv.Error:  # named by the parse
        columns = first.count(",")
    if columns > MAX_COLUMNS:
        raise TrajectoryError(
            f"{'over ' if len(first) >= MAX_HEADER_BYTES else ''}{columns} columns after 't', "
            f"more than the {MAX_COLUMNS} channels kinetime retimes in one run; give the "
            "robot's joints or task channels only",
            src,
        )
    rows = text.count("\n") + (not text.endswith("\n"))
    if (rows - 1) * max(columns, 1) > MAX_VALUES_PER_SAMPLE * max_samples:
        raise TrajectoryError(
            f"{rows - 1} rows of {columns} values, more than the {MAX_VALUES_PER_SAMPLE} x "
            f"{max_samples} values accepted; resample the cycle or raise --max-samples",
            src,
        )


def _read_text(path: Path, max_samples: int, src: str) -> str:
    """The file's text, after checking it is a regular file of a plausible size."""
    from ..reading import read_text

    return read_text(
        path,
        MAX_VALUES_PER_SAMPLE * max_samples * MAX_CELL_BYTES + MAX_HEADER_BYTES,
        what="a trajectory CSV",
        error=TrajectoryError,
        bound="resample the cycle or raise --max-samples",
        source=src,
        encoding="utf-8-sig",
    )


#: A number as a CSV cell may write it: ASCII digits, an optional sign, point and exponent
#: (Python's float() would also take "1_000", "inf" and non-ASCII digits).
_NUMBER = re.compile(r"\s*[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\s*", re.ASCII)


#: Every cell at once, joined by NUL (which no number holds): one regular-expression pass.
_NUMBERS = re.compile(f"(?:{_NUMBER.pattern}\x00)*{_NUMBER.pattern}", re.ASCII)


def _parse_numbers(rows: list[list[str]], width: int, src: str) -> np.ndarray:
    """The rows' numbers, shape (len(rows), width); a bad cell is named by :func:`_checked`."""
    if rows and all(len(row) == width for row in rows):
        cells = [cell for row in rows for cell in row]
        if _NUMBERS.fullmatch("\x00".join(cells)):
            try:
                data = np.array([float(cell) for cell in cells]).reshape(len(rows), width)
            except ValueError:  # a NUL inside a cell: named below
                pass
            else:
                if np.all(np.abs(data) <= MAX_MAGNITUDE):
                    return data
    return _checked(rows, width, src)


def _checked(rows: list[list[str]], width: int, src: str) -> np.ndarray:
    """:func:`_parse_numbers` cell by cell, the first bad one refused by its line and column."""
    data = np.empty((len(rows), width))
    for i, row in enumerate(rows):
        line = i + 2
        if len(row) != width:
            raise TrajectoryError(
                f"line {line} has {len(row)} values, expected {width} like the header", src
            )
        for j, cell in enumerate(row):
            if cell.strip().lower().lstrip("+-") in ("nan", "inf", "infinity"):
                raise TrajectoryError(
                    f"line {line}, column {j + 1}: {cell.strip()!r} is not finite; "
                    "every value must be a finite number",
                    src,
                )
            if not _NUMBER.fullmatch(cell):
                raise TrajectoryError(
                    f"line {line}, column {j + 1}: {cell.strip()[:40]!r} is not a number "
                    "(digits, an optional sign, point and exponent)",
                    src,
                )
            data[i, j] = value = float(cell)
            if not abs(value) <= MAX_MAGNITUDE:
                raise TrajectoryError(
                    f"line {line}, column {j + 1}: {cell.strip()!r} is out of range (at most "
                    f"{MAX_MAGNITUDE:g} in size: seconds, metres or radians)",
                    src,
                )
    return data


def grid_fit(t: np.ndarray) -> tuple[float, float, np.ndarray]:
    """The uniform grid t0 + k dt fitted to ``t`` (least squares): dt [s], t0 [s] and each
    time's distance from it [s], shape (len(t),)."""
    k = np.arange(len(t), dtype=float)
    dt, t0 = np.polyfit(k, t, 1)
    return float(dt), float(t0), np.abs(t - (t0 + k * dt))


def _uniform_interval(t: np.ndarray, src: str) -> float:
    """The interval of the uniform grid fitted to ``t`` (least squares), checked against it."""
    dt, _, off = grid_fit(t)
    if not dt > 0:
        raise TrajectoryError("'t' does not increase; the times must rise by a constant step", src)
    worst = int(np.argmax(off))
    if off[worst] > UNIFORM_TOLERANCE * dt:
        raise TrajectoryError(
            f"'t' is not uniformly spaced: t = {t[worst]:.9g} at line {worst + 2} is "
            f"{off[worst]:.3g} s off the grid of step {dt:.9g} s (tolerance "
            f"{UNIFORM_TOLERANCE:.0%} of a step); resample the trajectory on a uniform grid",
            src,
        )
    return float(dt)


def format_csv(traj: Trajectory, t: np.ndarray | None = None) -> str:
    """The CSV text of a trajectory (``t`` defaults to k * dt), with the digits that read back
    to the same float (17 significant): rounding would be amplified by the third derivative."""
    times = traj.times if t is None else np.asarray(t, dtype=float)
    table = np.column_stack([times, traj.values])
    row = ",".join(["%.17g"] * table.shape[1])  # as numpy's savetxt writes it, faster
    lines = [",".join(("t",) + traj.names), *(row % tuple(r) for r in table.tolist())]
    return "\n".join(lines) + "\n"


def write_trajectory(path: str | Path, traj: Trajectory) -> None:
    """Write a trajectory CSV atomically (the file appears whole or not at all)."""
    write_text_atomic(Path(path), format_csv(traj))
