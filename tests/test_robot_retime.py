"""kinetime retime URDF TRAJ.csv on feeder5 and on other people's URDFs (example-robot-data)."""

import json

import numpy as np
import pytest
from helpers import ROOT, example_robot_data, joint_cycle, write_case

from kinetime.cli import main
from kinetime.method.trajectory import read_trajectory
from kinetime.robot.model import Robot

CELL = """line_period = {period}
die_areas = [[100, 400], [600, 900]]
tune = false
{extra}
[[districts]]
sigma = 1.5
[[districts]]
sigma = 1.5
"""


def run(tmp_path, urdf, traj, extra="", args=()):
    path = write_case(tmp_path, traj, CELL.format(period=traj.period * 1.4, extra=extra))
    out = tmp_path / "out"
    code = main(["retime", str(urdf), str(path), "--out", str(out), "-q", *args])
    doc = json.loads((out / "report.json").read_text()) if (out / "report.json").exists() else None
    return code, doc, out


def tool_back_on_path(urdf, out, doc, tool=None):
    """Largest distance of the output joints' tool from the retimed path, by our own FK."""
    robot = Robot(urdf, tool)
    result = read_trajectory(out / "retimed.csv")
    joints = result.select(robot.joint_names).values
    pos, _ = robot.tool_poses(joints)
    cols = [c for c in doc["robot"]["task"] if c in ("x", "y", "z")]
    targets = result.select(cols).values
    axes = ["xyz".index(c) for c in cols]
    return np.abs(pos[:, axes] - targets).max()


def test_ur5_six_axes_no_redundancy(tmp_path):
    urdf = example_robot_data("ur_description/urdf/ur5_robot.urdf")
    robot = Robot(urdf)
    traj = joint_cycle(
        robot.joint_names, [0.3, -1.2, 1.4, -1.6, -1.4, 0.2], [0.5, 0.3, 0.3, 0.3, 0.3, 0.4]
    )
    code, doc, out = run(tmp_path, urdf, traj)
    # the cell's fixed sigma on a sine cycle at speed at the district ends: I and III fail
    assert code == 1 and not doc["standards"]["I"]["pass"] and not doc["standards"]["III"]["pass"]
    assert doc["robot"]["task"] == ["x", "y", "z", "rx", "ry", "rz"]
    assert doc["robot"]["redundant"] == [] and doc["robot"]["input"] == "joints"
    assert doc["ik"]["max_error"] <= doc["ik"]["tolerance"] and doc["ik"]["failures"] == 0
    assert tool_back_on_path(urdf, out, doc) < 1e-6
    assert set(doc["joints"]) == set(robot.joint_names)
    assert doc["period"]["retimed"] == pytest.approx(traj.period * 1.4, abs=1e-12)


def test_panda_seven_axes_one_redundant_fingers_held(tmp_path):
    urdf = example_robot_data("panda_description/urdf/panda.urdf")
    robot = Robot(urdf)
    arm = robot.joint_names[:7]
    traj = joint_cycle(
        arm, [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8], [0.4, 0.2, 0.3, 0.2, 0.3, 0.2, 0.3]
    )
    code, doc, out = run(tmp_path, urdf, traj, args=("--redundant", "panda_joint3"))
    assert code == 1 and not doc["standards"]["I"]["pass"]  # fixed sigma on a sine cycle
    assert doc["robot"]["tool"] == "panda_hand_tcp"
    assert doc["robot"]["redundant"] == ["panda_joint3"]
    assert sorted(doc["robot"]["held"]) == ["panda_finger_joint1", "panda_finger_joint2"]
    assert doc["ik"]["max_error"] <= doc["ik"]["tolerance"] and doc["ik"]["failures"] == 0
    assert tool_back_on_path(urdf, out, doc, doc["robot"]["tool"]) < 1e-6
    result = read_trajectory(out / "retimed.csv")
    # held joints are named on the Robot line, not listed in Table II as rows of zeros
    text = (out / "report.txt").read_text()
    table = text[text.index("Table II") : text.index("Standards")]
    assert "panda_finger_joint1" not in table and "panda_joint7" in table
    assert "held panda_finger_joint1 = 0, panda_finger_joint2 = 0" in text
    assert np.all(
        result.column("panda_finger_joint1") == doc["robot"]["held"]["panda_finger_joint1"]
    )
    # the redundant joint is a retimed channel: it keeps the input's values (sample 0 at t = 0)
    out = result.column("panda_joint3")
    given = traj.column("panda_joint3")
    assert out[0] == pytest.approx(given[0], abs=1e-9)
    assert out.max() == pytest.approx(given.max(), abs=1e-4)
    assert out.min() == pytest.approx(given.min(), abs=1e-4)


