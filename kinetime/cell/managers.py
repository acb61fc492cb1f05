"""The second method for standard II: coal's broad-phase managers, sample by sample, to
cross-check :func:`~kinetime.cell.collision.sweep`."""

from __future__ import annotations

import numpy as np

from .scene import Scene


def manager_minimum(scene: Scene, times: np.ndarray) -> np.ndarray:
    """The smallest robot-to-other distance at each time, from coal's broad-phase
    managers (a dynamic AABB tree for the robot's bodies and one for the others).

    The second method: per sample it moves every object and lets the two trees find the closest
    pair. Slower in Python than :func:`sweep` (every object is moved at every sample), it serves
    to cross-check it.

    Returns:
        shape (len(times),) [m] (0 where bodies touch or overlap).
    """
    import coal

    place = scene.placements(times)
    objects = [coal.CollisionObject(t.body.geometry, coal.Transform3s()) for t in scene.tracks]
    robot, others = _manager(objects, scene.robot), _manager(objects, scene.others)
    out = np.empty(len(times))
    for k in range(len(times)):
        for i, track in enumerate(scene.tracks):
            tf = place[i, k] @ track.body.local
            objects[i].setTransform(coal.Transform3s(tf[:3, :3].copy(), tf[:3, 3].copy()))
        robot.update()
        others.update()
        callback = coal.DistanceCallBackDefault()
        robot.distance(others, callback)
        out[k] = max(callback.data.result.min_distance, 0.0)
    return out


def _manager(objects: list, which):
    """A dynamic AABB tree of ``objects[which]``."""
    import coal

    manager = coal.DynamicAABBTreeCollisionManager()
    for i in which:
        manager.registerObject(objects[i])
    manager.setup()
    return manager
