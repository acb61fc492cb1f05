"""A line file's robots as ``kinetime retime`` and the line reader find them: the URDF from
``--robot`` alone, and ``package://`` URDFs through the line's ``package_dirs``."""

import json
import shutil

import pytest
from helpers import ROOT, example_robot_data

from kinetime.cli import main
from kinetime.errors import ConfigError
from kinetime.line.reader import read_line

LINE = ROOT / "examples" / "line" / "line.toml"


def test_retime_takes_the_robots_urdf_from_the_line_file(tmp_path):
    out = tmp_path / "out"
    traj = ROOT / "examples" / "feeder5" / "traj.csv"
    args = ["retime", str(traj), "--cell", str(LINE), "--robot", "feeder", "--out", str(out)]
    assert main([*args, "-q", "--no-plots"]) in (0, 1)
    doc = json.loads((out / "report.json").read_text())
    assert doc["robot"]["name"] == "feeder5" and doc["robot"]["redundant"] == ["D4", "R6"]
    assert doc["robot"]["urdf"] == str(ROOT / "examples" / "line" / "../../robots/feeder5.urdf")
    assert set(doc["joints"]) == {"D1", "R2", "D4", "R5", "R6"}


def _line_with(tmp_path, urdf: str, dirs: str) -> str:
    text = LINE.read_text().replace('urdf = "../../robots/feeder5.urdf"', f'urdf = "{urdf}"')
    text = text.replace('"../', f'"{ROOT}/examples/line/../')
    return f"package_dirs = [{dirs}]\n" + text


def test_a_line_file_finds_a_package_urdf_in_its_package_dirs(tmp_path):
    ur5 = example_robot_data("ur_description/urdf/ur5_robot.urdf")
    robots = ur5.parents[2]  # the folder holding the ur_description package
    shutil.copytree(robots / "ur_description", tmp_path / "pkgs" / "ur_description")
    path = tmp_path / "line.toml"
    path.write_text(_line_with(tmp_path, "package://ur_description/urdf/ur5_robot.urdf", '"pkgs"'))
    line = read_line(path)
    assert line.robots[0].urdf.resolve() == (tmp_path / "pkgs/ur_description/urdf/ur5_robot.urdf")
    assert line.package_dirs == (tmp_path / "pkgs",)


@pytest.mark.parametrize(
    "uri, message",
    [
        ("package://nowhere/robot.urdf", "'package://nowhere/robot.urdf' not found"),
        ("package://pkg/../../x.urdf", "points outside its package 'pkg'"),
    ],
)
def test_a_package_urdf_the_line_cannot_find_is_refused(tmp_path, uri, message):
    (tmp_path / "pkgs" / "pkg").mkdir(parents=True)
    path = tmp_path / "line.toml"
    path.write_text(_line_with(tmp_path, uri, '"pkgs"'))
    with pytest.raises(ConfigError, match=message) as info:
        read_line(path)
    assert "robots[0].urdf" in str(info.value)
