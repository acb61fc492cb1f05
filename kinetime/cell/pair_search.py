"""One robot-other pair's closest approach over a sweep's samples, by branch and bound on its
screening bounds (:mod:`~kinetime.cell.screen`), and the local minima its refinement in
continuous time starts from (:mod:`~kinetime.cell.refine`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .refine import local_minima
from .span_bound import SpanTree, sweeps_a_box

#: Exact distances are computed where a pair's screening bound is below margin + NEAR [m].
NEAR = 0.30
#: A non-convex mesh is queried exactly where its hull's distance is below margin + BAND [m].
BAND = 0.05
#: The refined sweep's sampled minimum is exact to this [m]: a plateau of distances equal to
#: within it (a body beside a die, drifting by rounding) is measured once, not sample by sample.
EXACT_TOLERANCE = 1e-10


class PairSearch:
    """One robot-other pair: its bounds, its cached hull distances, the distance at any sample.

    Samples where neither body moved since the previous one form a run with one distance (a
    static pair is measured once). A hull distance measured at one sample bounds it at the
    others: it changes by no more than the two bodies move in between (``reach``, the
    cumulative motion [m], shape (n,)); runs and reach are made only for a pair that has
    samples to search."""

    def __init__(self, scene, place, exact, ab, need, bound, slack, screen) -> None:
        (a, b), self.still, self.motion = ab, screen.still, screen.motion
        self.scene, self.place, self.exact = scene, place, exact
        self.a, self.b, self.need, self.bound, self.slack = a, b, need, bound, slack
        self.tolerance = 0.0
        self.give_up = -np.inf  # stop once an exact distance is below this [m]
        self.cap = np.inf  # stop once every bound is above this [m]
        ba, bb = scene.tracks[a].body, scene.tracks[b].body
        self.bodies = (ba, bb)
        self.two_level = not (ba.convex and bb.convex)
        self.hulls: dict[int, float] = {}
        self.floor, self.full = np.inf, None  # bounds above floor may be partial (full() not)

    def _runs(self) -> None:
        """The run of every sample, the first sample of every run, and the reach."""
        a, b, n = self.a, self.b, len(self.bound)
        self.reach = np.concatenate([[0.0], np.cumsum(self.motion(a) + self.motion(b))])
        moved = np.ones(n, dtype=bool)
        moved[1:] = ~(self.still[a] & self.still[b])
        self.run = np.cumsum(moved) - 1  # run of every sample
        self.starts = np.append(np.nonzero(moved)[0], n)  # first sample of every run

    def _run_slack(self, firsts: np.ndarray) -> np.ndarray:
        """Per run starting at ``firsts``, how far the distance can fall between its samples
        and their neighbours [m]: the most the two bodies move over an interval next to one of
        its samples (the global slack at the ends of the period, where the refinement's bracket
        crosses the wrap)."""
        steps = np.diff(self.reach)  # (n - 1,): the interval from sample k to k + 1
        near = np.full(len(self.reach), self.slack)
        near[1:-1] = np.maximum(steps[:-1], steps[1:])
        return np.maximum.reduceat(near, self.starts[:-1])[self.run[firsts]]

    def distance(self, k: int, hull: bool) -> float:
        """The distance at sample k: the hull's, or the exact geometry's."""
        (ba, bb), a, b = self.bodies, self.a, self.b
        return self.exact.at_samples(a, ba, b, bb, k, hull=hull or not self.two_level)

    def closest(self, threshold: float) -> tuple[float, int, dict[int, float], bool]:
        """Branch and bound over the samples: the smallest distance, its sample, the distances
        evaluated, and whether the figure is on the exact geometry.

        The run with the lowest lower bound is measured next: first its hull (a non-convex
        mesh's exact distance follows where the hull is below ``threshold`` [m]); every hull
        distance raises the bounds of all the other runs by what the bodies cannot move in
        between; beside a die riding its stroke, a whole span of runs is bounded by one query
        (:class:`~.span_bound.SpanTree`). It stops when the lowest bound exceeds the best
        found, or margin + NEAR (+ the slack that lets the refinement see every sample around
        the minimum: each run's own in a refined sweep, to :data:`EXACT_TOLERANCE`), or once
        a distance on the exact geometry is below ``give_up`` (the figure then an upper bound
        of the minimum: all a search needs of a pair that rules its candidate out), or once
        every bound is above ``cap`` after one figure (the figure then above the cap too:
        all a search for the worst pair needs of a pair above a figure it has)."""
        bound, need, slack = self.bound, self.need, self.slack
        cand = np.nonzero(bound <= need + NEAR + slack)[0]
        if not len(cand):
            return self._far(threshold)
        self._runs()
        runs = self.run[cand]  # nondecreasing: each run once, in order
        firsts = self.starts[runs[np.r_[True, runs[1:] != runs[:-1]]]]
        low = bound[firsts].astype(float)  # lower bounds of the runs' distances
        hull_known = np.zeros(len(firsts), dtype=bool)
        reach = self.reach[firsts]
        best, best_k, values, on_mesh = np.inf, int(firsts[0]), {}, {}
        exact = self.tolerance == 0  # a refined sweep (a search's sweeps as they were)
        run_slack = self._run_slack(firsts) if exact else slack
        bar, pad = self._bar(best, run_slack)
        spans = (
            SpanTree(self, firsts, threshold, need + NEAR) if exact and sweeps_a_box(self) else None
        )
        while True:
            key = low - pad
            i = int(np.argmin(key))
            least = float(key[i])
            if not math.isfinite(least) or (values and least > bar):
                break
            pad_i = float(pad[i] if isinstance(pad, np.ndarray) else pad)
            if spans is not None and spans.split(i, low) and low[i] - pad_i > bar:
                continue  # the new span's bound lifts run i over the bar: measured no more
            k = int(firsts[i])
            level = least + pad_i + EXACT_TOLERANCE if exact else -np.inf
            d = self._measure(i, k, (low, hull_known, reach), threshold, level)
            if d is None:
                continue
            values.update(dict.fromkeys(range(k, int(self.starts[self.run[k] + 1])), d))
            on_mesh[k] = not self.two_level or not (self.hulls[int(self.run[k])] >= threshold)
            low[i] = np.inf
            if d < best:
                best, best_k = d, k
                if d < self.give_up and on_mesh[k]:
                    break
                bar, pad = self._bar(best, run_slack)
                if spans is not None:
                    spans.close(low, best - EXACT_TOLERANCE)
        return best, best_k, values, on_mesh[best_k]

    def _measure(self, i: int, k: int, state, threshold: float, level: float) -> float | None:
        """Run i's next figure (k its first sample): its hull, which raises every run's bound
        (``state``: the runs' bounds, whether their hulls are known, their reach), then for a
        mesh under ``threshold`` [m] its exact distance, at once while the hull is at most
        ``level`` [m] (the run still the lowest), else None (the next pick decides)."""
        low, hull_known, reach = state
        if hull_known[i]:
            return self.distance(k, hull=False)
        d = self._hull(k)
        np.maximum(low, d - np.abs(reach - reach[i]), out=low)
        hull_known[i] = True
        if not (self.two_level and d < threshold):
            return d
        low[i] = d
        return self.distance(k, hull=False) if d <= level else None

    def _far(self, threshold: float) -> tuple[float, int, dict[int, float], bool]:
        """:meth:`closest` of a pair whose bound never comes within margin + NEAR (+ slack):
        the hull distance at the first sample of the run where the bound is least (every
        sample of that run has that distance; the figure is never refined)."""
        if self.bound.min() > self.floor:  # the least may be where the box was not measured
            self.bound, self.floor = self.full(), np.inf
        k = run_start(self.still[self.a], self.still[self.b], int(np.argmin(self.bound)))
        d = self.distance(k, hull=True)
        return d, k, {k: d}, not self.two_level or not (d >= threshold)

    def _bar(self, best: float, run_slack: np.ndarray) -> tuple[float, np.ndarray | float]:
        """The lower bound above which no sample is measured, and the slack it is raised by:
        the best distance found less :data:`EXACT_TOLERANCE` plus the refinement's slack, each
        run's own (the refined sweep measures every sample whose neighbourhood may reach below
        the best), the pair's while the best is above margin + NEAR (the cap); for a search's
        sweep (``tolerance`` > 0), the best less the tolerance while it is positive (a
        penetration is measured whole, to the pair's slack)."""
        top = min(best, self.need + NEAR, self.cap)
        if self.tolerance > 0:
            return (
                (top - self.tolerance, 0.0) if top > self.tolerance else (max(top, 0.0), self.slack)
            )
        return max(top, 0.0) - EXACT_TOLERANCE, run_slack if best < self.need + NEAR else self.slack

    def _hull(self, k: int) -> float:
        """The hull distance at sample k (cached per run)."""
        r = int(self.run[k])
        if r not in self.hulls:
            self.hulls[r] = self.distance(k, hull=True)
        return self.hulls[r]


@dataclass
class Found:
    """A pair's branch and bound: its best sample and the local minima to refine.

    Attributes:
        a, b: the bodies' track indices.
        need: the pair's margin [m].
        best: the smallest sampled distance [m], at sample ``best_k``.
        on_mesh: that figure is on the exact geometry.
        refined: the pair came within margin + NEAR and is refined in continuous time.
        picks: (sample, distance) of the local minima to refine.
        threshold: a mesh pair's exact geometry is measured below this [m].
        excluded: a rule drops the pair.
    """

    a: int
    b: int
    need: float
    best: float
    best_k: int
    on_mesh: bool
    refined: bool
    picks: list[tuple[int, float]]
    threshold: float
    excluded: bool


def make_pair(
    context,
    key,
    coarse: np.ndarray | None = None,
    floor: float = np.inf,
    slack_up: float | None = None,
) -> PairSearch:
    """A pair's bounds at every sample (coarse, then the chains where the coarse bound comes
    within margin + NEAR) and its search state. A ``coarse`` bound given may be partial above
    ``floor`` (:meth:`Screen.against`). The slack (what the two bodies move at most from one
    sample to the next) is made only if the bounds come within margin + NEAR + ``slack_up``, an
    upper bound of it (else the pair is far and the slack plays no part)."""
    scene, place, exact, screen = context
    a, b, need = key
    bound = screen.coarse(a, [b])[0] if coarse is None else coarse
    near = np.nonzero(bound < need + NEAR)[0]
    if len(near):
        bound[near] = screen.fine(a, b, near)
    far = slack_up is not None and len(bound) and bound.min() > need + NEAR + slack_up
    slack = slack_up if far else screen.step(a) + screen.step(b)
    pair = PairSearch(scene, place, exact, (a, b), need, bound, slack, screen)
    if floor < np.inf:
        pair.floor, pair.full = floor, lambda: make_pair(context, key).bound
    return pair


def search_pair(pair: PairSearch, threshold: float, excluded: bool, refine: bool = True) -> Found:
    """A pair's branch and bound, and the local minima its refinement will search around."""
    best, best_k, evaluated, on_mesh = pair.closest(threshold)
    refined = refine and best < pair.need + NEAR
    picks = []
    if refined:
        picks = [(k, evaluated[k]) for k in local_minima(evaluated, best + pair.slack)]
    return Found(
        pair.a, pair.b, pair.need, best, best_k, on_mesh, refined, picks, threshold, excluded
    )


def far_pair(context, key, bound: np.ndarray, threshold: float, excluded: bool, refine=True):
    """:func:`search_pair` of a pair whose full bound (not partial, :meth:`Screen.against`)
    stays above margin + NEAR + its slack at every sample, without a search state: the hull
    distance at the first sample of the run where the bound is least (as
    :meth:`PairSearch.closest` finds it)."""
    scene, _place, exact, screen = context
    a, b, need = key
    k = run_start(screen.still[a], screen.still[b], int(np.argmin(bound)))
    ba, bb = scene.tracks[a].body, scene.tracks[b].body
    d = exact.at_samples(a, ba, b, bb, k, hull=True)
    on_mesh = (ba.convex and bb.convex) or not (d >= threshold)
    refined = refine and d < need + NEAR
    picks = [(k, d)] if refined else []
    return Found(a, b, need, d, k, on_mesh, refined, picks, threshold, excluded)


def run_start(still_a: np.ndarray, still_b: np.ndarray, k: int) -> int:
    """The first sample of the run holding sample k: where either body last moved
    (``still_*[j]``: the body stands still from sample j to j + 1)."""
    moved = ~(still_a[:k] & still_b[:k])  # moved[j]: at sample j + 1
    return int(np.nonzero(moved)[0][-1]) + 1 if moved.any() else 0
