"""Standard II: the FCL distance sweep over one line period.

Every body of the retimed robot against every die (the upper dies at their press height at that
moment) and every body of each neighbour (at its time-shifted pose). The sweep screens all pairs at
all samples at once (:mod:`~kinetime.cell.screen`: bounding spheres, then sphere chains and the
dies' oriented boxes), so coal's distance runs only where a pair comes within :data:`NEAR`
of its margin. A mesh is measured first by its convex hull (``coal.Convex``, GJK: a lower bound of
the mesh's distance, and the exact one for a convex mesh); the exact mesh is queried only where
the hull comes within :data:`BAND` of the margin. Around each pair's closest sample the sweep
refines in continuous time. A pair that never comes that near is reported with its distance at its
closest screened sample (the hull's, for a mesh: never more than the mesh's); the worst pair's
figure is always on the exact geometry.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..progress import Progress
from .distance import Distance
from .interference import interference
from .managers import manager_minimum
from .model import PairRule
from .pair_search import BAND, NEAR, Found, PairSearch, far_pair, make_pair, search_pair
from .refine import refine_all
from .rules import pair_rule, rule_margin
from .scene import Scene
from .screen import Screen

__all__ = [
    "NEAR",
    "PairResult",
    "SweepResult",
    "interference",
    "manager_minimum",
    "pair_rule",
    "sweep",
]

#: Without refinement (a phase or shift search's sweeps), a pair's minimum is found to this [m].
SEARCH_TOLERANCE = 1e-3


@dataclass(frozen=True)
class PairResult:
    """The closest approach of one body pair over the line period.

    Attributes:
        a: the robot's body.
        b: the other body ("press-1/press-1.upper_die", "feeder-left/boom").
        clearance: the smallest distance [m]; negative is a penetration of that depth.
        time: when [s], in line time.
        margin: the clearance this pair needs [m].
        excluded: a rule drops the pair from standard II.
        exact: False when the pair never came within NEAR of its margin: the figure is then
            the minimum over the samples, not refined between them.
        measured: "exact" (primitives, convex meshes, or the exact mesh at the minimum) or
            "hull" (a mesh's hull never came within BAND of the margin: the figure is the hull's
            distance, a lower bound of the mesh's).
    """

    a: str
    b: str
    clearance: float
    time: float
    margin: float
    excluded: bool
    exact: bool
    measured: str = "exact"

    @property
    def ok(self) -> bool:
        return self.excluded or self.clearance >= self.margin


@dataclass(frozen=True)
class SweepResult:
    """Standard II over one line period.

    Attributes:
        pairs: every robot-other pair, worst first.
        samples: the sweep's samples.
        exact_queries: coal distance queries, all kinds.
        margin: the safety margin [m].
        rules: the pair rules applied.
        mesh_queries: of those, queries on non-convex meshes' exact triangles.
        geometry: body label -> what it was measured with ("box", "cylinder", "sphere",
            "convex mesh (n triangles)", "hull + mesh (n triangles)").
        interference: the interference diagram's data when the sweep was asked for it
            (:func:`interference`), else None.
    """

    pairs: list[PairResult]
    samples: int
    exact_queries: int
    margin: float
    rules: tuple[PairRule, ...] = field(default=())
    mesh_queries: int = 0
    geometry: dict[str, str] = field(default_factory=dict)
    interference: dict | None = None

    @property
    def checked(self) -> list[PairResult]:
        return [p for p in self.pairs if not p.excluded]

    @property
    def worst(self) -> PairResult | None:
        checked = self.checked
        return min(checked, key=lambda p: p.clearance - p.margin) if checked else None

    @property
    def passed(self) -> bool:
        return all(p.ok for p in self.pairs)


def sweep(
    scene: Scene,
    times: np.ndarray,
    margin: float,
    rules: tuple[PairRule, ...] = (),
    period: float | None = None,
    place: np.ndarray | None = None,
    progress: Callable[[str], None] | None = None,
    refine: bool = True,
    motions: MotionCache | None = None,
    diagram: bool = False,
    enough: float = -np.inf,
    tops: dict | None = None,
    cap: float = np.inf,
    only: set[tuple[int, int]] | None = None,
) -> SweepResult:
    """The closest approach of every robot-other body pair over the sampled times.

    Per pair: bounds at every sample (bounding spheres, then sphere chains and die boxes where
    those come within margin + NEAR); distances in increasing order of the bound until it
    exceeds the best distance found, or margin + NEAR (branch and bound: the minimum over the
    samples is exact for every pair that comes that near, the deepest penetration too; meshes
    on their hulls, the exact mesh within margin + BAND); then a golden-section search in
    continuous time around every sample within what the bodies can close between two samples
    of that minimum (all pairs' searches step together, the scene placed once per step). The
    worst pair, if its figure is a hull's, is measured again on the exact meshes.

    Args:
        scene: the bodies and their placements.
        times: the sweep's samples [s], increasing (the output grid of one line period).
        margin: the safety margin [m] of pairs no rule names.
        rules: per-pair margins and exclusions.
        period, place: the line period [s] (across its wrap), ``scene.placements(times)`` if made.
        progress: called with a short line every second once the sweep has run a second.
        refine: refine in continuous time (False: the sampled minimum, for a search's sweeps).
        motions: the motion of tracks whose placements repeat from sweep to sweep.
        diagram: also make the interference diagram's data (:func:`interference`, its robot
            tops ``tops`` where made: :func:`~.interference.robot_tops`), as ``interference``.
        enough, cap: a pair's search stops once shown below ``enough`` [m] on the exact
            geometry, or above ``cap`` (its figure then one of its distances there).
        only: the (robot, other) track pairs searched and reported (None: every pair).
    """
    known = {} if motions is None else motions.found
    bodies = _Bodies(scene, times, place, {i: m for i, m in known.items() if i < len(scene.tracks)})
    bodies.ready(scene.robot)
    needs, how = _needs(scene, margin, rules), (refine, enough, cap)
    order = [(a, b) for a in scene.robot for b in scene.others if only is None or (a, b) in only]
    found = _searched(bodies, order, needs, rules, how, _Progress(progress, len(order)), only)
    data = _diagram(bodies, times, tops) if diagram else None
    screen, exact = bodies.screen, bodies.exact
    if motions is not None:
        motions.found.update({i: screen.known(i) for i in motions.ids if i in screen.still})
    results = _results(scene, [found[ab] for ab in order], times, period, exact)
    _exact_worst(results, lambda i: _exact_pair(bodies, order[i], needs, how), times, period)
    results.sort(key=lambda p: p.clearance - p.margin)
    geometry = {t.label: t.body.geometry_kind for t in scene.tracks}
    return SweepResult(
        results, len(times), exact.count, margin, tuple(rules), exact.mesh_count, geometry, data
    )


def _diagram(bodies: _Bodies, times: np.ndarray, tops: dict | None) -> dict:
    """The interference diagram's data of the sweep's robot against its upper dies (``tops``:
    the robot's tops under some of them, already made)."""
    bodies.ready(bodies.scene.robot + bodies.scene.upper_dies)
    return interference(bodies.scene, times, bodies.place, tops)


def _exact_pair(bodies: _Bodies, ab: tuple[int, int], needs: dict, how: tuple) -> PairSearch:
    """The search state of the pair ``ab`` on the exact meshes, to the sweep's tolerance
    (``how``: the sweep's refine, enough and cap)."""
    bodies.ready(list(ab))
    return _limited(make_pair(bodies.context, (*ab, needs[ab])), how)


def _limited(pair: PairSearch, how: tuple) -> PairSearch:
    """A pair's search told the sweep's tolerance and where it may stop (``how``: the sweep's
    refine, enough and cap; clearances minus margin [m])."""
    refine, enough, cap = how
    pair.tolerance = 0.0 if refine else SEARCH_TOLERANCE
    pair.give_up, pair.cap = enough + pair.need, cap + pair.need
    return pair


def _needs(scene: Scene, margin: float, rules: tuple[PairRule, ...]) -> dict[tuple, float]:
    """Every robot-other pair's margin: its rule's, else ``margin`` [m]."""
    needs = {}
    for b in scene.others:
        for a in scene.robot:
            rule = pair_rule(scene.tracks[a].label, scene.tracks[b].label, rules)
            needs[a, b] = rule_margin(rule, margin)
    return needs


def _searched(bodies: _Bodies, order, needs, rules, how, clock, only) -> dict:
    """Every pair of ``order``'s branch and bound, owner by owner (a station's dies, a
    neighbour's links: each placed as it comes; ``how``: the sweep's refine, enough and cap)."""
    found: dict[tuple[int, int], Found] = {}
    wanted = {b for _, b in order}
    for owner in _owners(bodies.scene):
        owner = [b for b in owner if b in wanted]
        found.update(_owner_pairs(bodies, owner, needs, rules, how, clock, only))
    return found


def _owner_pairs(
    bodies: _Bodies, owner: list[int], needs: dict, rules, how: tuple, clock: _Progress, only
) -> dict[tuple[int, int], Found]:
    """The branch and bound of every robot body (of a pair in ``only``, where given) against
    each of one owner's bodies: that body's box frames screened once, then every robot body
    (``how``: the sweep's refine, enough and cap)."""
    scene, screen = bodies.scene, bodies.screen
    refine = how[0]
    bodies.ready(owner)
    found = {}
    for b in owner:
        robot = [a for a in scene.robot if only is None or (a, b) in only]
        # the bounds are wanted exactly below margin + NEAR + slack: the slack's bound from
        # the bodies' screening as first made
        slack_up = {a: bodies.step_bound[a] + bodies.step_bound[b] for a in robot}
        below = np.array([needs[a, b] + NEAR + slack_up[a] for a in robot])
        bounds, floors = screen.against(b, robot, below)
        for a, bound, floor, far in zip(robot, bounds, floors, below, strict=True):
            rule = pair_rule(scene.tracks[a].label, scene.tracks[b].label, rules)
            key, threshold = (a, b, needs[a, b]), needs[a, b] + BAND
            if floor == np.inf and bound.min() > far:  # far: one query
                found[a, b] = far_pair(
                    bodies.context, key, bound, threshold, _excluded(rule), refine
                )
            else:
                pair = _limited(make_pair(bodies.context, key, bound, floor, slack_up[a]), how)
                found[a, b] = search_pair(pair, threshold, _excluded(rule), refine)
            clock.tick(bodies.exact)
    return found


def _owners(scene: Scene) -> list[list[int]]:
    """The other bodies by owner (a station's dies, a neighbour's links), in the scene's
    order."""
    owners: dict[str, list[int]] = {}
    for i in scene.others:
        owners.setdefault(scene.tracks[i].owner, []).append(i)
    return list(owners.values())


class _Bodies:
    """The sweep's placements and screening of its bodies: each body placed and screened when
    first wanted (all of them placed already when ``place`` is given).

    Args:
        scene, times: the sweep's.
        place: ``scene.placements(times)``, or None.
        known: body -> (motion, still), see :class:`~.screen.Screen`.
    """

    def __init__(self, scene: Scene, times: np.ndarray, place, known: dict) -> None:
        self.scene, self.times = scene, times
        n = len(scene.tracks)
        self.placed = set(range(n)) if place is not None else set()
        self.place = np.zeros((n, len(times), 4, 4)) if place is None else place
        self.screen = Screen(self.scene, self.place, known, bodies=())
        self.exact = Distance(self.place, {})
        self.step_bound: dict[int, float] = {}  # as first screened (the pairs' slack bound)

    @property
    def context(self) -> tuple:
        """What :func:`~.pair_search.make_pair` takes: the scene, placements, FCL, screen."""
        return self.scene, self.place, self.exact, self.screen

    def ready(self, ids) -> None:
        """Place and screen the bodies ``ids`` here."""
        missing = [i for i in ids if i not in self.placed]
        if missing:
            self.scene.placements(self.times, set(missing), out=self.place)
            self.placed.update(missing)
        new = [i for i in ids if i not in self.step_bound]
        self.screen.add(new)
        for i in new:
            self.step_bound[i] = self.screen.step_bound(i)
            self.exact.runs[i] = np.concatenate([[0], np.cumsum(~self.screen.still[i])])


class MotionCache:
    """How far each of some tracks moves between samples, and where it stands still, kept
    between sweeps that place those tracks the same way at the same times (a robot's bodies
    while a die's phase or another robot's shift is searched).

    Args:
        ids: the tracks' indices in those sweeps' scenes.
    """

    def __init__(self, ids) -> None:
        self.ids, self.found = set(ids), {}


def _results(scene: Scene, found: list[Found], times, period, exact: Distance) -> list[PairResult]:
    """Every pair's closest approach: its sampled minimum, or what its golden-section searches
    found below it (all pairs' searches evaluated together, :func:`refine_all`)."""
    tasks = [(f, k, d) for f in found for k, d in f.picks]
    distances = _batch_distance(scene, [f for f, _, _ in tasks], exact)
    refined = refine_all(distances, times, [(k, d) for _, k, d in tasks], period)
    better: dict[int, list[tuple[float, float]]] = {}
    for (f, _, _), t_d in zip(tasks, refined, strict=True):
        better.setdefault(id(f), []).append(t_d)
    out = []
    for f in found:
        t_best, d_best = float(times[f.best_k]), f.best
        for t, dd in better.get(id(f), []):
            if dd < d_best:
                t_best, d_best = t, dd
        ta, tb = scene.tracks[f.a], scene.tracks[f.b]
        measured = "exact" if f.on_mesh else "hull"
        out.append(
            PairResult(ta.label, tb.label, d_best, t_best, f.need, f.excluded, f.refined, measured)
        )
    return out


def _batch_distance(scene: Scene, found: list[Found], exact: Distance):
    """``f(t) -> distances``: task i's pair distance at line time ``t[i]`` [s] (the hull's; a
    mesh pair's exact one under its threshold), the scene placed once for all tasks."""
    bodies = sorted({i for f in found for i in (f.a, f.b)})

    def distances(t: np.ndarray) -> np.ndarray:
        unique, where = np.unique(t, return_inverse=True)
        place = scene.placements(unique, set(bodies))
        tf = {}
        out = np.empty(len(t))
        for n, (f, k) in enumerate(zip(found, where, strict=True)):
            ba, bb = scene.tracks[f.a].body, scene.tracks[f.b].body
            for i, body in ((f.a, ba), (f.b, bb)):
                if (i, k) not in tf:
                    tf[i, k] = exact.transform(place[i, k] @ body.local)
            two_level = not (ba.convex and bb.convex)
            d = exact.between(f.a, ba, tf[f.a, k], f.b, bb, tf[f.b, k], hull=True)
            if two_level and d < f.threshold:
                d = exact.between(f.a, ba, tf[f.a, k], f.b, bb, tf[f.b, k], hull=False)
            out[n] = d
        return out

    return distances


def _exact_worst(
    results: list[PairResult], pair: Callable[[int], PairSearch], times, period
) -> None:
    """Measure on the exact meshes every pair whose hull figure is (still) the worst (``pair(i)``
    rebuilds the search state of ``results[i]``), as the sweep measured it: refined in
    continuous time in a refined sweep (its tolerance 0), at the samples in a search's."""
    while True:
        checked = [i for i, p in enumerate(results) if not p.excluded]
        if not checked:
            return
        i = min(checked, key=lambda i: results[i].clearance - results[i].margin)
        if results[i].measured == "exact":
            return
        state = pair(i)
        found = search_pair(state, np.inf, results[i].excluded, state.tolerance == 0)
        results[i] = _results(state.scene, [found], times, period, state.exact)[0]


class _Progress:
    """The sweep's progress lines: pairs done and queries (see :mod:`~kinetime.progress`)."""

    def __init__(self, say: Callable[[str], None] | None, total: int) -> None:
        self.lines, self.total, self.done = Progress(say), total, 0

    def tick(self, exact: Distance) -> None:
        self.done += 1
        self.lines.tick(
            lambda: (
                f"collision sweep: {self.done}/{self.total} pairs, {exact.count} distance "
                f"queries ({exact.mesh_count} on meshes)"
            )
        )


def _excluded(rule: PairRule | None) -> bool:
    return bool(rule is not None and rule.exclude)
