"""The IK's batched evaluation: the tool's world-aligned Jacobian and pose against Pinocchio's on
the shipped robots and example-robot-data arms (revolute, continuous, prismatic, unaligned joints;
a base pose), the guessed-then-checked continuation against the step-by-step one, and the rank
check's screen."""

import numpy as np
import pinocchio as pin
import pytest
from helpers import example_robot_data
from test_kinematics import ARMS, SHIPPED, _base, _random_values

import kinetime.robot.ik as ik
from kinetime.errors import IKError
from kinetime.robot.ik import IKSolver
from kinetime.robot.model import Robot
from kinetime.robot.rank import RANK_TOLERANCE, check_rank, surely_full_rank

ROBOTS = [*SHIPPED, *(pytest.param(p, id=k) for k, p in ARMS.items())]


def _robot(urdf) -> Robot:
    return Robot(urdf if not isinstance(urdf, str) else example_robot_data(urdf))


def _pinocchio_jacobian(robot: Robot, values: np.ndarray, frame_id: int, joints: list[int]):
    """Pinocchio's tool positions, rotations and LOCAL_WORLD_ALIGNED Jacobian columns of
    ``joints``, sample by sample, with the robot's base applied."""
    m, d = robot.model, robot.model.createData()
    rb, tb = robot.base[:3, :3], robot.base[:3, 3]
    cols = [m.joints[j].idx_v for j in joints]
    pos, rot, jac = [], [], []
    for v in values:
        j6 = pin.computeFrameJacobian(m, d, robot.q(v), frame_id, pin.LOCAL_WORLD_ALIGNED)
        placement = d.oMf[frame_id]
        pos.append(rb @ placement.translation + tb)
        rot.append(rb @ placement.rotation)
        jac.append(np.vstack([rb @ j6[:3], rb @ j6[3:]])[:, cols])
    return np.array(pos), np.array(rot), np.array(jac)


@pytest.mark.parametrize("urdf", ROBOTS)
def test_frame_jacobian_agrees_with_pinocchio(urdf):
    """Every link as the tool, every joint's column (those off the link's chain zero), at random
    configurations, the robot on a turned and shifted base."""
    robot = _robot(urdf).with_base(_base())
    m = robot.model
    values = _random_values(robot, 25, seed=len(str(urdf)))
    joints = list(range(m.njoints - 1, 0, -1))  # any order of columns
    chain = robot._chain()
    links = [i for i, f in enumerate(m.frames) if f.type == pin.FrameType.BODY]
    off_chain = 0
    for fid in links:
        pos, rot, jac = chain.frame_jacobian(values, fid, joints, robot.base)
        ref_pos, ref_rot, ref_jac = _pinocchio_jacobian(robot, values, fid, joints)
        assert np.abs(pos - ref_pos).max() < 1e-12
        assert np.abs(rot - ref_rot).max() < 1e-12
        assert np.abs(jac - ref_jac).max() < 1e-12
        off_chain += int(np.sum(np.abs(ref_jac).max(axis=(0, 1)) == 0))
    if len(links) > 2:  # some joint is off some link's chain: its zero column was checked
        assert off_chain > 0


@pytest.mark.parametrize("urdf", ROBOTS)
def test_solver_kinematics_batched_equals_per_sample(urdf):
    """The IK's kinematics of a batch (the batched chain) equal those of its samples one by one
    (Pinocchio), for the tool and a subset of free joints, on a base; nq != n_joints where a
    joint is continuous."""
    robot = _robot(urdf).with_base(_base())
    free = robot.chain[-3:] if len(robot.chain) >= 3 else robot.chain
    solver = IKSolver(robot, robot.default_task(), free)
    values = _random_values(robot, ik.BATCHED_FROM + 5, seed=3)
    batched = solver._kinematics(values)
    single = [solver._kinematics(values[i : i + 1]) for i in range(len(values))]
    for k in range(3):
        one_by_one = np.concatenate([s[k] for s in single])
        assert batched[k].shape == one_by_one.shape
        assert np.abs(batched[k] - one_by_one).max() < 1e-12


