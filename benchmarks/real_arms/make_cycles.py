"""Press-tending cycles of example-robot-data arms, for ``bench_real_arms.py``.

Each arm picks a part in press-1 and places it in press-2: it swings its first joint to the
press, goes down into the die (a dwell at the part), comes up, swings to the other press and
does the same; the joints move on 7th-order smoothsteps (zero velocity, acceleration and jerk
at every waypoint), as a teach-pendant program with blended moves would. The CSVs are joint
space (every joint of the arm's chain), one cycle of ``SAMPLES`` rows at 12 significant digits.

It also writes the two cycles of a newcomer's line of two other robots (:data:`PROGRAMS`: a
Panda and a Kinova, from joint waypoints), links ``robots`` here to example-robot-data's robots
folder and ``share`` to the folder that holds it (the cells' and the lines' ``package://`` and
URDF paths go through them), and prints where the tool is at each press, the figures the cell
files' die positions were written from. Run:
python benchmarks/real_arms/make_cycles.py
"""

from __future__ import annotations

import importlib.util
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
SAMPLES = 4000


@dataclass(frozen=True)
class Arm:
    """An arm's cycle: its URDF (under example-robot-data's robots), the joints of the CSV, the
    centre pose, the first (swing) joint's value at press-1 and press-2, and the joints that
    lower the tool into a die with how far they move [rad or m]."""

    urdf: str
    joints: tuple[str, ...]
    centre: tuple[float, ...]
    swing: tuple[str, float, float]
    dip: dict[str, float]
    period: float  # P_M [s]
    yaw_deg: float = 0.0  # the base's yaw in the cell (the presses along the world's x)


ARMS = {
    "tiago": Arm(
        "tiago_description/robots/tiago.urdf",
        (
            "torso_lift_joint",
            "arm_1_joint",
            "arm_2_joint",
            "arm_3_joint",
            "arm_4_joint",
            "arm_5_joint",
            "arm_6_joint",
            "arm_7_joint",
        ),
        (0.20, 0.0, 0.3, -1.6, 1.6, 0.0, -0.9, 0.0),
        ("arm_1_joint", 0.35, 2.35),
        {"arm_2_joint": -0.5},
        7.0,
        -125.0,
    ),
    "pr2": Arm(
        "pr2_description/urdf/pr2.urdf",
        (
            "torso_lift_joint",
            "l_shoulder_pan_joint",
            "l_shoulder_lift_joint",
            "l_upper_arm_roll_joint",
            "l_elbow_flex_joint",
            "l_forearm_roll_joint",
            "l_wrist_flex_joint",
            "l_wrist_roll_joint",
        ),
        (0.15, 0.0, 0.5, 0.0, -0.5, 0.0, -0.8, 0.0),
        ("l_shoulder_pan_joint", -0.3, 2.1),
        {"l_elbow_flex_joint": 0.45},
        11.0,
        -142.0,
    ),
    "talos": Arm(
        "talos_data/robots/talos_left_arm.urdf",
        (
            "arm_left_2_joint",
            "arm_left_3_joint",
            "arm_left_4_joint",
            "arm_left_5_joint",
            "arm_left_6_joint",
            "arm_left_7_joint",
        ),
        (0.1, 0.0, -1.6, 0.0, 0.0, 0.0),
        ("arm_left_3_joint", -0.4, 2.4),
        {"arm_left_4_joint": 0.3},
        5.0,
        -147.0,
    ),
    "ur10": Arm(
        "ur_description/urdf/ur10_robot.urdf",
        (
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint",
        ),
        (0.0, -1.3, 1.6, -1.9, -1.57, 0.0),
        ("shoulder_pan_joint", -1.2, 1.2),
        {"shoulder_lift_joint": 0.18, "elbow_joint": 0.1},
        11.0,  # the swing's 2.4 rad in 2.64 s: 1.99 rad/s at its peak (v_max 2.16)
        -100.0,
    ),
}


