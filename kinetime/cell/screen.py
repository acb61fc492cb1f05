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


def place_points(place: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (k, 3) in a frame placed at (n, 4, 4) -> world (n, k, 3) (a view of
    :func:`placed_components`)."""
    return placed_components(place, points).transpose(2, 0, 1)


def placed_components(place: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (k, 3) in a frame placed at (n, 4, 4) -> world, shape (k, 3, n): each component a
    run over the samples, computed by multiply-adds along them (no BLAS call: a threaded BLAS
    on a loaded machine costs milliseconds per call)."""
    rot = np.ascontiguousarray(place[:, :3, :3].transpose(1, 2, 0))  # (3, 3, n)
    out = np.empty((len(points), 3, len(place)))
    for i in range(3):
        out[:, i] = place[None, :, i, 3] + points[:, 0, None] * rot[i, 0]
        out[:, i] += points[:, 1, None] * rot[i, 1]
        out[:, i] += points[:, 2, None] * rot[i, 2]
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


class BoxFrames:
    """A die's oriented box over the samples, component-major: centres (3, n) and one rotation
    (3, 3) when it only translates (the upper dies move up and down), else rotations (3, 3, n)."""

    def __init__(self, place: np.ndarray, body: Body) -> None:
        frame_local, self.half = body.box
        frame = place @ frame_local
        self.t = np.ascontiguousarray(frame[:, :3, 3].T)
        rot = frame[:, :3, :3]
        if np.all(rot == rot[:1]):
            self.rot = rot[0]
        else:
            self.rot = np.ascontiguousarray(rot.transpose(1, 2, 0))

    def distance(self, points: np.ndarray, samples: np.ndarray | None = None) -> np.ndarray:
        """Distance [m] from world points given by component, (k, 3, m) at ``samples`` (default
        all), to the box -> (k, m)."""
        t = self.t if samples is None else self.t[:, samples]
        rot = self.rot
        if rot.ndim == 3 and samples is not None:
            rot = rot[:, :, samples]
        rel = [points[:, i] - t[i] for i in range(3)]
        total = np.zeros(points.shape[::2])
        for j in range(3):
            loc = rel[0] * rot[0, j] + rel[1] * rot[1, j] + rel[2] * rot[2, j]
            excess = np.maximum(np.abs(loc) - self.half[j], 0.0)
            total += excess * excess
        return np.sqrt(total)


class Screen:
    """Lower bounds of the distances of the scene's robot-other pairs.

    Args:
        scene: the bodies.
        place: their placements, (n_bodies, n, 4, 4).
    """

    def __init__(self, scene: Scene, place: np.ndarray) -> None:
        self.scene, self.place = scene, place
        tracks = scene.tracks
        self.covers = {i: cover_spheres(t.body) for i, t in enumerate(tracks)}
        self.centers = np.stack(  # (n_bodies, 3, n)
            [placed_components(place[i], t.body.center[None, :])[0] for i, t in enumerate(tracks)]
        )
        self.radii = np.array([t.body.radius for t in tracks])
        self.boxed = {
            i
            for i in scene.others
            if tracks[i].role in ("lower_die", "upper_die") or tracks[i].body.kind == "box"
        }
        self._box: tuple[int, BoxFrames] | None = None  # the last one made

    def box(self, i: int) -> BoxFrames:
        """Body i's box over the samples (the last one made is kept: the sweep takes the other
        bodies one at a time, so at most one box's frames are in memory)."""
        if self._box is None or self._box[0] != i:
            self._box = (i, BoxFrames(self.place[i], self.scene.tracks[i].body))
        return self._box[1]

    def coarse(self, a: int, others: list[int]) -> np.ndarray:
        """Bounds of body ``a`` against each of ``others`` at every sample, (len(others), n)."""
        ca = self.centers[a]
        out = np.empty((len(others), ca.shape[1]))
        spheres = [j for j, b in enumerate(others) if b not in self.boxed]
        if spheres:
            idx = [others[j] for j in spheres]
            diff = self.centers[idx] - ca[None]
            d = np.sqrt(np.einsum("bin,bin->bn", diff, diff))
            out[spheres] = d - self.radii[idx][:, None]
        for j, b in enumerate(others):
            if b in self.boxed:
                out[j] = self.box(b).distance(ca[None])[0]
        return np.maximum(out - self.radii[a], 0.0)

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

    def motion(self, i: int, chunk: int = 8192) -> np.ndarray:
        """The farthest any point of body i moves between consecutive samples [m], shape
        (n - 1,) (from its hull points, or its oriented box's corners when those are fewer: the
        farthest-moving point of a convex set is a corner). A distance to the body changes by no
        more than that from one sample to the next."""
        body = self.scene.tracks[i].body
        pts = body.points if len(body.points) <= 24 else box_corners(body)
        place = self.place[i]
        out = np.zeros(max(len(place) - 1, 0))
        for s in range(0, len(place) - 1, chunk):
            w = placed_components(place[s : s + chunk + 1], pts)  # (k, 3, c)
            step = np.diff(w, axis=2)
            out[s : s + w.shape[2] - 1] = np.sqrt(np.einsum("kjc,kjc->kc", step, step)).max(axis=0)
        return out
