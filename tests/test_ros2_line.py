"""``kinetime line --ros2``: every robot's bag and goal on the line's clock (issue 29)."""

from __future__ import annotations

import json

import numpy as np
import yaml
from helpers import ROOT
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from kinetime.cli import main
from kinetime.method.trajectory import read_trajectory

LINE = ROOT / "examples" / "line" / "line.toml"
STORE = get_typestore(Stores.ROS2_HUMBLE)
#: The line file's robots and offsets [ns]: the tender's cycle starts at line time 2.2426 s.
OFFSETS = {"feeder": 0, "tender": 2_242_600_000}


def test_each_robots_bag_runs_on_the_line_clock(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["line", str(LINE), "--out", str(out), "-q", "--no-plots", "--workers", "1"]
    assert main([*argv, "--ros2", "--rate", "0.007"]) in (0, 1)
    err = capsys.readouterr().err  # 9.0 / 0.007 = 1285.7: 1286 rows, 9.002 s
    assert "controller rate-0.007: P_S = 9 s" in err and "(--period 9.002)" in err
    for name, start in OFFSETS.items():
        csv = read_trajectory(out / name / "retimed.csv")
        n, step = csv.n_samples, round(csv.dt * 1e9)
        with AnyReader([out / name / "ros2"], default_typestore=STORE) as reader:
            found = {}
            for con, t, raw in reader.messages():
                found.setdefault(con.topic, []).append((t, reader.deserialize(raw, con.msgtype)))
        ((t_traj, traj),) = found["/joint_trajectory"]
        assert t_traj == start
        assert traj.header.stamp.sec * 10**9 + traj.header.stamp.nanosec == start
        times = [t for t, _ in found["/joint_states"]]
        assert len(times) == n and times[0] == start
        # each stamp rounded from its own k P_S / n: no drift over the cycle
        assert np.array_equal(times, start + np.rint(np.arange(n) * 9e9 / n).astype(int))
        assert np.diff(times).min() >= step - 1 and np.diff(times).max() <= step + 1
        joints = csv.select(tuple(traj.joint_names))
        assert np.array_equal([m.position for _, m in found["/joint_states"]], joints.values)
        goal = yaml.safe_load((out / name / "retimed.trajectory.yaml").read_text())
        # the goal starts on receipt (stamp 0): sending it at the offset is the cell's part
        assert goal["trajectory"]["header"]["stamp"] == {"sec": 0, "nanosec": 0}
        side = json.loads((out / name / "controller" / "rate-0.007.json").read_text())
        assert side["rows"] == 1286 and side["line_period"] == 9.0
