"""Joint limits: an input outside a joint's URDF range is refused (exit 2 naming the joint, the
first sample and the excess) or, with ``limits_outside = "report"``, retimed and reported, never
clamped; the output's range and |v| are judged in standard III, and a joint within 1% of its
range's width of a limit is named."""

import json

import numpy as np
import pytest
from helpers import joint_cycle, write_case

from kinetime.cli import main
from kinetime.method.limits import Limits, read_limits_file, resolve_limits
from kinetime.method.standards import Metrics, standard_three
from kinetime.method.trajectory import read_trajectory

#: A planar 3R arm in the x-z plane: j2's range is [-1, 1] rad, j1's velocity limit 2 rad/s.
PLANAR_3R = """<robot name="planar3r">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="{v1}"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.5"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="10"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0 0 0.4"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="10"/></joint>
  <joint name="tip" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0 0 0.3"/></joint>
</robot>
"""

CELL = """line_period = 3.36
die_areas = [[100, 400], [600, 900]]
{extra}
"""


def cycle(j2_peak: float):
    """A smooth cycle whose j2 peaks at ``j2_peak`` [rad] (its first time at sample ``first``)."""
    traj = joint_cycle(("j1", "j2", "j3"), [0.3, 0.0, -0.4], [0.4, 1.0, 0.3])
    j2 = traj.values[:, 1]
    values = traj.values.copy()
    values[:, 1] = 0.4 + (j2 - j2.mean()) * (j2_peak - 0.4) / (j2.max() - j2.mean())
    return type(traj)(traj.dt, traj.names, values)


def run(tmp_path, traj, extra="", v1=5.0):
    (tmp_path / "r.urdf").write_text(PLANAR_3R.format(v1=v1))
    path = write_case(tmp_path, traj, CELL.format(extra=extra))
    out = tmp_path / "out"
    code = main(["retime", str(tmp_path / "r.urdf"), str(path), "--out", str(out), "-q"])
    doc = json.loads((out / "report.json").read_text()) if out.exists() else None
    return code, doc, out


def test_an_input_outside_a_joints_range_is_refused(tmp_path, capsys):
    traj = cycle(1.010)
    first = int(np.flatnonzero(traj.values[:, 1] > 1.0)[0])
    code, doc, out = run(tmp_path, traj)
    err = capsys.readouterr().err
    assert code == 2 and doc is None and not out.exists()
    assert len(err.strip().splitlines()) == 1
    assert "joint 'j2' leaves its URDF range [-1, 1] rad" in err
    assert f"at sample {first} (t = {first * traj.dt:.6g} s)" in err
    assert "the most by 0.01 rad" in err and 'limits_outside = "report"' in err


def test_a_joint_space_input_outside_a_range_is_refused_before_any_stage(tmp_path, monkeypatch):
    """The joints a CSV gives are checked with the other inputs (the resolution stage), not
    when the original is prepared: no stage runs, no progress line precedes the error."""
    import kinetime.run.pipeline as pipeline

    def no_stage(*_args, **_kwargs):
        raise AssertionError("a stage ran before the input was refused")

    monkeypatch.setattr(pipeline, "prepare", no_stage)
    code, doc, out = run(tmp_path, cycle(1.010))
    assert code == 2 and doc is None and not out.exists()


def test_an_allowed_input_outside_its_range_is_retimed_and_reported_not_clamped(tmp_path):
    traj = cycle(1.010)
    code, doc, out = run(tmp_path, traj, 'limits_outside = "report"')
    assert code in (0, 1)
    assert any("joint 'j2' leaves its URDF range" in w for w in doc["warnings"])
    three = doc["standards"]["III"]
    # the output follows the input (no clamp at 1.0), and says so
    j2 = read_trajectory(out / "retimed.csv").column("j2")
    assert j2.max() == pytest.approx(1.010, abs=2e-4)
    assert three["outside_range"]["j2"] == pytest.approx(j2.max() - 1.0, abs=1e-4)
    assert three["range_enforced"] is False
    assert not any(f.endswith(".range") for f in three["failing"])
    text = (out / "report.txt").read_text()
    assert "OUTSIDE its range: j2" in text and 'limits_outside = "report"' in text


def test_a_retime_near_a_limit_is_named(tmp_path):
    traj = cycle(1.0 - 1e-4)  # 0.005% of j2's 2 rad range from its upper limit
    code, doc, out = run(tmp_path, traj)
    three = doc["standards"]["III"]
    assert three["near_limits"] == ["j2"] and three["outside_range"] == {}
    assert three["channels"]["j2"]["limit_margin"] == pytest.approx(0.5e-4, abs=2e-5)
    assert "within 1% of a joint limit: j2" in (out / "report.txt").read_text()


