"""Numerical IK against the analytic inverse of feeder5, convergence, branches, failures."""

import numpy as np
import pytest
from feeder5_kinematics import feeder5_fk, feeder5_ik
from helpers import ROOT

from kinetime.errors import IKError, RobotError
from kinetime.robot.ik import IKSolver
from kinetime.robot.model import Robot
from kinetime.robot.rank import check_rank
from kinetime.robot.rotations import wrap_angle
from kinetime.robot.tasks import make_task

FEEDER5 = ROOT / "robots" / "feeder5.urdf"


@pytest.fixture(scope="module")
def feeder5():
    return Robot(FEEDER5)


def random_reachable(robot, n, rng):
    lo, hi = robot.lower(), robot.upper()
    margin = 0.08 * (hi - lo)
    q = rng.uniform(lo + margin, hi - margin, (n, 5))
    # keep away from a horizontal boom, where the two R2 branches meet
    keep = np.abs(np.sin(q[:, 1])) > 0.15
    return q[keep]


def test_fk_matches_the_analytic_model(feeder5):
    q = random_reachable(feeder5, 300, np.random.default_rng(3))
    task = feeder5.task_values(q, feeder5.default_task())
    analytic = feeder5_fk(*q.T)
    assert np.allclose(task[:, :2], analytic[:, :2], atol=1e-12)
    phi = -task[:, 2]  # the tool's world pitch is -(R2 + R5 + R6)
    assert np.allclose(np.cos(phi), np.cos(analytic[:, 2]), atol=1e-12)
    assert np.allclose(np.sin(phi), np.sin(analytic[:, 2]), atol=1e-12)


def test_numerical_ik_matches_the_analytic_inverse(feeder5):
    rng = np.random.default_rng(7)
    q = random_reachable(feeder5, 2000, rng)
    task = feeder5.default_task()
    targets = feeder5.task_values(q, task)
    solver = IKSolver(feeder5, task, ("D1", "R2", "R5"))
    seed = q.copy()
    seed[:, [0, 1, 3]] += rng.normal(0, 0.05, (len(q), 3))  # warm starts 5 cm / 3 deg off
    result = solver.solve(targets, seed)
    assert result.residual.max() <= 1e-9
    x, z, pitch = targets.T
    branch = np.where(np.sin(q[:, 1]) >= 0, 1, -1)
    for b in (1, -1):
        sel = branch == b
        ref = feeder5_ik(x[sel], z[sel], -pitch[sel], q[sel, 2], q[sel, 4], branch=b)
        got = result.values[sel][:, [0, 1, 3]]
        got[:, 2] = wrap_angle(got[:, 2])
        assert np.abs(got - ref).max() < 1e-9
    # redundant joints untouched
    assert np.array_equal(result.values[:, [2, 4]], q[:, [2, 4]])


def test_residual_decreases_quadratically(feeder5):
    task = feeder5.default_task()
    q = np.array([[2.0, 2.2, 0.4, -0.5, 0.6]])
    target = feeder5.task_values(q, task)
    solver = IKSolver(feeder5, task, ("D1", "R2", "R5"))
    seed = q.copy()
    seed[0, [0, 1, 3]] += [0.02, -0.03, 0.04]
    residuals = []
    values = seed.copy()
    for _ in range(4):
        err, jac = solver._evaluate(values, target)
        residuals.append(np.abs(err).max())
        from kinetime.robot.ik import _dls_step

        values[:, solver.free_index] += _dls_step(jac, err)
    assert residuals[1] < residuals[0] and residuals[2] < 10 * residuals[1] ** 2 + 1e-13


