"""Where the replay's camera looks: at the middle of the cell's bounding box (every body over the
whole cycle), from a distance at which the whole box is in view.

meshcat 0.3.2's orbit controls always look at the viewer's origin and its protocol has no command
to move that target, so the replay moves the cell instead: the ``kinetime`` node (every body) and
the floor grid are shifted by minus the box's middle, which puts the middle at the viewer's
origin. Bodies keep their world poses relative to the ``kinetime`` node; the camera's position is
set in the frame ``/Cameras/default/rotated`` (``[x, z, -y]`` of a world offset).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: The camera's vertical field of view [deg] (meshcat's default 75 distorts a long cell) and
#: meshcat 0.3.2's far plane [m].
FOV_DEG = 45.0
DEFAULT_FAR = 100.0
#: The width / height of the page the framing assumes (a landscape window; a taller one crops
#: the box's sides, a wider one leaves room beside it).
ASPECT = 4 / 3
#: From the box's middle towards the camera: in front (-y), a little downstream (+x), above.
DIRECTION = (0.25, -1.0, 0.35)
#: The box's projection fills 1 / MARGIN of the view in its tighter direction.
MARGIN = 1.05
#: The camera keeps at least this far from the box's middle [m].
MIN_DISTANCE = 0.1


@dataclass(frozen=True)
class CameraView:
    """A camera placement in the world frame.

    Attributes:
        lower, upper: the bounding box's corners [m], shape (3,).
        target: the point looked at, the box's middle [m], shape (3,).
        position: the camera [m], shape (3,).
        far: the far clipping distance [m].
        fov_deg: the vertical field of view [deg].
    """

    lower: np.ndarray
    upper: np.ndarray
    target: np.ndarray
    position: np.ndarray
    far: float
    fov_deg: float = FOV_DEG


def node_extent(node) -> tuple[np.ndarray, np.ndarray]:
    """A replay node's geometry bounds in its own frame (meshcat's: cylinders along y) [m]."""
    if node.kind == "mesh":
        vertices = np.asarray(node.mesh[0], dtype=float)
        return vertices.min(axis=0), vertices.max(axis=0)
    dims = np.asarray(node.dims, dtype=float)
    if node.kind == "box":
        half = 0.5 * dims
    elif node.kind == "cylinder":
        half = np.array([dims[0], 0.5 * dims[1], dims[0]])
    else:  # sphere
        half = np.full(3, dims[0])
    return -half, half


def bounding_box(replay) -> tuple[np.ndarray, np.ndarray]:
    """The world-frame box that holds every body of the replay at every frame [m], (3,), (3,)."""
    lower, upper = np.full(3, np.inf), np.full(3, -np.inf)
    signs = np.array([[i >> k & 1 for k in range(3)] for i in range(8)], dtype=bool)
    for i, node in enumerate(replay.nodes):
        lo, hi = node_extent(node)
        corners = np.where(signs, hi, lo)  # (8, 3)
        frames = replay.transforms[:, i]  # (n_frames, 4, 4)
        world = corners @ frames[:, :3, :3].transpose(0, 2, 1) + frames[:, None, :3, 3]
        lower = np.minimum(lower, world.reshape(-1, 3).min(axis=0))
        upper = np.maximum(upper, world.reshape(-1, 3).max(axis=0))
    return lower, upper


def frame_box(
    lower: np.ndarray,
    upper: np.ndarray,
    direction: tuple[float, float, float] = DIRECTION,
    fov_deg: float = FOV_DEG,
    aspect: float = ASPECT,
    margin: float = MARGIN,
) -> CameraView:
    """The camera that looks at the box's middle along ``-direction`` with the whole box in view.

    Each corner ``q`` (from the middle) needs the camera at a distance ``d`` along ``direction``
    with ``|q . right| <= (d - q . w) tan(h / 2)`` and ``|q . up| <= (d - q . w) tan(v / 2)``;
    ``d`` is the smallest that holds for all eight, the lateral parts scaled by ``margin``.
    """
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    target = 0.5 * (lower + upper)
    w = np.asarray(direction, dtype=float)
    w /= np.linalg.norm(w)
    right = np.cross(-w, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, -w)
    tan_v = np.tan(np.radians(fov_deg) / 2)
    tan_h = aspect * tan_v
    signs = np.array([[i >> k & 1 for k in range(3)] for i in range(8)], dtype=bool)
    q = np.where(signs, upper, lower) - target
    lateral = np.maximum(np.abs(q @ right) / tan_h, np.abs(q @ up) / tan_v)
    distance = max(float(np.max(q @ w + margin * lateral)), MIN_DISTANCE)
    radius = 0.5 * float(np.linalg.norm(upper - lower))
    far = max(DEFAULT_FAR, 2.0 * (distance + radius))
    return CameraView(lower, upper, target, target + distance * w, far, float(fov_deg))


def aim(vis, view: CameraView) -> None:
    """Point a meshcat visualizer's camera at ``view``: the cell and grid shifted so that the
    target sits at the viewer's origin, the camera placed and its far plane set."""
    shift = np.eye(4)
    shift[:3, 3] = -view.target
    vis["kinetime"].set_transform(shift)
    vis["/Grid"].set_transform(shift)
    vis["/Axes"].set_transform(shift)
    x, y, z = (float(v) for v in view.position - view.target)
    camera = vis["/Cameras/default/rotated/<object>"]
    camera.set_property("position", [x, z, -y])
    camera.set_property("far", float(view.far))
    camera.set_property("fov", float(view.fov_deg))
