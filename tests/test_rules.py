"""The cell's [[pairs]] rules: matching in either order, and every pattern naming a body."""

import shutil

import pytest
from helpers import ROOT

from kinetime.cell.model import PairRule
from kinetime.cell.reader import read_cell
from kinetime.cell.rules import check_rules, pair_rule
from kinetime.cli import main
from kinetime.errors import ConfigError

EXAMPLE = ROOT / "examples" / "feeder5"
FEEDER5 = ROOT / "robots" / "feeder5.urdf"
LABELS = [
    "base",
    "boom",
    "tool",
    "wrist#0",
    "wrist#1",
    "feeder-upstream/tool",
    "press-1.lower_die",
    "press-1.upper_die",
]


def test_a_rule_matches_its_pair_in_either_order_and_the_first_rule_wins():
    first = PairRule("tool", "*.lower_die", 0.0, False, "on the part")
    second = PairRule("*", "*", 0.02, False, "everything else")
    assert pair_rule("tool", "press-1.lower_die", (first, second)) is first
    assert pair_rule("press-1.lower_die", "tool", (first, second)) is first
    assert pair_rule("boom", "press-1.lower_die", (first, second)) is second
    assert pair_rule("boom", "press-1.lower_die", (first,)) is None


def test_patterns_that_name_bodies_pass():
    rules = (
        PairRule("wrist#*", "*.upper_die", 0.01, False, ""),
        PairRule("*tool", "feeder-upstream/*", None, True, ""),
    )
    check_rules(LABELS, rules)  # no error


@pytest.mark.parametrize(
    "rule, key, pattern",
    [
        (PairRule("tol", "*.lower_die", 0.0, False, ""), "a", "tol"),
        (PairRule("tool", "*.lower-die", 0.0, False, ""), "b", "*.lower-die"),
        (PairRule("wrist", "*.upper_die", 0.0, False, ""), "a", "wrist"),  # it is wrist#0, #1
        (PairRule("Tool", "*", 0.0, False, ""), "a", "Tool"),  # case-sensitive
    ],
)
def test_a_pattern_that_matches_no_body_is_an_error_listing_the_bodies(rule, key, pattern):
    ok = PairRule("tool", "*", 0.0, False, "")
    with pytest.raises(ConfigError) as info:
        check_rules(LABELS, (ok, rule), "cell.toml")
    message = str(info.value)
    assert message.startswith("cell.toml: ")
    assert f"pairs[1].{key} = {pattern!r} matches no body" in message
    assert ", ".join(LABELS) in message
    assert "\n" not in message


def test_the_shipped_cells_rules_all_name_bodies():
    import numpy as np

    from kinetime.cell.scene import build_scene
    from kinetime.method.spline import fit_periodic
    from kinetime.robot.model import Robot

    cell = read_cell(EXAMPLE / "cell.toml")
    robot = Robot(FEEDER5)
    q = np.tile(robot.mid_values(), (8, 1))
    joints = fit_periodic(np.arange(8) * 0.5, q, 4.0, np.zeros(len(robot.joint_names)))
    scene = build_scene(robot, joints, cell, 4.0)  # checks the rules: no error
    labels = {t.label for t in scene.tracks}
    assert {"tool", "wrist", "press-1.lower_die", "feeder-upstream/tool"} <= labels


def test_a_misspelt_pair_in_the_cell_file_is_exit_2_and_nothing_is_written(tmp_path, capsys):
    text = (EXAMPLE / "cell.toml").read_text().replace('b = "*.lower_die"', 'b = "*.lowerdie"', 1)
    (tmp_path / "cell.toml").write_text(text)
    shutil.copy(EXAMPLE / "joint_limits.yaml", tmp_path)
    out = tmp_path / "out"
    cell = tmp_path / "cell.toml"
    argv = [
        "retime",
        str(FEEDER5),
        str(EXAMPLE / "traj.csv"),
        "--cell",
        str(cell),
        "--out",
        str(out),
    ]
    code = main(argv + ["--no-tune", "--no-plots", "-q"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1
    assert "pairs[0].b = '*.lowerdie' matches no body" in err
    assert "press-1.lower_die" in err and "feeder-upstream/tool" in err
    assert not out.exists()


def test_a_pairs_margin_is_its_first_rules_else_the_cells():
    """rule_margin: the first matching rule's margin (either order), the cell's margin where
    that rule gives none or no rule matches."""
    from kinetime.cell.rules import rule_margin

    rules = (
        PairRule("tool", "press-1.*", 0.01, False, ""),
        PairRule("*", "press-1.*", None, True, ""),
        PairRule("wrist", "press-2.*", 0.2, False, ""),
    )
    assert rule_margin(pair_rule("press-1.upper_die", "tool", rules), 0.05) == 0.01
    assert rule_margin(pair_rule("elbow", "press-1.lower_die", rules), 0.05) == 0.05
    assert rule_margin(pair_rule("wrist", "press-2.upper_die", rules), 0.05) == 0.2
    assert rule_margin(pair_rule("wrist", "press-3.upper_die", rules), 0.05) == 0.05