@dataclass(frozen=True)
class Program:
    """A pick-and-place program of joint waypoints, as a newcomer wrote it (a helper who read only
    the README, 2026-12-24, solving each waypoint with Pinocchio's IK: the tool pointing down on
    press-1's lower die, lifted above it, lifted above press-2's, on it): every move a
    smoothstep, each segment's length from the URDF's velocity limits (95% of them), at 2 ms.

    Attributes:
        urdf: under example-robot-data's robots; joints: the CSV's columns.
        pick, lifted_pick, lifted_place, place: the waypoints [rad].
        samples: each segment's samples: a half dwell at the pick, the lift, the carry, the
            approach, the dwell at the place, the lift, the return, the approach, a half dwell.
    """

    urdf: str
    joints: tuple[str, ...]
    pick: tuple[float, ...]
    lifted_pick: tuple[float, ...]
    lifted_place: tuple[float, ...]
    place: tuple[float, ...]
    samples: tuple[int, ...]
    dt: float = 0.002


#: The newcomer's line of two other robots (``line_panda_kinova.toml``).
PROGRAMS = {
    "panda": Program(
        "panda_description/urdf/panda.urdf",
        tuple(f"panda_joint{i}" for i in range(1, 8)),
        (2.29743866748, 0.310337435814, 4.051198519e-16, -2.00136748227, 4.41277959417e-16,
         2.31170491808, 0.785),
        (2.29743866748, -0.399215781255, 5.19911152107e-16, -2.42808816627, 6.36287483564e-16,
         2.02887238501, 0.785),
        (0.844153986113, -0.399215781255, 5.19911152107e-16, -2.42808816627, 6.36287483564e-16,
         2.02887238501, 0.785),
        (0.844153986113, 0.310337435801, 3.36360153217e-16, -2.00136748249, 5.12698621816e-16,
         2.31170491829, 0.785),
        (75, 376, 769, 376, 150, 376, 769, 376, 75),
    ),
    "kinova": Program(
        "kinova_description/robots/kinova.urdf",
        tuple(f"j2s6s200_joint_{i}" for i in range(1, 7)),
        (2.56291345841, 4.10618475804, 0.85251285938, -0.285938699191, 1.46323204896,
         -0.0315519566833),
        (2.42471386698, 3.85311223787, 0.531471428763, -0.499711614415, 1.41237303019,
         -0.0859143928663),
        (3.35200908498, 3.85311223787, 0.531471428763, -0.499711614415, 1.41237303019,
         -0.0859143928663),
        (3.49020867641, 4.10618475804, 0.85251285938, -0.285938699191, 1.46323204896,
         -0.0315519566833),
        (75, 588, 1699, 588, 150, 588, 1699, 588, 75),
    ),
}  # fmt: skip


def program_cycle(program: Program) -> np.ndarray:
    """The joint values over one cycle of a :class:`Program`, shape (n, len(joints))."""
    at = [program.pick, program.lifted_pick, program.lifted_place, program.place]
    moves = [(0, 0), (0, 1), (1, 2), (2, 3), (3, 3), (3, 2), (2, 1), (1, 0), (0, 0)]
    rows = []
    for (a, b), n in zip(moves, program.samples, strict=True):
        start, end = np.asarray(at[a]), np.asarray(at[b])
        rows.append(start + np.outer(smoothstep(np.arange(n) / n), end - start))
    return np.vstack(rows)


def robots_folder() -> Path:
    """example-robot-data's ``robots`` folder (its URDFs and meshes)."""
    spec = importlib.util.find_spec("cmeel")
    prefix = Path(sys.prefix) / "lib"
    share = "python*/site-packages/cmeel.prefix/share/example-robot-data/robots"
    found = sorted(prefix.glob(share))
    if not found:
        raise SystemExit(f"example-robot-data is not installed (cmeel: {spec})")
    return found[0]


