"""Die areas, districts and the allocation of extra time: METHOD.md Eq. (1)-(8).

Sample ``k`` of a cycle of ``n`` samples is at ``k * t_M``; interval ``k`` runs from sample ``k`` to
sample ``k + 1`` (interval ``n - 1`` ends at sample 0 of the next cycle). A die area
``[enter, exit]`` (:mod:`kinetime.method.die_area`) holds the intervals ``enter .. exit - 1``
(cyclically); a district is a maximal run of intervals
outside every die area. Die-area intervals keep ``t_M``; interval ``I`` of district ``k`` becomes
``t_M + dP_k * w_I``. The weights ``w_I`` come from the district's :class:`Shape`: the paper's
:class:`NormalCurve` (the share of the normal curve on each slice of ``[-t_i, t_j]``), or any
other allocation's shape (see :mod:`kinetime.allocation`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np
from scipy.special import ndtr

from ..errors import TimingError
from .die_area import DieArea, check_die_areas, die_areas_from_x

__all__ = [
    "DieArea",
    "District",
    "DistrictParams",
    "NormalCurve",
    "Shape",
    "Timing",
    "check_die_areas",
    "die_areas_from_x",
    "find_districts",
    "ignored_samples",
    "normal_weights",
    "plan_timing",
]


@runtime_checkable
class Shape(Protocol):
    """How one district shares its extra time among its intervals: one type per allocation.

    Attributes:
        kind: the allocation's name (``--allocation``), written as the district's ``allocation``.
    """

    kind: ClassVar[str]

    def weights(self, n_intervals: int) -> np.ndarray:
        """w_I, shape (n_intervals,), ``w >= 0``, ``sum(w) == 1``."""
        ...

    def check(self, label: str) -> None:
        """Raise :class:`TimingError` naming ``label`` when a value is out of range."""
        ...

    def report(self) -> dict:
        """Its parameters, JSON-ready (the district's report fields)."""
        ...

    def text(self) -> str:
        """Its parameters in a few words, for ``report.txt``."""
        ...


@dataclass(frozen=True)
class NormalCurve:
    """The paper's allocation, Eq. (4)-(7): the normal curve on ``[-t_i, t_j]``.

    Attributes:
        mu: mean of the normal curve, in the units of ``x`` (``-t_i .. t_j``).
        sigma: standard deviation of the curve, same units.
        t_i: the curve's span to the left of 0.
        t_j: the curve's span to the right of 0.
    """

    kind: ClassVar[str] = "normal"

    mu: float = 0.0
    sigma: float = 2.0
    t_i: float = 8.0
    t_j: float = 8.0

    def weights(self, n_intervals: int) -> np.ndarray:
        """Eq. (5), (7): see :func:`normal_weights`."""
        return normal_weights(n_intervals, self)

    def check(self, label: str) -> None:
        for name in ("mu", "sigma", "t_i", "t_j"):
            value = getattr(self, name)
            if not np.isfinite(value):
                raise TimingError(f"{label}: {name} = {value} is not finite; give a number")
        if not self.sigma > 0:
            raise TimingError(f"{label}: sigma = {self.sigma} must be > 0")
        if not self.t_i + self.t_j > 0:
            raise TimingError(f"{label}: t_i + t_j = {self.t_i + self.t_j} must be > 0")

    def report(self) -> dict:
        return {"mu": self.mu, "sigma": self.sigma, "t_i": self.t_i, "t_j": self.t_j}

    def text(self) -> str:
        return (
            f"normal curve mu {self.mu:.2f} sigma {self.sigma:.3f} t_i {self.t_i:.2f} "
            f"t_j {self.t_j:.2f}"
        )


@dataclass(frozen=True, init=False)
class DistrictParams:
    """One district's allocation: the shape of its increments and its ignored samples.

    ``DistrictParams(mu, sigma, t_i, t_j, ignore)`` is the paper's normal curve (each argument
    defaulting to :class:`NormalCurve`'s); ``DistrictParams(shape=..., ignore=...)`` any other
    allocation's shape.

    Attributes:
        shape: the allocation's shape (:class:`NormalCurve` or another :class:`Shape`).
        ignore: samples dropped on the die side of each end of the district before the refit.
    """

    shape: Shape
    ignore: int

    def __init__(
        self,
        mu: float | None = None,
        sigma: float | None = None,
        t_i: float | None = None,
        t_j: float | None = None,
        ignore: int = 0,
        *,
        shape: Shape | None = None,
    ) -> None:
        curve = {"mu": mu, "sigma": sigma, "t_i": t_i, "t_j": t_j}
        given = {k: v for k, v in curve.items() if v is not None}
        if shape is not None and given:
            raise TypeError(f"give either the normal curve's {sorted(given)} or a shape, not both")
        object.__setattr__(self, "shape", shape if shape is not None else NormalCurve(**given))
        object.__setattr__(self, "ignore", ignore)

    def check(self, label: str) -> None:
        """Raise :class:`TimingError` naming ``label`` when a value is out of range."""
        self.shape.check(label)
        if int(self.ignore) != self.ignore or self.ignore < 0:
            raise TimingError(f"{label}: ignore = {self.ignore} must be a whole number >= 0")

    def report(self) -> dict:
        """The shape's report fields and ``ignore``, JSON-ready."""
        return {**self.shape.report(), "ignore": int(self.ignore)}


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

    def end_sample(self, n_samples: int) -> int:
        """``end`` as a sample of the cycle (``n`` itself when the district ends at the wrap)."""
        return self.end if self.end == n_samples else self.end % n_samples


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

    def die_area_samples(self) -> np.ndarray:
        """Sorted indices of the samples inside the die areas (ends included), shape (m,)."""
        return np.unique(np.concatenate([w.samples(self.n_samples) for w in self.die_areas]))

    def time_of(self, k: int) -> float:
        """The new time of sample index ``k``, which may be past the wrap (``k >= n``) [s]."""
        turns, sample = divmod(int(k), self.n_samples)
        return float(self.times[sample] + turns * self.line_period)


def normal_weights(n_intervals: int, params: NormalCurve) -> np.ndarray:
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


def find_districts(die_areas: list[DieArea], n_samples: int) -> list[tuple[int, int]]:
    """The (start, end) of each district, in cycle order after ``die_areas[0]``; ends may wrap."""
    first = die_areas[0]
    order = sorted(die_areas, key=lambda w: (w.enter - first.enter) % n_samples)
    spans = []
    for a, b in zip(order, order[1:] + order[:1], strict=True):
        start = a.unwrapped_exit(n_samples)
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
    _check_line_period(line_period, n_samples * dt)
    check_die_areas(die_areas, n_samples)
    spans = find_districts(die_areas, n_samples)
    params = _district_params(len(spans), params, default)
    district_intervals = sum(end - start for start, end in spans)
    n_in = n_samples - district_intervals
    p_d = line_period - n_in * dt
    intervals = np.full(n_samples, dt)
    districts = []
    for k, ((start, end), p) in enumerate(zip(spans, params, strict=True)):
        p.check(f"district {k} ({start}..{end})")
        n_k = end - start
        extra = p_d * n_k / district_intervals - n_k * dt
        w = p.shape.weights(n_k)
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


def _district_params(
    n_districts: int, params: list[DistrictParams] | None, default: DistrictParams | None
) -> list[DistrictParams]:
    """One entry per district: ``params``, then ``default`` (or the defaults) for the rest.

    Raises:
        TimingError: no district (the die areas cover the cycle), or more entries than districts.
    """
    if not n_districts:
        raise TimingError(
            "the die areas cover the whole cycle, no district is left to stretch; leave some "
            "samples outside every window",
            "die_areas",
        )
    params = list(params or [])
    if len(params) > n_districts:
        raise TimingError(
            f"{len(params)} [[districts]] entries given, but the die areas leave {n_districts} "
            "districts; give one entry per district",
            "districts",
        )
    return params + [default or DistrictParams()] * (n_districts - len(params))


def _check_line_period(line_period: float, robot_period: float) -> None:
    """P_S must be a positive time, at least P_M [s]: retiming only stretches."""
    if not (np.isfinite(line_period) and line_period > 0):
        raise TimingError(f"line period P_S = {line_period} must be a positive number of seconds")
    if line_period < robot_period * (1 - 1e-12):
        raise TimingError(
            f"line period P_S = {line_period:.6g} s is shorter than the robot's P_M = "
            f"{robot_period:.6g} s; retiming only stretches: give P_S >= P_M"
        )


def _check_ignored_fit(die_areas: list[DieArea], districts: list[District], n: int) -> None:
    """Ignored samples must leave each die area at least one kept interior sample."""
    for w in die_areas:
        length = w.length(n)
        taken = sum(int(d.params.ignore) for d in districts if w.borders(d.start, d.end, n))
        if taken > length - 1:
            raise TimingError(
                f"ignore drops {taken} samples of die area [{w.enter}, {w.exit}], which has only "
                f"{length + 1}; lower ignore below {max(length - 1, 0)} in its districts",
                "districts",
            )
