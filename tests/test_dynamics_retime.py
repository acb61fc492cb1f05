"""The torques in a retime: press7's J1 against its torque limit (report, exit code), the
payload example against press7 without it, a payload's bad input, a URDF without inertias, the
line's energy."""

from __future__ import annotations

import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import PAPER_CELL, ROOT, joint_cycle, planar_arm, write_case

from kinetime.cell.reader import read_cell
from kinetime.cli import main
from kinetime.line.report import line_energy
from kinetime.method.trajectory import read_trajectory, write_trajectory
from kinetime.run.pipeline import retime

PRESS7 = ROOT / "examples" / "press7"
PAYLOAD = ROOT / "examples" / "press7_payload"
URDF = ROOT / "robots" / "press7.urdf"


def _press7_with_j1_limit(tmp_path, limit: float, *extra: str) -> tuple[int, dict, Path]:
    """press7 retimed with the limits file's J1 torque limit at ``limit`` [N m]."""
    limits = yaml.safe_load((PRESS7 / "joint_limits.yaml").read_text())
    limits["joint_limits"]["J1"].update(has_effort_limits=True, max_effort=limit)
    tmp_path.mkdir(exist_ok=True)
    path = tmp_path / "limits.yaml"
    path.write_text(yaml.safe_dump(limits))
    out = tmp_path / "out"
    args = ["retime", str(URDF), str(PRESS7 / "traj.csv"), "--limits", str(path), *extra]
    code = main([*args, "--out", str(out), "-q", "--no-plots"])
    return code, json.loads((out / "report.json").read_text()), out


def test_press7_fails_iii_naming_j1_when_its_torque_limit_is_below_the_retimed_peak(
    tmp_path, capsys
):
    """12000 N m: below what any timing of press7's path reaches (the die areas' own motion,
    whose timing is kept, peaks at 13975 N m), so the default retime fails III on J1."""
    code, doc, out = _press7_with_j1_limit(tmp_path, 12000.0)
    j1 = doc["dynamics"]["joints"]["J1"]
    assert code == 1 and doc["standards"]["III"]["failing"] == ["J1.effort"]
    assert doc["standards"]["I"]["pass"] and doc["standards"]["II"]["pass"]
    # the original's peak (26.9 kN m, found outside kinetime) and the retimed one, below the
    # URDF's 20000 but above the file's 12000
    assert j1["tau_peak_before"] == pytest.approx(26.9e3, rel=2e-3)
    assert 12000.0 < j1["tau_peak_after"] < 20000.0
    assert j1["effort"] == 12000.0 and j1["effort_from"] == "joint_limits.yaml"
    assert j1["original_exceeds"] and j1["retimed_exceeds"]
    assert doc["dynamics"]["joints"]["J2"]["effort_from"] == "URDF"
    line = (
        f"III: J1 |tau| peak {j1['tau_peak_after']:.5g} N m at t = "
        f"{j1['tau_peak_time_after']:.4f} s > effort 12000 N m (joint_limits.yaml)"
    )
    assert line in doc["failed"][0] and line in capsys.readouterr().err
    text = (out / "report.txt").read_text()
    assert "the original already exceeds J1's torque limit" in text


def test_the_default_keeps_a_torque_limit_the_normal_curve_exceeds(tmp_path):
    """18000 N m: the normal curve's retime peaks above it (exit 1, J1 named); the default's
    convex stretch keeps the limit as a constraint and passes, its peak within it."""
    code, doc, _ = _press7_with_j1_limit(tmp_path / "normal", 18000.0, "--allocation", "normal")
    assert code == 1 and doc["standards"]["III"]["failing"] == ["J1.effort"]
    assert doc["dynamics"]["joints"]["J1"]["tau_peak_after"] > 18000.0
    code, doc, _ = _press7_with_j1_limit(tmp_path / "best", 18000.0)
    assert code == 0 and doc["standards"]["III"]["pass"]
    assert doc["dynamics"]["joints"]["J1"]["tau_peak_after"] <= 18000.0
    assert {d["allocation"] for d in doc["districts"]} == {"convex"}


@pytest.fixture(scope="module")
def press7_both():
    """press7 retimed without and with the payload example's panel (the same cell else)."""
    cell = read_cell(PAYLOAD / "cell.toml")
    traj = read_trajectory(PRESS7 / "traj.csv")
    loaded = retime(traj, cell, robot=URDF)
    bare = retime(traj, replace(cell, payload=None), robot=URDF)
    return bare, loaded


def test_the_payload_changes_the_torques_only_where_it_is_carried(press7_both):
    bare, loaded = press7_both
    assert bare.timing.times == pytest.approx(loaded.timing.times, abs=0)  # the same retime
    for when in ("before", "after"):
        a, b = getattr(bare.dynamics, when), getattr(loaded.dynamics, when)
        carried = b.carried
        assert 0.3 < carried.mean() < 0.7  # samples 950 .. 2950 of 4000
        assert np.array_equal(a.torque[~carried], b.torque[~carried])
        assert np.abs(b.torque[carried] - a.torque[carried]).min(axis=0)[1] > 100.0  # J2 lifts
    t = loaded.timing
    first, last = np.flatnonzero(loaded.dynamics.after.carried)[[0, -1]]
    step = loaded.dynamics.after.step
    assert loaded.dynamics.after.times[first] == pytest.approx(t.times[950], abs=step)
    assert loaded.dynamics.after.times[last] == pytest.approx(t.times[2950], abs=step)
    assert loaded.dynamics.energy_after.total > bare.dynamics.energy_after.total


