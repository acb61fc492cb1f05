"""Make ``examples/press7/traj.csv``: one cycle of the 7-axis press-tending arm, in joint space.

``robots/press7.urdf`` stands between press i-1 (x = -3 m) and press i (x = +3 m) on a robot line
at 8.6 SPM (P_M = 7.0 s, 4000 samples): from a wait pose facing sideways, J1 swings to press i-1,
the crossbar goes in, down to the part (its axis 0.17 m above the pass line, the cups below it),
lifts and comes out; J1 swings through the side to press i, places, and returns. The crossbar axis
J7 tilts the panel on the way. Joint via points (pick and place poses solved for the tool over the
die, pointing down) are joined by quintic Hermite segments and smoothed (examples/cycles.py).

All seven joints are written (joint-space input); J7 is the redundant joint in the cell file, so
IK solves J1-J6 for the 6-D tool pose. Run from the repository root:
``python examples/make_press7_traj.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from cycles import check_limits, hermite_cycle, smooth_cycle
from scipy.optimize import least_squares

from kinetime.robot.model import Robot
from kinetime.trajectory import Trajectory, write_trajectory

URDF = Path(__file__).resolve().parents[1] / "robots" / "press7.urdf"
N_SAMPLES = 4000
PERIOD = 7.0  # [s], 8.6 SPM
PICK_Z = 1.50 + 0.17  # crossbar axis over the pass line [m]
SMOOTHING = 30.0  # [samples]


def planar_pose(
    robot: Robot, j1: float, radius: float, z: float, j7: float, near: np.ndarray | None = None
) -> np.ndarray:
    """Joints with the tool at ``radius`` from the J1 axis and height ``z``, the tooling boom
    pointing down and the crossbar tilted by ``j7`` [deg]; of the solutions found, the one
    nearest ``near`` (J2, J3, J5 [rad])."""
    j1r = np.radians(j1)

    def residual(v):
        q = np.array([j1r, v[0], v[1], 0.0, v[2], 0.0, 0.0])  # the boom down; J7 tilts after
        pos, rot = robot.tool_poses(q[None, :])
        r = pos[0, 0] * np.cos(j1r) + pos[0, 1] * np.sin(j1r)
        return [r - radius, pos[0, 2] - z, rot[0, 2, 2] + 1.0]  # tool z (the boom) straight down

    lim = [robot.joint(n) for n in ("J2", "J3", "J5")]
    bounds = ([j.lower for j in lim], [j.upper for j in lim])
    near = np.radians([60, -100, 110]) if near is None else near
    best = None
    for guess in (near, np.radians([40, -60, 60]), np.radians([60, -90, 100])):
        sol = least_squares(residual, guess, bounds=bounds, xtol=1e-14, ftol=1e-14, gtol=1e-14)
        if np.abs(sol.fun).max() < 1e-8 and (
            best is None or np.linalg.norm(sol.x - near) < np.linalg.norm(best - near)
        ):
            best = sol.x
    if best is None:
        raise SystemExit(f"no pose reaches radius {radius} m at z = {z} m")
    return np.array([j1r, best[0], best[1], 0.0, best[2], 0.0, np.radians(j7)])


def make() -> Trajectory:
    robot = Robot(URDF)
    deg = np.radians
    wait = np.array([deg(90), deg(-5), deg(-50), 0.0, deg(60), 0.0, 0.0])
    via = []
    for side, j1 in ((0, 178.0), (1, 2.0)):
        base = 550 + side * 2000  # press i-1 first, then press i
        tilt = 12.0 if side == 0 else -12.0
        over = planar_pose(robot, j1, 3.0, PICK_Z + 0.2, 0.0)
        near = over[[1, 2, 4]]
        via += [
            (base, planar_pose(robot, j1, 2.7, 1.95, 0.0, near), False),  # press opening
            (base + 250, over, False),  # above the die
            (base + 350, planar_pose(robot, j1, 3.0, PICK_Z, 0.0, near), True),  # pick / place
            (base + 450, planar_pose(robot, j1, 3.0, PICK_Z, 0.0, near), True),
            (base + 550, planar_pose(robot, j1, 3.0, PICK_Z + 0.2, tilt, near), False),  # lifted
            (base + 800, planar_pose(robot, j1, 2.7, 1.95, tilt, near), False),  # out
        ]
    via.insert(6, (1950, np.array([deg(90), deg(-5), deg(-45), 0.0, deg(55), 0.0, deg(15)]), False))
    via.insert(0, (0, wait, False))
    knots = np.array([v[0] for v in via], dtype=float)
    joints = np.array([v[1] for v in via])
    dwell = np.array([v[2] for v in via])
    q = smooth_cycle(
        hermite_cycle(knots, joints, dwell, np.arange(N_SAMPLES, dtype=float), N_SAMPLES),
        SMOOTHING,
    )
    dt = PERIOD / N_SAMPLES
    check_limits(robot, q, dt)
    return Trajectory(dt, robot.joint_names, q)


def main() -> None:
    out = Path(__file__).resolve().parent / "press7" / "traj.csv"
    write_trajectory(out, make())
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
