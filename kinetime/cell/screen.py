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
    """Points (k, 3) in a frame placed at (n, 4, 4) -> world (n, k, 3).

    Three broadcast multiply-adds, no BLAS call (a threaded BLAS on a loaded machine costs
    milliseconds per call)."""
    rot = place[:, None, :3, :3]  # (n, 1, 3, 3)
    out = place[:, None, :3, 3] + rot[..., 0] * points[None, :, 0, None]
    out += rot[..., 1] * points[None, :, 1, None]
    out += rot[..., 2] * points[None, :, 2, None]
    return out


def to_frame(rel: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """World offsets (n, k, 3) into frames of rotation (3, 3) or (n, 3, 3): ``rel @ rot``
    per sample, without BLAS."""
    r = rot[None, None] if rot.ndim == 2 else rot[:, None]  # (., 1, 3, 3)
    return (
        rel[..., 0, None] * r[..., 0, :]
        + rel[..., 1, None] * r[..., 1, :]
        + (rel[..., 2, None] * r[..., 2, :])
    )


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
    """A die's oriented box over the samples: centres (n, 3) and one rotation (3, 3) when it
    only translates (the upper dies move up and down), else rotations (n, 3, 3)."""

    def __init__(self, place: np.ndarray, body: Body) -> None:
        frame_local, self.half = body.box
        frame = place @ frame_local
        self.t = frame[:, :3, 3]
        rot = frame[:, :3, :3]
        self.rot = rot[0] if np.all(rot == rot[:1]) else rot

    def distance(self, points: np.ndarray, samples: np.ndarray | None = None) -> np.ndarray:
        """Distance from world points (n, k, 3) (at ``samples``, default all) -> (n, k) [m]."""
        t = self.t if samples is None else self.t[samples]
        rel = points - t[:, None, :]
        rot = self.rot if self.rot.ndim == 2 or samples is None else self.rot[samples]
        loc = to_frame(rel, rot)
        return np.linalg.norm(np.maximum(np.abs(loc) - self.half, 0.0), axis=2)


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
        self.centers = np.stack(
            [place_points(place[i], t.body.center[None, :])[:, 0] for i, t in enumerate(tracks)]
        )
        self.radii = np.array([t.body.radius for t in tracks])
        self.boxes = {
            i: BoxFrames(place[i], tracks[i].body)
            for i in scene.others
            if tracks[i].role in ("lower_die", "upper_die") or tracks[i].body.kind == "box"
        }

    def coarse(self, a: int, others: list[int]) -> np.ndarray:
        """Bounds of body ``a`` against each of ``others`` at every sample, (len(others), n)."""
        ca = self.centers[a]
        out = np.empty((len(others), len(ca)))
        spheres = [j for j, b in enumerate(others) if b not in self.boxes]
        if spheres:
            idx = [others[j] for j in spheres]
            d = np.linalg.norm(self.centers[idx] - ca[None], axis=2)
            out[spheres] = d - self.radii[idx][:, None]
        for j, b in enumerate(others):
            if b in self.boxes:
                out[j] = self.boxes[b].distance(ca[:, None, :])[:, 0]
        return np.maximum(out - self.radii[a], 0.0)

    def fine(self, a: int, b: int, samples: np.ndarray) -> np.ndarray:
        """Bounds from the sphere chains (a die's box) at the given samples, (len(samples),)."""
        ca, ra = self.covers[a]
        wa = place_points(self.place[a, samples], ca)
        if b in self.boxes:
            d = self.boxes[b].distance(wa, samples) - ra[None, :]
            return np.maximum(d.min(axis=1), 0.0)
        cb, rb = self.covers[b]
        wb = place_points(self.place[b, samples], cb)
        d = np.linalg.norm(wa[:, :, None, :] - wb[:, None, :, :], axis=3)
        return np.maximum((d - ra[None, :, None] - rb[None, None, :]).min(axis=(1, 2)), 0.0)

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
            w = place_points(place[s : s + chunk + 1], pts)
            out[s : s + len(w) - 1] = np.linalg.norm(np.diff(w, axis=0), axis=2).max(axis=1)
        return out
