"""Batched forward kinematics against Pinocchio's, sample by sample, on the shipped robots and
example-robot-data arms (revolute, continuous, prismatic and unaligned joints; fixed joints as
frames), with a base pose."""

import numpy as np
import pinocchio as pin
import pytest
from helpers import ROOT, example_robot_data

from kinetime.robot.model import Robot

ARMS = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "panda (prismatic fingers)": "panda_description/urdf/panda.urdf",
    "so101 (mesh arm)": "so_arm_description/urdf/so101.urdf",
    "double pendulum (continuous)": (
        "double_pendulum_description/urdf/double_pendulum_continuous.urdf"
    ),
    "kinova": "kinova_description/robots/kinova.urdf",
}
SHIPPED = sorted((ROOT / "robots").glob("*.urdf"))


def _random_values(robot: Robot, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.lower()), robot.lower(), -2 * np.pi)
    hi = np.where(np.isfinite(robot.upper()), robot.upper(), 2 * np.pi)
    return rng.uniform(lo, hi, size=(n, len(robot.joints)))


def _base() -> np.ndarray:
    from scipy.spatial.transform import Rotation

    out = np.eye(4)
    out[:3, :3] = Rotation.from_euler("xyz", (0.3, -0.2, 1.1)).as_matrix()
    out[:3, 3] = (1.5, -0.7, 0.4)
    return out


def _pinocchio_frames(robot: Robot, values: np.ndarray, frame_ids: list[int]) -> np.ndarray:
    m, d = robot.model, robot.model.createData()
    out = np.empty((len(frame_ids), len(values), 4, 4))
    for i, v in enumerate(values):
        pin.forwardKinematics(m, d, robot.q(v))
        pin.updateFramePlacements(m, d)
        for k, f in enumerate(frame_ids):
            out[k, i] = robot.base @ d.oMf[f].homogeneous
    return out


@pytest.mark.parametrize(
    "urdf",
    [*SHIPPED, *(pytest.param(p, id=k) for k, p in ARMS.items())],
)
def test_every_frame_agrees_with_pinocchio(urdf):
    path = urdf if isinstance(urdf, type(ROOT)) else example_robot_data(urdf)
    robot = Robot(path).with_base(_base())
    values = _random_values(robot, 40, seed=len(str(path)))
    frames = [
        f for f in robot.model.frames if f.type in (pin.FrameType.BODY, pin.FrameType.FIXED_JOINT)
    ]
    ids = [robot.model.getFrameId(f.name, f.type) for f in frames]
    expected = _pinocchio_frames(robot, values, ids)
    got = robot._chain().frame_placements(values, ids, robot.base)
    assert np.abs(got - expected).max() < 1e-12
    links = [f.name for f in frames if f.type == pin.FrameType.BODY]
    body_ids = [robot.model.getFrameId(n, pin.FrameType.BODY) for n in links]
    assert (
        np.abs(
            robot.link_placements(values, links) - expected[[ids.index(b) for b in body_ids]]
        ).max()
        < 1e-12
    )
    pos, rot = robot.tool_poses(values)
    tool = _pinocchio_frames(robot, values, [robot.tool_id])[0]
    assert np.abs(pos - tool[:, :3, 3]).max() < 1e-12
    assert np.abs(rot - tool[:, :3, :3]).max() < 1e-12


def test_the_joint_kinds_are_all_covered():
    """The arms above hold every joint kind the batched kinematics reads."""
    kinds = set()
    for rel in ARMS.values():
        m = pin.buildModelFromUrdf(str(example_robot_data(rel)))
        kinds |= {m.joints[j].shortname() for j in range(1, m.njoints)}
    m = pin.buildModelFromUrdf(str(SHIPPED[0]))
    kinds |= {m.joints[j].shortname() for j in range(1, m.njoints)}
    for kind in ("RUB", "PrismaticUnaligned", "RevoluteUnaligned", "JointModelPX", "JointModelRZ"):
        assert any(kind in k for k in kinds), kind


def test_a_robot_crosses_processes_without_its_workspace():
    """Pickled (a line's retimes and checks go to and come from workers), a robot leaves
    Pinocchio's Data behind and makes its own on arrival: the same placements, tool poses and
    moved axes (Pinocchio's Jacobians, in that Data), and fewer bytes."""
    import pickle

    robot = Robot(example_robot_data(ARMS["ur5"])).with_base(_base())
    values = _random_values(robot, 20, seed=3)
    moved = robot.moved_axes()  # the workspace used before the robot is sent
    sent = pickle.dumps(robot)
    back = pickle.loads(sent)
    assert isinstance(back.data, pin.Data) and back.data is not robot.data
    links = [f.name for f in robot.model.frames if f.type == pin.FrameType.BODY]
    assert np.array_equal(back.link_placements(values, links), robot.link_placements(values, links))
    for got, expected in zip(back.tool_poses(values), robot.tool_poses(values), strict=True):
        assert np.array_equal(got, expected)
    assert np.array_equal(back.moved_axes(), moved)
    assert len(sent) < len(pickle.dumps(robot.__dict__))  # the Data was most of it
