"""The cell file: every key read into the cell's values, paths relative to the file, and every
malformed entry refused with the key named."""

import numpy as np
import pytest

from kinetime.cell import read_cell
from kinetime.cell.model import Pose
from kinetime.cell.press import CrankPress, TablePress
from kinetime.cell.reader import parse_cell
from kinetime.errors import ConfigError
from kinetime.method.timing import DieArea

FULL = """line_period = 5.5
die_areas = [[10, 40], [60, 90]]
redundant = "D4, R6"
tune = false
limits = "limits/joint_limits.yaml"
safety_margin = 0.08
tool = "wrist"
task = ["x", "z", "pitch"]
base = [0.5, 0.0, 0.1]
base_rpy = [0.0, 0.0, 1.5707963267948966]
[hold]
D1 = 2.0
[ik_seed]
R2 = 1.2
[[districts]]
sigma = 3.2
ignore = 20
[[districts]]
mu = 0.5
t_i = 6.0
[[stations]]
name = "press-1"
die_area_x = [-5.4, -0.6]
[stations.lower_die]
size = [2.5, 2.0, 0.7]
center = [-3.0, 0.0, 1.15]
[stations.upper_die]
size = [2.5, 2.0, 0.7]
center_xy = [-3.0, 0.0]
[stations.press]
stroke = 1.7
top = 3.2
phase_deg = 249.0
[[stations]]
name = "servo"
[stations.lower_die]
mesh = "dies/lower.stl"
xyz = [3.0, 0.0, 0.8]
scale = 0.001
[stations.upper_die]
size = [1.0, 1.0, 0.5]
center_xy = [3.0, 0.0]
[stations.press]
kind = "table"
angles_deg = [0.0, 90.0, 180.0, 270.0]
heights = [3.0, 2.2, 1.5, 2.2]
[[neighbours]]
name = "upstream"
base = [-6.0, 0.0, 0.0]
time_shift = 1.8
[[pairs]]
a = "tool"
b = "*.lower_die"
margin = 0.0
reason = "the crossbar on the part"
"""


@pytest.fixture
def full(tmp_path):
    (tmp_path / "dies").mkdir()
    (tmp_path / "dies" / "lower.stl").write_text("solid x\nendsolid x\n")
    path = tmp_path / "cell.toml"
    path.write_text(FULL)
    return read_cell(path)


def test_every_key_is_read(full, tmp_path):
    c = full
    assert c.line_period == 5.5
    assert c.die_areas == (DieArea(10, 40), DieArea(60, 90))
    assert c.redundant == ("D4", "R6") and c.task == ("x", "z", "pitch") and c.tool == "wrist"
    assert c.tune is False and c.safety_margin == 0.08
    assert c.limits == tmp_path / "limits" / "joint_limits.yaml"  # relative to the file
    assert c.hold == {"D1": 2.0} and c.ik_seed == {"R2": 1.2}
    first, second = c.districts
    assert (first.shape.sigma, first.ignore, first.shape.mu) == (3.2, 20, 0.0)
    s = second.shape
    assert (s.mu, s.t_i, s.t_j, second.ignore) == (0.5, 6.0, 6.0, 0)  # t_j = t_i
    base = c.base.matrix()
    assert np.allclose(base[:3, 3], [0.5, 0.0, 0.1])
    assert np.allclose(base[:3, :3] @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-12)  # yaw 90 deg


def test_stations_neighbours_and_pairs(full, tmp_path):
    crank, servo = full.stations
    assert crank.die_area_x == (-5.4, -0.6)
    assert crank.lower_die.size == (2.5, 2.0, 0.7) and crank.lower_die.pose.xyz == (-3.0, 0.0, 1.15)
    assert crank.upper_die.pose.xyz == (-3.0, 0.0, 0.0)  # the press sets its height
    assert isinstance(crank.press, CrankPress) and crank.press.rod_ratio == 0.2  # the default
    assert crank.press.phase_deg == 249.0
    assert (
        servo.lower_die.mesh == tmp_path / "dies" / "lower.stl" and servo.lower_die.scale == 0.001
    )
    assert isinstance(servo.press, TablePress) and servo.press.heights == (3.0, 2.2, 1.5, 2.2)
    (nb,) = full.neighbours
    assert (nb.name, nb.urdf, nb.time_shift) == ("upstream", None, 1.8)
    (rule,) = full.pairs
    assert (rule.a, rule.b, rule.margin, rule.exclude) == ("tool", "*.lower_die", 0.0, False)


def test_a_table_press_passes_through_its_heights_and_repeats():
    press = TablePress((0.0, 90.0, 180.0, 270.0), None, (3.0, 2.2, 1.5, 2.2), 0.0)
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])  # line period 4 s: 90 deg per second
    assert np.allclose(press.underside(t, 4.0), [3.0, 2.2, 1.5, 2.2, 3.0], atol=1e-12)


def test_unknown_keys_name_the_key_and_the_known_ones(tmp_path):
    with pytest.raises(ConfigError) as info:
        parse_cell({"line_period": 5.0, "stations": [{"name": "p", "colour": 1}]}, tmp_path / "c")
    message = str(info.value)
    assert "stations[0].colour is not a known key" in message and "name" in message