def smoothstep(u: np.ndarray) -> np.ndarray:
    """0 -> 1 with zero velocity, acceleration and jerk at both ends (degree 7)."""
    u = np.clip(u, 0.0, 1.0)
    return u**4 * (35 - 84 * u + 70 * u**2 - 20 * u**3)


#: The program as fractions of the cycle: (start, end) of each move.
SWING_OUT, SWING_BACK = (0.28, 0.52), (0.78, 1.02)
DOWN_1, UP_1 = (0.04, 0.12), (0.16, 0.24)
DOWN_2, UP_2 = (0.54, 0.62), (0.66, 0.74)


def _move(u: np.ndarray, span: tuple[float, float]) -> np.ndarray:
    a, b = span
    return smoothstep((u - a) / (b - a)) + smoothstep((u + 1 - a) / (b - a)) - 1.0


def cycle(arm: Arm, n: int = SAMPLES) -> np.ndarray:
    """The joint values over one cycle, shape (n, len(arm.joints))."""
    u = np.arange(n) / n
    q = np.tile(np.asarray(arm.centre, dtype=float), (n, 1))
    joint, s0, s1 = arm.swing
    q[:, arm.joints.index(joint)] = s0 + (s1 - s0) * (_move(u, SWING_OUT) - _move(u, SWING_BACK))
    dip = _move(u, DOWN_1) - _move(u, UP_1) + _move(u, DOWN_2) - _move(u, UP_2)
    for name, amount in arm.dip.items():
        q[:, arm.joints.index(name)] += amount * dip
    return q


def write(name: str, arm: Arm, robots: Path) -> None:
    from kinetime.robot.model import Robot

    q = cycle(arm)
    t = np.arange(len(q)) * arm.period / len(q)
    header = ",".join(("t", *arm.joints))
    rows = np.column_stack([t, q])
    np.savetxt(HERE / f"{name}.csv", rows, fmt="%.12g", delimiter=",", header=header, comments="")
    yaw = np.radians(arm.yaw_deg)
    base = np.eye(4)
    base[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    robot = Robot(robots / arm.urdf, package_dirs=(robots,), base=base, columns=arm.joints)
    full = np.tile(robot.neutral_values(), (len(q), 1))
    for k, j in enumerate(arm.joints):
        full[:, robot.joint_names.index(j)] = q[:, k]
    pos = robot.tool_poses(full)[0]
    for label, k in (("press-1 pick", int(0.14 * len(q))), ("press-2 place", int(0.64 * len(q)))):
        print(f"{name}: tool {robot.tool_name} at {label}: {np.round(pos[k], 3)}")
    d = pos[int(0.64 * len(q))] - pos[int(0.14 * len(q))]
    angle = np.degrees(np.arctan2(d[1], d[0]))
    print(f"{name}: press-1 to press-2 {np.linalg.norm(d[:2]):.3f} m at {angle:.1f} deg")
    x, z = pos[:, 0], pos[:, 2]
    print(f"{name}: tool x {x.min():.3f}..{x.max():.3f}, z max {z.max():.3f}")


def main() -> None:
    robots = robots_folder()
    for link, target in ((HERE / "robots", robots), (HERE / "share", robots.parents[1])):
        if not link.exists():  # share: the folder that holds package example-robot-data
            link.symlink_to(target)
    for name, arm in ARMS.items():
        write(name, arm, robots)
    for name, program in PROGRAMS.items():
        q = program_cycle(program)
        rows = np.column_stack([np.arange(len(q)) * program.dt, q])
        header = ",".join(("t", *program.joints))
        path = HERE / f"{name}.csv"
        np.savetxt(path, rows, fmt="%.12g", delimiter=",", header=header, comments="")
        print(f"{name}: {len(q)} samples, P_M = {len(q) * program.dt:.3f} s")


if __name__ == "__main__":
    main()