def test_path_stays_on_the_starting_branch(feeder5):
    task = feeder5.default_task()
    t = np.linspace(0, 1, 400, endpoint=False)
    q = np.column_stack(
        [
            2.0 + 0.3 * np.sin(2 * np.pi * t),
            2.3 + 0.4 * np.sin(2 * np.pi * t),  # boom above the axis, upstream
            0.5 + 0.2 * np.cos(2 * np.pi * t),
            -0.4 + 0.3 * np.sin(4 * np.pi * t),
            0.3 * np.cos(2 * np.pi * t),
        ]
    )
    targets = feeder5.task_values(q, task)
    solver = IKSolver(feeder5, task, ("D1", "R2", "R5"))
    fixed = np.full_like(q, np.nan)
    fixed[:, [2, 4]] = q[:, [2, 4]]
    result = solver.solve_path(targets, fixed, feeder5.mid_values(), t)
    assert np.abs(result.values - q).max() < 1e-8
    assert np.abs(np.diff(result.values, axis=0)).max() < 0.05  # no flip between samples


def test_unreachable_pose_names_time_residual_and_cause(feeder5):
    task = feeder5.default_task()
    solver = IKSolver(feeder5, task, ("D1", "R2", "R5"))
    seed = np.array([[2.0, 1.5, 0.5, 0.0, 0.0], [2.0, 1.5, 0.5, 0.0, 0.0]])
    targets = np.array([[0.5, 3.0, -1.5], [9.0, 2.0, 0.0]])  # the second is 9 m away
    with pytest.raises(IKError, match=r"t = 0.250000 s: residual .* likely cause") as info:
        solver.solve(targets, seed, np.array([0.0, 0.25]))
    assert info.value.time == 0.25 and info.value.residual > 1.0


RAIL_ARM = """<robot name="rail_arm">
  <link name="base"/><link name="cart"/><link name="arm"/><link name="tool"/>
  <joint name="rail" type="prismatic"><parent link="base"/><child link="cart"/>
    <axis xyz="1 0 0"/><limit lower="-100" upper="100" effort="1" velocity="1"/></joint>
  <joint name="shoulder" type="revolute"><parent link="cart"/><child link="arm"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="tip" type="fixed"><parent link="arm"/><child link="tool"/>
    <origin xyz="0 0 1"/></joint>
</robot>
"""


def test_failure_diagnoses_the_worst_samples_own_jacobian(tmp_path):
    """Two samples fail: the first (t = 0) holds the 1 m arm straight up below a target at z = 5 m
    (a singular Jacobian); the worst (t = 0.1 s) is 60 m down a rail it cannot travel in the
    iterations (a regular Jacobian). The cause named is the worst sample's: not "singular"."""
    (tmp_path / "rail.urdf").write_text(RAIL_ARM)
    robot = Robot(tmp_path / "rail.urdf", tool="tool")
    task = make_task(("x", "z"))
    solver = IKSolver(robot, task, ("rail", "shoulder"))
    seed = np.array([[0.0, 0.0], [0.0, 0.3]])  # the first: arm up, where it stays
    targets = np.array([[0.0, 5.0], [60.0, 0.5]])
    with pytest.raises(IKError, match=r"t = 0.100000 s: .* likely cause: out of reach") as info:
        solver.solve(targets, seed, np.array([0.0, 0.1]))
    assert info.value.cause == "out of reach" and info.value.residual > 40
    with pytest.raises(IKError, match=r"t = 0.000000 s: .* likely cause: singular"):
        solver.solve(targets[:1], seed[:1], np.array([0.0]))  # alone, the first one is singular


def test_a_task_the_joints_cannot_meet_is_refused(tmp_path):
    """The rail moves the tool in x only; the shoulder alone tilts it and moves it in z. So x and
    pitch can be met by (rail, shoulder), z and pitch cannot: its Jacobian has rank 1 of 2."""
    (tmp_path / "rail.urdf").write_text(RAIL_ARM)
    robot = Robot(tmp_path / "rail.urdf", tool="tool")
    ok = IKSolver(robot, make_task(("x", "pitch")), ("rail", "shoulder"))
    values = np.column_stack([np.linspace(-1, 1, 50), np.linspace(-0.5, 0.5, 50)])
    check_rank(ok, values, np.arange(50) * 0.01)
    bad = IKSolver(robot, make_task(("z", "pitch")), ("rail", "shoulder"))
    with pytest.raises(RobotError, match=r"task z,pitch cannot be met .* rank 1 of 2 at 50 of 50"):
        check_rank(bad, values, np.arange(50) * 0.01)