def test_the_urdf_velocity_is_checked_on_input_and_output(tmp_path):
    traj = cycle(0.8)
    code, doc, _ = run(tmp_path, traj, v1=0.5)
    v_before = doc["joints"]["j1"]["v_peak_before"]
    assert v_before > 0.5  # the cycle's j1 moves faster than its URDF allows
    assert any("j1 reaches |v|" in w and "v_max 0.5 (from the URDF)" in w for w in doc["warnings"])
    j1 = doc["standards"]["III"]["channels"]["j1"]
    assert j1["v_max"] == 0.5 and j1["v_max_from"] == "URDF"
    assert code == 1 and "j1.v_max" in doc["standards"]["III"]["failing"]


def figures(low, high, v_peak):
    one = np.array
    return Metrics(
        one([1.0]), one([1.0]), one([1.0]), one([1.0]), one([1.0]), one([high - low]),
        one([v_peak]), one([low]), one([high]),
    )  # fmt: skip


@pytest.mark.parametrize("enforce", [True, False])
def test_standard_three_judges_the_range_and_v_max(enforce):
    limits = Limits(
        {"q": 10.0}, {"q": 10.0}, {"q": "x"}, {"q": 2.0}, {"q": "URDF"}, {"q": (-1.0, 1.0)}, enforce
    )
    before = figures(-0.5, 0.5, 1.0)
    ok = standard_three(("q",), before, figures(-0.5, 0.99, 1.9), limits)
    assert ok.passed and ok.figures["near_limits"] == ["q"]  # 0.01 of 2 rad: 0.5% of its range
    assert ok.figures["channels"]["q"]["limit_margin"] == pytest.approx(0.005)
    # 1% of the range is the line: 0.03 of 2 rad (1.5%) is not named, 0.018 (0.9%) is
    clear = standard_three(("q",), before, figures(-0.5, 0.97, 1.9), limits)
    assert clear.passed and clear.figures["near_limits"] == []
    assert clear.figures["channels"]["q"]["limit_margin"] == pytest.approx(0.015)
    close = standard_three(("q",), before, figures(-0.5, 0.982, 1.9), limits)
    assert close.figures["near_limits"] == ["q"]
    assert close.figures["channels"]["q"]["limit_margin"] == pytest.approx(0.009)
    out = standard_three(("q",), before, figures(-1.25, 0.5, 2.1), limits)
    assert out.figures["outside_range"] == {"q": pytest.approx(0.25)}
    expect = ["q.v_max", "q.range"] if enforce else ["q.v_max"]
    assert out.figures["failing"] == expect and not out.passed


def test_moveit_max_velocity_wins_over_the_urdf(tmp_path):
    path = tmp_path / "joint_limits.yaml"
    path.write_text(
        "joint_limits:\n  a: {has_velocity_limits: true, max_velocity: 1.5, max_jerk: 9}\n"
        "  b: {has_velocity_limits: false, max_velocity: 1.5}\n  c: {max_jerk: 9}\n"
    )
    given = read_limits_file(path)
    assert given == {"a": {"v_max": 1.5, "j_max": 9.0}, "b": {"v_max": np.inf}, "c": {"j_max": 9}}
    peaks = np.array([1.0, 1.0, 1.0, 1.0])
    urdf = {"a": 3, "b": 4, "c": 5, "d": np.inf}
    lim = resolve_limits(("a", "b", "c", "d"), peaks, peaks, given, urdf_velocity=urdf)
    # the file's wins; has_velocity_limits: false removes the URDF's; else the URDF's, if any
    assert lim.v_max == {"a": 1.5, "c": 5.0}
    assert lim.v_source == {"a": "joint_limits.yaml", "c": "URDF"}
    assert lim.source["b"] == "original peak x 1.25"  # no a_max, j_max in the file
    assert lim.j_max["a"] == 9.0 and lim.source["a"] == "joint_limits.yaml + original peak"


def test_a_still_joint_resting_on_its_limit_is_not_named_near_it():
    """A held finger at its lower limit 0 does not move: not "near a limit"; leaving the range
    is still judged."""
    limits = Limits({"q": 1.0}, {"q": 1.0}, {"q": "x"}, position={"q": (0.0, 1.0)})
    resting = figures(0.0, 0.0, 0.0)
    assert resting.still[0]
    three = standard_three(("q",), resting, resting, limits)
    assert three.passed and three.figures["near_limits"] == []
    assert three.figures["channels"]["q"]["limit_margin"] == 0.0
    below = standard_three(("q",), resting, figures(-0.5, -0.5, 0.0), limits)
    assert below.figures["outside_range"] == {"q": 0.5} and "q.range" in below.figures["failing"]
