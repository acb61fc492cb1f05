"""The joint torques in the convex allocation: the model's tau = g + P/phi^2 - Q phi'/phi^3
against the RNEA of the retimed joints, and the caps the steps keep on press7."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from helpers import ROOT

from kinetime.allocation.convex_model import DistrictModel
from kinetime.cell.reader import read_cell
from kinetime.dynamics import dynamic_model, joint_torques
from kinetime.method.limits import read_limits_file
from kinetime.method.trajectory import read_trajectory
from kinetime.robot.model import Robot
from kinetime.robot.roles import resolve_roles
from kinetime.run.pipeline import retime
from kinetime.run.problem import prepare

PRESS7 = ROOT / "examples" / "press7"
URDF = ROOT / "robots" / "press7.urdf"


@pytest.fixture(scope="module")
def press7_convex(tmp_path_factory):
    """press7 retimed by the convex allocation with J1's torque limit 9000 N m (below the
    original's at the districts' ends, 10.1-11.7 kN m, where the timing joins the die areas'
    and cannot change), and its problem."""
    limits = yaml.safe_load((PRESS7 / "joint_limits.yaml").read_text())
    limits["joint_limits"]["J1"].update(has_effort_limits=True, max_effort=9000.0)
    path = tmp_path_factory.mktemp("limits") / "limits.yaml"
    path.write_text(yaml.safe_dump(limits))
    cell, traj = read_cell(PRESS7 / "cell.toml"), read_trajectory(PRESS7 / "traj.csv")
    given = read_limits_file(path)
    result = retime(traj, cell, robot=URDF, allocation="convex", limits=given)
    robot = Robot(URDF)
    roles = resolve_roles(robot, traj.names, cell.redundant, cell.hold, cell.task, traj.values)
    return result, prepare(traj, cell, robot, roles, given)


def test_the_models_torques_are_the_rnea_of_the_retimed_joints(press7_convex):
    result, problem = press7_convex
    robot, t = result.robot, result.timing
    model = dynamic_model(robot)
    for d in t.districts:
        district = DistrictModel(problem, d, np.ones(len(problem.names)))
        c = np.array(d.params.shape.coefficients)
        tau_model, _ = district.torque(c)
        # the nodes are the intervals' midpoints; their retimed times halfway between samples
        k = (d.start + np.arange(d.intervals)) % t.n_samples
        when = t.times[k] + 0.5 * t.intervals[k]
        q, v, a = result.joints.after.derivatives(when, (0, 1, 2))
        tau = joint_torques(model, robot, q, v, a)
        scale = np.abs(tau).max(axis=0)
        error = np.abs(tau_model - tau).max(axis=0)
        assert np.all(error < 0.001 * scale), error / scale  # within 0.1% of each peak
        assert scale[0] > 2000.0  # J1 moves: a cross-check of real torques, not of zeros


def test_where_the_limit_cannot_hold_the_steps_keep_the_original_no_worse(press7_convex):
    result, problem = press7_convex
    note = result.search.report.as_dict()["note"]
    assert "the joints' torque limits everywhere could not be kept" in note
    assert "torque limits (no worse than the original where it is not)" in note
    assert "every column's |v|, |a| and |j| limits" in note  # kept: not lost with the torques
    three = result.standards["III"].figures
    assert three["failing"] == ["J1.effort"] and result.standards["I"].passed
    # the excess is the original's, next to the die areas: the retimed J1 peak stays below it
    effort = three["effort"]["J1"]
    assert effort["original_exceeds"] and effort["tau_peak"] < effort["tau_peak_before"]
    for d in result.timing.districts:
        district = DistrictModel(problem, d, np.ones(len(problem.names)))
        terms = district.torque_terms
        tau, _ = district.torque(np.array(d.params.shape.coefficients))
        relaxed = terms.caps("relaxed")[:, 0]
        assert np.all(np.abs(tau[:, 0]) <= relaxed * 1.001)
        assert np.any(relaxed > terms.cap[:, 0])  # the original exceeds somewhere
