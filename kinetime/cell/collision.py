"""Standard II: the FCL distance sweep over one line period.

Every body of the retimed robot against every die (the upper dies at their press height at that
moment) and every body of each neighbour (at its time-shifted pose). The sweep screens all pairs at
all samples at once (:mod:`~kinetime.cell.screen`: bounding spheres, then sphere chains and the
dies' oriented boxes), so python-fcl's distance runs only where a pair comes within :data:`NEAR`
of its margin. A mesh is measured first by its convex hull (``fcl.Convex``, GJK: a lower bound of
the mesh's distance, and the exact one for a convex mesh); the exact mesh is queried only where
the hull comes within :data:`BAND` of the margin. Around each pair's closest sample the sweep
refines in continuous time. A pair that never comes that near is reported with its distance at its
closest screened sample (the hull's, for a mesh: never more than the mesh's); the worst pair's
figure is always on the exact geometry.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .geometry import Body
from .interference import interference
from .managers import manager_minimum
from .model import PairRule
from .refine import local_minima, refine_all
from .rules import pair_rule
from .scene import Scene
from .screen import Screen

__all__ = ["PairResult", "SweepResult", "interference", "manager_minimum", "pair_rule", "sweep"]

#: Exact distances are computed where a pair's screening bound is below margin + NEAR [m].
NEAR = 0.30
#: A non-convex mesh is queried exactly where its hull's distance is below margin + BAND [m].
BAND = 0.05
#: Without refinement (a phase or shift search's sweeps), a pair's minimum is found to this [m].
SEARCH_TOLERANCE = 1e-3
#: Seconds between progress lines (the first after one second).
PROGRESS_EVERY = 1.0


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
        exact_queries: python-fcl distance queries, all kinds.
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


class _Exact:
    """python-fcl distance of two bodies at given placements (signed: < 0 inside), on their
    hulls (meshes' ``fcl.Convex``) or their exact geometry.

    Args:
        place: the sweep's placements (n_bodies, n, 4, 4), for :meth:`at_samples`.
        runs: per body, the run of every sample (samples where it stands still share one), so
            a body's FCL transform is made once per run.
    """

    def __init__(self, place: np.ndarray | None = None, runs=None) -> None:
        import fcl

        self.fcl = fcl
        self.request = fcl.DistanceRequest(enable_signed_distance=True)
        self.objects: dict[tuple[int, bool], object] = {}
        self.place, self.runs = place, runs
        self.transforms: dict[tuple[int, int], object] = {}
        self.count = 0
        self.mesh_count = 0

    def obj(self, i: int, body: Body, hull: bool):
        key = (i, hull and body.hull is not None)
        if key not in self.objects:
            geometry = body.hull if key[1] else body.geometry
            self.objects[key] = self.fcl.CollisionObject(geometry, self.fcl.Transform())
        return self.objects[key]

    def transform(self, placed: np.ndarray):
        """The FCL transform of a geometry placed at (4, 4) in the world."""
        return self.fcl.Transform(placed[:3, :3], placed[:3, 3])

    def sample_transform(self, i: int, body: Body, k: int):
        """Body i's geometry at sample k of the sweep (made once per run of its samples)."""
        key = (i, int(self.runs[i][k]))
        tf = self.transforms.get(key)
        if tf is None:
            tf = self.transforms[key] = self.transform(self.place[i, k] @ body.local)
        return tf

    def __call__(self, i, a: Body, pa, j, b: Body, pb, hull: bool = False) -> float:
        ta, tb = self.transform(pa @ a.local), self.transform(pb @ b.local)
        return self.between(i, a, ta, j, b, tb, hull)

    def at_samples(self, i, a: Body, j, b: Body, k: int, hull: bool = False) -> float:
        """The distance at sample k of the sweep."""
        ta, tb = self.sample_transform(i, a, k), self.sample_transform(j, b, k)
        return self.between(i, a, ta, j, b, tb, hull)

    def between(self, i, a: Body, ta, j, b: Body, tb, hull: bool) -> float:
        """The distance with the bodies' geometries at FCL transforms ``ta`` and ``tb``."""
        fcl = self.fcl
        oa, ob = self.obj(i, a, hull), self.obj(j, b, hull)
        oa.setTransform(ta)
        ob.setTransform(tb)
        self.count += 1
        if not hull and not (a.convex and b.convex):
            self.mesh_count += 1
        d = fcl.distance(oa, ob, self.request, fcl.DistanceResult())
        if d <= 0.0:  # inside: the penetration depth from the contacts
            res = fcl.CollisionResult()
            fcl.collide(oa, ob, fcl.CollisionRequest(enable_contact=True, num_max_contacts=8), res)
            depth = max((c.penetration_depth for c in res.contacts), default=0.0)
            d = -abs(depth) if res.contacts else min(d, 0.0)
        return float(d)


class _Pair:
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
        between. It stops when the lowest bound exceeds the best found, or margin + NEAR (+ the
        slack that lets the refinement see every sample around the minimum)."""
        bound, need, slack = self.bound, self.need, self.slack
        cand = np.nonzero(bound <= need + NEAR + slack)[0]
        if not len(cand):
            return self._far(threshold)
        self._runs()
        firsts = self.starts[np.unique(self.run[cand])]
        low = bound[firsts].astype(float)  # lower bounds of the runs' distances
        hull_known = np.zeros(len(firsts), dtype=bool)
        reach = self.reach[firsts]
        best, best_k, values, on_mesh = np.inf, int(firsts[0]), {}, {}
        bar = self._bar(best)
        while True:
            i = int(np.argmin(low))
            least = float(low[i])
            if not math.isfinite(least) or (values and least > bar):
                break
            k = int(firsts[i])
            if not hull_known[i]:
                d = self._hull(k)
                np.maximum(low, d - np.abs(reach - reach[i]), out=low)
                hull_known[i] = True
                if self.two_level and d < threshold:
                    low[i] = d
                    continue
            else:
                d = self.distance(k, hull=False)
            values.update(dict.fromkeys(range(k, int(self.starts[self.run[k] + 1])), d))
            on_mesh[k] = not self.two_level or not (self.hulls[int(self.run[k])] >= threshold)
            low[i] = np.inf
            if d < best:
                best, best_k = d, k
                bar = self._bar(best)
        return best, best_k, values, on_mesh[best_k]

    def _far(self, threshold: float) -> tuple[float, int, dict[int, float], bool]:
        """:meth:`closest` of a pair whose bound never comes within margin + NEAR (+ slack):
        the hull distance at the first sample of the run where the bound is least (every
        sample of that run has that distance; the figure is never refined)."""
        if self.bound.min() > self.floor:  # the least may be where the box was not measured
            self.bound, self.floor = self.full(), np.inf
        k = int(np.argmin(self.bound))
        moved = ~(self.still[self.a][:k] & self.still[self.b][:k])  # moved[j]: at sample j + 1
        k = int(np.nonzero(moved)[0][-1]) + 1 if moved.any() else 0
        d = self.distance(k, hull=True)
        return d, k, {k: d}, not self.two_level or not (d >= threshold)

    def _bar(self, best: float) -> float:
        """The lower bound above which no sample is measured: the best distance found (capped at
        margin + NEAR) plus the refinement's slack; for a search's sweep (``tolerance`` > 0), the
        best less the tolerance while it is positive (a penetration is measured whole)."""
        top = min(best, self.need + NEAR)
        if self.tolerance > 0 and top > self.tolerance:
            return top - self.tolerance
        return max(top, 0.0) + self.slack

    def _hull(self, k: int) -> float:
        """The hull distance at sample k (cached per run)."""
        r = int(self.run[k])
        if r not in self.hulls:
            self.hulls[r] = self.distance(k, hull=True)
        return self.hulls[r]


@dataclass
class _Found:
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
) -> SweepResult:
    """The closest approach of every robot-other body pair over the sampled times.

    Per pair: bounds at every sample (bounding spheres, then sphere chains and die boxes where
    those come within margin + NEAR); distances in increasing order of the bound until the bound
    exceeds the best distance found, or margin + NEAR (branch and bound: the minimum over the
    samples is exact for every pair that comes that near, the deepest penetration too; meshes on
    their hulls, the exact mesh within margin + BAND); then a golden-section search in
    continuous time around every sample whose distance is within what the bodies can close
    between two samples of that minimum (the searches of all pairs step together, the scene
    placed once per step for all of them). Finally the worst pair, if its figure is a hull's,
    is measured again on the exact meshes.

    The other bodies are taken an owner at a time (a station's dies, a neighbour's links), each
    placed and screened by the lane that takes it: with ``refine``, two lanes share the owners
    (the second forked where it can be, :mod:`kinetime.forking`), with the same figures
    wherever an owner is done.

    Args:
        scene: the bodies and their placements.
        times: the sweep's samples [s], increasing (the output grid of one line period).
        margin: the safety margin [m] of pairs no rule names.
        rules: per-pair margins and exclusions.
        period: the line period [s], for refining across the wrap.
        place: ``scene.placements(times)`` if already computed.
        progress: called with a short line every second once the sweep has run a second.
        refine: refine in continuous time (False: the minimum over the samples, for a sweep
            repeated many times whose figure is checked again with refinement).
        motions: the motion of tracks whose placements repeat from sweep to sweep.
        diagram: also make the interference diagram's data (:func:`interference`), one more
            of the lanes' tasks: the result's ``interference``.
    """
    tracks = scene.tracks
    known = {} if motions is None else motions.found
    bodies = _Bodies(scene, times, place, {i: m for i, m in known.items() if i < len(tracks)})
    bodies.ready(scene.robot)
    screen, exact = bodies.screen, bodies.exact
    context = (scene, bodies.place, exact, screen)
    needs = {}
    for b in scene.others:
        for a in scene.robot:
            rule = pair_rule(tracks[a].label, tracks[b].label, rules)
            needs[a, b] = rule.margin if rule is not None and rule.margin is not None else margin
    clock = _Progress(progress, len(scene.robot) * len(scene.others))  # every pair, both lanes

    def lane(numbered, clock: _Progress) -> _Lane:
        """The branch and bound of every robot body against the others of the ``(number,
        task)`` tasks (an owner's bodies, or None: the diagram)."""
        out, before = _Lane({}, 0, 0), (exact.count, exact.mesh_count)
        for number, task in numbered:
            out.done.append(number)
            if task is None:
                bodies.ready(scene.robot + scene.upper_dies)
                out.data = interference(scene, times, bodies.place)
                continue
            bodies.ready(task)
            for b in task:  # one other body at a time: its box frames, then every robot body
                # the bounds are wanted exactly below margin + NEAR + slack: the slack's
                # bound from the bodies' screening as first made, the same in either lane
                slack_up = {a: bodies.step_bound[a] + bodies.step_bound[b] for a in scene.robot}
                below = np.array([needs[a, b] + NEAR + slack_up[a] for a in scene.robot])
                bounds, floors = screen.against(b, scene.robot, below)
                for a, bound, floor in zip(scene.robot, bounds, floors, strict=True):
                    rule = pair_rule(tracks[a].label, tracks[b].label, rules)
                    pair = _make_pair(context, (a, b, needs[a, b]), bound, floor, slack_up[a])
                    pair.tolerance = 0.0 if refine else SEARCH_TOLERANCE
                    out.found[a, b] = _search(pair, needs[a, b] + BAND, _excluded(rule), refine)
                    clock.tick(exact)
        out.queries, out.mesh_queries = exact.count - before[0], exact.mesh_count - before[1]
        return out

    tasks = list(enumerate(_owners(scene) + ([None] if diagram else [])))
    start = (exact.count, exact.mesh_count)
    done = lane(tasks, clock)
    found, data = done.found, done.data
    exact.count, exact.mesh_count = start[0] + done.queries, start[1] + done.mesh_queries
    if motions is not None:  # the bodies screened here (a forked lane's are made again)
        motions.found.update({i: screen.known(i) for i in motions.ids if i in screen.still})
    order = [(a, b) for a in scene.robot for b in scene.others]
    results = _results(scene, [found[ab] for ab in order], times, period, exact)

    def exact_pair(i: int) -> _Pair:  # the worst pair on the exact meshes, to the same tolerance
        bodies.ready(list(order[i]))
        pair = _make_pair(context, (*order[i], needs[order[i]]))
        pair.tolerance = 0.0 if refine else SEARCH_TOLERANCE
        return pair

    _exact_worst(results, exact_pair, times, period)
    results.sort(key=lambda p: p.clearance - p.margin)
    geometry = {t.label: t.body.geometry_kind for t in tracks}
    return SweepResult(
        results, len(times), exact.count, margin, tuple(rules), exact.mesh_count, geometry, data
    )


@dataclass
class _Lane:
    """What a lane of the sweep found: every pair's search, its exact queries (all, those on
    meshes), the diagram's data if it made it, and the numbers of the tasks it did."""

    found: dict[tuple[int, int], _Found]
    queries: int
    mesh_queries: int
    data: dict | None = None
    done: list[int] = field(default_factory=list)

    def merge(self, other: _Lane) -> None:
        self.found.update(other.found)
        self.queries += other.queries
        self.mesh_queries += other.mesh_queries
        self.data = self.data if self.data is not None else other.data
        self.done += other.done


def _owners(scene: Scene) -> list[list[int]]:
    """The other bodies by owner (a station's dies, a neighbour's links), in the scene's
    order."""
    owners: dict[str, list[int]] = {}
    for i in scene.others:
        owners.setdefault(scene.tracks[i].owner, []).append(i)
    return list(owners.values())


class _Bodies:
    """The sweep's placements and screening of the bodies one lane has taken: each body placed
    and screened when first wanted here (all of them placed already when ``place`` is given).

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
        self.exact = _Exact(self.place, {})
        self.step_bound: dict[int, float] = {}  # as first screened (the pairs' slack bound)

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


def _make_pair(
    context,
    key,
    coarse: np.ndarray | None = None,
    floor: float = np.inf,
    slack_up: float | None = None,
) -> _Pair:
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
    pair = _Pair(scene, place, exact, (a, b), need, bound, slack, screen)
    if floor < np.inf:
        pair.floor, pair.full = floor, lambda: _make_pair(context, key).bound
    return pair


def _search(pair: _Pair, threshold: float, excluded: bool, refine: bool = True) -> _Found:
    """A pair's branch and bound, and the local minima its refinement will search around."""
    best, best_k, evaluated, on_mesh = pair.closest(threshold)
    refined = refine and best < pair.need + NEAR
    picks = []
    if refined:
        picks = [(k, evaluated[k]) for k in local_minima(evaluated, best + pair.slack)]
    return _Found(
        pair.a, pair.b, pair.need, best, best_k, on_mesh, refined, picks, threshold, excluded
    )


def _results(scene: Scene, found: list[_Found], times, period, exact: _Exact) -> list[PairResult]:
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


def _batch_distance(scene: Scene, found: list[_Found], exact: _Exact):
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


def _exact_worst(results: list[PairResult], pair: Callable[[int], _Pair], times, period) -> None:
    """Measure on the exact meshes every pair whose hull figure is (still) the worst (``pair(i)``
    rebuilds the search state of ``results[i]``)."""
    while True:
        checked = [i for i, p in enumerate(results) if not p.excluded]
        if not checked:
            return
        i = min(checked, key=lambda i: results[i].clearance - results[i].margin)
        if results[i].measured == "exact":
            return
        state = pair(i)
        found = _search(state, np.inf, results[i].excluded)
        results[i] = _results(state.scene, [found], times, period, state.exact)[0]


class _Progress:
    """Progress lines of the sweep: pairs done, queries, seconds (none in the first second)."""

    def __init__(self, say: Callable[[str], None] | None, total: int) -> None:
        self.say, self.total, self.done = say, total, 0
        self.start = self.last = time.perf_counter()

    def tick(self, exact: _Exact) -> None:
        self.done += 1
        now = time.perf_counter()
        if self.say is not None and now - self.last >= PROGRESS_EVERY:
            self.last = now
            self.say(
                f"collision sweep: {self.done}/{self.total} pairs, {exact.count} distance "
                f"queries ({exact.mesh_count} on meshes), {now - self.start:.0f} s"
            )


def _excluded(rule: PairRule | None) -> bool:
    return bool(rule is not None and rule.exclude)