def test_the_arms_hold_continuous_and_prismatic_joints():
    """The robots above have a continuous joint (nq > nv) and prismatic joints."""
    models = [_robot(p).model for p in ARMS.values()] + [Robot(p).model for p in SHIPPED]
    assert any(m.nq > m.nv for m in models)
    assert any("P" in m.joints[j].shortname() for m in models for j in range(1, m.njoints))


# -- the continuation -------------------------------------------------------------------------


def _step_by_step(solver: IKSolver, targets, fixed, start, times) -> np.ndarray:
    """The continuation one step at a time (each step solved alone, from the two before)."""
    free = solver.free_index
    solved = np.empty((len(targets), len(free)))
    current = np.array(start, dtype=float)
    for j in range(len(targets)):
        guess = fixed[j].copy()
        guess[free] = 2 * solved[j - 1] - solved[j - 2] if j >= 2 else current[free]
        guess[free] = np.clip(guess[free], solver.lower, solver.upper)
        one = solver.solve(targets[j : j + 1], guess[None, :], times[j : j + 1])
        solved[j], current = one.values[0, free], one.values[0]
    return solved


def _feeder5_path(n: int = 160):
    robot = Robot(SHIPPED[0])
    assert robot.name.startswith("feeder5")
    t = np.linspace(0, 1, n, endpoint=False)
    q = np.column_stack(
        [
            2.0 + 0.3 * np.sin(2 * np.pi * t),
            2.3 + 0.9 * np.sin(2 * np.pi * t),  # R2 swings by 1.8 rad: a coarse guess goes astray
            0.5 + 0.2 * np.cos(2 * np.pi * t),
            -0.4 + 0.6 * np.sin(4 * np.pi * t),
            0.3 * np.cos(2 * np.pi * t),
        ]
    )
    task = robot.default_task()
    solver = IKSolver(robot, task, ("D1", "R2", "R5"))
    fixed = np.full_like(q, np.nan)
    fixed[:, [2, 4]] = q[:, [2, 4]]
    return solver, robot.task_values(q, task), fixed, robot.mid_values(), t, q


@pytest.mark.parametrize("speculation", [1, 4, 64])
def test_continuation_is_the_step_by_step_one(monkeypatch, speculation):
    """Guessed along every 1st, 4th or 64th step, then checked: the same steps as one at a time
    (64 guesses badly: the checks refuse guesses and the rounds start again)."""
    monkeypatch.setattr(ik, "SPECULATION", speculation)
    rounds = []
    guess_steps = IKSolver._guess_steps

    def counted(self, *args):
        rounds.append(args[-2:])
        return guess_steps(self, *args)

    monkeypatch.setattr(IKSolver, "_guess_steps", counted)
    solver, targets, fixed, start, t, q = _feeder5_path()
    expected = _step_by_step(solver, targets, fixed, start, t)
    got = solver._continuation(targets, fixed, start, t)
    assert np.abs(got - expected).max() < 1e-12
    assert np.abs(got - q[:, [0, 1, 3]]).max() < 1e-9  # on the path's own branch
    if speculation == 64:
        assert len(rounds) > 1 and rounds[-1][1] < 64  # guesses refused, the spread narrowed


def test_continuation_fails_where_the_step_by_step_one_fails():
    """An unreachable pose partway: the error names that step's time, as one step at a time."""
    solver, targets, fixed, start, t, _ = _feeder5_path(80)
    targets = targets.copy()
    targets[50:53, 0] += 9.0  # 9 m away
    with pytest.raises(IKError) as expected:
        _step_by_step(solver, targets, fixed, start, t)
    with pytest.raises(IKError) as got:
        solver._continuation(targets, fixed, start, t)
    assert got.value.time == expected.value.time == t[50]
    assert got.value.cause == expected.value.cause


