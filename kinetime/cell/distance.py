"""Coal's signed distance between two of a sweep's bodies: on their hulls (a mesh's
``coal.Convex``) or their exact geometry, the penetration depth where they overlap, each body's
transform made once per run of samples where it stands still.

Coal (the maintained FCL, Pinocchio's own collision library) is used rather than python-fcl:
python-fcl's libccd GJK returns distances too long between boxes, and between a hull and a box,
whose faces are parallel (flexible-collision-library/fcl#508): 3.317 m for two unit boxes 4 m
apart, a clearance overstated by up to 0.69 m in about 3% of axis-aligned placements on a
0.1 m grid, exactly how a press cell's dies and boxes stand. Coal's GJK/EPA gives them to 1e-10 m.
"""

from __future__ import annotations

import coal
import numpy as np

from .geometry import Body


class Distance:
    """Coal's distance of two bodies at given placements (signed: < 0 inside), on their hulls
    (meshes' ``coal.Convex``) or their exact geometry.

    Args:
        place: the sweep's placements (n_bodies, n, 4, 4), for :meth:`at_samples`.
        runs: per body, the run of every sample (samples where it stands still share one), so
            a body's transform is made once per run.
    """

    def __init__(self, place: np.ndarray | None = None, runs=None) -> None:
        self.request = coal.DistanceRequest()
        self.request.enable_signed_distance = True
        self.contact = coal.CollisionRequest(coal.CollisionRequestFlag.CONTACT, 8)
        self.place, self.runs = place, runs
        self.transforms: dict[tuple[int, int], object] = {}
        self.count = 0
        self.mesh_count = 0

    def transform(self, placed: np.ndarray):
        """The coal transform of a geometry placed at (4, 4) in the world."""
        return coal.Transform3s(np.ascontiguousarray(placed[:3, :3]), placed[:3, 3].copy())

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

    def between(self, i, a: Body, ta, j, b: Body, tb, hull: bool, result=None) -> float:
        """The distance with the bodies' geometries at coal transforms ``ta`` and ``tb`` (its
        witness points and normal, from a to b, in ``result``: a ``coal.DistanceResult``)."""
        if not hull and not (a.convex and b.convex):
            self.mesh_count += 1
        return self._signed(_shape(a, hull), ta, _shape(b, hull), tb, result)

    def to_box(self, i, a: Body, ta, size: np.ndarray, frame: np.ndarray, hull: bool) -> float:
        """The distance of body i (its hull, or its exact geometry) at coal transform ``ta`` to
        a box of edges ``size`` [m] placed at ``frame`` (4, 4) (a die's box swept along its
        stroke)."""
        if not hull and not a.convex:
            self.mesh_count += 1
        box = coal.Box(*np.asarray(size, dtype=float))
        return self._signed(_shape(a, hull), ta, box, self.transform(frame))

    def _signed(self, ga, ta, gb, tb, result=None) -> float:
        """Coal's distance of two placed geometries, their penetration depth (< 0) where they
        overlap (a mesh's triangle tree gives no depth by distance: its contacts do)."""
        self.count += 1
        result = coal.DistanceResult() if result is None else result
        d = coal.distance(ga, ta, gb, tb, self.request, result)
        if d <= 0.0 and (isinstance(ga, coal.BVHModelBase) or isinstance(gb, coal.BVHModelBase)):
            res = coal.CollisionResult()
            coal.collide(ga, ta, gb, tb, self.contact, res)
            depths = [c.penetration_depth for c in res.getContacts()]
            d = min(min(depths), 0.0) if depths else min(d, 0.0)
        return float(d)


def _shape(body: Body, hull: bool):
    """The body's geometry to measure: its hull where asked and it has one."""
    return body.hull if hull and body.hull is not None else body.geometry
