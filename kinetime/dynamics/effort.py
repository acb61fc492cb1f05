"""Torque limits and standard III's effort check: the URDF's ``effort``, overridden by the
limits file's ``max_effort`` (URDF efforts are often placeholders). A retime whose peak |tau|
exceeds a joint's limit fails; an original that already exceeds it is reported as such, the
retime not blamed for it."""

from __future__ import annotations

import math

from ..method.limits import Limits


def effort_limits(robot, limits: Limits | None) -> tuple[dict[str, float], dict[str, str]]:
    """Per joint its torque limit [N m or N] (inf: none) and where it came from ("URDF",
    "joint_limits.yaml" or "none").

    Args:
        robot: a :class:`~kinetime.robot.model.Robot` (its URDF efforts, Pinocchio's
            ``effortLimit``; 0 or missing: none).
        limits: the run's limits (the file's ``max_effort`` in ``limits.effort``), or None.
    """
    given = {} if limits is None else limits.effort
    limit, source = {}, {}
    for joint in robot.joints:
        urdf = float(robot.model.effortLimit[joint.iv])
        if joint.name in given:
            limit[joint.name], source[joint.name] = given[joint.name], "joint_limits.yaml"
        elif math.isfinite(urdf) and urdf > 0:
            limit[joint.name], source[joint.name] = urdf, "URDF"
        else:
            limit[joint.name], source[joint.name] = math.inf, "none"
    return limit, source


def effort_check(dynamics) -> dict[str, dict]:
    """Standard III's effort figures per joint with a limit: the peaks before and after
    [N m or N] and their times [s], the limit and its source, whether the original already
    exceeds it, and "pass" (the retimed peak within the limit).

    Args:
        dynamics: a :class:`~kinetime.dynamics.result.Dynamics`.
    """
    before, after = dynamics.before, dynamics.after
    peak_b, time_b = before.peak(), before.peak_time()
    peak_a, time_a = after.peak(), after.peak_time()
    was, now = dynamics.exceeds(before), dynamics.exceeds(after)
    out = {}
    for i, name in enumerate(dynamics.names):
        limit = dynamics.effort[name]
        if not math.isfinite(limit):
            continue
        out[name] = {
            "tau_peak_before": float(peak_b[i]),
            "tau_peak_time_before": float(time_b[i]),
            "tau_peak": float(peak_a[i]),
            "tau_peak_time": float(time_a[i]),
            "effort": limit,
            "effort_from": dynamics.effort_from[name],
            "unit": dynamics.units[i],
            "original_exceeds": bool(was[i]),
            "pass": not now[i],
        }
    return out
