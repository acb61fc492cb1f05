"""Make ``examples/press7/``: one cycle of the 7-axis press-tending arm (``traj.csv``, in joint
space) and its cell (``cell.toml``: the die areas and the two presses' phases).

``robots/press7.urdf`` stands between press i-1 (x = -3 m) and press i (x = +3 m) on a robot line
at 8.6 SPM (P_M = 7.0 s, 4000 samples), retimed to a line at 7.1 SPM (P_S = 8.4 s). From a wait
pose facing sideways, J1 swings to press i-1; the arm comes in low, under the upper die, and stops
in the press's opening (the tool 2.7 m from J1, 1.95 m high): the die area begins. The crossbar
goes over the die, down to the part (its axis 0.17 m above the pass line, the cups below it),
lifts, comes back to the opening and stops: the die area ends. It leaves low and turned aside,
rises only outside the dies' footprint, swings through the side to press i, places the same way,
and returns. The crossbar axis J7 tilts the panel on the way. The stops at the die areas' ends
(press-tending robots wait there for the press's signal) are what let the districts, the
swings, take the line's extra time without jerking the arm.

Joint via points (poses solved for the tool pointing down) are joined by quintic Hermite segments
and smoothed (examples/cycles.py). All seven joints are written (joint-space input); J7 is the
redundant joint in the cell file, so IK solves J1-J6 for the 6-D tool pose; J4 and J6 (the wrist
rolls) stay 0. Each press is at its top dead centre in the middle of its die area, in line time
(the retime's Eq. (1)-(8) with the cell's district parameters). Run from the repository root:
``python examples/make_press7_traj.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from cycles import check_limits, hermite_cycle, smooth_cycle
from scipy.optimize import least_squares

from kinetime.method.timing import DieArea, DistrictParams, plan_timing
from kinetime.method.trajectory import Trajectory, write_trajectory
from kinetime.robot.model import Robot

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


#: Where each press's die area begins, in samples (press i-1, then press i), and how long the
#: arm stays in it; the arm stops in the press's opening at both ends.
DIE_AREA_START = (550, 2550)
DIE_AREA_LENGTH = 800
LINE_PERIOD = 8.4  # [s], 7.1 SPM
SIGMA = 2.0  # the districts' sigma in the cell file (t_i = t_j = 8)
LOW = (2.2, 2.2)  # the tool turning aside, low: radius from J1 [m], height [m]
SWING = (2.0, 2.8)  # the tool passing the side, between the presses: radius [m], height [m]
LEAVE = 250  # samples from the die area's end to the arm turned aside
OPENING = (2.7, 1.95)  # the tool in the press's opening: radius from J1 [m], height [m]


def make() -> Trajectory:
    robot = Robot(URDF)
    over = planar_pose(robot, 178.0, 3.0, PICK_Z + 0.2, 0.0)
    wait = planar_pose(robot, 90.0, *SWING, 0.0, over[[1, 2, 4]])
    via = [(0, wait, False)]
    for side, j1 in ((0, 178.0), (1, 2.0)):
        base = DIE_AREA_START[side]
        tilt = 12.0 if side == 0 else -12.0
        over = planar_pose(robot, j1, 3.0, PICK_Z + 0.2, 0.0)
        near = over[[1, 2, 4]]
        pick = planar_pose(robot, j1, 3.0, PICK_Z, 0.0, near)
        # the arm enters and leaves the press low, under the upper die, turned aside, and rises
        # to swing only outside the dies' footprint
        aside = j1 - 43.0 if side == 0 else j1 + 43.0
        via += [
            (base - LEAVE, planar_pose(robot, aside, *LOW, 0.0, near), False),
            (base, planar_pose(robot, j1, *OPENING, 0.0, near), True),  # in the press's opening
            (base + 250, over, False),  # above the die
            (base + 350, pick, True),  # pick / place
            (base + 450, pick, True),
            (base + 550, planar_pose(robot, j1, 3.0, PICK_Z + 0.2, tilt, near), False),  # lifted
            (base + DIE_AREA_LENGTH, planar_pose(robot, j1, *OPENING, tilt, near), True),  # out
            (base + DIE_AREA_LENGTH + LEAVE, planar_pose(robot, aside, *LOW, tilt, near), False),
        ]
        if side == 0:  # the loaded swing passes the side
            mid = (DIE_AREA_START[0] + DIE_AREA_LENGTH + DIE_AREA_START[1]) // 2
            via.append((mid, planar_pose(robot, 90.0, *SWING, 15.0, over[[1, 2, 4]]), False))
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


def press_phases() -> list[float]:
    """Each press's crank angle at t = 0 [deg] that puts its top dead centre in the middle of its
    die area, in line time (Eq. (1)-(8) with the cell's sigma)."""
    windows = [DieArea(a, a + DIE_AREA_LENGTH) for a in DIE_AREA_START]
    timing = plan_timing(
        N_SAMPLES, PERIOD / N_SAMPLES, LINE_PERIOD, windows, [DistrictParams(sigma=SIGMA)] * 2
    )
    mids = [0.5 * (timing.times[w.enter] + timing.times[w.exit]) for w in windows]
    return [round(float(-360.0 * t / LINE_PERIOD) % 360.0, 1) for t in mids]


CELL = """# Made by examples/make_press7_traj.py: the 7-axis press-tending arm between two crank
# presses on an 8.6 SPM robot line run at 7.1 SPM. Each die area runs from the arm's stop in
# the press's opening, over the die and back; each press is at its top dead centre mid-way.
line_period = {period}
die_areas = [{windows}]
redundant = ["J7"]
limits = "joint_limits.yaml"
tune = true
safety_margin = 0.05
[[districts]]
sigma = {sigma}
[[districts]]
sigma = {sigma}
{stations}
# The cups take the part: the crossbar comes closer to the lower dies than the safety margin.
[[pairs]]
a = "crossbar#*"
b = "*.lower_die"
margin = 0.0
reason = "the cups on the part at pick and place"
"""

STATION = """
[[stations]]
name = "{name}"
[stations.lower_die]
size = [2.5, 2.0, 0.7]
center = [{x}, 0.0, 1.15]
[stations.upper_die]
size = [2.5, 2.0, 0.7]
center_xy = [{x}, 0.0]
[stations.press]
kind = "crank"
stroke = 1.9
rod_ratio = 0.2
top = 3.4
phase_deg = {phase}
"""


def cell_text() -> str:
    stations = "".join(
        STATION.format(name=name, x=x, phase=phase)
        for name, x, phase in zip(("press-1", "press-2"), (-3.0, 3.0), press_phases(), strict=True)
    )
    windows = ", ".join(f"[{a}, {a + DIE_AREA_LENGTH}]" for a in DIE_AREA_START)
    return CELL.format(period=LINE_PERIOD, windows=windows, sigma=SIGMA, stations=stations)


def main() -> None:
    folder = Path(__file__).resolve().parent / "press7"
    write_trajectory(folder / "traj.csv", make())
    (folder / "cell.toml").write_text(cell_text())
    print(f"wrote {folder / 'traj.csv'} and {folder / 'cell.toml'}")


if __name__ == "__main__":
    main()
