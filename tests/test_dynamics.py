"""Joint torques, payload and energy (kinetime.dynamics) against hand-derived values: a planar
two-link arm's closed-form inverse dynamics, Pinocchio's generalized gravity at rest, a
payload's m g lever arm, the work of a sinusoidal swing."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from helpers import ROOT, planar_arm

from kinetime.cell.model import Payload
from kinetime.dynamics import (
    carried_mask,
    cycle_energy,
    dynamic_model,
    effort_limits,
    has_inertia,
    joint_torques,
    torque_profile,
)
from kinetime.method.limits import read_limits_file, resolve_limits
from kinetime.method.spline import fit_periodic
from kinetime.robot.model import Robot

G = 9.81
#: The two-link arm: masses [kg], lengths [m], centres of mass [m], inertias about them [kg m^2].
M1, M2, L1, L2, C1, C2, I1, I2 = 12.0, 7.0, 0.9, 0.6, 0.4, 0.25, 0.8, 0.3


@pytest.fixture
def two_link(tmp_path):
    return planar_arm(tmp_path / "arm.urdf", [(L1, M1, C1, I1), (L2, M2, C2, I2)])


def hand_torques(q, v, a):
    """The two-link arm's inverse dynamics by Lagrange (angles from the horizontal, gravity
    -z): tau = M(q) q'' + C(q, q') q' + g(q), shape (n, 2)."""
    q1, q2 = q.T
    v1, v2 = v.T
    a1, a2 = a.T
    c2 = np.cos(q2)
    m11 = M1 * C1**2 + M2 * (L1**2 + C2**2 + 2 * L1 * C2 * c2) + I1 + I2
    m12 = M2 * (C2**2 + L1 * C2 * c2) + I2
    m22 = M2 * C2**2 + I2
    h = -M2 * L1 * C2 * np.sin(q2)
    g1 = (M1 * C1 + M2 * L1) * G * np.cos(q1) + M2 * C2 * G * np.cos(q1 + q2)
    g2 = M2 * C2 * G * np.cos(q1 + q2)
    tau1 = m11 * a1 + m12 * a2 + h * v2**2 + 2 * h * v1 * v2 + g1
    tau2 = m12 * a1 + m22 * a2 - h * v1**2 + g2
    return np.column_stack([tau1, tau2])


def test_two_link_torques_match_the_hand_derived_dynamics(two_link):
    rng = np.random.default_rng(3)
    q, v, a = (rng.uniform(-2, 2, (50, 2)) for _ in range(3))
    tau = joint_torques(dynamic_model(two_link), two_link, q, v, a)
    assert tau == pytest.approx(hand_torques(q, v, a), rel=1e-10, abs=1e-9)


def test_a_tilted_base_turns_gravity_with_it(tmp_path, two_link):
    # the base turned by phi about the joints' axis: gravity torques are those at q1 + phi
    phi = 0.35
    base = np.eye(4)
    base[:3, :3] = pin.utils.rotate("y", -phi)
    tilted = two_link.with_base(base)
    q = np.array([[0.2, -0.9], [1.1, 0.4]])
    zero = np.zeros_like(q)
    tau = joint_torques(dynamic_model(tilted), tilted, q, zero, zero)
    assert tau == pytest.approx(hand_torques(q + [phi, 0.0], zero, zero), rel=1e-10)


def test_press7_torques_at_rest_are_pinocchios_generalized_gravity():
    robot = Robot(ROOT / "robots" / "press7.urdf")
    model = dynamic_model(robot)
    rng = np.random.default_rng(0)
    q = rng.uniform(robot.lower(), robot.upper(), (20, len(robot.joints)))
    tau = joint_torques(model, robot, q, np.zeros_like(q), np.zeros_like(q))
    data = model.createData()
    gravity = np.array([pin.computeGeneralizedGravity(model, data, robot.q(x)) for x in q])
    assert np.abs(tau).max() > 1e3  # the arm's own weight, not zeros
    assert tau == pytest.approx(gravity, rel=1e-12, abs=1e-9)


@pytest.mark.parametrize("box", [None, (1.2, 0.8, 0.01)])
def test_a_payload_adds_m_g_times_its_lever_arm_at_a_static_pose(two_link, box):
    mass, cx, cz = 30.0, 0.1, 0.05
    payload = Payload(mass, (cx, 0.0, cz), box=box)
    q = np.array([[0.4, -0.7], [0.0, 0.0], [-1.2, 2.0]])
    zero = np.zeros_like(q)
    bare = joint_torques(dynamic_model(two_link), two_link, q, zero, zero)
    loaded = joint_torques(dynamic_model(two_link, payload), two_link, q, zero, zero)
    q1, theta = q[:, 0], q[:, 0] + q[:, 1]
    # the payload's centre of mass, horizontally from joint 1's axis and from joint 2's
    x_com = L1 * np.cos(q1) + (L2 + cx) * np.cos(theta) - cz * np.sin(theta)
    lever = np.column_stack([x_com, x_com - L1 * np.cos(q1)])
    assert loaded - bare == pytest.approx(mass * G * lever, rel=1e-12, abs=1e-9)
    assert loaded[1] - bare[1] == pytest.approx([mass * G * (L1 + L2 + cx), mass * G * (L2 + cx)])


def test_a_box_payloads_inertia_resists_the_wrist_turning(two_link):
    # at rest, link 2 hanging down, joint 2 accelerating: the box at the tool adds
    # (its I_yy + m L2^2) q2'' to joint 2's torque
    mass, size = 20.0, (0.5, 0.3, 0.2)
    payload = Payload(mass, (0.0, 0.0, 0.0), box=size)
    q, v, a = np.array([[0.0, -math.pi / 2]]), np.zeros((1, 2)), np.array([[0.0, 2.0]])
    extra = joint_torques(dynamic_model(two_link, payload), two_link, q, v, a) - joint_torques(
        dynamic_model(two_link), two_link, q, v, a
    )
    i_yy = mass * (size[0] ** 2 + size[2] ** 2) / 12
    # the com straight below joint 2: gravity has no lever arm on it
    assert extra[0, 1] == pytest.approx((i_yy + mass * L2**2) * 2.0, rel=1e-12)


def test_a_cycle_with_no_motion_has_zero_energy_and_its_gravity_torque():
    robot = Robot(ROOT / "robots" / "press7.urdf")
    model = dynamic_model(robot)
    pose = robot.mid_values() + 0.3
    times = np.arange(400) * 0.01
    still = fit_periodic(times, np.tile(pose, (400, 1)), 4.0)
    profile = torque_profile(robot, model, None, still, times, np.zeros(400, bool))
    energy = cycle_energy(profile)
    assert np.abs(energy.work).max() < 1e-9 and energy.total < 1e-9
    gravity = pin.computeGeneralizedGravity(model, model.createData(), robot.q(pose))
    assert profile.peak() == pytest.approx(np.abs(gravity), rel=1e-9, abs=1e-6)


def test_a_sinusoidal_swing_does_twice_i_a2_w2_of_work_a_cycle(tmp_path):
    # one link turning about the vertical (no gravity torque): tau = I q'', q = A sin(w t);
    # int |tau q'| dt over a period = I A^2 w^3 T / pi = 2 I A^2 w^2, half of it motoring
    inertia, amp, period = 2.5, 0.6, 2.0
    robot = planar_arm(tmp_path / "swing.urdf", [(1.0, 4.0, 0.0, inertia)], axis="0 0 1")
    w = 2 * np.pi / period
    times = np.arange(2000) * period / 2000
    spline = fit_periodic(times, amp * np.sin(w * times), period)
    profile = torque_profile(robot, dynamic_model(robot), None, spline, times, np.zeros(2000, bool))
    energy = cycle_energy(profile)
    assert energy.work[0] == pytest.approx(2 * inertia * amp**2 * w**2, rel=1e-5)
    assert energy.positive[0] == pytest.approx(inertia * amp**2 * w**2, rel=1e-5)
    assert energy.mean_power[0] == pytest.approx(energy.work[0] / period)
    assert profile.peak()[0] == pytest.approx(inertia * amp * w**2, rel=1e-6)
    assert profile.rms()[0] == pytest.approx(inertia * amp * w**2 / math.sqrt(2), rel=1e-6)


def test_the_payload_counts_only_in_its_carried_windows(two_link):
    times = np.arange(10) * 0.1
    assert carried_mask(times, [(0.2, 0.4)]).nonzero()[0].tolist() == [2, 3, 4]
    assert carried_mask(times, [(0.75, 0.15)]).nonzero()[0].tolist() == [0, 1, 8, 9]
    assert carried_mask(times, None).all()
    pose = np.tile([0.2, 0.3], (10, 1))
    spline = fit_periodic(times, pose, 1.0)
    payload = Payload(10.0, (0.0, 0.0, 0.0))
    model, loaded = dynamic_model(two_link), dynamic_model(two_link, payload)
    carried = carried_mask(times, [(0.75, 0.15)])
    tau = torque_profile(two_link, model, loaded, spline, times, carried).torque
    lever = L1 * np.cos(0.2) + L2 * np.cos(0.5)
    assert tau[carried, 0] - tau[~carried, 0][0] == pytest.approx(10.0 * G * lever)
    assert np.ptp(tau[~carried, 0]) < 1e-9


def test_a_urdf_without_inertias_has_no_dynamics(tmp_path):
    bare = planar_arm(tmp_path / "bare.urdf", [(1.0, None, 0, 0), (1.0, None, 0, 0)])
    assert not has_inertia(bare.model)
    assert has_inertia(Robot(ROOT / "robots" / "press7.urdf").model)


def test_the_limits_files_max_effort_wins_over_the_urdfs(tmp_path, two_link):
    path = tmp_path / "limits.yaml"
    path.write_text(
        "joint_limits:\n"
        "  j1:\n    has_effort_limits: true\n    max_effort: 55.5\n    max_acceleration: 3\n"
        "  j2:\n    has_effort_limits: false\n    max_effort: 1\n"
    )
    given = read_limits_file(path)
    assert given == {"j1": {"a_max": 3.0, "tau_max": 55.5}, "j2": {"tau_max": math.inf}}
    limits = resolve_limits(("j1", "j2"), np.ones(2), np.ones(2), given)
    assert limits.source["j1"] == "joint_limits.yaml + original peak"
    limit, source = effort_limits(two_link, limits)
    assert limit == {"j1": 55.5, "j2": math.inf}
    assert source == {"j1": "joint_limits.yaml", "j2": "joint_limits.yaml"}
    assert effort_limits(two_link, None) == (
        {"j1": 100.0, "j2": 100.0},
        {"j1": "URDF", "j2": "URDF"},
    )