def test_the_payload_example_passes_with_j1s_drive_rating(press7_both, tmp_path):
    _, loaded = press7_both
    assert loaded.passed
    effort = loaded.standards["III"].figures["effort"]["J1"]
    assert effort["effort"] == 25000.0 and effort["effort_from"] == "joint_limits.yaml"
    assert effort["original_exceeds"] and effort["tau_peak"] < 25000.0
    assert loaded.dynamics.as_dict()["payload"]["carried"] == [[950, 2950]]


@pytest.mark.parametrize(
    ("payload", "message"),
    [
        ("com = [0, 0, 0]", "payload.mass is missing"),
        ("mass = 30", "payload.com is missing"),
        ("mass = -1\ncom = [0, 0, 0]", "payload.mass = -1 must be > 0"),
        ("mass = 3\ncom = [0, 0]", "payload.com = [0, 0] must be a list of 3 numbers"),
        ("mass = 3\ncom = [0, 0, 0]\nbox = [1, 1, 1]\ninertia = [[1,0,0],[0,1,0],[0,0,1]]", "both"),
        ("mass = 3\ncom = [0, 0, 0]\ninertia = [[1,2,0],[0,1,0],[0,0,1]]", "not symmetric"),
        ("mass = 3\ncom = [0, 0, 0]\ncarried = [[5, 5]]", "payload.carried = [[5, 5]] must be"),
        ("mass = 3\ncom = [0, 0, 0]\ncarried = [[100, 5000]]", "runs past the trajectory's last"),
        ("mass = 3\ncom = [0, 0, 0]\nshape = 1", "payload.shape is not a known key"),
    ],
)
def test_a_bad_payload_exits_2_with_one_line_before_any_work(tmp_path, capsys, payload, message):
    shutil.copy(PRESS7 / "traj.csv", tmp_path / "traj.csv")
    cell = (PRESS7 / "cell.toml").read_text().replace('"joint_limits.yaml"', '"limits.yaml"')
    shutil.copy(PRESS7 / "joint_limits.yaml", tmp_path / "limits.yaml")
    (tmp_path / "cell.toml").write_text(cell + f"\n[payload]\n{payload}\n")
    code = main(["retime", str(URDF), str(tmp_path / "traj.csv"), "-q"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert message in err and "cell.toml" in err
    assert not (tmp_path / "traj-retimed").exists()


def test_a_payload_without_a_robot_exits_2(tmp_path, capsys, paper_cycle):
    path = write_case(tmp_path, paper_cycle, PAPER_CELL + "[payload]\nmass = 3\ncom = [0, 0, 0]\n")
    assert main(["retime", str(path), "-q"]) == 2
    assert "has a [payload] but the run has no robot" in capsys.readouterr().err


def test_a_urdf_without_inertias_reports_no_torques_in_one_line(tmp_path):
    robot = planar_arm(
        tmp_path / "bare.urdf", [(1.0, None, 0, 0), (0.8, None, 0, 0), (0.3, None, 0, 0)]
    )
    traj = joint_cycle(robot.joint_names, [0.3, -0.6, 0.4], [0.2, 0.2, 0.2], n=600, period=2.0)
    write_trajectory(tmp_path / "traj.csv", traj)
    (tmp_path / "cell.toml").write_text("line_period = 2.4\ndie_areas = [[50, 150], [350, 450]]\n")
    main(["retime", str(tmp_path / "bare.urdf"), str(tmp_path / "traj.csv"), "-q", "--no-plots"])
    out = tmp_path / "traj-retimed"
    doc = json.loads((out / "report.json").read_text())
    assert doc["dynamics"] is None and "effort" not in doc["standards"]["III"]
    torques = [ln for ln in (out / "report.txt").read_text().splitlines() if "torque" in ln]
    assert torques == ["Joint torques: none (the URDF has no <inertial> masses; nothing computed)"]


def test_the_lines_energy_is_its_robots_retimed_work_a_line_period():
    def robot(after):
        energy = {"before": 1.0, "after": after}
        return {"dynamics": None if after is None else {"energy_per_cycle": energy}}

    robots = {"a": robot(300.0), "b": robot(None), "c": robot(600.0)}
    assert line_energy(robots, 9.0) == {
        "energy_per_cycle": 900.0,
        "mean_power": 100.0,
        "robots": ["a", "c"],
        "without_inertias": ["b"],
    }
    assert line_energy({"b": robot(None)}, 9.0)["energy_per_cycle"] is None


def test_a_line_robots_payload_counts_in_its_torques_and_the_lines_energy(tmp_path):
    text = (ROOT / "examples" / "line" / "line.toml").read_text()
    text = text.replace('"../../robots/', f'"{ROOT}/robots/').replace('"../', f'"{ROOT}/examples/')
    panel = "\n[robots.payload]\nmass = 30.0\ncom = [0.0, 0.0, 0.15]\ncarried = [[950, 2950]]\n"
    (tmp_path / "line.toml").write_text(text + panel)  # the last robot's: the tender's
    out = tmp_path / "out"
    main(["line", str(tmp_path / "line.toml"), "--out", str(out), "-q", "--no-plots"])
    doc = json.loads((out / "line.json").read_text())
    tender, feeder = doc["robots"]["tender"]["dynamics"], doc["robots"]["feeder"]["dynamics"]
    assert tender["payload_mass"] == 30.0 and feeder["payload_mass"] is None
    total = tender["energy_per_cycle"]["after"] + feeder["energy_per_cycle"]["after"]
    assert doc["energy"]["energy_per_cycle"] == pytest.approx(total, rel=1e-12)
    assert doc["energy"]["mean_power"] == pytest.approx(total / doc["period"]["line"])
    robot = json.loads((out / "tender" / "report.json").read_text())["dynamics"]
    assert robot["payload"]["carried"] == [[950, 2950]]
    assert robot["energy_per_cycle"] == tender["energy_per_cycle"]
    assert "Energy per cycle" in (out / "line.txt").read_text()
