"""Task forms: each form's Jacobian against finite differences on real URDFs, the registry, and
6-D IK measured on SO(3)."""

import json

import numpy as np
import pytest
from helpers import ROOT, example_robot_data, joint_cycle, write_case

from kinetime.cli import main
from kinetime.errors import RobotError
from kinetime.robot.ik import IKSolver
from kinetime.robot.model import Robot
from kinetime.robot.rotations import log3, wrap_angle
from kinetime.robot.tasks import FORMS, FullTask, PlanarTask, PositionTask, make_task

FEEDER5 = ROOT / "robots" / "feeder5.urdf"
PRESS7 = ROOT / "robots" / "press7.urdf"


def random_values(robot: Robot, n: int, seed: int) -> np.ndarray:
    lo = np.where(np.isfinite(robot.lower()), robot.lower(), -np.pi)
    hi = np.where(np.isfinite(robot.upper()), robot.upper(), np.pi)
    margin = 0.1 * (hi - lo)
    return np.random.default_rng(seed).uniform(lo + margin, hi - margin, (n, len(robot.joints)))


def well_conditioned(solver: IKSolver, q: np.ndarray, ratio: float = 0.05) -> np.ndarray:
    """The joint vectors (n, n_joints) whose task Jacobian w.r.t. the solver's joints is far from
    singular (smallest singular value at least ``ratio`` of the largest)."""
    pos, rot, jac6 = solver._kinematics(q)
    sv = np.linalg.svd(solver.task.jacobian(pos, rot, jac6), compute_uv=False)
    return q[sv[:, -1] >= ratio * sv[:, 0]]


def check_jacobian(robot: Robot, task, n: int = 20, seed: int = 0, step: float = 1e-6) -> float:
    """Largest gap between the task's error Jacobian and central differences of its error, at
    random joint values and random targets near the poses' own values; every joint free."""
    solver = IKSolver(robot, task, robot.joint_names)
    q = random_values(robot, n, seed)
    pos, rot, jac6 = solver._kinematics(q)
    rng = np.random.default_rng(seed + 1)
    targets = task.values(pos, rot) + rng.normal(0, 0.2, (n, task.dim))
    jac = task.jacobian(pos, rot, jac6, targets)
    assert jac.shape == (n, task.dim, len(robot.joints))
    gap = 0.0
    for j in range(len(robot.joints)):
        plus, minus = q.copy(), q.copy()
        plus[:, j] += step
        minus[:, j] -= step
        e_plus = task.error(*solver._kinematics(plus)[:2], targets)
        e_minus = task.error(*solver._kinematics(minus)[:2], targets)
        numeric = (e_plus - e_minus) / (2 * step)
        gap = max(gap, np.abs(numeric - jac[:, :, j]).max())
    return gap


@pytest.mark.parametrize(
    ("urdf", "channels"),
    [
        (FEEDER5, ("x", "z", "pitch")),
        (PRESS7, ("x", "z", "pitch")),  # not a planar robot: the angle's exact Jacobian
        (PRESS7, ("x", "y", "z", "roll", "pitch", "yaw")),
        ("panda_description/urdf/panda.urdf", ("x", "y", "z", "roll", "pitch", "yaw")),
        ("ur_description/urdf/ur5_robot.urdf", ("x", "y", "z")),
        ("ur_description/urdf/ur5_robot.urdf", ("x", "y", "yaw")),
    ],
)
def test_jacobian_matches_finite_differences(urdf, channels):
    robot = Robot(urdf if isinstance(urdf, type(FEEDER5)) else example_robot_data(urdf))
    task = make_task(channels)
    if isinstance(task, FullTask):  # a reference orientation of its own, not the identity
        q = random_values(robot, 30, 5)
        task = task.anchored(task.columns_from_poses(*robot.tool_poses(q)))
        assert not np.allclose(task.reference_rotation, np.eye(3))
    assert check_jacobian(robot, task) < 1e-6


def test_values_jacobian_is_the_error_jacobian_at_zero_error():
    """The channels' own rates: FD of ``values`` along a short path equals ``jacobian`` there."""
    robot = Robot(PRESS7)
    task = make_task(("x", "y", "z", "roll", "pitch", "yaw"))
    task = task.anchored(task.columns_from_poses(*robot.tool_poses(random_values(robot, 9, 3))))
    solver = IKSolver(robot, task, robot.joint_names)
    q = random_values(robot, 1, 4)[0]
    dq = np.random.default_rng(2).normal(0, 1, len(q))
    h = 1e-6
    path = np.array([q - h * dq, q, q + h * dq])
    pos, rot, jac6 = solver._kinematics(path)
    values = task.values(pos, rot)
    numeric = (values[2] - values[0]) / (2 * h)
    rates = task.jacobian(pos, rot, jac6, np.zeros((3, task.dim)))[1]  # values = error from 0
    assert np.abs(numeric - rates @ dq).max() < 1e-6


