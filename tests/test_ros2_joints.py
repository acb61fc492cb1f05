"""The joint exports carry the joints the cycle drives (follow-up of issue 29): a robot's held
joints (off the tool's chain, or the cell's ``[hold]``) are left out of the goal, the
JointTrajectory and the controller file (the JointState stream keeps every one); a robot-free
run's every column, a still one too; ``--joints`` names them in another order; bad names are
refused in one line before any work."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from helpers import ROOT, one_line_exit_2, smooth_cycle, write_case
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from kinetime.cli import main
from kinetime.method.trajectory import Trajectory, read_trajectory
from kinetime.ros.motion import JointMotion

STORE = get_typestore(Stores.ROS2_HUMBLE)
CELL = "line_period = 2.6\ndie_areas = [[40, 120], [220, 300]]\ntune = false\n"
#: The held column's value [rad].
HELD = 0.4


@pytest.fixture(scope="module")
def held_case(tmp_path_factory):
    """A 3-column robot-free cycle whose c1 stays at HELD."""
    folder = tmp_path_factory.mktemp("held")
    cycle = smooth_cycle(n=400, period=2.0, channels=3)
    values = cycle.values.copy()
    values[:, 1] = HELD
    return write_case(folder, Trajectory(cycle.dt, cycle.names, values), CELL)


def run(case, out, *more) -> None:
    argv = ["retime", str(case), "--out", str(out), "-q", "--no-plots", "--ros2"]
    assert main([*argv, "--rate", "0.01", *more]) in (0, 1)  # 1: its jerk limits, no matter


def outputs(out):
    """retimed.csv, the goal, the bag's (JointTrajectory, JointState messages), the controller
    file's header and rows, its sidecar."""
    csv = read_trajectory(out / "retimed.csv")
    goal = yaml.safe_load((out / "retimed.trajectory.yaml").read_text())["trajectory"]
    with AnyReader([out / "ros2"], default_typestore=STORE) as reader:
        found: dict = {}
        for con, _, raw in reader.messages():
            found.setdefault(con.topic, []).append(reader.deserialize(raw, con.msgtype))
    (traj,) = found["/joint_trajectory"]
    text = (out / "controller" / "rate-0.01.csv").read_text().splitlines()
    rows = np.loadtxt(text[1:], delimiter=",")
    side = json.loads((out / "controller" / "rate-0.01.json").read_text())
    return csv, goal, (traj, found["/joint_states"]), (text[0], rows), side


def check_exports(out, names: tuple[str, ...]) -> None:
    """The goal, the JointTrajectory and the controller file name exactly ``names`` with
    retimed.csv's columns; the JointState stream every column."""
    csv, goal, (traj, states), (header, rows), side = outputs(out)
    n = csv.n_samples
    expect = csv.select(names).values
    assert goal["joint_names"] == list(names) and tuple(traj.joint_names) == names
    assert np.array_equal([p["positions"] for p in goal["points"][:n]], expect)
    assert np.array_equal([p.positions for p in traj.points[:n]], expect)
    assert all(tuple(m.name) == ("c0", "c1", "c2") for m in states) and len(states) == n
    assert np.array_equal([m.position for m in states], csv.select(("c0", "c1", "c2")).values)
    assert header == "t," + ",".join(names) and side["joints"] == list(names)
    # 260 rows at k P_S / 260 = k 10 ms; retimed.csv's step is 5 ms (520 rows over 2.6 s):
    # controller row k is retimed.csv's row 2 k
    assert rows.shape == (260, 1 + len(names)) and n == 520
    assert np.max(np.abs(rows[:, 1:] - expect[::2])) < 1e-12


def test_a_still_column_of_a_robot_free_run_is_exported(held_case, tmp_path):
    """Without a robot nothing is held: every column is a joint of the controller, a still one
    too (press7's controller owns its J4, which its cycle keeps at 0)."""
    out = tmp_path / "out"
    run(held_case, out)
    check_exports(out, ("c0", "c1", "c2"))
    held = read_trajectory(out / "retimed.csv").select(("c1",)).values
    assert np.max(np.abs(held - HELD)) < 1e-12
    assert (out / "report.txt").read_text().splitlines()[-1] == (
        "ros2 and controller: 3 joints exported (c0, c1, c2); none left out"
    )


def _arm_with_a_camera(path):
    """A planar two-link arm whose base also carries a camera on a joint of its own (off the
    tool's chain: held)."""
    from helpers import planar_arm

    planar_arm(path, [(0.5, 1.0, 0.25, 0.01), (0.4, 1.0, 0.2, 0.01)])
    text = path.read_text().replace(
        "</robot>",
        '<link name="camera"/><joint name="camera_pan" type="revolute"><parent link="base"/>'
        '<child link="camera"/><axis xyz="0 0 1"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>',
    )
    path.write_text(text)


