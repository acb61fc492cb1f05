"""Die areas: the windows of samples inside the dies, whose timing the retime keeps.

A die area ``[enter, exit]`` holds the intervals ``enter .. exit - 1`` of a cycle of ``n``
samples, cyclically: ``exit`` may be written past the wrap (``n .. 2n-1``) or below ``enter``.
The wrap-around arithmetic lives here, on :class:`DieArea`, and nowhere else.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import TimingError


@dataclass(frozen=True)
class DieArea:
    """A window of samples inside a die: intervals ``enter .. exit - 1`` (cyclic).

    Attributes:
        enter: sample index where the tool enters, ``0 <= enter < n``.
        exit: sample index where it leaves; ``exit <= enter`` means the window wraps.
    """

    enter: int
    exit: int

    def unwrapped_exit(self, n_samples: int) -> int:
        """``exit`` on the cycle after ``enter``: in ``(enter, enter + n]`` for a valid window
        (an exit written below ``enter`` is moved past the wrap; one written past it is kept)."""
        if self.exit >= n_samples or self.exit > self.enter:
            return self.exit
        return self.exit + n_samples

    def length(self, n_samples: int) -> int:
        """Its number of intervals (Eq. (2) sums them)."""
        return self.unwrapped_exit(n_samples) - self.enter

    def samples(self, n_samples: int) -> np.ndarray:
        """Its sample indices ``enter .. exit`` (ends included), shape (length + 1,)."""
        return np.arange(self.enter, self.unwrapped_exit(n_samples) + 1) % n_samples

    def contains(self, k: np.ndarray | int, n_samples: int) -> np.ndarray:
        """Whether sample index ``k`` (any integer: taken modulo n) is inside, ends included."""
        return (np.asarray(k) - self.enter) % n_samples <= self.length(n_samples)

    def borders(self, start: int, end: int, n_samples: int) -> bool:
        """Whether a district of samples ``start .. end`` starts at this window's exit or ends
        at its enter."""
        return (
            start % n_samples == self.exit % n_samples or end % n_samples == self.enter % n_samples
        )


def check_die_areas(die_areas: list[DieArea], n_samples: int, source: str = "die_areas") -> None:
    """Raise :class:`TimingError` unless the windows are inside the cycle and do not overlap.

    ``enter`` must be a sample of the cycle (``0 .. n-1``); ``exit`` may be written past the wrap
    (``n .. 2n-1``) or below ``enter``; a window spans fewer than ``n`` intervals. An exit past
    the wrap that runs into the next window is reported as outside the cycle (most often a sample
    index of another, longer trajectory), not as an overlap.
    """
    if not die_areas:
        raise TimingError("no die area given; give at least one window [enter, exit]", source)
    order = sorted(die_areas, key=lambda w: w.enter)
    for i, w in enumerate(order):
        next_enter = order[(i + 1) % len(order)].enter + (n_samples if w is order[-1] else 0)
        wrapped_ok = n_samples <= w.exit < w.enter + n_samples
        if not (0 <= w.enter < n_samples and (0 <= w.exit < n_samples or wrapped_ok)) or (
            w.exit >= n_samples and len(order) > 1 and w.exit > next_enter
        ):
            raise TimingError(
                f"window [{w.enter}, {w.exit}] is outside the cycle's samples 0..{n_samples - 1} "
                "(an exit written past the wrap must stay below enter + n and before the next "
                "window's enter); give sample indices of this trajectory",
                source,
            )
        if not 0 < w.length(n_samples) < n_samples:
            raise TimingError(
                f"window [{w.enter}, {w.exit}] spans no interval or the whole cycle; give enter "
                "and exit of a part of it",
                source,
            )
    for i, a in enumerate(order):
        b = order[(i + 1) % len(order)]
        b_enter = b.enter + (n_samples if i == len(order) - 1 else 0)
        if a.unwrapped_exit(n_samples) > b_enter:
            raise TimingError(
                f"windows [{a.enter}, {a.exit}] and [{b.enter}, {b.exit}] overlap; die areas must "
                "not share intervals",
                source,
            )


def die_areas_from_x(tool_x: np.ndarray, ranges: list[tuple[str, float, float]]) -> list[DieArea]:
    """Die-area windows where the tool's x is inside each station's range.

    Args:
        tool_x: the tool frame's x at every sample of the cycle [m], shape (n,).
        ranges: (station name, x_min, x_max) [m], in the order the windows are wanted.

    Returns:
        One window per station: from the first sample inside to the last (cyclically).

    Raises:
        TimingError: the tool never enters a range, enters it more than once, or never leaves.
    """
    out = []
    for name, lo, hi in ranges:
        inside = (tool_x >= lo) & (tool_x <= hi)
        if not inside.any():
            raise TimingError(
                f"station {name!r}: the tool never enters die_area_x = [{lo}, {hi}] (its x runs "
                f"{tool_x.min():.3f} .. {tool_x.max():.3f} m); fix the range or give die_areas",
                "die_area_x",
            )
        if inside.all():
            raise TimingError(
                f"station {name!r}: the tool never leaves die_area_x = [{lo}, {hi}]; narrow it",
                "die_area_x",
            )
        starts = np.nonzero(inside & ~np.roll(inside, 1))[0]
        ends = np.nonzero(inside & ~np.roll(inside, -1))[0]
        if len(starts) != 1:
            raise TimingError(
                f"station {name!r}: the tool enters die_area_x = [{lo}, {hi}] {len(starts)} times "
                f"(at samples {', '.join(map(str, starts[:5]))}); one visit per cycle is expected, "
                "give die_areas as sample windows instead",
                "die_area_x",
            )
        out.append(DieArea(int(starts[0]), int(ends[0])))
    return out