def test_forms_by_channel_names():
    assert isinstance(make_task(("z", "x")), PositionTask)
    planar = make_task(("pitch", "z", "x"))
    assert isinstance(planar, PlanarTask) and planar.channels == ("x", "z", "pitch")
    assert planar.plane_axis == 1 and make_task(("x", "y", "roll"), planar_axis=2).axis == 2
    full = make_task(("x", "y", "z", "roll", "pitch", "yaw"))
    assert full.channels == ("x", "y", "z", "rx", "ry", "rz") and full.dim == 6
    assert full.columns == ("x", "y", "z", "roll", "pitch", "yaw")
    assert full.units() == {"x": "m", "y": "m", "z": "m", "rx": "rad", "ry": "rad", "rz": "rad"}
    with pytest.raises(RobotError, match=r"task x,y,z,pitch,yaw fits no task form; give .*6-D"):
        make_task(("x", "y", "z", "pitch", "yaw"))
    with pytest.raises(RobotError, match="task channel 'w' is unknown"):
        make_task(("x", "w"))


def test_full_chart_of_a_turn_about_one_axis_is_its_angle():
    """Orientations Ry(a) R0: rx = rz = 0 and ry = a - (the mean of a), through pitch 90 deg."""
    task = make_task(("roll", "pitch", "yaw"))
    a = np.linspace(-0.3, 0.9, 50)  # pitch from 60 deg to 141 deg: through straight down
    rpy = np.column_stack([0 * a, np.pi / 2 + a, 0 * a])
    task = task.anchored(rpy)
    values = task.from_columns(rpy)
    assert np.abs(values[:, [0, 2]]).max() < 1e-12
    assert np.allclose(np.diff(values[:, 1]), np.diff(a), atol=1e-12)
    # back to the CSV's angles: the same triples (starting from the first row), continuous
    assert np.abs(task.to_columns(values) - rpy).max() < 1e-12


def test_differences_wrap_and_measure_on_so3():
    planar = make_task(("x", "z", "pitch"))
    d = planar.difference(np.array([[0.0, 1.0, 3.1]]), np.array([[0.5, 0.0, -3.1]]))
    assert np.allclose(d, [[-0.5, 1.0, 6.2 - 2 * np.pi]])
    full = make_task(("roll", "pitch", "yaw"))
    # rotations 0.3 rad and -0.2 rad about z: 0.5 rad apart, whichever chart sheet
    a, b = np.array([[0.0, 0.0, 0.3]]), np.array([[0.0, 0.0, -0.2 - 2 * np.pi]])
    assert np.allclose(full.difference(a, b), [[0.0, 0.0, 0.5]])
    assert full.residual(np.array([[0.3, 0.4, 0.0]]))[0] == pytest.approx(0.5)


def test_six_d_ik_residual_on_so3():
    """IK of the Panda (joint 3 redundant) to tool poses: the rotation error log3(R R_t^T) of the
    solution, by Pinocchio's FK, is below the tolerance."""
    robot = Robot(example_robot_data("panda_description/urdf/panda.urdf"))
    arm = [n for n in robot.joint_names if "finger" not in n]
    solved = tuple(n for n in arm if n != "panda_joint3")
    task = make_task(("x", "y", "z", "roll", "pitch", "yaw"))
    q = random_values(robot, 400, 11)
    task = task.anchored(task.columns_from_poses(*robot.tool_poses(q)))
    q = well_conditioned(IKSolver(robot, task, solved), q)
    assert len(q) > 100
    targets = task.from_columns(task.columns_from_poses(*robot.tool_poses(q)))
    seed = q.copy()
    free = [robot.joint_names.index(n) for n in solved]
    seed[:, free] += np.random.default_rng(1).normal(0, 0.03, (len(q), len(free)))
    result = IKSolver(robot, task, solved).solve(targets, seed)
    pos, rot = robot.tool_poses(result.values)
    pos_t, rot_t = robot.tool_poses(q)
    assert np.linalg.norm(log3(rot @ rot_t.transpose(0, 2, 1)), axis=1).max() < 1e-9
    assert np.abs(pos - pos_t).max() < 1e-9
    assert result.residual.max() < 1e-9


