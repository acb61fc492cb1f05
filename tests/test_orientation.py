"""6-D tasks through gimbal lock: a UR5 whose tool points straight down (pitch 90 deg) in both
die areas and tilts past it on the transfer, given as the principal roll, pitch, yaw that
FK-based tools write (roll and yaw jump by pi where the tilt passes the vertical)."""

import json
import warnings

import numpy as np
import pytest
from helpers import example_robot_data

from kinetime.cli import main
from kinetime.method.trajectory import Trajectory, read_trajectory, write_trajectory
from kinetime.robot.model import Robot
from kinetime.robot.rotations import log3, rpy_to_matrix

N, PERIOD, TILT = 1200, 2.4, 0.4
#: samples of the die areas (the tool still, straight down) and of the two districts
DIES = ((100, 400), (600, 900))
DISTRICTS = ((400, 600), (900, 1300))
UR5_JOINTS = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
UR5_JOINTS = tuple(f"{j}_joint" for j in UR5_JOINTS)
UR5_SEED = (
    "ik_seed = {shoulder_pan_joint = 0.3, shoulder_lift_joint = -1.2, elbow_joint = 1.4, "
    "wrist_1_joint = -1.6, wrist_2_joint = -1.4, wrist_3_joint = 0.2}\n"
)


def bump(t: np.ndarray, order: int = 0) -> np.ndarray:
    """``sin(pi u)^6`` on each district (``u`` from 0 to 1 across it), 0 in the die areas, and
    its time derivatives (``order`` 0 or 2): smooth to the jerk at every district end."""
    dt = PERIOD / N
    out = np.zeros_like(t)
    for a, b in DISTRICTS:
        span = (b - a) * dt
        u = ((t - a * dt) % PERIOD) / span
        inside = u < 1
        s, c, w = np.sin(np.pi * u), np.cos(np.pi * u), np.pi / span
        value = s**6 if order == 0 else 6 * w**2 * (5 * s**4 * c**2 - s**6)
        out += np.where(inside, value, 0.0)
    return out


def travel(t: np.ndarray) -> np.ndarray:
    """0 in die area 1, 1 in die area 2: a smooth step (the normalised integral of
    :func:`bump`) over the transfer, and back over the return."""
    dt = PERIOD / N

    def step(a: int, b: int, since: np.ndarray) -> np.ndarray:
        u = np.clip(since / ((b - a) * dt), 0, 1)
        w = 2 * np.pi * u
        return u - (7.5 * np.sin(w) - 1.5 * np.sin(2 * w) + np.sin(3 * w) / 6) / (10 * np.pi)

    between = (t >= DIES[0][0] * dt) & (t < DIES[1][1] * dt)
    (a0, b0), (a1, b1) = DISTRICTS
    return np.where(between, step(a0, b0, t - a0 * dt), 1 - step(a1, b1, (t - a1 * dt) % PERIOD))


def principal_rpy(rot: np.ndarray) -> np.ndarray:
    """roll, pitch, yaw with |pitch| <= 90 deg, roll = yaw = 0 in gimbal lock (as FK tools do)."""
    cos_p = np.hypot(rot[:, 0, 0], rot[:, 1, 0])
    lock = cos_p < 1e-9
    roll = np.where(lock, 0.0, np.arctan2(rot[:, 2, 1], rot[:, 2, 2]))
    yaw = np.where(lock, 0.0, np.arctan2(rot[:, 1, 0], rot[:, 0, 0]))
    return np.column_stack([roll, np.arctan2(-rot[:, 2, 0], cos_p), yaw])


