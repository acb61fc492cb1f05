"""Playback of a retimed cycle in meshcat: live from a local server, or as one standalone HTML.

The replay is built as plain data first (:class:`Replay`: named bodies and, per frame, each
body's world transform), apart from the meshcat transport, so it is tested without a browser.
The live player pushes frames in real time with an injectable clock; the standalone file carries
a meshcat animation with play, pause and scrubbing.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..cell.scene import Scene
from ..errors import ConfigError

#: Frames per second of the replay.
FPS = 30
#: Colours by role (RGB hex); the original's ghost is translucent.
COLOURS = {
    "robot": 0xE8731A,
    "neighbour": 0x8A9099,
    "lower_die": 0x4A5A70,
    "upper_die": 0x6A7F9E,
    "original": 0xD62728,
}
GHOST_OPACITY = 0.35
#: meshcat's cylinders run along y, URDF's along z.
_CYLINDER_FIX = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])


@dataclass(frozen=True)
class Node:
    """One body of the replay.

    Attributes:
        path: meshcat path, "kinetime/<owner>/<body>".
        kind: "box", "cylinder", "sphere" or "mesh".
        dims: box size, (radius, length) or (radius,) [m]; None for a mesh.
        mesh: (vertices (m, 3), faces (k, 3)) for a mesh.
        colour: RGB hex.
        opacity: 1 opaque.
    """

    path: str
    kind: str
    dims: tuple | None
    mesh: tuple | None = field(repr=False)
    colour: int
    opacity: float


@dataclass(frozen=True)
class Replay:
    """Frames of named transforms.

    Attributes:
        nodes: the bodies.
        times: frame times [s], shape (n_frames,), over one line period.
        transforms: world transform of each node's geometry, (n_frames, n_nodes, 4, 4).
        period: the line period [s].
    """

    nodes: tuple[Node, ...]
    times: np.ndarray = field(repr=False)
    transforms: np.ndarray = field(repr=False)
    period: float

    def frame(self, t: float) -> dict[str, np.ndarray]:
        """The transforms of the frame nearest line time ``t`` (looping) [s]."""
        k = int(round((t % self.period) * len(self.times) / self.period)) % len(self.times)
        return {n.path: self.transforms[k, i] for i, n in enumerate(self.nodes)}


def _geometry_fix(kind: str) -> np.ndarray:
    return _CYLINDER_FIX if kind == "cylinder" else np.eye(4)


def build_replay(
    scene: Scene,
    period: float,
    fps: int = FPS,
    ghost: tuple[Scene, float] | None = None,
) -> Replay:
    """The replay of a scene over one line period.

    Args:
        scene: bodies and placements (the retimed robot, dies, neighbours).
        period: the line period [s].
        fps: frames per second.
        ghost: (scene of the original robot, its period P_M [s]), shown translucent, running
            on its own clock (line time modulo P_M).
    """
    n = max(2, int(round(period * fps)))
    times = np.arange(n) * period / n
    parts = [(scene, times, None)]
    if ghost is not None:
        parts.append((ghost[0], times % ghost[1], "original"))
    nodes, blocks = [], []
    for sc, tt, role in parts:
        place = sc.placements(tt)
        for i, track in enumerate(sc.tracks):
            body = track.body
            owner = "original" if role else track.owner
            colour = COLOURS["original" if role else track.role]
            dims = None
            mesh = None
            if body.kind == "mesh":
                mesh = (body.vertices, body.faces)
            else:
                dims = body.dims
            nodes.append(
                Node(
                    f"kinetime/{owner}/{body.name}".replace("#", "_"),
                    body.kind,
                    dims,
                    mesh,
                    colour,
                    GHOST_OPACITY if role else 1.0,
                )
            )
            blocks.append(place[i] @ body.local @ _geometry_fix(body.kind))
    transforms = np.stack(blocks, axis=1)
    return Replay(tuple(nodes), times, transforms, float(period))


# -- meshcat transport -------------------------------------------------------------------------


def _meshcat_object(node: Node):
    import meshcat.geometry as mg

    if node.kind == "box":
        geom = mg.Box(list(node.dims))
    elif node.kind == "cylinder":
        geom = mg.Cylinder(node.dims[1], node.dims[0])
    elif node.kind == "sphere":
        geom = mg.Sphere(node.dims[0])
    else:
        geom = mg.TriangularMeshGeometry(*node.mesh)
    material = mg.MeshLambertMaterial(
        color=node.colour, opacity=node.opacity, transparent=node.opacity < 1.0
    )
    return geom, material


def load(vis, replay: Replay) -> None:
    """Put every body of the replay into a meshcat visualizer, at its first frame, with the
    camera on the cell's bounding box (see :mod:`~kinetime.view.camera`)."""
    from .camera import aim, bounding_box, frame_box

    for i, node in enumerate(replay.nodes):
        geom, material = _meshcat_object(node)
        vis[node.path].set_object(geom, material)
        vis[node.path].set_transform(replay.transforms[0, i])
    aim(vis, frame_box(*bounding_box(replay)))


