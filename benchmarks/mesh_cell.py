"""A press cell around an example-robot-data arm with collision meshes, for the mesh benchmarks
and the exhaustive-sweep test.

The arm swings its first joint between two presses (at -x and +x), dipping into each; two
neighbours (the same arm) stand beyond the presses and run the same cycle slightly shifted in
time. The dies are placed from the arm's own motion: a lower die's top a few centimetres under
the lowest point of the arm over its footprint, an upper die's stroke and top chosen so its
underside stays above the arm while the arm is inside. Dies are boxes, or meshes of a few
thousand triangles (a slab with a punch on it: not convex).
"""

from __future__ import annotations

import importlib.metadata
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kinetime.cell.geometry import robot_bodies
from kinetime.cell.model import Cell, Neighbour, PairRule, Pose, Solid, Station
from kinetime.cell.press import CrankPress
from kinetime.method.trajectory import Trajectory
from kinetime.robot.model import Robot


@dataclass(frozen=True)
class Arm:
    """An example-robot-data arm and its cycle: centre joint values, which joint swings and
    which lifts, and the joints left redundant (7-DOF arms)."""

    urdf: str
    centre: tuple[float, ...]
    lift: int = 1
    redundant: tuple[str, ...] = ()
    hold: tuple[str, ...] = ()


ARMS = {
    "ur5": Arm("ur_description/urdf/ur5_robot.urdf", (0.0, -1.2, 1.4, -1.6, -1.4, 0.2)),
    "xarm7": Arm(
        "xarm_description/urdf/xarm7.urdf", (0.0, 0.3, 0.0, 1.2, 0.0, 0.9, 0.0), 1, ("joint3",)
    ),
    "panda": Arm(
        "panda_description/urdf/panda.urdf",
        (0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8, 0.02, 0.02),
        1,
        ("panda_joint3",),
        ("panda_finger_joint1", "panda_finger_joint2"),
    ),
}
#: Clearance of the dies from the arm's reach [m] (so the minimum clearance is a few cm).
GAP = 0.06
DIE = (0.30, 0.40, 0.10)


def urdf_path(relative: str) -> Path:
    """A URDF shipped by the example-robot-data package."""
    dist = importlib.metadata.distribution("example-robot-data")
    for f in dist.files or ():
        if str(f).replace("\\", "/").endswith(relative):
            return Path(dist.locate_file(f))
    raise FileNotFoundError(relative)


def cycle(robot: Robot, arm: Arm, n: int, period: float = 4.0) -> Trajectory:
    """The arm's joint cycle: joint 0 swings from +x (t = 0) to -x (t = P/2); ``lift`` dips in."""
    t = np.arange(n) * period / n
    w = 2 * np.pi / period
    q = np.tile(np.asarray(arm.centre, dtype=float), (n, 1))
    q[:, 0] = 0.05 + (np.pi / 2 - 0.05) * (1 - np.cos(w * t))
    q[:, arm.lift] += 0.12 * np.cos(2 * w * t)
    for k, joint in enumerate(robot.joints):
        if k not in (0, arm.lift) and joint.upper - joint.lower > 0.1:  # fingers are held
            q[:, k] += 0.05 * np.sin(w * t + k)
    return Trajectory(period / n, robot.joint_names, q)


def _reach(robot: Robot, traj: Trajectory) -> tuple[np.ndarray, list[np.ndarray]]:
    """The tool's x over the cycle, and every body's hull points in the world, (n, k, 3) each."""
    bodies = robot_bodies(robot.urdf, robot.package_dirs)
    links = list(dict.fromkeys(b.link for b in bodies))
    place = robot.link_placements(traj.values, links)
    pts = [
        np.einsum("nij,kj->nki", place[links.index(b.link), :, :3, :3], b.points)
        + place[links.index(b.link), :, None, :3, 3]
        for b in bodies
    ]
    return robot.tool_poses(traj.values)[0][:, 0], pts


