"""Standard II: the FCL distance sweep over one line period.

Every body of the retimed robot against every die (the upper dies at their press height at that
moment) and every body of each neighbour (at its time-shifted pose). The sweep screens all pairs at
all samples at once with bounding spheres (one per body, then a chain of smaller ones along each
body), so python-fcl's exact distance runs only where a pair comes within :data:`NEAR` of touching;
around each pair's closest sample it then refines in continuous time. A pair that never comes that
near is reported with the exact distance at its closest screened sample.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .geometry import Body
from .model import PairRule
from .rules import pair_rule
from .scene import Scene

#: Exact distances are computed where a pair's screening bound is below margin + NEAR [m].
NEAR = 0.30
#: Golden-section steps of the continuous-time refinement around a pair's closest samples.
REFINE_STEPS = 10
#: Local minima of a pair's sampled distance that are refined in continuous time.
REFINE_MINIMA = 2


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
            the exact minimum over the samples, not refined between them.
    """

    a: str
    b: str
    clearance: float
    time: float
    margin: float
    excluded: bool
    exact: bool

    @property
    def ok(self) -> bool:
        return self.excluded or self.clearance >= self.margin


@dataclass(frozen=True)
class SweepResult:
    """Standard II over one line period."""

    pairs: list[PairResult]
    samples: int
    exact_queries: int
    margin: float
    rules: tuple[PairRule, ...] = field(default=())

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


def cover_spheres(body: Body) -> tuple[np.ndarray, np.ndarray]:
    """A chain of spheres covering the body, in its frame: centres (k, 3), radii (k,)."""
    if body.kind == "sphere":
        return body.center[None, :], np.array([body.radius])
    local = body.local
    g = (body.points - local[:3, 3]) @ local[:3, :3]  # in the geometry frame: axis-aligned
    lo, hi = g.min(axis=0), g.max(axis=0)
    half, mid = 0.5 * (hi - lo), 0.5 * (hi + lo)
    axis = int(np.argmax(half))
    cross = float(np.sqrt(np.sum(np.delete(half, axis) ** 2)))
    k = int(min(8, max(1, np.ceil(half[axis] / max(cross, 1e-3)))))
    step = 2 * half[axis] / k
    centers = np.tile(mid, (k, 1))
    centers[:, axis] = lo[axis] + step * (np.arange(k) + 0.5)
    radius = np.sqrt((0.5 * step) ** 2 + cross**2)
    return centers @ local[:3, :3].T + local[:3, 3], np.full(k, radius)


