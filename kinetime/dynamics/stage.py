"""The dynamics stage of a retime: the joint torques and the work of the original cycle (its
joint spline over P_M at the input's samples) and of the retimed one (the output joints' spline
over P_S at the output grid), with the payload where the cycle carries it, and the torque
limits. None for a robot-free run or a URDF without inertias."""

from __future__ import annotations

import numpy as np

from .effort import effort_limits
from .energy import cycle_energy
from .model import dynamic_model, has_inertia
from .profile import carried_mask, carried_windows, torque_profile
from .result import Dynamics


def cycle_dynamics(problem, done) -> Dynamics | None:
    """Torques and energy before and after for the evaluated retime ``done``.

    Args:
        problem: the :class:`~kinetime.run.problem.Problem` (the robot, the original spline,
            the limits, the payload).
        done: the :class:`~kinetime.run.evaluation.Evaluation` of the chosen parameters.
    """
    robot, payload = problem.robot, problem.payload
    if robot is None or not has_inertia(robot.model):
        return None
    model = dynamic_model(robot)
    loaded = dynamic_model(robot, payload) if payload is not None else None
    timing, n_ch = done.timing, problem.n_channels
    original = problem.original.columns(n_ch, n_ch + len(robot.joints))
    t_before = np.arange(timing.n_samples) * timing.dt
    carried_before = carried_mask(t_before, carried_windows(payload, t_before))
    carried_after = carried_mask(done.grid, carried_windows(payload, timing.times))
    before = torque_profile(robot, model, loaded, original, t_before, carried_before)
    after = torque_profile(robot, model, loaded, done.joint_spline, done.grid, carried_after)
    limit, source = effort_limits(robot, problem.limits)
    return Dynamics(
        robot.joint_names,
        before,
        after,
        cycle_energy(before),
        cycle_energy(after),
        limit,
        source,
        tuple("N" if j.kind == "prismatic" else "N m" for j in robot.joints),
        payload,
    )
