"""Batched rotations: against Pinocchio and hand-computed matrices, near pi and in gimbal lock."""

import warnings

import numpy as np
import pinocchio as pin
import pytest

from kinetime.robot.rotations import (
    continue_rotvec,
    exp3,
    log3,
    log3_jacobian,
    matrix_to_rpy,
    mean_rotation,
    rpy_to_matrix,
    wrap_angle,
)


def random_axes(n: int, seed: int) -> np.ndarray:
    axes = np.random.default_rng(seed).normal(size=(n, 3))
    return axes / np.linalg.norm(axes, axis=1)[:, None]


def test_wrap_angle():
    assert np.allclose(
        wrap_angle([0.0, np.pi, -np.pi, 3 * np.pi / 2, 7.0]),
        [0, -np.pi, -np.pi, -np.pi / 2, 7 - 2 * np.pi],
    )


def test_log3_and_exp3_match_pinocchio_at_every_angle_including_pi():
    rng = np.random.default_rng(0)
    angle = np.concatenate(
        [rng.uniform(0, np.pi, 300), np.pi - 10 ** rng.uniform(-12, -2, 100), [np.pi, 0.0, 1e-9]]
    )
    rotvec = random_axes(len(angle), 1) * angle[:, None]
    rot = exp3(rotvec)
    assert np.abs(rot - np.array([pin.exp3(r) for r in rotvec])).max() < 1e-14
    back = log3(rot)
    assert np.abs(exp3(back) - rot).max() < 1e-14  # the same rotation, |r| <= pi
    assert np.linalg.norm(back, axis=1).max() <= np.pi + 1e-15
    away = angle < np.pi - 1e-6  # below pi the vector is unique: equal to Pinocchio's
    assert np.abs(back[away] - np.array([pin.log3(r) for r in rot[away]])).max() < 1e-9


def test_log3_jacobian_is_pinocchios_transposed_and_finite_differences():
    rotvec = random_axes(50, 2) * np.random.default_rng(3).uniform(0, 3.0, (50, 1))
    jac = log3_jacobian(rotvec)
    assert np.abs(jac - np.array([pin.Jlog3(pin.exp3(r)).T for r in rotvec])).max() < 1e-9
    h, w = 1e-6, np.array([0.3, -0.2, 0.5])
    numeric = (log3(exp3(h * w[None]) @ exp3(rotvec)) - log3(exp3(-h * w[None]) @ exp3(rotvec))) / (
        2 * h
    )
    assert np.abs(numeric - jac @ w).max() < 1e-6


def test_rpy_is_fixed_axis_xyz_by_hand():
    # pitch 90 deg: the tool's x axis points down (-z), its z axis along +x
    assert np.allclose(
        rpy_to_matrix([[0.0, np.pi / 2, 0.0]])[0], [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]
    )
    # roll 90 deg then yaw 90 deg (fixed axes): Rz(90) Rx(90)
    assert np.allclose(
        rpy_to_matrix([[np.pi / 2, 0.0, np.pi / 2]])[0], [[0, 0, 1], [1, 0, 0], [0, 1, 0]]
    )
    rpy = np.random.default_rng(4).uniform(-3, 3, (100, 3))
    assert (
        np.abs(rpy_to_matrix(rpy) - np.array([pin.rpy.rpyToMatrix(*a) for a in rpy])).max() < 1e-14
    )


def test_matrix_to_rpy_through_straight_down_is_continuous_and_exact():
    t = np.linspace(0, 1, 400, endpoint=False)
    tilt = 0.4 * np.maximum(0.0, np.sin(2 * np.pi * t)) ** 2  # 0 (straight down) half the time
    truth = np.column_stack([0.2 + 0 * t, np.pi / 2 + tilt, 0.5 * t])
    rot = rpy_to_matrix(truth)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = matrix_to_rpy(rot, start=truth[0])
    assert np.linalg.norm(log3(rpy_to_matrix(got) @ rot.transpose(0, 2, 1)), axis=1).max() < 1e-9
    assert np.abs(np.diff(got, axis=0)).max() < 0.01  # no jump of pi, nor of 2 pi
    unlocked = np.abs(np.cos(truth[:, 1])) > 1e-3
    assert np.abs(got[unlocked] - truth[unlocked]).max() < 1e-9  # past 90 deg, as given
    # without a start: the triple with |pitch| <= 90 deg first
    assert matrix_to_rpy(rpy_to_matrix([[0.0, 2.0, 0.0]]))[0] == pytest.approx(
        [np.pi, np.pi - 2.0, np.pi]
    )


def _rpy_sample_by_sample(rot, start=None):
    """matrix_to_rpy's definition, one sample at a time: the triple nearest the one before."""
    from kinetime.robot.rotations import GIMBAL_LOCK, _nearest, _roll_pitch

    out, prev = [], None if start is None else [float(v) for v in start]
    for k in range(len(rot)):
        one = rot[k : k + 1]
        if np.hypot(one[0, 0, 0], one[0, 1, 0]) < GIMBAL_LOCK:
            y = prev[2] if prev is not None else 0.0
        else:
            y = float(np.arctan2(one[0, 1, 0], one[0, 0, 0]))
        pair = _roll_pitch(one, np.array([[y], [y + np.pi]]))[:, 0].tolist()
        prev = [-float(wrap_angle(-a)) for a in pair[0]] if prev is None else _nearest(pair, prev)
        out.append(prev)
    return np.array(out)


@pytest.mark.parametrize("case", ["smooth", "through 90 deg", "locked", "flips at lock"])
def test_matrix_to_rpy_at_once_is_the_sample_by_sample_choice_bit_for_bit(case):
    rng = np.random.default_rng(len(case))
    t = np.linspace(0, 1, 300)[:, None]
    truth = rng.uniform(0.5, 6, 3) * np.sin(rng.uniform(1, 20, 3) * t + rng.uniform(0, 6, 3))
    if case == "through 90 deg":
        truth[:, 1] = np.pi / 2 * np.sin(3 * t[:, 0])
    if case == "locked":
        truth[:, 1] = np.pi / 2
    if case == "flips at lock":
        truth[150:, 1] = -np.pi / 2
    rot = rpy_to_matrix(truth)
    for start in (None, truth[0] + 0.05):
        expected = _rpy_sample_by_sample(rot, start)
        assert np.array_equal(matrix_to_rpy(rot, start), expected)
    assert case != "smooth" or np.abs(expected).max() > np.pi  # whole turns were added


def test_mean_rotation_and_continued_rotation_vectors():
    centre = exp3([[0.1, 0.2, 0.3]])[0]
    spread = exp3(np.array([[0.2, 0, 0], [-0.2, 0, 0], [0, 0.3, 0], [0, -0.3, 0]])) @ centre
    assert np.allclose(mean_rotation(spread), centre, atol=1e-12)
    angle = np.linspace(2.5, 3.8, 60)  # a turn about z through pi
    principal = log3(exp3(np.column_stack([0 * angle, 0 * angle, angle])))
    assert np.abs(np.diff(principal[:, 2])).max() > 6  # jumps by 2 pi at pi
    assert np.allclose(continue_rotvec(principal)[:, 2], angle, atol=1e-12)
