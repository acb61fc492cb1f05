"""The largest value of an objective on a cyclic grid, by branch and bound: the result of an
exhaustive search of the grid without evaluating most of it.

The grid is ``n`` angles ``k * 360 / n`` [deg] (a robot's offset as an angle of the line period).
Some values are known cheaply (``fixed``: not NaN); each of the others costs an exact evaluation,
which also gives an upper bound of the objective at every index (for a clearance: the binding
pair at the binding time, its bodies moved as far as they can between the two angles). The
index with the highest bound is evaluated next, until no index's bound is above the best value
known plus ``tolerance``: the best then lies within ``tolerance`` of the grid's maximum.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .circle import farthest_end


@dataclass
class GridSearch:
    """What is known of the objective on the grid.

    Attributes:
        evaluate: ``evaluate(k, enough) -> (value, ceiling)``: the objective at index k [m]
            (expensive; exact, or once shown below ``enough`` an upper bound of it below
            ``enough``) and an upper bound of it at every index, (n,).
        fixed: (n,) the values known without ``evaluate`` (NaN where not).
        bound: (n,) upper bounds of the values known without ``evaluate`` (None: none).
        certify: ``certify(k) -> bool``: True only where the value at index k is >= 0, shown
            more cheaply than by ``evaluate`` (from lower bounds; None: never tried).
        decide: ``decide(k, exact) -> (sign, ceiling)``: whether the value at index k is
            >= 0, more cheaply than by ``evaluate`` (``sign`` >= 0 exactly where it is; an
            upper bound of the value either way), and upper bounds at every index (None:
            ``evaluate``); ``exact`` False where the probe is far from every other (a range
            end's bracketing), so that what it measures besides the sign helps no other.
        evaluated: index -> its exact value, for every ``evaluate`` call made.
        decided: index -> the figure ``decide`` gave there.
    """

    evaluate: Callable[[int], tuple[float, np.ndarray]]
    fixed: np.ndarray
    bound: np.ndarray | None = None
    certify: Callable[[int], bool] | None = None
    decide: Callable[[int, bool], tuple[float, np.ndarray]] | None = None
    evaluated: dict[int, float] = field(default_factory=dict)
    decided: dict[int, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.open = np.isnan(self.fixed)  # not known yet
        self.known = np.where(self.open, -np.inf, self.fixed)  # exact values, -inf if unknown
        self.bounded = np.zeros(self.n, dtype=bool)  # known only as an upper bound (below all)
        self.ceiling = np.where(self.open, np.inf, self.fixed)
        if self.bound is not None:
            self._lower(np.asarray(self.bound, dtype=float))

    @property
    def n(self) -> int:
        return len(self.fixed)

    def at(self, k: int, enough: float = -np.inf) -> float:
        """The value at index k (cyclic), evaluated if not known: exact, or once shown below
        ``enough`` an upper bound of it below ``enough``."""
        k = int(k) % self.n
        if self.open[k] or (self.bounded[k] and self.known[k] >= enough):
            value, ceiling = self.evaluate(k, enough)
            self.evaluated[k] = float(value)
            self._lower(ceiling)
            self.open[k], self.bounded[k] = False, value < enough
            self.known[k] = self.ceiling[k] = float(value)
        return float(self.known[k])

    def _lower(self, ceiling: np.ndarray) -> None:
        """The open indices' bounds brought down to ``ceiling`` where it is lower."""
        self.ceiling = np.where(self.open, np.minimum(self.ceiling, ceiling), self.ceiling)

    def sign_at(self, k: int, exact: bool = True) -> bool:
        """Whether the value at index k is >= 0 (the bounds decide it when they can;
        ``exact``: as ``decide`` takes it)."""
        k = int(k) % self.n
        if self.open[k] and self.ceiling[k] < 0:
            return False
        if self.open[k] and self.certify is not None and self.certify(k):
            return True
        if self.open[k] and self.decide is not None:
            sign, ceiling = self.decide(k, exact)
            self._lower(ceiling)
            self.decided[k] = float(sign)
            return sign >= 0
        return self.at(k, 0.0) >= 0

    def estimate(self, k: int) -> float:
        """The value at index k as far as it is known [m]: where evaluated, its value (exact,
        or an upper bound where the evaluation stopped early), else the figure a decision made
        there, else its upper bound."""
        k = int(k) % self.n
        if not self.open[k]:
            return float(self.known[k])
        return self.decided.get(k, float(self.ceiling[k]))

    def maximise(
        self, tolerance: float, start: Sequence[int] = (), floor: float | None = None
    ) -> int | None:
        """The index of the largest value (the lowest index among equals), within ``tolerance``
        [m] of the grid's maximum.

        An evaluation may stop once it shows its value below the best known (and ``floor``):
        that index can no longer be the result.

        Args:
            tolerance: how far below the grid's maximum the result may be [m].
            start: indices evaluated first (a previous search's best).
            floor: stop, returning None, once no index can reach this value [m] (None: never).
        """
        least = -np.inf if floor is None else floor
        for k in start:
            self.at(k, max(self.known.max(), least))
        while self.open.any():
            k = int(np.argmax(np.where(self.open, self.ceiling, -np.inf)))
            if floor is not None and max(self.ceiling[k], self.known.max()) < floor:
                return None
            if self.ceiling[k] <= self.known.max() + tolerance:
                break
            self.at(k, max(self.known.max(), least))
        if floor is not None and self.known.max() < floor:
            return None
        return int(np.argmax(self.known))

    def edge(self, inside: int, direction: int, step: int, other: int | None = None) -> int:
        """The last index from ``inside`` (value >= 0) in ``direction`` (+1 or -1) where the
        value stays >= 0: bracketed in steps of ``step`` indices that double (each probe a
        sign alone: ``decide``'s ``exact`` False), then narrowed to one index, each probe
        where the line through the two sides' figures crosses 0 (:meth:`_between`), or at
        the middle after a probe that did not halve the bracket (so it takes at most twice a
        bisection's probes). Where the value crosses 0 once in the bracket, this is the index
        a bisection finds. It stops one index short of a whole turn from ``inside`` and, where
        given, of ``other`` (the range's other end moved a turn on): a range never spans a
        whole turn. Returns an index not wrapped (it may be < 0 or >= n)."""
        stop = farthest_end(inside, direction, self.n, 1, other)
        good, bad = inside, None
        while bad is None:
            if good == stop:
                return good
            probe = good + direction * step
            probe = min(probe, stop) if direction > 0 else max(probe, stop)
            if self.sign_at(probe, exact=False):  # far apart: a sign is all it gives
                good, step = probe, 2 * step
            else:
                bad = probe
        halved = True  # the last probe at least halved the bracket
        while abs(bad - good) > 1:
            width = abs(bad - good)
            mid = self._between(good, bad) if halved else (good + bad) // 2
            if self.sign_at(mid):
                good = mid
            else:
                bad = mid
            halved = 2 * abs(bad - good) <= width
        return good

    def _between(self, good: int, bad: int) -> int:
        """The next probe strictly between ``good`` (value >= 0) and ``bad`` (< 0): where the
        line through their :meth:`estimate` crosses 0 (a clearance near a range end is
        nearly linear in the offset), else their midpoint."""
        high, low = self.estimate(good), self.estimate(bad)
        if not (np.isfinite(high) and np.isfinite(low) and high >= 0 > low):
            return (good + bad) // 2
        mid = good + int(round((bad - good) * high / (high - low)))
        return min(max(mid, min(good, bad) + 1), max(good, bad) - 1)
