"""report.json carries the keys DESIGN.md promises other tools, with their types."""

import json

import pytest
from helpers import METRIC_KEYS, ROOT

from kinetime.cell import read_cell
from kinetime.method.trajectory import read_trajectory
from kinetime.report import report_dict, report_json
from kinetime.run.pipeline import retime

EXAMPLE = ROOT / "examples" / "feeder5"
NUMBER = (int, float)


@pytest.fixture(scope="module")
def doc():
    cell = read_cell(EXAMPLE / "cell.toml")
    result = retime(
        read_trajectory(EXAMPLE / "traj.csv"),
        cell,
        robot=ROOT / "robots" / "feeder5.urdf",
        tune=False,
    )
    return json.loads(report_json(report_dict(result)))  # what a reader of the file gets


def test_period_and_districts(doc):
    for key in ("robot", "line", "dt", "P_d", "retimed"):
        assert isinstance(doc["period"][key], float), key
    for key in ("samples", "in_die_intervals"):
        assert isinstance(doc["period"][key], int), key
    assert len(doc["districts"]) == 2
    for d in doc["districts"]:
        for key in ("start", "end", "intervals", "ignored"):
            assert isinstance(d[key], int), key
        for key in ("extra_time", "mu", "sigma", "t_i", "t_j"):
            assert isinstance(d[key], NUMBER), key


def test_channels_joints_and_standards(doc):
    assert set(doc["channels"]) == {"x", "z", "pitch", "D4", "R6"}
    assert set(doc["joints"]) == {"D1", "R2", "D4", "R5", "R6"}
    for group in ("channels", "joints"):
        for name, entry in doc[group].items():
            assert METRIC_KEYS <= set(entry), name
            assert all(isinstance(entry[k], float) for k in METRIC_KEYS), name
    for name in ("I", "II", "III"):
        assert isinstance(doc["standards"][name]["pass"], bool)
    two = doc["standards"]["II"]
    assert isinstance(two["min_clearance"], float) and isinstance(two["time"], float)
    assert len(two["pair"]) == 2 and all(isinstance(b, str) for b in two["pair"])
    assert isinstance(doc["passed"], bool)


def test_ik_collision_timing_and_robot(doc):
    assert isinstance(doc["ik"]["max_error"], float) and doc["ik"]["failures"] == 0
    assert doc["ik"]["max_error"] <= doc["ik"]["tolerance"]
    pairs = doc["collision"]["pairs"]
    assert pairs and all({"a", "b", "clearance", "time", "margin"} <= set(p) for p in pairs)
    checked = [p for p in pairs if not p["excluded"]]
    worst = min(checked, key=lambda p: p["clearance"] - p["margin"])
    assert [worst["a"], worst["b"]] == doc["standards"]["II"]["pair"]
    assert worst["clearance"] == doc["standards"]["II"]["min_clearance"]
    assert doc["timing"]["total"] > 0 and "evaluate" in doc["timing"]
    assert doc["robot"]["tool"] == "tool" and doc["robot"]["redundant"] == ["D4", "R6"]
    assert doc["units"]["x"] == "m" and doc["units"]["R2"] == "rad"
    assert "tuning" not in doc  # tune = false: the cell's parameters as given


def test_the_report_is_the_same_on_every_run_but_for_its_timing(doc):
    cell = read_cell(EXAMPLE / "cell.toml")
    again = retime(
        read_trajectory(EXAMPLE / "traj.csv"),
        cell,
        robot=ROOT / "robots" / "feeder5.urdf",
        tune=False,
    )
    second = json.loads(report_json(report_dict(again)))
    first = dict(doc)
    assert first.pop("timing").keys() == second.pop("timing").keys()
    assert first == second  # no time outside "timing" (tuning.seconds once was)
