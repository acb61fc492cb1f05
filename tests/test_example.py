"""The main job as a user meets it: the README's command on the shipped feeder5 example."""

import json
import re
import shutil
from dataclasses import replace

import numpy as np
import pytest
from helpers import ROOT

from kinetime.cell.reader import read_cell
from kinetime.cli import main
from kinetime.method.trajectory import read_trajectory
from kinetime.robot.model import Robot
from kinetime.robot.roles import resolve_roles
from kinetime.run.problem import prepare

EXAMPLE = ROOT / "examples" / "feeder5"


def readme_command() -> list[str]:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Quick start\n+```\n(.*?)```", text, re.S).group(1).splitlines()
    assert len(block) == 2
    run = block[0].split("&&")[1].split()
    assert run[:2] == ["kinetime", "retime"]
    return run[1:]


@pytest.fixture(scope="module")
def example_run(tmp_path_factory):
    """The README's command, run through main() on a copy of the repository's example."""
    root = tmp_path_factory.mktemp("repo")
    shutil.copytree(ROOT / "robots", root / "robots")
    shutil.copytree(
        EXAMPLE, root / "examples" / "feeder5", ignore=shutil.ignore_patterns("*-retimed")
    )
    import os

    cwd = os.getcwd()
    os.chdir(root)
    try:
        code = main([*readme_command(), "-q"])
    finally:
        os.chdir(cwd)
    out = root / "examples" / "feeder5" / "traj-retimed"
    return code, out, json.loads((out / "report.json").read_text())


def test_the_readme_command_exits_0_and_writes_everything(example_run):
    code, out, doc = example_run
    assert code == 0
    assert {p.name for p in out.iterdir()} == {"retimed.csv", "report.json", "report.txt", "plots"}
    assert {p.name for p in (out / "plots").iterdir()} == {
        "task.png",
        "redundant.png",
        "joints.png",
        "torques.png",
        "interference.png",
    }
    assert doc["passed"] is True
    assert all(doc["standards"][k]["pass"] for k in ("I", "II", "III"))


def test_periods_and_extra_times_are_the_papers(example_run):
    _, _, doc = example_run
    n, p_m, p_s = 4097, 3.75, 5.6881
    t_m = p_m / n
    n_in = (1846 - 531) + (3552 - 2306)
    p_d = p_s - n_in * t_m  # Eq. (3)
    assert doc["period"]["samples"] == n
    assert doc["period"]["in_die_intervals"] == n_in
    assert doc["period"]["P_d"] == pytest.approx(p_d, abs=1e-12)
    assert doc["period"]["retimed"] == pytest.approx(p_s, abs=1e-12)
    extra = [d["extra_time"] for d in doc["districts"]]
    expected = [p_d * k / (n - n_in) - k * t_m for k in (460, 1076)]  # Eq. (8)
    assert extra == pytest.approx(expected, abs=1e-12)
    assert [round(e, 3) for e in extra] == [0.580, 1.358]  # the paper's 0.5801 and 1.3570
    assert [(w["enter"], w["exit"]) for w in doc["die_areas"]] == [(531, 1846), (2306, 3552)]


def test_smoothness_is_kept_for_every_channel_and_joint(example_run):
    _, _, doc = example_run
    for group in ("channels", "joints"):
        for name, m in doc[group].items():
            assert m["f1_after"] <= m["f1_before"], (group, name)
            assert m["f2_after"] <= 1.05 * m["f2_before"], (group, name)
    assert doc["ik"]["max_error"] < 1e-9 and doc["ik"]["failures"] == 0


def test_retimed_csv_is_one_line_period_with_every_joint(example_run):
    _, out, doc = example_run
    traj = read_trajectory(out / "retimed.csv")
    assert traj.names == ("D1", "R2", "D4", "R5", "R6", "x", "z", "pitch")
    # the step nearest t_M that divides P_S: 5.6881 s / 0.9153 ms = 6214.44 -> 6214 rows, so a
    # controller replaying the rows runs exactly P_S a cycle
    assert traj.n_samples == round(5.6881 / (3.75 / 4097)) == 6214
    assert traj.dt * traj.n_samples == pytest.approx(5.6881, abs=1e-12)
    assert traj.times[-1] + traj.dt == pytest.approx(5.6881, abs=1e-12)
    assert doc["standards"]["II"]["min_clearance"] >= 0.05


