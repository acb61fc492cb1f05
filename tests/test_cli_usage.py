"""The command's usage line, its inputs, and that each line of output is printed once."""

import pytest
from helpers import smooth_cycle

from kinetime.cli import main
from kinetime.method.trajectory import write_trajectory

CELL = """line_period = 5.6881
die_areas = [[531, 1846], [2306, 3552]]
tune = false
"""


def test_the_usage_line_takes_one_trajectory(capsys):
    assert main(["retime", "--help"]) == 0
    usage = capsys.readouterr().out.splitlines()[0]
    assert usage == "usage: kinetime retime [URDF] TRAJ.csv [options]"


def test_three_inputs_are_a_one_line_error_naming_them(tmp_path, capsys):
    code = main(["retime", "a.urdf", "b.csv", "c.csv", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert "3 inputs given (a.urdf, b.csv, c.csv), expected [URDF] TRAJ.csv" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("flag", ["-v", None])
def test_the_output_folder_is_announced_once(tmp_path, capsys, flag):
    traj = tmp_path / "traj.csv"
    write_trajectory(traj, smooth_cycle(channels=2))
    (tmp_path / "cell.toml").write_text(CELL)
    out = tmp_path / "out"
    argv = ["retime", str(traj), "--out", str(out), "--no-plots"] + ([flag] if flag else [])
    code = main(argv)
    captured = capsys.readouterr()
    assert code == (0 if "All standards hold: yes" in captured.out else 1)  # as reported
    both = captured.out + captured.err
    assert both.count(f"wrote {out}") == 1
    assert captured.out.rstrip().endswith(f"kinetime: wrote {out}")