def test_a_new_form_is_one_class_and_one_registration(monkeypatch):
    """A form the package does not have (the tool's x axis as a direction: pitch and yaw, for a
    5-axis arm) is a subclass plus one line in FORMS; IK solves it unchanged."""

    class PointingTask(PositionTask):
        accepts = "positions with pitch and yaw (the tool's x axis)"

        @classmethod
        def from_names(cls, names, planar_axis=-1):
            ok = [c for c in names if c in ("roll", "pitch", "yaw")] == ["pitch", "yaw"]
            return cls(tuple(names), (0, 1, 2)[: len(names) - 2]) if ok else None

        def angle_values(self, rot):
            a = rot[:, :, 0]
            return np.column_stack([np.arcsin(-a[:, 2]), np.arctan2(a[:, 1], a[:, 0])])

        def angle_error(self, rot, targets):
            return self.angle_difference(self.angle_values(rot), targets)

        def angle_jacobian(self, rot, jac_w, targets):
            a = rot[:, :, 0]
            rate = np.cross(jac_w.transpose(0, 2, 1), a[:, None, :])  # da = w x a, (n, nv, 3)
            cos_p = np.hypot(a[:, 0], a[:, 1])[:, None]
            d_pitch = -rate[:, :, 2] / cos_p
            d_yaw = (a[:, 0, None] * rate[:, :, 1] - a[:, 1, None] * rate[:, :, 0]) / cos_p**2
            return np.stack([d_pitch, d_yaw], axis=1)

        def angle_difference(self, a, b):
            return wrap_angle(a - b)

    monkeypatch.setitem(FORMS, "pointing", PointingTask)
    task = make_task(("x", "y", "z", "pitch", "yaw"))
    assert isinstance(task, PointingTask) and task.dim == 5
    robot = Robot(example_robot_data("ur_description/urdf/ur5_robot.urdf"))
    assert check_jacobian(robot, task) < 1e-6
    solved = robot.joint_names[:5]  # five joints for five channels; wrist 3 keeps its values
    solver = IKSolver(robot, task, solved)
    q = well_conditioned(solver, random_values(robot, 200, 8))
    assert len(q) > 30
    targets = task.values(*robot.tool_poses(q))
    seed = q.copy()
    seed[:, :5] += 0.02
    result = solver.solve(targets, seed)
    assert np.abs(task.values(*robot.tool_poses(result.values)) - targets).max() < 1e-9


SO100_CELL = """line_period = {period}
die_areas = [[100, 400], [600, 900]]
tune = false
[[districts]]
sigma = 1.5
[[districts]]
sigma = 1.5
"""


def test_a_task_the_arm_cannot_hold_is_exit_2(tmp_path, capsys):
    """The 5-axis SO-100's wrist (a link the URDF names) cannot hold its pitch about world y
    while the arm pans: x,y,z,pitch loses rank on the cycle and is refused with the reason;
    x,y,z,roll on the same cycle is met."""
    urdf = example_robot_data("so_arm_description/urdf/so100.urdf")
    names = Robot(urdf, "wrist").joint_names[:4]
    traj = joint_cycle(names, [0.3, 1.5, -1.5, 0.3], [0.4, 0.3, 0.3, 0.3])
    path = write_case(tmp_path, traj, SO100_CELL.format(period=traj.period * 1.4))
    args = ["retime", str(urdf), str(path), "--tool", "wrist", "-q", "--no-plots", "--out"]
    code = main([*args, str(tmp_path / "pitch"), "--task", "x,y,z,pitch"])
    err = capsys.readouterr().err
    assert code == 2 and not (tmp_path / "pitch").exists()
    assert "the task x,y,z,pitch cannot be met by the solved joints" in err
    assert "rank 3 of 4" in err and len(err.strip().splitlines()) == 1
    code = main([*args, str(tmp_path / "roll"), "--task", "x,y,z,roll"])
    doc = json.loads((tmp_path / "roll" / "report.json").read_text())
    # it runs; this quick cycle moves hard at the district ends, so standard III fails
    assert code == 1 and not doc["standards"]["III"]["pass"]
    assert doc["robot"]["task"] == ["x", "y", "z", "roll"] and doc["ik"]["max_error"] < 1e-9
