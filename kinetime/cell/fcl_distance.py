"""python-fcl's signed distance between two of a sweep's bodies: on their hulls (a mesh's
``fcl.Convex``) or their exact geometry, the penetration depth where they overlap, each body's
FCL transform made once per run of samples where it stands still."""

from __future__ import annotations

import fcl
import numpy as np

from .geometry import Body


class FclDistance:
    """python-fcl distance of two bodies at given placements (signed: < 0 inside), on their
    hulls (meshes' ``fcl.Convex``) or their exact geometry.

    Args:
        place: the sweep's placements (n_bodies, n, 4, 4), for :meth:`at_samples`.
        runs: per body, the run of every sample (samples where it stands still share one), so
            a body's FCL transform is made once per run.
    """

    def __init__(self, place: np.ndarray | None = None, runs=None) -> None:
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
        oa, ob = self.obj(i, a, hull), self.obj(j, b, hull)
        oa.setTransform(ta)
        ob.setTransform(tb)
        if not hull and not (a.convex and b.convex):
            self.mesh_count += 1
        return self._signed(oa, ob)

    def to_geometry(self, i, a: Body, ta, geometry, tb, hull: bool) -> float:
        """The distance of body i (its hull, or its exact geometry) at FCL transform ``ta`` to
        a convex FCL ``geometry`` at ``tb`` (a die's box swept along its stroke)."""
        oa = self.obj(i, a, hull)
        oa.setTransform(ta)
        if not hull and not a.convex:
            self.mesh_count += 1
        return self._signed(oa, self.fcl.CollisionObject(geometry, tb))

    def _signed(self, oa, ob) -> float:
        """python-fcl's distance of two placed objects, their penetration depth (< 0) where
        they overlap."""
        fcl = self.fcl
        self.count += 1
        d = fcl.distance(oa, ob, self.request, fcl.DistanceResult())
        if d <= 0.0:  # inside: the penetration depth from the contacts
            res = fcl.CollisionResult()
            fcl.collide(oa, ob, fcl.CollisionRequest(enable_contact=True, num_max_contacts=8), res)
            depth = max((c.penetration_depth for c in res.contacts), default=0.0)
            d = -abs(depth) if res.contacts else min(d, 0.0)
        return float(d)