def _apply(place: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (k, 3) in a frame placed at (n, 4, 4) -> world (n, k, 3)."""
    return np.matmul(points, place[:, :3, :3].transpose(0, 2, 1)) + place[:, None, :3, 3]


class _BoxFrames:
    """A box body's frames over the samples: translations (n, 3) and one rotation (3, 3) when
    it only translates (dies: the upper ones move up and down), else rotations (n, 3, 3)."""

    def __init__(self, place: np.ndarray, body: Body) -> None:
        frame = place @ body.local
        self.t = frame[:, :3, 3]
        rot = frame[:, :3, :3]
        self.rot = rot[0] if np.all(rot == rot[:1]) else rot
        self.half = 0.5 * body.size

    def distance(self, points: np.ndarray, samples: np.ndarray | None = None) -> np.ndarray:
        """Distance from world points (n, k, 3) (at ``samples``, default all) -> (n, k)."""
        t = self.t if samples is None else self.t[samples]
        rel = points - t[:, None, :]
        if self.rot.ndim == 2:
            loc = rel @ self.rot
        else:
            loc = np.matmul(rel, self.rot if samples is None else self.rot[samples])
        return np.linalg.norm(np.maximum(np.abs(loc) - self.half, 0.0), axis=2)


class _Screen:
    """Lower bounds of pair distances, single bounding spheres first, then sphere chains."""

    def __init__(self, scene: Scene, place: np.ndarray) -> None:
        self.scene, self.place = scene, place
        self.covers = {i: cover_spheres(t.body) for i, t in enumerate(scene.tracks)}
        self.centers = {
            i: _apply(place[i], t.body.center[None, :])[:, 0] for i, t in enumerate(scene.tracks)
        }
        self.boxes = {
            i: _BoxFrames(place[i], t.body)
            for i, t in enumerate(scene.tracks)
            if t.body.kind == "box" and i in scene.others
        }

    def coarse(self, a: int, b: int) -> np.ndarray:
        """Bound from the bodies' bounding spheres at every sample, shape (n,)."""
        ta, tb = self.scene.tracks[a].body, self.scene.tracks[b].body
        if b in self.boxes:
            d = self.boxes[b].distance(self.centers[a][:, None, :])[:, 0]
            return np.maximum(d - ta.radius, 0.0)
        d = np.linalg.norm(self.centers[a] - self.centers[b], axis=1)
        return np.maximum(d - ta.radius - tb.radius, 0.0)

    def fine(self, a: int, b: int, samples: np.ndarray) -> np.ndarray:
        """Bound from the sphere chains at the given samples, shape (len(samples),)."""
        ca, ra = self.covers[a]
        wa = _apply(self.place[a, samples], ca)
        if b in self.boxes:
            d = self.boxes[b].distance(wa, samples) - ra[None, :]
            return np.maximum(d.min(axis=1), 0.0)
        cb, rb = self.covers[b]
        wb = _apply(self.place[b, samples], cb)
        d = np.linalg.norm(wa[:, :, None, :] - wb[:, None, :, :], axis=3)
        return np.maximum((d - ra[None, :, None] - rb[None, None, :]).min(axis=(1, 2)), 0.0)

    def step(self, i: int) -> float:
        """The farthest any hull point of body i moves between two samples [m]."""
        pts = _apply(self.place[i], self.scene.tracks[i].body.points)
        return float(np.linalg.norm(np.diff(pts, axis=0), axis=2).max()) if len(pts) > 1 else 0.0


class _Exact:
    """python-fcl distance of two bodies at given placements (signed: < 0 inside)."""

    def __init__(self) -> None:
        import fcl

        self.fcl = fcl
        self.request = fcl.DistanceRequest(enable_signed_distance=True)
        self.objects: dict[int, object] = {}
        self.count = 0

    def obj(self, i: int, body: Body):
        if i not in self.objects:
            self.objects[i] = self.fcl.CollisionObject(body.geometry, self.fcl.Transform())
        return self.objects[i]

    def __call__(self, i: int, a: Body, pa: np.ndarray, j: int, b: Body, pb: np.ndarray) -> float:
        fcl = self.fcl
        oa, ob = self.obj(i, a), self.obj(j, b)
        ta = pa @ a.local
        tb = pb @ b.local
        oa.setTransform(fcl.Transform(ta[:3, :3], ta[:3, 3]))
        ob.setTransform(fcl.Transform(tb[:3, :3], tb[:3, 3]))
        self.count += 1
        d = fcl.distance(oa, ob, self.request, fcl.DistanceResult())
        if d <= 0.0:  # inside: the penetration depth from the contacts
            res = fcl.CollisionResult()
            fcl.collide(oa, ob, fcl.CollisionRequest(enable_contact=True, num_max_contacts=8), res)
            depth = max((c.penetration_depth for c in res.contacts), default=0.0)
            d = -abs(depth) if res.contacts else min(d, 0.0)
        return float(d)


def sweep(
    scene: Scene,
    times: np.ndarray,
    margin: float,
    rules: tuple[PairRule, ...] = (),
    period: float | None = None,
    place: np.ndarray | None = None,
) -> SweepResult:
    """The closest approach of every robot-other body pair over the sampled times.

    Per pair: bounds at every sample (bounding spheres, then sphere chains where those come
    within margin + NEAR); exact distances in increasing order of the bound until the bound
    exceeds the best exact distance found, or margin + NEAR (branch and bound: the minimum over
    the samples is exact for every pair that comes that near, the deepest penetration too); then a
    golden-section search in continuous time around every sample whose distance is within what
    the bodies can close between two samples of that minimum.

    Args:
        scene: the bodies and their placements.
        times: the sweep's samples [s], increasing (the output grid of one line period).
        margin: the safety margin [m] of pairs no rule names.
        rules: per-pair margins and exclusions.
        period: the line period [s], for refining across the wrap.
        place: ``scene.placements(times)`` if already computed.
    """
    place = scene.placements(times) if place is None else place
    screen = _Screen(scene, place)
    exact = _Exact()
    tracks = scene.tracks
    steps = {i: screen.step(i) for i in range(len(tracks))}
    results = []
    for a in scene.robot:
        for b in scene.others:
            ta, tb = tracks[a], tracks[b]
            rule = pair_rule(ta.label, tb.label, rules)
            need = rule.margin if (rule is not None and rule.margin is not None) else margin
            bound = screen.coarse(a, b)
            near = np.nonzero(bound < need + NEAR)[0]
            if len(near):
                bound[near] = screen.fine(a, b, near)
            order = np.argsort(bound, kind="stable")
            best, best_k, evaluated = np.inf, int(order[0]), {}
            slack = steps[a] + steps[b]
            for k in order:
                # exact where the bound could still beat the best found (every overlapping
                # sample when the pair penetrates; no further than NEAR past the margin)
                if evaluated and bound[k] > max(min(best, need + NEAR), 0.0) + slack:
                    break
                d = exact(a, ta.body, place[a, k], b, tb.body, place[b, k])
                evaluated[int(k)] = d
                if d < best:
                    best, best_k = d, int(k)
            refined = bound[best_k] < need + NEAR
            t_best, d_best = float(times[best_k]), best
            if refined:
                for k in _local_minima(evaluated, best + slack):
                    t, dd = _refine(scene, exact, a, b, times, k, evaluated[k], period)
                    if dd < d_best:
                        t_best, d_best = t, dd
            results.append(
                PairResult(ta.label, tb.label, d_best, t_best, need, _excluded(rule), refined)
            )
    results.sort(key=lambda p: p.clearance - p.margin)
    return SweepResult(results, len(times), exact.count, margin, tuple(rules))


def _local_minima(
    evaluated: dict[int, float], ceiling: float, most: int = REFINE_MINIMA
) -> list[int]:
    """The samples (at most ``most``, lowest first) whose distance is below ``ceiling`` and not
    above that of an evaluated neighbour; of a flat run, its first sample."""
    picks = []
    for k in sorted(evaluated, key=evaluated.get):
        d = evaluated[k]
        if d > ceiling or len(picks) >= most:
            break
        left, right = evaluated.get(k - 1, np.inf), evaluated.get(k + 1, np.inf)
        if d <= left and d <= right and all(abs(k - p) > 2 for p in picks):
            picks.append(k)
    return picks


def _excluded(rule: PairRule | None) -> bool:
    return bool(rule is not None and rule.exclude)


def _refine(scene, exact, a, b, times, k, d_k, period) -> tuple[float, float]:
    """Golden-section search for the pair's minimum between the samples around ``k``."""
    n = len(times)
    lo = times[k - 1] if k > 0 else (times[-1] - period if period else times[0])
    hi = times[k + 1] if k + 1 < n else (times[0] + period if period else times[-1])
    tracks = scene.tracks

    def f(t: float) -> float:
        tt = t % period if period else t
        p = scene.placements(np.array([tt]), {a, b})
        return exact(a, tracks[a].body, p[a, 0], b, tracks[b].body, p[b, 0])

    g = (np.sqrt(5) - 1) / 2
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = f(x1), f(x2)
    for _ in range(REFINE_STEPS):
        if f1 < f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - g * (hi - lo)
            f1 = f(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + g * (hi - lo)
            f2 = f(x2)
    t_best, d_best = (x1, f1) if f1 < f2 else (x2, f2)
    if d_k <= d_best:
        return float(times[k]), d_k
    return float(t_best % period if period else t_best), d_best


def interference(scene: Scene, times: np.ndarray, place: np.ndarray) -> dict[str, dict]:
    """For each upper die: its underside over time, and the highest point of the retimed
    robot inside the die's footprint (NaN when none is inside).

    Returns:
        die name -> {"time": [s], "underside": [m], "robot_top": [m]}.
    """
    out = {}
    robot = scene.robot
    hulls = [(_apply(place[i], scene.tracks[i].body.points)) for i in robot]
    for i, track in enumerate(scene.tracks):
        body = track.body
        if track.role != "upper_die":
            continue
        frame = place[i] @ body.local
        if body.size is None:  # a mesh die: its footprint is its bounding box
            lo, hi = body.points.min(axis=0), body.points.max(axis=0)
            half = 0.5 * (hi - lo)
        else:
            half = 0.5 * body.size
        top = np.full(len(times), -np.inf)
        for pts in hulls:
            loc = np.matmul(pts - frame[:, None, :3, 3], frame[:, :3, :3])
            inside = (np.abs(loc[:, :, 0]) <= half[0]) & (np.abs(loc[:, :, 1]) <= half[1])
            top = np.maximum(top, np.where(inside, pts[:, :, 2], -np.inf).max(axis=1))
        out[body.name] = {
            "time": times,
            "underside": place[i, :, 2, 3],
            "robot_top": np.where(np.isfinite(top), top, np.nan),
        }
    return out


def manager_minimum(scene: Scene, times: np.ndarray) -> np.ndarray:
    """The smallest robot-to-other distance at each time, from python-fcl's broad-phase
    managers (a dynamic AABB tree for the robot's bodies and one for the others).

    The second method: per sample it moves every object and lets the two trees find the closest
    pair. Slower in Python than :func:`sweep` (every object is moved at every sample), it serves
    to cross-check it.

    Returns:
        shape (len(times),) [m] (0 where bodies touch or overlap).
    """
    import fcl

    place = scene.placements(times)
    objects = [fcl.CollisionObject(t.body.geometry, fcl.Transform()) for t in scene.tracks]
    robot = fcl.DynamicAABBTreeCollisionManager()
    robot.registerObjects([objects[i] for i in scene.robot])
    robot.setup()
    others = fcl.DynamicAABBTreeCollisionManager()
    others.registerObjects([objects[i] for i in scene.others])
    others.setup()
    out = np.empty(len(times))
    for k in range(len(times)):
        for i, track in enumerate(scene.tracks):
            tf = place[i, k] @ track.body.local
            objects[i].setTransform(fcl.Transform(tf[:3, :3], tf[:3, 3]))
        robot.update()
        others.update()
        data = fcl.DistanceData(request=fcl.DistanceRequest())
        robot.distance(others, data, fcl.defaultDistanceCallback)
        out[k] = max(data.result.min_distance, 0.0)
    return out