def animate(vis, replay: Replay, play: bool = True, repetitions: int = 1000) -> None:
    """Give the visualizer the replay as a meshcat animation (play, pause, scrub)."""
    from meshcat.animation import Animation

    fps = len(replay.times) / replay.period
    anim = Animation(default_framerate=fps)
    for k in range(len(replay.times)):
        with anim.at_frame(vis, k) as frame:
            for i, node in enumerate(replay.nodes):
                frame[node.path].set_transform(replay.transforms[k, i])
    vis.set_animation(anim, play=play, repetitions=repetitions)


def standalone_html(replay: Replay) -> str:
    """One self-contained HTML page (no network, no server) that replays the cycle; the same
    replay gives the same bytes (see :mod:`~kinetime.view.page`)."""
    from .page import recording_visualizer

    vis = recording_visualizer()
    load(vis, replay)
    animate(vis, replay, play=True)
    return vis.window.html()


class Player:
    """Plays a replay in real time by pushing each frame's transforms.

    Args:
        replay: the frames.
        send: ``send(path, transform)`` (a meshcat visualizer's set_transform, or a test's list).
        clock: seconds, monotonic (injectable).
        sleep: waits a number of seconds (injectable).
    """

    def __init__(
        self,
        replay: Replay,
        send: Callable[[str, np.ndarray], None],
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.replay, self.send, self.clock, self.sleep = replay, send, clock, sleep

    def run(self, duration: float | None = None) -> int:
        """Loop until ``duration`` [s] has passed (forever when None); returns frames sent."""
        start = self.clock()
        step = self.replay.period / len(self.replay.times)
        sent = 0
        while True:
            now = self.clock() - start
            if duration is not None and now >= duration:
                return sent
            for path, tf in self.replay.frame(now).items():
                self.send(path, tf)
            sent += 1
            self.sleep(max(0.0, step - ((self.clock() - start) - now)))


def replay_of_result(result, fps: int = FPS, ghost: bool = True) -> Replay:
    """The replay of a retime: its cell scene (or the robot alone) and the original as a ghost."""
    from ..cell.model import Cell
    from ..cell.scene import build_scene

    robot = result.robot
    if robot is None or result.joints is None:
        raise ConfigError("a replay needs a robot: give the URDF before the trajectory", "--html")
    period = result.timing.line_period
    if result.collision is not None and result.collision.scene is not None:
        scene = result.collision.scene
    else:  # the robot alone, or in the cell it was checked in (a line's robot)
        cell = result.collision.cell if result.collision is not None else None
        scene = build_scene(robot, result.joints.after, cell or Cell(), period)
    original = None
    if ghost:
        original = (
            build_scene(robot, result.joints.before, Cell(), result.timing.robot_period),
            result.timing.robot_period,
        )
    return build_replay(scene, period, fps, original)