def test_seeds_interpolate_through_the_steps():
    """The seeds' curve passes through the continuation's steps, follows a straight line exactly
    and a smooth one closer than straight lines (here a sine, known at uneven indices), and
    holds the end values outside."""
    at = np.array([0, 32, 64, 96, 128, 150])
    x = np.arange(-5, 160)
    line = np.column_stack([0.3 * at - 1.0, -0.02 * at])
    got = ik._interpolated(at, line, x)
    inside = (x >= 0) & (x <= 150)
    assert np.abs(got[inside] - np.column_stack([0.3 * x - 1.0, -0.02 * x])[inside]).max() < 1e-12
    assert np.array_equal(got[x < 0], np.repeat(line[:1], 5, axis=0))
    assert np.array_equal(got[x > 150], np.repeat(line[-1:], 9, axis=0))
    assert np.abs(ik._interpolated(at, line, at) - line).max() < 1e-15
    wave = np.sin(at / 30.0)[:, None]
    cubic = np.abs(ik._interpolated(at, wave, x[inside])[:, 0] - np.sin(x[inside] / 30.0)).max()
    linear = np.abs(np.interp(x[inside], at, wave[:, 0]) - np.sin(x[inside] / 30.0)).max()
    assert cubic < 0.5 * linear
    # by hand: slopes 2, 1, -1 at 0, 2, 3; halfway from 0 to 2 (h = 2), the Hermite basis
    # (1/2, 1/8, 1/2, -1/8) gives 0 / 2 + 2 * 2 / 8 + 4 / 2 - 2 * 1 / 8 = 2.25
    assert ik._interpolated(np.array([0, 2, 3]), np.array([[0.0], [4.0], [3.0]]), [1])[0, 0] == 2.25


def test_rank_screen_passes_only_full_rank_jacobians():
    """The screen that spares the SVD never passes a Jacobian whose singular values' ratio is
    below the tolerance, for ratios spread across it (1e-6 to 1e-2) and square sizes 1 to 6;
    and it passes most well-conditioned ones (ratio at least 0.25)."""
    rng = np.random.default_rng(4)
    for d in range(1, 7):
        u = np.linalg.qr(rng.normal(size=(600, d, d)))[0]
        v = np.linalg.qr(rng.normal(size=(600, d, d)))[0]
        sv = rng.uniform(0.5, 2.0, size=(600, d))
        sv[:, -1] = sv[:, 0] * 10 ** rng.uniform(-6, -2, 600)  # the ratio, across the tolerance
        sv[:100, -1] = sv[:100, 0] * 0.5
        jac = (u * sv[:, None, :]) @ v
        ratio = np.linalg.svd(jac, compute_uv=False)
        ratio = ratio[:, -1] / ratio[:, 0]
        passed = surely_full_rank(jac)
        assert not np.any(passed & (ratio < RANK_TOLERANCE))
        if d > 1:
            assert passed[:100].mean() > 0.5  # most well-conditioned ones need no SVD


def test_rank_check_refuses_what_the_singular_values_refuse(tmp_path):
    """The rail arm's x, z task loses rank where the arm stands upright (shoulder 0): a share of
    upright samples above ``lost_share`` is refused, below it accepted."""
    from test_ik import RAIL_ARM

    from kinetime.errors import RobotError
    from kinetime.robot.tasks import make_task

    (tmp_path / "rail.urdf").write_text(RAIL_ARM)
    robot = Robot(tmp_path / "rail.urdf", tool="tool")
    solver = IKSolver(robot, make_task(("x", "z")), ("rail", "shoulder"))
    values = np.column_stack([np.linspace(-1, 1, 100), np.linspace(0.2, 1.0, 100)])
    values[:30, 1] = 0.0  # upright: x moves with both joints, z with neither
    check_rank(solver, values, np.arange(100) * 0.01, lost_share=0.5)
    with pytest.raises(RobotError, match=r"rank 1 of 2 at 30 of 100 samples"):
        check_rank(solver, values, np.arange(100) * 0.01, lost_share=0.2)
