"""The stamping cell as a scene: every body and its world placement at any line time.

The retimed robot's links follow its joint splines; the lower dies stand still; each upper die
follows its press (underside at z_ud(t)); each neighbour robot stands at its base pose with the
retimed robot's joints at ``t + time_shift``, and each of a line's other robots
(:class:`RunningRobot`) with its own joints. Plain data, no transport: the collision sweep and the
viewer both read it.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..method.spline import PeriodicSpline
from ..robot.model import Robot
from .geometry import Body, robot_bodies, solid_body
from .model import Cell
from .rules import check_rules

#: Samples placed at once (the kinematics' temporaries grow with it).
CHUNK = 8192


@dataclass(frozen=True)
class Track:
    """A body, who owns it ("robot", a station's name or a neighbour's name) and its role:
    "robot", "neighbour", "lower_die" or "upper_die"."""

    body: Body
    owner: str
    role: str = "robot"

    @property
    def label(self) -> str:
        return (
            self.body.name
            if self.owner == "robot" or self.body.link is None
            else (f"{self.owner}/{self.body.name}")
        )


class Scene:
    """Bodies and their world placements at any line time.

    Args:
        tracks: the bodies, the retimed robot's first.
        placements: ``placements(times, only) -> (n_bodies, n_times, 4, 4)``: the world
            placement of each body's frame (its link's frame for robot bodies, the die's
            placement frame), of the bodies ``only`` (None: all); it may take ``out``, the
            array to fill (see :meth:`placements`).
    """

    def __init__(self, tracks: list[Track], placements: Callable[..., np.ndarray]) -> None:
        self.tracks = tracks
        self._placements = placements
        self._fills = callable(placements) and "out" in inspect.signature(placements).parameters

    def placements(
        self, times: np.ndarray, only: set[int] | None = None, out: np.ndarray | None = None
    ) -> np.ndarray:
        """World placements (n_bodies, n_times, 4, 4); with ``only``, just those bodies' are
        filled (the others are left zero, or as they are in ``out``, filled and returned)."""
        if out is None:
            return self._placements(times, only)
        if self._fills:
            return self._placements(times, only, out=out)
        rows = sorted(only) if only is not None else slice(None)
        out[rows] = self._placements(times, only)[rows]
        return out

    @property
    def robot(self) -> list[int]:
        return [i for i, t in enumerate(self.tracks) if t.owner == "robot"]

    @property
    def others(self) -> list[int]:
        return [i for i, t in enumerate(self.tracks) if t.owner != "robot"]

    @property
    def upper_dies(self) -> list[int]:
        return [i for i, t in enumerate(self.tracks) if t.role == "upper_die"]


@dataclass(frozen=True)
class RunningRobot:
    """Another robot of a line, running its own retimed trajectory.

    Attributes:
        name: its name in reports (its tracks' owner).
        robot: its model at its base in the world.
        joints: its joints over the line period in its own time, in ``robot.joint_names`` order.
        time_shift: its joints at this scene's time ``t`` are ``joints((t + time_shift) % P_S)``
            [s].
    """

    name: str
    robot: Robot
    joints: PeriodicSpline
    time_shift: float


def neighbour_robot(robot: Robot, nb) -> Robot:
    """The neighbour's robot at its base: the retimed robot's model, or its own URDF's (with the
    same joints: a neighbour runs the same cycle)."""
    if nb.urdf is None or Path(nb.urdf).resolve() == Path(robot.urdf).resolve():
        return robot.with_base(nb.base.matrix())
    other = Robot(nb.urdf, None, robot.package_dirs, nb.base.matrix())
    if other.joint_names != robot.joint_names:
        raise ConfigError(
            f"neighbour {nb.name!r}: its URDF's joints ({', '.join(other.joint_names)}) are "
            f"not the retimed robot's ({', '.join(robot.joint_names)}); a neighbour runs the "
            "same cycle, so give a robot with the same joints",
            "neighbours",
        )
    return other


def build_scene(
    robot: Robot,
    joints: PeriodicSpline,
    cell: Cell,
    line_period: float,
    robot_bodies_: list[Body] | None = None,
    others: tuple[RunningRobot, ...] = (),
    time_shift: float = 0.0,
) -> Scene:
    """The cell around the retimed robot.

    Args:
        robot: the retimed robot (its ``base`` in the world).
        joints: its joint values over the line period, channels in ``robot.joint_names`` order.
        cell: stations and neighbours.
        line_period: P_S [s].
        robot_bodies_: the robot's collision bodies, if already read.
        others: a line's other robots, each with its own trajectory (role "neighbour").
        time_shift: the retimed robot's joints at scene time ``t`` are
            ``joints((t + time_shift) % line_period)`` [s] (a line's playback runs the scene on
            the line clock, where each robot is at its own time ``t - offset``).
    """
    bodies = (
        robot_bodies_
        if robot_bodies_ is not None
        else robot_bodies(robot.document, robot.package_dirs)
    )
    tracks, movers = _robot_tracks(robot, joints, cell, bodies, others, time_shift)
    static, presses = _die_tracks(cell, tracks)
    placements = _placer(len(tracks), movers, static, presses, line_period)
    check_rules([t.label for t in tracks], cell.pairs, str(cell.path or "cell"))
    return Scene(tracks, placements)


def _robot_tracks(
    robot: Robot,
    joints: PeriodicSpline,
    cell: Cell,
    bodies: list[Body],
    others: tuple[RunningRobot, ...],
    time_shift: float,
) -> tuple[list[Track], list[tuple]]:
    """The robots' tracks: the retimed robot's, then each neighbour's and each of a line's
    other robots'; and per robot (its model, joint spline, time shift [s], track ids, links)."""
    tracks = [Track(b, "robot") for b in bodies]
    movers: list[tuple] = []  # robot, joints, shift, track ids, links
    movers.append((robot, joints, time_shift, list(range(len(tracks))), [b.link for b in bodies]))
    running = [
        (neighbour_robot(robot, nb), joints, nb.name, nb.time_shift) for nb in cell.neighbours
    ]
    running += [(o.robot, o.joints, o.name, o.time_shift) for o in others]
    for other, spline, name, shift in running:
        nb_bodies = robot_bodies(other.document, other.package_dirs)
        start = len(tracks)
        tracks += [Track(b, name, "neighbour") for b in nb_bodies]
        movers.append(
            (other, spline, shift, list(range(start, len(tracks))), [b.link for b in nb_bodies])
        )
    return tracks, movers


