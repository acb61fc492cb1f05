"""report.txt's Robot line: held joints counted by kind when there are many, and those that move
a link near a die named."""

from types import SimpleNamespace

from helpers import ROOT

from kinetime.report.document import HELD_NEAR_DIE, held_near_die
from kinetime.report.text import held_text
from kinetime.robot.model import Robot
from kinetime.robot.roles import joint_kinds, links_moved_by

PRESS7 = ROOT / "robots" / "press7.urdf"

#: TIAGo-like held joints: 10 fingers, 4 wheels (2 casters), 2 head.
TIAGO_HELD = (
    [f"hand_{f}_joint" for f in ("index_1", "index_2", "index_3", "mrl_1", "mrl_2", "mrl_3")]
    + ["hand_thumb_joint", "gripper_left_finger_joint", "gripper_right_finger_joint", "hand_x"]
    + ["wheel_left_joint", "wheel_right_joint", "caster_front_left_1_joint", "caster_back_1"]
    + ["head_1_joint", "head_2_joint", "torso_lift_joint"]
)


def test_held_joints_are_counted_by_kind():
    assert joint_kinds(TIAGO_HELD) == {"fingers": 10, "wheels": 4, "head": 2, "torso": 1}
    assert joint_kinds(["right_s0", "l_gripper_l_finger_joint", "head_pan"]) == {
        "other": 1,
        "fingers": 1,
        "head": 1,
    }
    robot = {"held": dict.fromkeys(TIAGO_HELD, 0.0), "held_kinds": joint_kinds(TIAGO_HELD)}
    assert held_text(robot) == "17 joints (10 fingers, 4 wheels, 2 head, 1 torso)"
    few = {"held": {"a": 0.5, "b": 0.0}}
    assert held_text(few) == "a = 0.5, b = 0"


def test_a_held_joint_moving_a_link_near_a_die_is_named():
    robot = Robot(PRESS7)
    # J6 moves the flange, tool boom, crossbar and tool; J1 everything past the base
    assert links_moved_by(robot, "J6") == {"flange", "tool_boom", "crossbar", "tool"}
    assert "turret" in links_moved_by(robot, "J1") and "turret" not in links_moved_by(robot, "J2")

    def pair(a, b, clearance):
        return SimpleNamespace(a=a, b=b, clearance=clearance)

    pairs = [
        pair("crossbar#1", "press-1.lower_die", 0.03),  # moved by J6 and J7: near
        pair("tool_boom", "press-2.upper_die", 0.02),  # moved by J6, not by J7: nearer
        pair("turret", "press-1.upper_die", 0.01),  # moved by neither
        pair("crossbar#0", "feeder/tool", 0.001),  # a neighbour, not a die
        pair("tool", "press-1.upper_die", HELD_NEAR_DIE + 0.01),  # not near
    ]
    result = SimpleNamespace(
        robot=robot,
        roles=SimpleNamespace(held={"J6": 0.0, "J7": 0.1}),
        collision=SimpleNamespace(sweep=SimpleNamespace(pairs=pairs)),
    )
    near = held_near_die(result)
    assert near == [
        {"joint": "J6", "body": "tool_boom", "die": "press-2.upper_die", "clearance": 0.02},
        {"joint": "J7", "body": "crossbar#1", "die": "press-1.lower_die", "clearance": 0.03},
    ]
    text = held_text({"held": {"J6": 0.0, "J7": 0.1}, "held_near_die": near})
    assert text == (
        "J6 = 0, J7 = 0.1; near a die: J6 (tool_boom 0.020 m from press-2.upper_die), "
        "J7 (crossbar#1 0.030 m from press-1.lower_die)"
    )
