"""One case through the three entry points (the Python API, ``kinetime retime``, ``kinetime
view``): the cell's tool frame and base apply the same way in each."""

import shutil
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT

from kinetime.cell import read_cell
from kinetime.cli import build_parser, main
from kinetime.method.trajectory import Trajectory, read_trajectory, write_trajectory
from kinetime.robot.model import Robot
from kinetime.robot.roles import resolve_roles
from kinetime.run.pipeline import retime
from kinetime.run.problem import prepare
from kinetime.view.command import view_replay

FEEDER5 = ROOT / "robots" / "feeder5.urdf"
EXAMPLE = ROOT / "examples" / "feeder5"
BASE = (0.4, 0.0, 0.25)
#: The example's timing, but the cell names the wrist as the tool (not the URDF's 'tool' frame)
#: and moves the robot's base.
CELL = """line_period = 5.6881
die_areas = [[531, 1846], [2306, 3552]]
redundant = ["D4", "R6"]
tool = "wrist"
base = [{bx}, {by}, {bz}]
limits = "joint_limits.yaml"
[[districts]]
sigma = 3.2
ignore = 200
[[districts]]
sigma = 1.0
"""


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    """The shipped example's joints as a task-form CSV (x, z, pitch of the wrist in the world;
    D4, R6), made by FK with the cell's tool and base, and that cell."""
    folder = tmp_path_factory.mktemp("entry")
    example = read_trajectory(EXAMPLE / "traj.csv")
    cell = read_cell(EXAMPLE / "cell.toml")
    robot = Robot(FEEDER5)
    roles = resolve_roles(robot, example.names, cell.redundant, cell.hold, cell.task)
    q = prepare(example, cell, robot, roles).samples[:, roles.task.dim + 2 :]
    base = np.eye(4)
    base[:3, 3] = BASE
    wrist = Robot(FEEDER5, "wrist", base=base)
    task = wrist.task_values(q, wrist.default_task())
    values = np.hstack([task, q[:, [2, 4]]])
    write_trajectory(folder / "traj.csv", Trajectory(example.dt, example.names, values))
    shutil.copy(EXAMPLE / "joint_limits.yaml", folder)
    (folder / "cell.toml").write_text(CELL.format(bx=BASE[0], by=BASE[1], bz=BASE[2]))
    return folder, q


def test_api_and_command_give_the_same_retime(case, tmp_path):
    folder, q = case
    out = tmp_path / "out"
    code = main(["retime", str(FEEDER5), str(folder / "traj.csv"), "--out", str(out), "-q"])
    assert code == 0
    by_cli = read_trajectory(out / "retimed.csv")
    api = retime(
        read_trajectory(folder / "traj.csv"), read_cell(folder / "cell.toml"), robot=Robot(FEEDER5)
    )
    assert api.robot.tool_name == "wrist"
    assert np.allclose(api.robot.base[:3, 3], BASE)
    assert api.output.names == by_cli.names
    assert np.abs(api.output.values - by_cli.values).max() < 1e-9
    # the original's IK (the cell's tool and base) recovers the joints the CSV was made from
    before = api.joints.before(np.arange(len(q)) * api.timing.dt)
    assert np.abs(before - q).max() < 1e-7


def test_an_explicit_robot_tool_wins_over_the_cell(case):
    folder, _ = case
    cell = read_cell(folder / "cell.toml")
    from kinetime.run.resolve import resolve_robot

    explicit = resolve_robot(Robot(FEEDER5, "tool"), cell)
    assert explicit.tool_name == "tool"
    assert np.allclose(explicit.base[:3, 3], BASE)  # the base was not given: the cell's
    assert resolve_robot(Robot(FEEDER5), cell).tool_name == "wrist"


def test_view_places_the_robot_and_the_ghost_as_the_retime_did(case, tmp_path):
    folder, q = case
    out = tmp_path / "out"
    assert main(["retime", str(FEEDER5), str(folder / "traj.csv"), "--out", str(out), "-q"]) == 0
    args = build_parser().parse_args(
        ["view", str(FEEDER5), str(out / "retimed.csv"), "--original", str(folder / "traj.csv")]
    )
    replay = view_replay(args)
    paths = [n.path for n in replay.nodes]
    retimed = read_trajectory(out / "retimed.csv")
    base = np.eye(4)
    base[:3, 3] = BASE
    robot = Robot(FEEDER5, base=base)
    k = 0  # frame 0 is line time 0: the first output sample and the original's first sample
    assert replay.times[k] == 0.0
    q_out = retimed.select(robot.joint_names).values[:1]
    boom_out = robot.link_placements(q_out, ["boom"])[0, 0]
    boom_orig = robot.link_placements(q[:1], ["boom"])[0, 0]
    local = np.eye(4)
    local[0, 3] = 0.6  # the boom box's centre in its link frame
    got = replay.transforms[k, paths.index("kinetime/robot/boom")]
    ghost = replay.transforms[k, paths.index("kinetime/original/boom")]
    assert np.allclose(got, boom_out @ local, atol=1e-9)
    assert np.allclose(ghost, boom_orig @ local, atol=1e-7)
    assert Path(out / "report.json").is_file()