def case(
    name: str, n: int = 1200, dies: str = "box", folder: Path | None = None, neighbours: int = 2
) -> tuple[Robot, Trajectory, Cell]:
    """The robot, its cycle of ``n`` samples and the cell (2 presses, ``neighbours`` arms).

    Args:
        name: a key of :data:`ARMS`.
        n: samples of the cycle.
        dies: "box" or "mesh" (meshes are written into ``folder``).
        folder: where mesh dies are written (needed for "mesh").
        neighbours: 0 to 6 neighbour arms (pairs at +-2x, +-4x, +-6x the press distance).
    """
    arm = ARMS[name]
    robot = Robot(urdf_path(arm.urdf))
    traj = cycle(robot, arm, n)
    tool_x, pts = _reach(robot, traj)
    px = float(np.max(np.abs(tool_x))) * 0.95
    period = traj.period * 1.3
    stations = []
    for s, (sign, phase) in enumerate(((-1, 180.0), (1, 0.0))):
        cx = sign * px
        inside = [
            (np.abs(p[:, :, 0] - cx) < 0.5 * DIE[0] + GAP)
            & (np.abs(p[:, :, 1]) < 0.5 * DIE[1] + GAP)
            for p in pts
        ]
        z_low = min(float(p[:, :, 2][i].min()) for p, i in zip(pts, inside, strict=True) if i.any())
        lower_centre = (cx, 0.0, z_low - GAP - 0.5 * DIE[2])
        press = CrankPress(0.25, 0.2, 0.0, phase)
        t_line = np.arange(n) * period / n  # the retime keeps die-area times roughly in place
        s_t = press.slide(press.crank_angle(t_line, period))[:, None]
        z_high = max(
            float((p[:, :, 2] + s_t)[i].max()) for p, i in zip(pts, inside, strict=True) if i.any()
        )
        press = CrankPress(0.25, 0.2, z_high + 2 * GAP, phase)
        name_s = f"press-{s + 1}"
        lower = _die(f"{name_s}.lower_die", dies, folder, Pose(lower_centre), False)
        upper = _die(f"{name_s}.upper_die", dies, folder, Pose((cx, 0.0, 0.0)), True)
        x_range = (cx - 0.5 * DIE[0] - 0.1, cx + 0.5 * DIE[0] + 0.1)
        stations.append(Station(name_s, tuple(sorted(x_range)), lower, upper, press))
    nbs = tuple(
        Neighbour(f"arm-{side}{k + 1}", None, Pose((sgn * 2 * px * (k + 1), 0.0, 0.0)), 0.05 * sgn)
        for k in range((neighbours + 1) // 2)
        for side, sgn in (("right", 1), ("left", -1))
    )[:neighbours]
    cell = Cell(
        line_period=period,
        tune=False,
        redundant=arm.redundant,
        hold={name: float(arm.centre[robot.joint_names.index(name)]) for name in arm.hold},
        safety_margin=0.02,
        stations=tuple(stations),
        neighbours=nbs,
        pairs=(PairRule("*", "*.lower_die", 0.0, False, "the arm dips towards the part"),),
    )
    return robot, traj, cell


def _die(name: str, dies: str, folder: Path | None, pose: Pose, moving: bool) -> Solid:
    if dies == "box":
        return Solid(name, DIE, None, pose)
    path = Path(folder) / "die.stl"
    if not path.exists():
        die_mesh().export(path)
    if not moving:  # the mesh's frame is its underside's centre
        pose = Pose((pose.xyz[0], pose.xyz[1], pose.xyz[2] - 0.5 * DIE[2]))
    return Solid(name, None, path, pose)


def die_mesh(subdivisions: int = 3):
    """A die of a few thousand triangles (3840 by default): a slab of the box die's size with a
    punch on its top, inside the box's outline (not convex). Each subdivision quadruples the
    triangles."""
    import trimesh

    slab = trimesh.creation.box((DIE[0], DIE[1], 0.6 * DIE[2]))
    slab.apply_translation((0, 0, 0.3 * DIE[2]))
    punch = trimesh.creation.box((0.5 * DIE[0], 0.6 * DIE[1], 0.4 * DIE[2]))
    punch.apply_translation((0, 0, 0.8 * DIE[2]))
    for _ in range(subdivisions):
        slab, punch = slab.subdivide(), punch.subdivide()
    return trimesh.util.concatenate([slab.subdivide(), punch])