def test_a_pose_is_urdfs_fixed_axis_rpy():
    """rpy turns about the fixed x, then y, then z axis: Rz(yaw) Ry(pitch) Rx(roll), by hand."""

    def turn(axis, angle):
        c, s = np.cos(angle), np.sin(angle)
        i, j = (axis + 1) % 3, (axis + 2) % 3  # cyclic: Ry takes z to x
        m = np.eye(3)
        m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
        return m

    rng = np.random.default_rng(2)
    for rpy in rng.uniform(-4, 4, (200, 3)):
        want = turn(2, rpy[2]) @ turn(1, rpy[1]) @ turn(0, rpy[0])
        assert np.abs(Pose((0.0, 0.0, 0.0), tuple(rpy)).matrix()[:3, :3] - want).max() < 1e-15
    # a quarter turn of yaw takes x to y; a quarter of roll then one of yaw takes y to z
    pose = Pose((1.0, 2.0, 3.0), (0.0, 0.0, np.pi / 2)).matrix()
    assert np.allclose(pose @ [1, 0, 0, 1], [1.0, 3.0, 3.0, 1.0], atol=1e-15)
    assert np.allclose(Pose(rpy=(np.pi / 2, 0, np.pi / 2)).matrix()[:3, 1], [0, 0, 1], atol=1e-15)


def test_two_bodies_of_one_name_are_refused(tmp_path):
    doc = {"stations": [{"name": "p"}], "neighbours": [{"name": "p"}]}
    with pytest.raises(ConfigError, match="'p' is used twice"):
        parse_cell(doc, tmp_path / "cell.toml")


def _box(size):
    return {"stations": [{"name": "p", "lower_die": {"size": size, "center": [0, 0, 1]}}]}


def _table(**keys):
    table = {"kind": "table", "angles_deg": [0.0, 90.0, 180.0, 270.0], "heights": [3, 2, 1.5, 2]}
    table.update(keys)
    die = {"size": [1, 1, 1], "center_xy": [0, 0]}
    return {"stations": [{"name": "p", "upper_die": die, "press": table}]}


@pytest.mark.parametrize(
    "doc, message",
    [
        ({"line_period": 5.0, "colour": 1}, "colour is not a known key"),
        (
            {"stations": [{"name": "p", "lower_die": {"size": [1, -2, 1], "center": [0, 0, 0]}}]},
            "every entry > 0",
        ),
        ({"stations": [{"name": "p", "lower_die": {"mesh": "nope.stl"}}]}, "no such file"),
        (
            {
                "stations": [
                    {
                        "name": "p",
                        "upper_die": {"size": [1, 1, 1], "center_xy": [0, 0]},
                        "press": {"stroke": 1.0, "top": 2.5, "rod_ratio": 1.5},
                    }
                ]
            },
            "rod_ratio = 1.5 must be in (0, 1)",
        ),
        (
            {
                "stations": [
                    {"name": "p", "press": {"kind": "crank", "stroke": 1.0, "top": 2.0, "phase": 3}}
                ]
            },
            "phase is not a known key",
        ),
        (
            {"stations": [{"name": "p", "upper_die": {"size": [1, 1, 1], "center_xy": [0, 0]}}]},
            "an upper die moves with its press",
        ),
        ({"line_period": -1.0}, "line_period = -1.0 must be > 0"),
        ({"die_areas": [[1, 2, 3]]}, "must be [enter, exit]"),
        ({"tune": "yes"}, "tune = 'yes' must be true or false"),
        ({"safety_margin": -0.1}, "must be >= 0"),
        ({"districts": [{"ignore": 1.5}]}, "ignore = 1.5 must be a whole number"),
        ({"pairs": [{"a": "tool", "b": "x"}]}, "margin or exclude = true"),
        ({"stations": [{"name": "p", "die_area_x": [1.0, -1.0]}]}, "x_min < x_max"),
        (_box([1e155, 1, 1]), "is implausibly large"),  # once a segfault in FCL
        (_box([1e20, 1, 1]), "is implausibly large"),
        (_box([2000.0, 1, 1]), "implausibly large for a size"),
        (_table(heights=[3.0, 2.0, 1.5, True]), "heights = [3.0, 2.0, 1.5, True] must be a list"),
        (_table(angles_deg=["0", "90", "180", "270"]), "must be a list of finite numbers"),
        (_table(angles_deg=[[0], [90], [180], [270]]), "must be a list of finite numbers"),
        (_table(angles_deg=[0.0, 90.0, 180.0, float("nan")]), "must be a list of finite numbers"),
        (_table(angles_deg=[0.0, 120.0, 240.0, 400.0]), "one turn is < 360"),
        ({"task": []}, "task = [] names nothing"),
        ({"line_period": 1e300}, "implausibly large"),
    ],
)
def test_bad_cell_files(tmp_path, doc, message):
    with pytest.raises(ConfigError) as info:
        parse_cell(doc, tmp_path / "cell.toml")
    assert message in str(info.value)
