"""Make ``examples/feeder5/traj.csv``: one cycle of the planar feeder, in the paper's input form.

A pick-transfer-place-return cycle of robots/feeder5.urdf at 16 SPM (P_M = 3.75 s, 4097 samples,
the paper's sampling): from a wait pose above the column, into press i-1 (x = -3.0 m), pick 0.05 m
above the pass line, lift, transfer over the column into press i (x = +3.0 m), place, lift, and the
empty return to the wait pose. Via points of the tool (x, z, direction phi) and the redundant
joints (D4, R6) are joined by quintic Hermite segments (velocities by central differences, zero at
pick and place, accelerations zero at the via points), so the motion is C2 and dwells where it picks
and places. The tool crosses x = -0.6 m and x = +0.6 m (the press openings, the cell's
``die_area_x``) half a sample before samples 531 and 2306 and half a sample after 1846 and 3552:
the paper's die-area windows.

Columns: t, x, z, pitch (the tool frame's world pitch, -phi), D4, R6. Run from the repository root:
``python examples/make_feeder5_traj.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from cycles import check_limits, hermite_cycle, smooth_cycle
from feeder5_kinematics import feeder5_fk, feeder5_ik

from kinetime.method.spline import fit_periodic
from kinetime.method.trajectory import Trajectory, write_trajectory
from kinetime.robot.model import Robot

URDF = Path(__file__).resolve().parents[1] / "robots" / "feeder5.urdf"

N_SAMPLES = 4097
PERIOD = 3.75  # [s], 16 SPM
PASS_LINE = 1.50  # lower die top [m]

#: Die-area boundaries: the tool's x where it enters or leaves a station's area [m].
OPENING_X = 0.6

# Via points in joint space: sample, D1 [m], R2 [deg], D4 [m], R5 [deg], R6 [deg], dwell.
# An R5 of ("-x" | "+x", hint) is solved, the root nearest hint [deg], for the tool at x =
# -+OPENING_X there. Pick and place poses
# are given in task space instead: ("at" | "above", (x, z), D4, R6 [deg]), solved with the
# analytic IK, the tool pointing down and outwards 35 deg below the horizontal. The boom stays
# above the horizontal (0 < R2 < 180 deg): with D4 and R6 given, a horizontal boom cannot move
# the tool along x, and IK there would amplify any change of the path.
PICK = (-3.0, PASS_LINE + 0.05)
PLACE = (3.0, PASS_LINE + 0.05)
LIFT = 0.18  # [m] straight up before moving along x
SMOOTHING = 120.0  # [samples] Gaussian smoothing of the via-point motion (110 ms)
VIA = [
    (0.0, 1.30, 93.0, 0.10, -3.0, 3.0, True),  # wait pose above the column: a short rest
    (110.0, 1.30, 97.0, 0.10, -7.0, 7.0, True),
    (530.5, 1.30, 88.0, 0.05, ("-x", 30.0), 25.0, False),  # into station i-1's area
    (680.0, 1.30, 117.0, 0.10, 63.0, 30.0, False),  # at the press: forearm level, tool at its edge
    (840.0, 1.25, 150.0, 0.40, 30.0, 35.0, False),  # going in under the upper die
    (1000.0, "above", PICK, 0.64, 35.0, None, False),  # above the part
    (1070.0, "at", PICK, 0.64, 35.0, None, True),  # pick
    (1140.0, "at", PICK, 0.64, 45.0, None, True),  # the crossbar tilts to peel the part off
    (1220.0, "above", PICK, 0.64, 50.0, None, False),  # lifted
    (1380.0, 1.25, 150.0, 0.40, 30.0, 35.0, False),
    (1540.0, 1.30, 117.0, 0.10, 63.0, 30.0, False),  # out of the press
    (1846.5, 1.30, 88.0, 0.05, ("-x", 30.0), 25.0, False),  # out of station i-1's area
    (2076.0, 1.30, 90.0, 0.05, 0.0, 0.0, True),  # over the column
    (2305.5, 1.30, 92.0, 0.05, ("+x", -30.0), -25.0, False),  # into station i's area
    (2455.0, 1.30, 63.0, 0.10, -63.0, -30.0, False),
    (2615.0, 1.25, 30.0, 0.40, -30.0, -35.0, False),
    (2775.0, "above", PLACE, 0.64, -35.0, None, False),
    (2845.0, "at", PLACE, 0.64, -45.0, None, True),  # place, the crossbar tilted
    (2915.0, "at", PLACE, 0.64, -35.0, None, True),  # and levelled as it lets go
    (2995.0, "above", PLACE, 0.64, -35.0, None, False),
    (3155.0, 1.25, 30.0, 0.40, -30.0, -35.0, False),
    (3315.0, 1.30, 63.0, 0.10, -63.0, -30.0, False),
    (3552.5, 1.30, 92.0, 0.05, ("+x", -30.0), -25.0, False),  # out of station i's area
    (3850.0, 1.30, 80.0, 0.10, 5.0, -5.0, False),  # the empty return
    (3990.0, 1.30, 89.0, 0.10, 1.0, -1.0, True),  # at the wait pose
]


def via_joints() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Knots (samples), joint values (n_via, 5: D1, R2, D4, R5, R6 in m/rad) and dwell flags."""
    knots, rows, dwell = [], [], []
    for sample, a, b, d4, c, r6, stop in VIA:
        if a in ("at", "above"):
            x, z = b
            z += LIFT if a == "above" else 0.0
            phi = np.radians(215.0 if x < 0 else -35.0)
            r6_rad = np.radians(c)
            d1, r2, r5 = feeder5_ik(x, z, phi, d4, r6_rad)
            rows.append([d1, r2, d4, r5, r6_rad])
        else:
            d1, r2, r5, r6_rad = a, np.radians(b), c, np.radians(r6)
            if isinstance(r5, tuple):  # (side, hint): the elbow angle nearest hint [deg]
                side = -1.0 if r5[0] == "-x" else 1.0
                r5 = _solve_r5(d1, r2, d4, r6_rad, side * OPENING_X, np.radians(r5[1]))
            else:
                r5 = np.radians(r5)
            rows.append([d1, r2, d4, r5, r6_rad])
        knots.append(sample)
        dwell.append(stop)
    return np.array(knots), np.array(rows, dtype=float), np.array(dwell)