def test_continuous_joints(tmp_path):
    urdf = example_robot_data("double_pendulum_description/urdf/double_pendulum_continuous.urdf")
    robot = Robot(urdf)
    assert [j.kind for j in robot.joints] == ["continuous", "continuous"]
    # joint 1 turns a full revolution per cycle: an unbounded angle
    n, period = 1200, 2.4
    t = np.arange(n) * period / n
    from kinetime.method.trajectory import Trajectory

    q1 = 2 * np.pi * t / period + 0.3 * np.sin(2 * np.pi * t / period)
    q2 = 0.8 + 0.4 * np.sin(4 * np.pi * t / period)
    traj = Trajectory(period / n, robot.joint_names, np.column_stack([q1, q2]))
    # the tool frame (link2's origin) is on joint2's axis: IK of joint1 for the link's roll
    code, doc, out = run(tmp_path, urdf, traj, args=("--task", "roll", "--redundant", "joint2"))
    assert code == 1 and not doc["standards"]["I"]["pass"]  # fixed sigma on a fast winding
    assert doc["robot"]["task"] == ["roll"] and doc["robot"]["solved"] == ["joint1"]
    assert doc["ik"]["max_error"] < 1e-9
    result = read_trajectory(out / "retimed.csv")
    roll = result.column("roll")
    assert roll[-1] - roll[0] == pytest.approx(2 * np.pi, abs=0.05)  # it winds once a cycle
    assert np.allclose(result.column("joint1") + result.column("joint2"), roll, atol=1e-9)
    # inside die area [100, 400] the winding joint moves as it did originally (velocity to jerk
    # unchanged), and the cycle closes on itself with one turn
    from kinetime.method.timing import DieArea, DistrictParams
    from kinetime.robot.roles import resolve_roles
    from kinetime.run.pipeline import retime

    roles = resolve_roles(robot, traj.names, ("joint2",), None, ("roll",))
    res = retime(
        traj,
        robot=robot,
        roles=roles,
        line_period=traj.period * 1.4,
        die_areas=[DieArea(100, 400), DieArea(600, 900)],
        districts=[DistrictParams(sigma=1.5)] * 2,
        tune=False,
    )
    before, after = res.joints.before, res.joints.after
    shift = res.timing.times[250] - 250 * traj.dt
    for order in (1, 2, 3):
        scale = np.abs(before(np.linspace(0, 2.4, 500), order)[:, 0]).max()
        for tt in (0.4, 0.5, 0.6):
            got = after(tt + shift, order)[0]
            assert got == pytest.approx(before(tt, order)[0], abs=1e-5 * scale)
    assert after(0.0)[0] == pytest.approx(q1[0], abs=1e-12)
    assert after(after.period - 1e-9)[0] == pytest.approx(q1[0] + 2 * np.pi, abs=1e-6)


def test_feeder5_paper_form_and_joint_form_agree(tmp_path):
    """The paper's input (x, z, pitch, D4, R6) and the same cycle as joints give the same output."""
    urdf = ROOT / "robots" / "feeder5.urdf"
    robot = Robot(urdf)
    q = joint_cycle(robot.joint_names, [2.0, 2.4, 0.5, -0.6, 0.3], [0.2, 0.3, 0.2, 0.3, 0.3])
    task = robot.default_task()
    x, z, pitch = robot.task_values(q.values, task).T
    from kinetime.method.trajectory import Trajectory

    paper = Trajectory(
        q.dt,
        ("x", "z", "pitch", "D4", "R6"),
        np.column_stack([x, z, pitch, q.column("D4"), q.column("R6")]),
    )
    extra = 'redundant = ["D4", "R6"]'
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    code_a, doc_a, out_a = run(tmp_path / "a", urdf, q, extra)
    code_b, doc_b, out_b = run(tmp_path / "b", urdf, paper, extra)
    assert doc_a["robot"]["input"] == "joints" and doc_b["robot"]["input"] == "task"
    a = read_trajectory(out_a / "retimed.csv")
    b = read_trajectory(out_b / "retimed.csv")
    assert a.names == b.names == ("D1", "R2", "D4", "R5", "R6", "x", "z", "pitch")
    assert np.abs(a.values - b.values).max() < 1e-7
    # on the original's branch: R2 stays where the joint-space input had it
    assert np.all(a.column("R2") > 1.5)
    assert np.abs(np.diff(a.column("R5"))).max() < 0.01
    assert doc_a["joints"]["D1"]["f2_before"] == pytest.approx(
        doc_b["joints"]["D1"]["f2_before"], rel=1e-6
    )


