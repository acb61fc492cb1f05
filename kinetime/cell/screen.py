"""Lower bounds of body-pair distances at many samples at once: the sweep's screening.

Two levels, each a lower bound of the exact distance: one bounding sphere per body (every pair of
a robot body with all the other bodies at all samples in one array operation), then a chain of
spheres along each body's oriented bounding box where the spheres come near. A die (it never
rotates with a robot) and any other box is screened by its oriented box itself: the exact
distance from a sphere's centre to the box, minus the radius.
"""

from __future__ import annotations

import numpy as np

from .geometry import Body
from .scene import Scene

#: Most spheres in a body's chain.
CHAIN = 8
#: A run of samples over which a body moves at most this far [m] is searched as one pose ...
RUN_DRIFT = 2.5e-4
#: ... when it is at least this many samples long (:func:`still_runs`).
RUN_SHORTEST = 16


def place_points(place: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (k, 3) in a frame placed at (n, 4, 4) -> world (n, k, 3) (a view of
    :func:`placed_components`)."""
    return placed_components(place, points).transpose(2, 0, 1)


def components(place: np.ndarray, rows: int = 3) -> np.ndarray:
    """Placements (n, 4, 4) component-major: the first ``rows`` rows of every placement, shape
    (rows, 4, n), each entry a contiguous run over the samples (one copy; the screening's
    arithmetic then reads contiguous memory)."""
    return np.ascontiguousarray(place[:, :rows, :].transpose(1, 2, 0))


def placed_components(place: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (k, 3) in a frame placed at (n, 4, 4) -> world, shape (k, 3, n): each component a
    run over the samples, computed by multiply-adds along them (no BLAS call: a threaded BLAS
    on a loaded machine costs milliseconds per call)."""
    return placed_from(components(place), points)


def placed_from(comp: np.ndarray, points: np.ndarray) -> np.ndarray:
    """:func:`placed_components` from placements already component-major ((3, 4, n) or more
    rows, :func:`components`): points (k, 3) -> world (k, 3, n)."""
    out = np.empty((len(points), 3, comp.shape[2]))
    for i in range(3):
        out[:, i] = comp[i, 3] + points[:, 0, None] * comp[i, 0]
        out[:, i] += points[:, 1, None] * comp[i, 1]
        out[:, i] += points[:, 2, None] * comp[i, 2]
    return out


def cover_spheres(body: Body) -> tuple[np.ndarray, np.ndarray]:
    """A chain of spheres covering the body's oriented box, in its link frame: centres (k, 3),
    radii (k,); for a sphere, the sphere."""
    if body.kind == "sphere":
        return body.center[None, :], np.array([body.radius])
    frame, half = body.box
    axis = int(np.argmax(half))
    cross = float(np.sqrt(np.sum(np.delete(half, axis) ** 2)))
    k = int(min(CHAIN, max(1, np.ceil(half[axis] / max(cross, 1e-3)))))
    step = 2 * half[axis] / k
    centers = np.zeros((k, 3))
    centers[:, axis] = -half[axis] + step * (np.arange(k) + 0.5)
    radius = np.sqrt((0.5 * step) ** 2 + cross**2)
    return centers @ frame[:3, :3].T + frame[:3, 3], np.full(k, radius)


def box_corners(body: Body) -> np.ndarray:
    """The corners of the body's oriented box in its link frame, (8, 3)."""
    frame, half = body.box
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    return (signs * half) @ frame[:3, :3].T + frame[:3, 3]


def frames_of(comp: np.ndarray, local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A frame fixed on a body (``local`` (4, 4) in its placement frame) over the samples,
    from the body's placements component-major ((3, 4, n), :func:`components`): rotations
    (3, 3), or (3, 3, n) if it turns, and origins (3, n), or (3, 1) if it never moves."""
    rot_fixed = bool(np.all(comp[:, :3] == comp[:, :3, :1]))
    if rot_fixed and bool(np.all(comp[:, 3] == comp[:, 3, :1])):
        comp = comp[:, :, :1]
    rot = comp[:, :3, :1] if rot_fixed else comp[:, :3]  # (3, 3, n or 1)
    lr, lt = local[:3, :3], local[:3, 3]
    t = np.empty((3, comp.shape[2]))
    for i in range(3):
        t[i] = comp[i, 3] + (rot[i, 0] * lt[0] + rot[i, 1] * lt[1] + rot[i, 2] * lt[2])
    frame_rot = np.einsum("ikn,kj->ijn", rot, lr)
    return (frame_rot[:, :, 0] if rot_fixed else np.ascontiguousarray(frame_rot)), t


class BoxFrames:
    """An oriented box over the samples, component-major: centres (3, n), or (3, 1) for a box
    that never moves (a lower die), and one rotation (3, 3) when it only translates (the upper
    dies move up and down), else rotations (3, 3, n).

    Args:
        place: the body's placements, (n, 4, 4).
        body: the body (its oriented box).
        comp: ``components(place)`` if already made.
        still: where the body stands still (its placement equal to the previous one's), (n - 1,).
    """

    def __init__(
        self,
        place: np.ndarray,
        body: Body,
        comp: np.ndarray | None = None,
        still: np.ndarray | None = None,
    ) -> None:
        frame_local, self.half = body.box
        if still is not None and still.all():  # one placement for every sample
            comp = components(place[:1])
        elif comp is None:
            comp = components(place)
        self.rot, self.t = frames_of(comp, frame_local)
        self.moving = self.t.shape[1] > 1

    def distance(self, points: np.ndarray, samples: np.ndarray | None = None) -> np.ndarray:
        """Distance [m] from world points given by component, (k, 3, m) at ``samples`` (default
        all), to the box -> (k, m)."""
        t = self.t if samples is None or not self.moving else self.t[:, samples]
        rot = self.rot
        if rot.ndim == 3 and samples is not None:
            rot = rot[:, :, samples]
        rel = [points[:, i] - t[i] for i in range(3)]
        total = np.zeros(points.shape[::2])
        for j in range(3):
            if rot.ndim == 2:  # terms of a fixed rotation that vanish are left out
                terms = [(m, rot[m, j]) for m in range(3) if rot[m, j] != 0.0]
                loc = rel[terms[0][0]] * terms[0][1]
                for m, r in terms[1:]:
                    loc = loc + rel[m] * r
            else:
                loc = rel[0] * rot[0, j] + rel[1] * rot[1, j] + rel[2] * rot[2, j]
            excess = np.maximum(np.abs(loc) - self.half[j], 0.0)
            total += excess * excess
        return np.sqrt(total)


class Screen:
    """Lower bounds of the distances of the scene's robot-other pairs.

    Args:
        scene: the bodies.
        place: their placements, (n_bodies, n, 4, 4).
        known: body -> (motion, still) of bodies whose :meth:`moves` are already known (the
            others' are made with the centres, from the same copy of the placements).
        bodies: the bodies screened now (default all); :meth:`add` screens others once their
            rows of ``place`` are filled.
    """

    def __init__(
        self, scene: Scene, place: np.ndarray, known: dict | None = None, bodies=None
    ) -> None:
        self.scene, self.place = scene, place
        tracks = scene.tracks
        self.known_moves = known or {}
        self.covers: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self.centers = np.empty((len(tracks), 3, place.shape[1]))  # (n_bodies, 3, n)
        self.still: dict[int, np.ndarray] = {}
        self._motion: dict[int, np.ndarray] = {}
        self._step_bound: dict[int, float] = {}
        self.radii = np.array([t.body.radius for t in tracks])
        self.boxed = {
            i
            for i in scene.others
            if tracks[i].role in ("lower_die", "upper_die") or tracks[i].body.kind == "box"
        }
        self._box: tuple[int, BoxFrames] | None = None  # the last one made
        self.add(range(len(tracks)) if bodies is None else bodies)

    def add(self, bodies) -> None:
        """Screen ``bodies`` too (their placements filled): centres, stillness, motion bounds;
        those already screened are left as they are."""
        for i in bodies:
            if i in self.covers:
                continue
            body = self.scene.tracks[i].body
            self.covers[i] = cover_spheres(body)
            comp = components(self.place[i], rows=4)
            self.centers[i] = placed_from(comp, body.center[None, :])[0]
            motion, still = self.known_moves.get(i, (None, None))
            self.still[i] = _still(comp) if still is None else still
            if motion is not None:
                self._motion[i] = motion
            elif self.still[i].all():  # a body that never moves (a lower die)
                self._motion[i] = np.zeros(len(self.still[i]))
            else:
                offsets = motion_points(body) - body.center
                radius = float(np.sqrt((offsets**2).sum(axis=1)).max())
                self._step_bound[i] = _step_bound(comp, self.centers[i], radius)

    def box(self, i: int) -> BoxFrames:
        """Body i's box over the samples (the last one made is kept: the sweep takes the other
        bodies one at a time, so at most one box's frames are in memory)."""
        if self._box is None or self._box[0] != i:
            body, still = self.scene.tracks[i].body, self.still[i]
            self._box = (i, BoxFrames(self.place[i], body, still=still))
        return self._box[1]

    def coarse(self, a: int, others: list[int]) -> np.ndarray:
        """Bounds of body ``a`` against each of ``others`` at every sample, (len(others), n)."""
        return np.stack([self.against(b, [a])[0][0] for b in others])

    def against(
        self, b: int, bodies: list[int], below: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of each of ``bodies`` against body ``b`` at every sample, (len(bodies), n):
        the bounding spheres, all bodies in one array operation; of a boxed ``b``, the box.

        With ``below`` (per body [m], (len(bodies),)), a box's bound is made only where the
        spheres' bound (never above it, nor more than ``b``'s radius below it) is at most
        ``below`` or within that radius of its least; elsewhere the spheres' bound stands. A
        body whose spheres' bound is above ``below`` at every sample keeps the spheres' bound
        whole (floor +inf): the box can only lift it, and its pair is far either way.

        Returns:
            the bounds, and per body a floor [m]: where a row is partial, the full bound is
            above that floor (so a row equals it wherever either is at most the floor).
        """
        centers = self.centers[bodies]  # (k, 3, n)
        diff = self.centers[b][None] - centers
        spheres = np.sqrt(np.einsum("bin,bin->bn", diff, diff)) - self.radii[b]
        spheres = np.maximum(spheres - self.radii[bodies][:, None], 0.0)
        floors = np.full(len(bodies), np.inf)
        if b not in self.boxed:
            return spheres, floors
        box = self.box(b)
        radii = self.radii[bodies]
        if below is not None:
            least = spheres.min(axis=1)
            far = least > below
            floors = np.where(far, -np.inf, np.maximum(below, least + self.radii[b] + 1e-9))
            rows, cols = np.nonzero(spheres <= floors[:, None])
            if 2 * len(rows) < spheres.size:  # else the whole rows cost about as much
                points = centers[rows, :, cols].T[None]  # (1, 3, m)
                boxed = box.distance(points, cols)[0] - radii[rows]
                spheres[rows, cols] = np.maximum(boxed, 0.0)
                floors[far] = np.inf
                return spheres, floors
            floors[:] = np.inf
        return np.maximum(box.distance(centers) - radii[:, None], 0.0), floors

    def fine(self, a: int, b: int, samples: np.ndarray) -> np.ndarray:
        """Bounds from the sphere chains (a die's box) at the given samples, (len(samples),)."""
        ca, ra = self.covers[a]
        wa = placed_components(self.place[a, samples], ca)  # (ka, 3, m)
        if b in self.boxed:
            d = self.box(b).distance(wa, samples) - ra[:, None]
            return np.maximum(d.min(axis=0), 0.0)
        cb, rb = self.covers[b]
        wb = placed_components(self.place[b, samples], cb)  # (kb, 3, m)
        diff = wa[:, None] - wb[None]  # (ka, kb, 3, m)
        d = np.sqrt(np.einsum("abim,abim->abm", diff, diff))
        return np.maximum((d - ra[:, None, None] - rb[None, :, None]).min(axis=(0, 1)), 0.0)

    def motion(self, i: int) -> np.ndarray:
        """The farthest any point of body i moves between consecutive samples [m], shape
        (n - 1,) (:func:`body_motion`; made when first asked)."""
        if i not in self._motion:
            body = self.scene.tracks[i].body
            self._motion[i] = body_motion(components(self.place[i]), motion_points(body))
        return self._motion[i]

    def step(self, i: int) -> float:
        """The farthest body i moves from one sample to the next [m]."""
        motion = self.motion(i)
        return float(motion.max()) if len(motion) else 0.0

    def step_bound(self, i: int) -> float:
        """An upper bound of :meth:`step` [m], made without it: its value if already made, else
        from the motion of the body's centre and the change of its rotation."""
        return self.step(i) if i in self._motion else self._step_bound[i]

    def known(self, i: int) -> tuple[np.ndarray | None, np.ndarray]:
        """Body i's motion (None if not made) and stillness, for a :class:`MotionCache`."""
        return self._motion.get(i), self.still[i]


def motion_points(body: Body) -> np.ndarray:
    """The points whose motion is the body's (k, 3) in its link frame: its hull points, or its
    oriented box's corners when those are fewer (the farthest-moving point of a convex set is a
    corner)."""
    return body.points if len(body.points) <= 24 else box_corners(body)


def body_motion(comp: np.ndarray, points: np.ndarray, chunk: int = 2048) -> np.ndarray:
    """The farthest any of the points (k, 3) moves between consecutive samples [m], (n - 1,),
    for placements component-major (3 or 4, 4, n); a distance to the body changes by no more
    than that from one sample to the next."""
    n = comp.shape[2]
    motion = np.zeros(max(n - 1, 0))
    for s in range(0, n - 1, chunk):
        step = np.diff(placed_from(comp[:, :, s : s + chunk + 1], points), axis=2)  # (k, 3, c)
        motion[s : s + step.shape[2]] = np.sqrt(np.einsum("kjc,kjc->kc", step, step).max(axis=0))
    return motion


def _still(comp: np.ndarray) -> np.ndarray:
    """Where a placement (component-major (4, 4, n)) equals the previous sample's, (n - 1,)."""
    return np.all(comp[:, :, 1:] == comp[:, :, :-1], axis=(0, 1))


def _step_bound(comp: np.ndarray, center: np.ndarray, radius: float) -> float:
    """An upper bound [m] of :func:`body_motion`'s largest value: a point at distance ``radius``
    [m] from the centre, whose world positions are ``center`` (3, n), moves by at most
    |dc| + r |dR| (|dR| the Frobenius norm of the rotation's change), with room for rounding."""
    dc = np.diff(center, axis=1)
    dr = np.diff(comp[:3, :3], axis=2)
    move = np.sqrt(np.einsum("in,in->n", dc, dc))
    turn = np.sqrt(np.einsum("ijn,ijn->n", dr, dr))
    return float((move + radius * turn).max()) * (1.0 + 1e-9) + 1e-9


def still_runs(path: np.ndarray, drift: float = RUN_DRIFT, shortest: int = RUN_SHORTEST):
    """The runs [start, stop) of at least ``shortest`` samples over which a body's ``path``
    (its cumulative motion [m], nondecreasing) grows by at most ``drift``, taken first to last
    without overlap, and each sample's run (-1 where none)."""
    stops = np.searchsorted(path, path + drift, side="right")
    starts = np.nonzero(stops - np.arange(len(path)) >= shortest)[0]
    runs, of = [], np.full(len(path), -1)
    at = 0
    while at < len(starts):
        start = int(starts[at])
        stop = int(stops[start])
        of[start:stop] = len(runs)
        runs.append((start, stop))
        at = int(np.searchsorted(starts, stop))
    return runs, of