@pytest.fixture(scope="module")
def down_case(tmp_path_factory):
    folder = tmp_path_factory.mktemp("down")
    t = np.arange(N) * PERIOD / N
    tilt = TILT * bump(t)  # about world y, past straight down
    rot = rpy_to_matrix(np.column_stack([0 * t, np.pi / 2 + tilt, 0 * t]))
    x = 0.35 + 0.2 * travel(t)
    z = 0.25 + 0.08 * bump(t)
    rpy = principal_rpy(rot)
    # straight down at the bump's ends (pitch pi/2 to the last bit), past it between
    assert np.ptp(rpy[:, 0]) == pytest.approx(np.pi)
    assert rpy[:, 1].max() == pytest.approx(np.pi / 2, abs=1e-15)
    cols = np.column_stack([x, 0.15 + 0 * t, z, rpy])
    write_trajectory(
        folder / "traj.csv", Trajectory(PERIOD / N, ("x", "y", "z", "roll", "pitch", "yaw"), cols)
    )
    (folder / "cell.toml").write_text(UR5_SEED)
    # the tilt turns the wrist faster than the URDF's 3.2 rad/s: not what this test is about
    free = "".join(f"  {j}: {{has_velocity_limits: false}}\n" for j in UR5_JOINTS)
    (folder / "limits.yaml").write_text("joint_limits:\n" + free)
    urdf = example_robot_data("ur_description/urdf/ur5_robot.urdf")
    out = folder / "out"
    args = ["retime", str(urdf), str(folder / "traj.csv"), "--line-period", str(PERIOD * 1.3)]
    args += ["--limits", str(folder / "limits.yaml")]
    for a, b in DIES:
        args += ["--die-area", f"{a}:{b}"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "Gimbal lock detected" (nor any other warning)
        code = main([*args, "--out", str(out), "-q", "--no-plots"])
    doc = json.loads((out / "report.json").read_text())
    return code, doc, out, urdf, t, tilt


def test_straight_down_retimes_without_gimbal_lock(down_case):
    code, doc, out, urdf, t, tilt = down_case
    assert code == 0, doc["standards"]
    assert doc["robot"]["task"] == ["x", "y", "z", "rx", "ry", "rz"]
    ch = doc["channels"]
    # a turn about world y alone: ry is the tilt (less the reference), rx = rz = 0
    assert ch["rx"]["f1_before"] < 1e-9 and ch["rz"]["f1_before"] < 1e-9
    f1 = np.sqrt(np.mean((TILT * bump(t, order=2)) ** 2))
    assert ch["ry"]["f1_before"] == pytest.approx(f1, rel=1e-3)
    for name in ("ry", "x", "z"):
        assert ch[name]["f2_after"] < ch[name]["f2_before"]  # slower, not jerkier
    assert doc["ik"]["max_error"] < 1e-9 and doc["ik"]["failures"] == 0


def test_output_angles_continuous_and_on_the_tools_rotation(down_case):
    code, doc, out, urdf, t, tilt = down_case
    result = read_trajectory(out / "retimed.csv")
    rpy = result.select(("roll", "pitch", "yaw")).values
    # the input's roll and yaw jump by pi at every district end; the output's start from the
    # input's first row (+-pi, 90 deg - tilt, +-pi: the signs are rounding's) and stay there,
    # through the gimbal lock
    first = read_trajectory(out.parent / "traj.csv").select(("roll", "pitch", "yaw")).values[0]
    assert np.ptp(rpy[:, 0]) < 1e-9 and np.ptp(rpy[:, 2]) < 1e-9
    assert abs(first[0]) == abs(first[2]) == pytest.approx(np.pi)
    assert rpy[0, 0] == pytest.approx(first[0]) and rpy[0, 2] == pytest.approx(first[2])
    assert rpy[:, 1].min() == pytest.approx(np.pi / 2 - TILT, abs=1e-4)
    assert rpy[:, 1].max() == pytest.approx(np.pi / 2, abs=1e-9)
    assert np.abs(np.diff(rpy[:, 1])).max() < 0.01
    # FK of the output joints gives the rotation those angles say, to 1e-9 rad on SO(3)
    robot = Robot(urdf)
    pos, rot = robot.tool_poses(result.select(robot.joint_names).values)
    err = log3(rot @ rpy_to_matrix(rpy).transpose(0, 2, 1))
    assert np.linalg.norm(err, axis=1).max() < 1e-9
    assert np.abs(pos - result.select(("x", "y", "z")).values).max() < 1e-9
