"""The second method for standard II: python-fcl's broad-phase managers, sample by sample, to
cross-check :func:`~kinetime.cell.collision.sweep`."""

from __future__ import annotations

import numpy as np

from .scene import Scene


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
