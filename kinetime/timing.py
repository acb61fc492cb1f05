"""Die areas, districts and the normal-curve allocation of extra time: METHOD.md Eq. (1)-(8).

Sample ``k`` of a cycle of ``n`` samples is at ``k * t_M``; interval ``k`` runs from sample ``k`` to
sample ``k + 1`` (interval ``n - 1`` ends at sample 0 of the next cycle). A die area
``[enter, exit]``
holds the intervals ``enter .. exit - 1`` (cyclically); a district is a maximal run of intervals
outside every die area. Die-area intervals keep ``t_M``; interval ``I`` of district ``k`` becomes
``t_M + dP_k * w_I`` with ``w_I`` the share of the normal curve on its slice of ``[-t_i, t_j]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.special import ndtr

from .errors import TimingError


@dataclass(frozen=True)
class DieArea:
    """A window of samples inside a die: intervals ``enter .. exit - 1`` (cyclic).

    Attributes:
        enter: sample index where the tool enters, ``0 <= enter < n``.
        exit: sample index where it leaves; ``exit <= enter`` means the window wraps.
    """

    enter: int
    exit: int


@dataclass(frozen=True)
class DistrictParams:
    """Shape of one district's time allocation (Eq. (4)-(7)) and its ignored samples.

    Attributes:
        mu: mean of the normal curve, in the units of ``x`` (``-t_i .. t_j``).
        sigma: standard deviation of the curve, same units.
        t_i: the curve's span to the left of 0.
        t_j: the curve's span to the right of 0.
        ignore: samples dropped on the die side of each end of the district before the refit.
        shape: coefficients of the smooth allocation of :func:`smooth_weights` (the optimal
            allocation); when given, they replace the normal curve.
    """

    mu: float = 0.0
    sigma: float = 2.0
    t_i: float = 8.0
    t_j: float = 8.0
    ignore: int = 0
    shape: tuple[float, ...] = ()

    def check(self, label: str) -> None:
        """Raise :class:`TimingError` naming ``label`` when a value is out of range."""
        for name in ("mu", "sigma", "t_i", "t_j"):
            value = getattr(self, name)
            if not np.isfinite(value):
                raise TimingError(f"{label}: {name} = {value} is not finite; give a number")
        if not self.sigma > 0:
            raise TimingError(f"{label}: sigma = {self.sigma} must be > 0")
        if not self.t_i + self.t_j > 0:
            raise TimingError(f"{label}: t_i + t_j = {self.t_i + self.t_j} must be > 0")
        if int(self.ignore) != self.ignore or self.ignore < 0:
            raise TimingError(f"{label}: ignore = {self.ignore} must be a whole number >= 0")


@dataclass(frozen=True)
class District:
    """A run of intervals outside every die area, with its share of the extra time.

    Attributes:
        start: sample index where it starts (a die area's exit).
        end: sample index where it ends, ``start + intervals`` (may exceed n: it wraps).
        intervals: n_k, its number of intervals.
        extra_time: dP_k, Eq. (8) [s].
        params: the allocation's shape and ignored samples.
        weights: w_I, shape (intervals,), summing to 1.
    """

    start: int
    end: int
    intervals: int
    extra_time: float
    params: DistrictParams
    weights: np.ndarray = field(repr=False)

    def interval_indices(self, n_samples: int) -> np.ndarray:
        """Indices of its intervals in the cycle, shape (intervals,)."""
        return np.arange(self.start, self.end) % n_samples


@dataclass(frozen=True)
class Timing:
    """The new time of every sample of one cycle.

    Attributes:
        n_samples: n_M.
        dt: t_M [s].
        line_period: P_S [s].
        die_areas: the windows, in cycle order starting with the user's first.
        districts: in cycle order, the first starting where ``die_areas[0]`` ends.
        intervals: the new intervals, shape (n_samples,) [s]; they sum to P_S.
        times: the new time of each sample, shape (n_samples,) [s]; ``times[0] == 0``.
    """

    n_samples: int
    dt: float
    line_period: float
    die_areas: tuple[DieArea, ...]
    districts: tuple[District, ...]
    intervals: np.ndarray = field(repr=False)
    times: np.ndarray = field(repr=False)

    @property
    def robot_period(self) -> float:
        """P_M = n_M t_M [s], Eq. (1)."""
        return self.n_samples * self.dt

    @property
    def in_die_intervals(self) -> int:
        """n_in, Eq. (2)."""
        return self.n_samples - sum(d.intervals for d in self.districts)

    @property
    def district_time(self) -> float:
        """P_d = P_S - n_in t_M [s], Eq. (3)."""
        return self.line_period - self.in_die_intervals * self.dt

    def ignored_samples(self) -> np.ndarray:
        """Sorted sample indices dropped before the refit, shape (n_ignored,)."""
        return ignored_samples(self.n_samples, self.districts)


def normal_weights(n_intervals: int, params: DistrictParams) -> np.ndarray:
    """Eq. (5), (7): the share of the normal curve's area on each of ``n_intervals`` slices.

    Args:
        n_intervals: n_k, the district's intervals.
        params: mu, sigma, t_i, t_j of the curve.

    Returns:
        w, shape (n_intervals,), ``w >= 0``, ``sum(w) == 1``.
    """
    x = np.linspace(-params.t_i, params.t_j, n_intervals + 1)
    cdf = ndtr((x - params.mu) / params.sigma)
    mass = cdf[-1] - cdf[0]
    if not mass > 1e-300:
        raise TimingError(
            f"the normal curve mu = {params.mu}, sigma = {params.sigma} has no area on "
            f"[-{params.t_i}, {params.t_j}]; move mu inside the span or widen sigma"
        )
    return np.diff(cdf) / mass


def smooth_weights(n_intervals: int, shape: tuple[float, ...] | np.ndarray) -> np.ndarray:
    """A smooth allocation beyond the normal curve: ``w(x) ~ sin^2(pi x) exp(sum c_k P_k(2x-1))``
    at the interval midpoints ``x = (I - 1/2) / n_k``, with Legendre polynomials P_k.

    It is positive, starts and ends at zero with zero slope (so the district joins the die-area
    timing without a jump in the intervals or their rate), and sums to 1.

    Args:
        n_intervals: n_k.
        shape: the coefficients c_k (all zero: a raised-cosine bell).
    """
    x = (np.arange(n_intervals) + 0.5) / n_intervals
    coefficients = np.asarray(shape, dtype=float)
    log = np.polynomial.legendre.legval(2 * x - 1, coefficients) if len(coefficients) else 0 * x
    w = np.sin(np.pi * x) ** 2 * np.exp(log - np.max(log))
    return w / w.sum()


def district_weights(n_intervals: int, params: DistrictParams) -> np.ndarray:
    """The allocation of a district: its smooth shape when given, else the normal curve."""
    if params.shape:
        return smooth_weights(n_intervals, params.shape)
    return normal_weights(n_intervals, params)


def check_die_areas(die_areas: list[DieArea], n_samples: int, source: str = "die_areas") -> None:
    """Raise :class:`TimingError` unless the windows are inside the cycle and do not overlap.

    ``enter`` must be a sample of the cycle (``0 .. n-1``); ``exit`` may be written past the wrap
    (``n .. 2n-1``) or below ``enter``; a window spans fewer than ``n`` intervals.
    """
    if not die_areas:
        raise TimingError("no die area given; give at least one window [enter, exit]", source)
    for w in die_areas:
        wrapped_ok = n_samples <= w.exit < w.enter + n_samples
        if not (0 <= w.enter < n_samples and (0 <= w.exit < n_samples or wrapped_ok)):
            raise TimingError(
                f"window [{w.enter}, {w.exit}] is outside the cycle's samples 0..{n_samples - 1} "
                "(an exit written past the wrap must stay below enter + n); give sample indices "
                "of this trajectory",
                source,
            )
        if not 0 < _unwrapped_exit(w, n_samples) - w.enter < n_samples:
            raise TimingError(
                f"window [{w.enter}, {w.exit}] spans no interval or the whole cycle; give enter "
                "and exit of a part of it",
                source,
            )
    order = sorted(die_areas, key=lambda w: w.enter)
    for i, a in enumerate(order):
        b = order[(i + 1) % len(order)]
        b_enter = b.enter + (n_samples if i == len(order) - 1 else 0)
        if _unwrapped_exit(a, n_samples) > b_enter:
            raise TimingError(
                f"windows [{a.enter}, {a.exit}] and [{b.enter}, {b.exit}] overlap; die areas must "
                "not share intervals",
                source,
            )


def _unwrapped_exit(w: DieArea, n_samples: int) -> int:
    """``exit`` on the cycle after ``enter``: in ``(enter, enter + n]``, or beyond when invalid."""
    if w.exit >= n_samples or w.exit > w.enter:
        return w.exit
    return w.exit + n_samples


def find_districts(die_areas: list[DieArea], n_samples: int) -> list[tuple[int, int]]:
    """The (start, end) of each district, in cycle order after ``die_areas[0]``; ends may wrap."""
    first = die_areas[0]
    order = sorted(die_areas, key=lambda w: (w.enter - first.enter) % n_samples)
    spans = []
    for a, b in zip(order, order[1:] + order[:1], strict=True):
        start = _unwrapped_exit(a, n_samples)
        end = b.enter
        while end < start:
            end += n_samples
        if len(order) == 1:
            end = a.enter + n_samples
        start_mod = start % n_samples
        if end > start:
            spans.append((start_mod, start_mod + (end - start)))
    return spans


def ignored_samples(n_samples: int, districts: tuple[District, ...] | list[District]) -> np.ndarray:
    """Samples dropped on the die side of each district end: ``ignore`` of them at each end."""
    dropped = []
    for d in districts:
        m = int(d.params.ignore)
        if m:
            dropped.append(np.arange(d.start - m + 1, d.start + 1))
            dropped.append(np.arange(d.end, d.end + m))
    if not dropped:
        return np.zeros(0, dtype=int)
    return np.unique(np.concatenate(dropped) % n_samples)


def plan_timing(
    n_samples: int,
    dt: float,
    line_period: float,
    die_areas: list[DieArea],
    params: list[DistrictParams] | None = None,
    default: DistrictParams | None = None,
) -> Timing:
    """Eq. (1)-(8): the new intervals and sample times of one cycle.

    Args:
        n_samples: n_M.
        dt: t_M [s].
        line_period: P_S [s], at least P_M.
        die_areas: the windows; the first one names where district 0 starts.
        params: per district, in cycle order; missing entries take ``default``.
        default: parameters for districts ``params`` does not cover.

    Raises:
        TimingError: bad windows, no district, P_S < P_M, bad parameters, ignored samples that
            would swallow a die area.
    """
    if not (np.isfinite(line_period) and line_period > 0):
        raise TimingError(f"line period P_S = {line_period} must be a positive number of seconds")
    robot_period = n_samples * dt
    if line_period < robot_period * (1 - 1e-12):
        raise TimingError(
            f"line period P_S = {line_period:.6g} s is shorter than the robot's P_M = "
            f"{robot_period:.6g} s; retiming only stretches: give P_S >= P_M"
        )
    check_die_areas(die_areas, n_samples)
    spans = find_districts(die_areas, n_samples)
    if not spans:
        raise TimingError(
            "the die areas cover the whole cycle, no district is left to stretch; leave some "
            "samples outside every window",
            "die_areas",
        )
    params = list(params or [])
    if len(params) > len(spans):
        raise TimingError(
            f"{len(params)} [[districts]] entries given, but the die areas leave {len(spans)} "
            "districts; give one entry per district",
            "districts",
        )
    default = default or DistrictParams()
    params += [default] * (len(spans) - len(params))
    district_intervals = sum(end - start for start, end in spans)
    n_in = n_samples - district_intervals
    p_d = line_period - n_in * dt
    intervals = np.full(n_samples, dt)
    districts = []
    for k, ((start, end), p) in enumerate(zip(spans, params, strict=True)):
        p.check(f"district {k} ({start}..{end})")
        n_k = end - start
        extra = p_d * n_k / district_intervals - n_k * dt
        w = district_weights(n_k, p)
        w.setflags(write=False)
        d = District(start, end, n_k, float(extra), p, w)
        intervals[d.interval_indices(n_samples)] += extra * w
        districts.append(d)
    _check_ignored_fit(die_areas, districts, n_samples)
    times = np.concatenate(([0.0], np.cumsum(intervals)[:-1]))
    intervals.setflags(write=False)
    times.setflags(write=False)
    return Timing(
        n_samples, dt, float(line_period), tuple(die_areas), tuple(districts), intervals, times
    )


def _check_ignored_fit(die_areas: list[DieArea], districts: list[District], n: int) -> None:
    """Ignored samples must leave each die area at least one kept interior sample."""
    for w in die_areas:
        length = _unwrapped_exit(w, n) - w.enter
        taken = sum(
            int(d.params.ignore)
            for d in districts
            if d.start % n == w.exit % n or d.end % n == w.enter % n
        )
        if taken > length - 1:
            raise TimingError(
                f"ignore drops {taken} samples of die area [{w.enter}, {w.exit}], which has only "
                f"{length + 1}; lower ignore below {max(length - 1, 0)} in its districts",
                "districts",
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