def test_the_search_is_never_worse_than_the_papers_parameters(example_run):
    _, _, doc = example_run
    t = doc["tuning"]
    assert t["f2_score_chosen"] <= t["f2_score_given"] + 1e-12
    given = [r["given"] for r in t["districts"]]
    assert given == [
        {"mu": 0.0, "sigma": 3.2, "t_i": 8.0, "t_j": 8.0, "ignore": 200},
        {"mu": 0.0, "sigma": 1.0, "t_i": 8.0, "t_j": 8.0, "ignore": 0},
    ]


def test_die_areas_from_die_area_x_fall_on_the_papers_windows():
    cell = read_cell(EXAMPLE / "cell.toml")
    cell = replace(cell, die_areas=())
    traj = read_trajectory(EXAMPLE / "traj.csv")
    robot = Robot(ROOT / "robots" / "feeder5.urdf")
    roles = resolve_roles(robot, traj.names, cell.redundant, cell.hold, cell.task)
    problem = prepare(traj, cell, robot, roles)
    assert problem.die_areas_from == "die_area_x"
    assert [(w.enter, w.exit) for w in problem.die_areas] == [(531, 1846), (2306, 3552)]


def test_no_tune_runs_the_papers_parameters_exactly(tmp_path):
    out = tmp_path / "out"
    code = main(
        [
            "retime",
            str(ROOT / "robots" / "feeder5.urdf"),
            str(EXAMPLE / "traj.csv"),
            "--no-tune",
            "--out",
            str(out),
            "-q",
            "--no-plots",
        ]
    )
    doc = json.loads((out / "report.json").read_text())
    assert code == 0 and "tuning" not in doc
    assert [(d["sigma"], d["ignored"]) for d in doc["districts"]] == [(3.2, 200), (1.0, 0)]


def test_press7_example_exits_0_with_all_three_standards(tmp_path):
    out = tmp_path / "out"
    code = main(
        [
            "retime",
            str(ROOT / "robots" / "press7.urdf"),
            str(ROOT / "examples" / "press7" / "traj.csv"),
            "--out",
            str(out),
            "-q",
            "--no-plots",
        ]
    )
    doc = json.loads((out / "report.json").read_text())
    assert code == 0, {k: v.get("failing") for k, v in doc["standards"].items()}
    assert {k: v["pass"] for k, v in doc["standards"].items()} == {
        "I": True,
        "II": True,
        "III": True,
    }
    assert doc["robot"]["task"] == ["x", "y", "z", "rx", "ry", "rz"]
    # retimed as a rotation vector about the cycle's mean orientation, written as roll, pitch, yaw
    assert read_trajectory(out / "retimed.csv").names[-3:] == ("roll", "pitch", "yaw")
    assert doc["robot"]["redundant"] == ["J7"] and doc["ik"]["max_error"] < 1e-9
    # the wrist rolls J4 and J6 are exactly 0 in the original: they stay still (not judged by
    # I and III, which check they do not start to move); the tool's orientation moves about
    # all three axes of the rotation vector (as Euler angles, roll was still)
    assert doc["standards"]["III"]["still"] == ["J4", "J6"]
    result = read_trajectory(out / "retimed.csv")
    for joint in ("J4", "J6"):
        assert np.abs(result.column(joint)).max() < 1e-6
    ratios = [c["f2_ratio"] for c in doc["standards"]["III"]["channels"].values() if c["f2_ratio"]]
    assert max(ratios) < 1.0
    # the original already drives J1 past its URDF effort (26.9 kN m against 20 kN m, found
    # outside kinetime): reported, not blamed on the retime, which keeps within it
    j1 = doc["dynamics"]["joints"]["J1"]
    assert j1["tau_peak_before"] == pytest.approx(26.9e3, rel=2e-3) and j1["effort"] == 20000.0
    assert j1["original_exceeds"] and not j1["retimed_exceeds"] and j1["tau_peak_after"] < 20000.0
    assert doc["dynamics"]["original_exceeds"] == ["J1"]
    assert "the original already exceeds J1's torque limit" in (out / "report.txt").read_text()