def _solve_r5(d1, r2, d4, r6, x_target, hint: float = 0.0) -> float:
    """The elbow angle nearest ``hint`` that puts the tool at x = x_target, the others given."""
    from scipy.optimize import brentq

    def f(r5):
        return feeder5_fk(d1, r2, d4, r5, r6)[0] - x_target

    grid = np.radians(np.linspace(-150, 150, 301))
    vals = np.array([f(g) for g in grid])
    idx = np.where(np.sign(vals[:-1]) != np.sign(vals[1:]))[0]
    if len(idx) == 0:
        raise SystemExit(f"no elbow angle puts the tool at x = {x_target}")
    best = idx[np.argmin(np.abs(grid[idx] - hint))]
    return brentq(f, grid[best], grid[best + 1], xtol=1e-14)


def land_windows(q: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Warp time smoothly (two harmonics) so the tool crosses x = -+OPENING_X at ``targets``.

    Args:
        q: joint samples of one cycle, shape (n, 5).
        targets: fractional sample indices of the four crossings, in cycle order.
    """
    n = len(q)
    spline = fit_periodic(np.arange(n, dtype=float), q, float(n))
    k = np.arange(n, dtype=float)

    def crossings(warp_coef):
        s = k + _harmonics(k, n) @ warp_coef
        x = feeder5_fk(*spline(s).T)[:, 0]
        found = []
        for tgt in targets:
            lvl = -OPENING_X if tgt < n / 2 else OPENING_X
            i = int(np.floor(tgt))
            window = np.arange(i - 300, i + 300)
            f = x[window % n] - lvl
            idx = np.where(np.sign(f[:-1]) != np.sign(f[1:]))[0]
            j = idx[np.argmin(np.abs(window[idx] - tgt))]
            found.append(window[j] + f[j] / (f[j] - f[j + 1]))
        return np.array(found)

    coef = np.zeros(4)
    for _ in range(8):
        err = crossings(coef) - targets
        if np.abs(err).max() < 1e-7:
            break
        jac = np.empty((4, 4))
        for c in range(4):
            d = np.zeros(4)
            d[c] = 1e-3
            jac[:, c] = (crossings(coef + d) - crossings(coef)) / 1e-3
        coef -= np.linalg.solve(jac, err)
    return spline(k + _harmonics(k, n) @ coef)


def _harmonics(k: np.ndarray, n: int) -> np.ndarray:
    w = 2 * np.pi * k / n
    return np.column_stack([np.sin(w), np.cos(w), np.sin(2 * w), np.cos(2 * w)])


def make() -> Trajectory:
    """The cycle in the paper's input form, checked against the URDF's position and speed limits."""
    knots, joints, dwell = via_joints()
    k = np.arange(N_SAMPLES, dtype=float)
    q = smooth_cycle(hermite_cycle(knots, joints, dwell, k, N_SAMPLES), SMOOTHING)
    q = land_windows(q, np.array([530.5, 1846.5, 2305.5, 3552.5]))
    dt = PERIOD / N_SAMPLES
    robot = Robot(URDF)
    check_limits(robot, q, dt)
    x, z, phi = feeder5_fk(*q.T).T
    values = np.column_stack([x, z, -phi, q[:, 2], q[:, 4]])
    return Trajectory(dt, ("x", "z", "pitch", "D4", "R6"), values)


def main() -> None:
    out = Path(__file__).resolve().parent / "feeder5" / "traj.csv"
    write_trajectory(out, make())
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
