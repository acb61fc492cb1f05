"""Lower bounds of a pair's distance over a whole span of samples from one FCL query: the
robot body held at one pose of the span (less how far it moves in the span) against the box the
other body sweeps over the span.

A die that only translates along one of its box's axes (an upper die riding its stroke) sweeps
a longer box: the distance of a body to it bounds the body's distance to the die at every time
of the span, between the samples too. Beside a die, a still body (a torso, a head) sees the
same distance at every height where the two overlap vertically: a plateau of hundreds of
samples equal to within rounding, which a bound per sample (what the bodies move between two
samples) cannot close, but the swept box's distance does in one query. The spans form a binary
tree over the pair's candidate runs, bounded as the pair's search reaches them
(:meth:`SpanTree.split`).
"""

from __future__ import annotations

import numpy as np

#: Spans of fewer candidate runs are not bounded as a whole.
SHORTEST_SPAN = 8
#: A span is bounded only where the robot body moves at most this far in it [m].
SPAN_DRIFT = 1e-6


class SpanTree:
    """The bounded spans of one pair's candidate runs (:class:`~.pair_search.PairSearch`).

    Args:
        pair: the pair's search state (runs made).
        firsts: the first sample of every candidate run, increasing, (m,).
        threshold: a mesh pair's exact geometry is measured below this [m].
        cap: no run's bound is raised above this [m] (margin + NEAR: beyond it the pair's
            figure is the least distance measured, and the same samples are measured).
    """

    def __init__(self, pair, firsts: np.ndarray, threshold: float, cap: float) -> None:
        self.pair, self.firsts, self.threshold, self.cap = pair, firsts, threshold, cap
        self.bounds: dict[tuple[int, int], float] = {}
        n = len(pair.bound)
        self.path = np.concatenate([[0.0], np.cumsum(pair.motion(pair.a))])
        self.pad_a, self.pad_b = _largest(pair.motion(pair.a)), _largest(pair.motion(pair.b))
        place, local = pair.place[pair.b], pair.scene.tracks[pair.b].body.local
        self.frame = place[0] @ local  # the box's frame at sample 0
        self.z = place[:, 2, :3] @ local[:3, 3] + place[:, 2, 3]  # its centre's height [m]
        self.last = n - 1

    def split(self, i: int, low: np.ndarray) -> bool:
        """Bound the largest span holding candidate run ``i`` not bounded yet (its runs'
        ``low`` raised to the bound; one query or two a call, so that the search measures a
        sample between two spans and closes a plateau's span at its first sample); False
        when no span was bounded."""
        lo, hi = 0, len(self.firsts)
        while hi - lo >= SHORTEST_SPAN:
            if (lo, hi) not in self.bounds:
                bound = self.bounds[lo, hi] = self._bound(lo, hi)
                if np.isfinite(bound):
                    np.maximum(low[lo:hi], min(bound, self.cap), out=low[lo:hi])
                    return True
            mid = (lo + hi) // 2
            lo, hi = (lo, mid) if i < mid else (mid, hi)
        return False

    def close(self, low: np.ndarray, level: float) -> None:
        """Drop every span whose bound is at least ``level`` [m] (nothing in it, between the
        samples either, comes below it)."""
        for (lo, hi), bound in self.bounds.items():
            if bound >= level:
                low[lo:hi] = np.inf

    def _bound(self, lo: int, hi: int) -> float:
        """The bound of the span of candidate runs [lo, hi) [m] (-inf where none is made)."""
        pair = self.pair
        first = int(self.firsts[lo])
        stop = int(pair.starts[pair.run[int(self.firsts[hi - 1])] + 1]) - 1  # its last sample
        ends = [max(first - 1, 0), min(stop + 1, self.last)]
        wraps = first == 0 or stop == self.last  # the refinement's bracket crosses the wrap
        held = int(self.firsts[(lo + hi) // 2])
        drift = max(abs(self.path[e] - self.path[held]) for e in ends) + self.pad_a
        if wraps:  # any sample is within the whole path of the held one
            drift = self.path[-1] + 2 * self.pad_a
        if drift > SPAN_DRIFT:
            return -np.inf
        z = self.z[ends[0] : ends[1] + 1]
        if wraps:
            z = np.concatenate([z, self.z[[0, -1]]])
        z_lo, z_hi = float(z.min()) - self.pad_b, float(z.max()) + self.pad_b
        bound = self._swept(held, z_lo, z_hi) - drift
        return bound if bound > 0 else -np.inf  # a penetration's depth bounds nothing here

    def _swept(self, k: int, z_lo: float, z_hi: float) -> float:
        """The robot body at sample k against the other's box swept from ``z_lo`` to ``z_hi``
        (its centre's height [m]): on the hull, then (a mesh below the threshold) the mesh."""
        pair, exact = self.pair, self.pair.exact
        ba, bb = pair.bodies
        axis = int(np.argmax(np.abs(self.frame[2, :3])))
        size = np.array(bb.size, dtype=float)
        size[axis] += z_hi - z_lo
        frame = self.frame.copy()
        frame[2, 3] = 0.5 * (z_lo + z_hi)
        ta = exact.sample_transform(pair.a, ba, k)
        hull = exact.to_box(pair.a, ba, ta, size, frame, hull=True)
        if not pair.two_level or hull >= self.threshold:
            return hull
        mesh = exact.to_box(pair.a, ba, ta, size, frame, hull=False)
        return max(hull, min(mesh, self.threshold))


def sweeps_a_box(pair) -> bool:
    """The pair's other body is a box that only translates along the world's vertical, one of
    its own axes (an upper die), and its robot body a mesh: :class:`SpanTree` bounds it.
    GJK on two polytopes (a mesh's ``coal.Convex``, a box) ends on their exact closest
    features; on a curved primitive it stops within its tolerance (~1e-7 m: a swept box's
    distance could exceed a sample's); a primitive robot body is measured per sample."""
    track = pair.scene.tracks[pair.b]
    if track.body.kind != "box" or track.body.size is None or pair.still[pair.b].all():
        return False
    if pair.scene.tracks[pair.a].body.kind != "mesh":
        return False
    place = pair.place[pair.b]  # a fixed rotation: the box's frame only rises and falls with it
    if not (
        np.all(place[:, :3, :3] == place[:1, :3, :3]) and np.all(place[:, :2, 3] == place[0, :2, 3])
    ):
        return False
    frame = place[0] @ track.body.local
    return bool(np.max(np.abs(frame[2, :3])) > 1.0 - 1e-12)


def _largest(motion: np.ndarray) -> float:
    return float(motion.max()) if len(motion) else 0.0
