"""Tool frames as URDFs name them, the default tool, and the joints off the tool's chain."""

import numpy as np
import pinocchio as pin
import pytest
from helpers import ROOT, example_robot_data

from kinetime.errors import RobotError
from kinetime.robot.model import Robot
from kinetime.robot.roles import resolve_roles

Z1 = "z1_description/urdf/z1.urdf"
SO100 = "so_arm_description/urdf/so100.urdf"
BAXTER = "baxter_description/urdf/baxter.urdf"
KINOVA = "kinova_description/robots/kinova.urdf"
SIX_D = ("x", "y", "z", "roll", "pitch", "yaw")


@pytest.mark.parametrize(
    "urdf, name, parent",
    [(Z1, "gripperStator", "joint6"), (SO100, "gripper", "wrist_roll")],
)
def test_a_tool_named_like_a_joint_is_the_links_body_frame(urdf, name, parent):
    robot = Robot(example_robot_data(urdf), name)
    frame = robot.model.frames[robot.tool_id]
    assert frame.name == name and frame.type == pin.FrameType.BODY
    assert robot.model.names[frame.parentJoint] == parent
    # the link's placement, not the joint frame's: FK agrees with Pinocchio's own body frame
    q = robot.mid_values()
    pos, _ = robot.tool_poses(q[None])
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q(q))
    body = robot.model.getFrameId(name, pin.FrameType.BODY)
    assert np.allclose(pos[0], data.oMf[body].translation, atol=1e-12)


def test_an_unknown_tool_lists_the_closest_links():
    with pytest.raises(RobotError) as err:
        Robot(example_robot_data(Z1), "gripper_stator")
    message = str(err.value)
    assert "has no frame 'gripper_stator'" in message and len(message.splitlines()) == 1
    assert "the closest links are gripperStator" in message


@pytest.mark.parametrize(
    "urdf, columns, tool, chain",
    [
        # joint form: the CSV's six joints; not the jaw (gripperMover), which it does not name
        (Z1, tuple(f"joint{k}" for k in range(1, 7)), "gripperStator", 6),
        # joint form: the fingers hang off fixed joints; the end effector, not a finger tip
        (KINOVA, tuple(f"j2s6s200_joint_{k}" for k in range(1, 7)), "j2s6s200_end_effector", 6),
        # task form: the left arm (its redundant joint named), not the right arm, head, fingers
        (BAXTER, (*SIX_D, "left_e0"), "left_gripper", 7),
        # task form: the arm's five joints, not the jaw joint "gripper"
        (SO100, ("x", "y", "z", "wrist_flex", "wrist_roll"), "gripper", 5),
    ],
)
def test_the_default_tool_ends_the_chain_the_csv_drives(urdf, columns, tool, chain):
    robot = Robot(example_robot_data(urdf), columns=columns)
    assert robot.tool_name == tool and len(robot.chain) == chain


def test_task_form_holds_every_joint_off_the_tools_chain():
    robot = Robot(example_robot_data(BAXTER), "left_gripper")
    columns = (*SIX_D, "left_e0", "right_e1")
    samples = np.zeros((10, len(columns)))
    samples[:, -1] = 0.7  # the right elbow is given: held at its CSV value
    roles = resolve_roles(robot, columns, ("left_e0",), None, None, samples)
    assert roles.form == "task"
    assert roles.solved == ("left_s0", "left_s1", "left_e1", "left_w0", "left_w1", "left_w2")
    off = set(robot.joint_names) - set(robot.chain)
    assert set(roles.held) == off and len(off) == 12
    assert roles.held["right_e1"] == 0.7 and roles.held["head_pan"] == 0.0
    # the hold table still overrides
    roles = resolve_roles(robot, columns, ("left_e0",), {"head_pan": 0.3}, None, samples)
    assert roles.held["head_pan"] == 0.3


def test_an_off_chain_joint_the_csv_moves_is_refused():
    robot = Robot(example_robot_data(BAXTER), "left_gripper")
    columns = (*SIX_D, "left_e0", "right_e1")
    samples = np.zeros((10, len(columns)))
    samples[:, -1] = np.linspace(0.0, 0.5, 10)
    with pytest.raises(RobotError, match="'right_e1' is not on the chain .* moves by 0.5"):
        resolve_roles(robot, columns, ("left_e0",), None, None, samples)


def test_a_task_column_the_robot_does_not_use_is_refused_not_dropped():
    feeder5 = Robot(ROOT / "robots" / "feeder5.urdf")  # planar: x, z, pitch
    with pytest.raises(RobotError, match="'y' is a task channel the task x,z,pitch does not use"):
        resolve_roles(feeder5, ("x", "y", "z", "pitch", "D4", "R6"), ("D4", "R6"))


def test_in_joint_form_a_joint_off_the_chain_follows_its_own_column():
    # talos's left arm: all its joints given, the gripper's joint is off the tool's chain
    robot = Robot(example_robot_data("talos_data/robots/talos_left_arm.urdf"))
    columns = robot.joint_names
    samples = np.tile(robot.neutral_values(), (20, 1)) + np.linspace(0, 0.1, 20)[:, None]
    roles = resolve_roles(robot, columns, None, samples=samples)
    assert roles.form == "joints" and roles.redundant == ("gripper_left_joint",)
    assert "gripper_left_joint" not in roles.solved and len(roles.solved) == roles.task.dim
