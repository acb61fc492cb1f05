"""``kinetime view --original`` takes every cycle ``kinetime retime`` takes: a joint-space cycle
whose wrist crosses its singularity (the robot's own 6-D task loses rank there) retimes, and its
original plays beside the retimed one."""

import numpy as np
from helpers import example_robot_data, joint_cycle, write_case

from kinetime.cli import build_parser, main
from kinetime.robot.model import Robot
from kinetime.view.command import view_replay

CELL = """line_period = 3.36
die_areas = [[100, 400], [600, 900]]
"""


def wrist_singular_cycle(names):
    """A UR5 cycle whose wrist_2 (its axes 4 and 6 aligned at 0) sits at 0 for a fifth of it."""
    traj = joint_cycle(names, [0.3, -1.2, 1.4, -1.6, 0.0, 0.2], [0.5, 0.3, 0.3, 0.3, 0.0, 0.4])
    w = 2 * np.pi * np.arange(traj.n_samples) / traj.n_samples
    values = traj.values.copy()
    values[:, 4] = 0.3 * np.maximum(np.sin(w) + 0.3, 0.0) ** 4
    return type(traj)(traj.dt, traj.names, values)


def test_view_original_plays_a_cycle_that_retime_takes(tmp_path, capsys):
    urdf = example_robot_data("ur_description/urdf/ur5_robot.urdf")
    traj = wrist_singular_cycle(Robot(urdf).joint_names)
    at_zero = np.mean(traj.values[:, 4] == 0.0)
    assert 0.1 < at_zero < 0.5  # rank lost on part of the cycle, less than half
    path = write_case(tmp_path, traj, CELL)
    out = tmp_path / "out"
    assert main(["retime", str(urdf), str(path), "--out", str(out), "-q", "--no-plots"]) in (0, 1)
    page = tmp_path / "page.html"
    args = ["view", str(urdf), str(out / "retimed.csv"), "--original", str(path)]
    code = main([*args, "--cell", str(tmp_path / "cell.toml"), "--html", str(page)])
    assert code == 0, capsys.readouterr().err
    replay = view_replay(build_parser().parse_args([*args, "--cell", str(tmp_path / "cell.toml")]))
    ghost = [n.path for n in replay.nodes if n.path.startswith("kinetime/original/")]
    robot = Robot(urdf)
    assert {f"kinetime/original/{n}" for n in robot.visual_links()} <= set(ghost)
    # the ghost plays the original on its own clock: its last link where the CSV's joints put
    # it (their samples interpolated linearly here: within 0.1 mm of the spline the page plays)
    link = robot.visual_links()[-1]
    i = [n.path for n in replay.nodes].index(f"kinetime/original/{link}")
    t = replay.times % traj.period
    columns = [traj.values[:, k] for k in range(traj.values.shape[1])]
    q = np.stack([np.interp(t, traj.times, c, period=traj.period) for c in columns], axis=1)
    expected = robot.link_placements(q, [link])[0][:, :3, 3]
    assert np.allclose(replay.transforms[:, i, :3, 3], expected, atol=1e-4)
    assert np.ptp(expected, axis=0).max() > 0.1  # the link travels: a still ghost would fail