BAD = {
    "unknown redundant": (
        ["--redundant", "D4,R9"],
        "redundant joint 'R9' is not a joint of feeder5; its joints are D1, R2, D4, R5, R6",
    ),
    "dimension mismatch": (["--redundant", "D4"], "has 3 dimensions but 4 joints are left for IK"),
    "unknown task channel": (["--task", "x,q"], "task channel 'q' is unknown"),
    "unknown tool": (["--tool", "gripper"], "has no frame 'gripper'"),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_robot_input(tmp_path, capsys, name):
    args, message = BAD[name]
    urdf = ROOT / "robots" / "feeder5.urdf"
    robot = Robot(urdf)
    q = joint_cycle(robot.joint_names, [2.0, 2.4, 0.5, -0.6, 0.3], [0.2, 0.3, 0.2, 0.3, 0.3])
    code, doc, out = run(tmp_path, urdf, q, 'redundant = ["D4", "R6"]', args)
    err = capsys.readouterr().err
    assert code == 2 and doc is None and not out.exists()
    assert len(err.strip().splitlines()) == 1 and message in err, err


def test_unknown_csv_column_lists_the_valid_names(tmp_path, capsys):
    urdf = ROOT / "robots" / "feeder5.urdf"
    q = joint_cycle(("D1", "R2", "D4", "R5", "R7"), [2.0, 2.4, 0.5, -0.6, 0.3], [0.2] * 5)
    code, _, out = run(tmp_path, urdf, q)
    err = capsys.readouterr().err
    assert code == 2 and not out.exists()
    assert (
        "column 'R7'" in err and "valid names: D1, R2, D4, R5, R6, x, y, z, roll, pitch, yaw" in err
    )


@pytest.mark.parametrize(
    "text, message",
    [
        (  # refused by our own reading of the XML, before any C++ parser sees it
            "<robot name='x'><link name='a'/><joint name='j' type='revolute'>",
            "does not read as XML (no element found",
        ),
        (  # urdfdom complains and still returns a model without the inertia: refused
            (ROOT / "robots" / "feeder5.urdf").read_text().replace('xyz="0 0 0"', 'xyz="1e300"', 1),
            "is not a valid URDF (Parser found 1 elements but 3 expected",
        ),
    ],
)
def test_urdf_that_does_not_load(tmp_path, capfd, text, message):
    bad = tmp_path / "bad.urdf"
    bad.write_text(text)
    q = joint_cycle(("j",), [0.0], [0.2])
    (tmp_path / "t").mkdir()
    code, _, out = run(tmp_path / "t", bad, q)
    err = capfd.readouterr().err  # the file descriptor: the C++ parser's lines too
    assert code == 2 and not out.exists()
    assert len(err.strip().splitlines()) == 1, err
    assert message in err


def test_unreachable_pose_exits_2(tmp_path, capsys):
    urdf = ROOT / "robots" / "feeder5.urdf"
    from kinetime.method.trajectory import Trajectory

    n = 1200
    t = np.arange(n) / n
    x = 1.5 + 3.0 * np.sin(2 * np.pi * t)  # reaches x = 4.5 m, beyond the 3.65 m arm
    values = np.column_stack([x, 2.0 + 0 * t, 0 * t, 0.5 + 0 * t, 0 * t])
    traj = Trajectory(2.4 / n, ("x", "z", "pitch", "D4", "R6"), values)
    code, _, out = run(tmp_path, urdf, traj, 'redundant = ["D4", "R6"]')
    err = capsys.readouterr().err
    assert code == 2 and not out.exists()
    assert "IK failed at t = " in err and "likely cause" in err


def test_ignored_samples_keep_the_joints_the_original_holds_still():
    """press7's wrist rolls J4, J6 are 0 all cycle, which ties its yaw to atan2(y, x); the
    ignored samples re-created one channel at a time broke the tie and IK turned J4, J6."""
    from kinetime.cell.reader import read_cell
    from kinetime.method.timing import DistrictParams
    from kinetime.run.pipeline import retime

    example = ROOT / "examples" / "press7"
    traj = read_trajectory(example / "traj.csv")
    cell = read_cell(example / "cell.toml")
    result = retime(
        traj,
        cell,
        robot=Robot(ROOT / "robots" / "press7.urdf"),
        districts=[DistrictParams(sigma=3.2, ignore=200)] * 2,
        tune=False,
    )
    assert len(result.refit.ignored) == 800
    out = result.output
    for joint in ("J4", "J6"):
        assert np.abs(out.column(joint)).max() < 1e-6
    heading = np.unwrap(out.column("yaw") - np.arctan2(out.column("y"), out.column("x")))
    assert np.ptp(heading) < 1e-9
    assert result.standards["III"].figures["channels"]["J4"]["pass"]