def test_a_robots_held_joint_is_left_out_of_the_joint_exports(tmp_path):
    """The arm's two joints are exported, the camera's (held) left out of the goal, the
    JointTrajectory and the controller file, and kept in the JointState stream."""
    urdf = tmp_path / "arm.urdf"
    _arm_with_a_camera(urdf)
    cycle = smooth_cycle(n=400, period=2.0, channels=2)
    bent = 0.3 * cycle.values + np.array([0.0, 1.0])  # the elbow bent: no singular pose
    case = write_case(tmp_path, Trajectory(cycle.dt, ("j1", "j2"), bent), CELL)
    out = tmp_path / "out"
    argv = ["retime", str(urdf), str(case), "--out", str(out), "-q", "--no-plots", "--ros2"]
    assert main([*argv, "--task", "x,z", "--rate", "0.01"]) in (0, 1)
    csv = read_trajectory(out / "retimed.csv")
    goal = yaml.safe_load((out / "retimed.trajectory.yaml").read_text())["trajectory"]
    assert goal["joint_names"] == ["j1", "j2"]
    positions = [p["positions"] for p in goal["points"][: csv.n_samples]]
    assert np.array_equal(positions, csv.select(("j1", "j2")).values)
    with AnyReader([out / "ros2"], default_typestore=STORE) as reader:
        names = {
            con.topic: tuple(getattr(reader.deserialize(raw, con.msgtype), attr))
            for con, _, raw in reader.messages()
            for attr in ["joint_names" if con.topic == "/joint_trajectory" else "name"]
        }
    every = ("camera_pan", "j1", "j2")  # the robot's order (Pinocchio's tree)
    assert names == {"/joint_trajectory": ("j1", "j2"), "/joint_states": every}
    side = json.loads((out / "controller" / "rate-0.01.json").read_text())
    assert side["joints"] == ["j1", "j2"] and side["joints_left_out"] == ["camera_pan"]
    assert (out / "report.txt").read_text().splitlines()[-1] == (
        "ros2 and controller: 2 joints exported (j1, j2); 1 held joint left out: pass --joints "
        "to name them"
    )


def test_joints_name_the_exports_in_the_controllers_order(held_case, tmp_path):
    out = tmp_path / "out"
    run(held_case, out, "--joints", "c2,c1")  # reversed, and the held one named
    check_exports(out, ("c2", "c1"))
    _, goal, _, (_, rows), side = outputs(out)
    assert np.max(np.abs(rows[:, 2] - HELD)) < 1e-12 and side["joints_left_out"] == ["c0"]
    velocities = np.array([p["velocities"][1] for p in goal["points"]])
    assert np.max(np.abs(velocities)) < 1e-9  # held: the spline is flat
    line = (out / "report.txt").read_text().splitlines()[-1]
    assert line == (
        "ros2 and controller: 2 joints exported (c2, c1) as --joints names them; 1 joint left out"
    )


def test_controller_joints_is_the_old_name_of_joints(held_case, tmp_path):
    out = tmp_path / "out"
    run(held_case, out, "--controller-joints", "c1,c0,c2")
    check_exports(out, ("c1", "c0", "c2"))
    assert (out / "report.txt").read_text().splitlines()[-1].endswith("; none left out")


def one_line_error(argv, capsys) -> str:
    return one_line_exit_2(argv, capsys, "kinetime: error: --joints: ")


def test_bad_joints_are_refused_in_one_line_before_any_work(held_case, tmp_path, capsys):
    (tmp_path / "t").mkdir()
    plain = smooth_cycle(n=400, period=2.0, channels=2)
    with_x = write_case(tmp_path / "t", Trajectory(plain.dt, ("c0", "x"), plain.values), CELL)
    out = tmp_path / "o"
    base = ["retime", str(held_case), "--out", str(out), "-q", "--ros2", "--joints"]
    err = one_line_error([*base, "c0,c9"], capsys)
    assert "'c9' is not a joint of the run; its joints are c0, c1, c2" in err
    assert "names the joint 'c2' twice" in one_line_error([*base, "c2,c0,c2"], capsys)
    assert "names no joint" in one_line_error([*base, ","], capsys)
    err = one_line_error(["retime", str(held_case), "--out", str(out), "--joints", "c0"], capsys)
    assert "give --ros2, --rate or --controller" in err
    err = one_line_error(
        ["retime", str(with_x), "--out", str(out), "--ros2", "--joints", "x"], capsys
    )
    assert "'x' is a task channel" in err and "no joint position" in err and "c0" in err
    assert not out.exists()


def test_press7s_joints_reorder_the_goal(tmp_path):
    out = tmp_path / "out"
    urdf, example = ROOT / "robots" / "press7.urdf", ROOT / "examples" / "press7"
    argv = ["retime", str(urdf), str(example / "traj.csv"), "--out", str(out), "-q", "--ros2"]
    assert main([*argv, "--no-plots", "--joints", "J7,J4,J1"]) == 0
    csv = read_trajectory(out / "retimed.csv")
    goal = yaml.safe_load((out / "retimed.trajectory.yaml").read_text())["trajectory"]
    assert goal["joint_names"] == ["J7", "J4", "J1"]
    positions = np.array([p["positions"] for p in goal["points"][:-1]])
    assert np.array_equal(positions, csv.select(("J7", "J4", "J1")).values)
    assert np.all(positions[:, 1] == 0.0)  # press7's J4 is held at 0


def test_the_goal_is_libyamls_text_and_reads_back_equal():
    from kinetime.method.spline import fit_periodic
    from kinetime.ros import goal

    cycle = smooth_cycle(n=200, period=2.0, channels=3)
    values = cycle.values * np.array([1.0, 1e-7, 3.0]) + np.array([0.0, -2.5e-5, 1e5])
    spline = fit_periodic(cycle.times, values, 2.0)
    motion = JointMotion(cycle.names, ("rad", "m", "rad"), 2.0, cycle.times, values, spline)
    text = goal.goal_yaml(motion)
    assert goal._Dumper is yaml.CSafeDumper  # libyaml's emitter where PyYAML has it
    assert text == yaml.dump(
        goal.goal_dict(motion),
        Dumper=yaml.SafeDumper,
        sort_keys=False,
        default_flow_style=None,
        width=1 << 20,
    )  # the pure-Python dumper's text, byte for byte
    back = yaml.safe_load(text)
    assert back == goal.goal_dict(motion)  # every float, int and name read back equal
    positions = np.array([p["positions"] for p in back["trajectory"]["points"][:-1]])
    assert np.array_equal(positions, values)