def _die_tracks(cell: Cell, tracks: list[Track]) -> tuple[list, list]:
    """Appends the stations' dies to ``tracks``: (track id, pose) of each lower die, and (track
    id, pose, press) of each upper die."""
    static: list[tuple[int, np.ndarray]] = []
    presses: list[tuple[int, np.ndarray, object]] = []
    for st in cell.stations:
        if st.lower_die is not None:
            static.append((len(tracks), st.lower_die.pose.matrix()))
            tracks.append(Track(solid_body(st.lower_die), st.name, "lower_die"))
        if st.upper_die is not None:
            presses.append((len(tracks), st.upper_die.pose.matrix(), st.press))
            tracks.append(Track(solid_body(st.upper_die, moving=True), st.name, "upper_die"))
    return static, presses


def _placer(
    n_tracks: int, movers: list[tuple], static: list, presses: list, line_period: float
) -> Callable[..., np.ndarray]:
    """The scene's ``placements(times, only=None, out=None)``: every track's (or the ``only``
    ones') world transforms at line times [s], shape (n_tracks, n_times, 4, 4)."""

    def placements(times: np.ndarray, only: set[int] | None = None, out=None) -> np.ndarray:
        times = np.atleast_1d(np.asarray(times, dtype=float))
        out = np.zeros((n_tracks, len(times), 4, 4)) if out is None else out
        for who, spline, shift, ids, links in movers:
            wanted = [k for k, i in enumerate(ids) if only is None or i in only]
            if not wanted:
                continue
            unique = list(dict.fromkeys(links[k] for k in wanted))
            for s in range(0, len(times), CHUNK):  # bounded temporaries of the kinematics
                span = slice(s, s + CHUNK)
                values = spline((times[span] + shift) % line_period)
                placed = who.link_placements(values, unique)
                for k in wanted:
                    out[ids[k], span] = placed[unique.index(links[k])]
        for i, pose in static:
            if only is None or i in only:
                out[i] = pose
        for i, pose, press in presses:
            if only is None or i in only:
                out[i] = upper_die_placements(pose, press, times, line_period)
        return out

    return placements


def upper_die_placements(pose: np.ndarray, press, times: np.ndarray, period: float) -> np.ndarray:
    """An upper die's world placements at line times ``times`` [s], (len(times), 4, 4): its
    pose (4, 4) at the top, lowered to its press's underside (``period``: P_S [s])."""
    out = np.broadcast_to(pose, (len(times), 4, 4)).copy()
    out[:, 2, 3] = pose[2, 3] + press.underside(times, period)
    return out
