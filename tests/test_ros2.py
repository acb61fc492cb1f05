"""ROS 2 out and in (issue 29): the bag read back by rosbags' AnyReader and by the mcap ROS 2
decoder (what Foxglove reads), the FollowJointTrajectory goal, the controller file, a retime
from a bag against the same cycle's CSV, and the bag inputs refused."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml
from helpers import ROOT, one_line_exit_2, smooth_cycle, write_case
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from kinetime.cli import build_parser, main
from kinetime.errors import TrajectoryError
from kinetime.files import OutputFolder
from kinetime.method.trajectory import Trajectory, read_trajectory
from kinetime.ros.bag_reader import read_bag
from kinetime.run.job import job_from_args
from kinetime.run.outputs import write_outputs

PRESS7 = ROOT / "examples" / "press7"
URDF = ROOT / "robots" / "press7.urdf"
STORE = get_typestore(Stores.ROS2_HUMBLE)
#: press7's output step: P_S = 8.4 s over 4800 rows, 1.75 ms, a whole number of ns.
STEP_NS = 1_750_000


def run_job(argv: list[str]):
    """A retime through the command line's job, keeping its RetimeResult (the spline)."""
    job = job_from_args(build_parser().parse_args(argv))
    with OutputFolder(job.out_dir) as folder:
        result = job.run()
        write_outputs(result, folder, lambda _m: None, plots=False, exports=job.exports)
    return job, result


@pytest.fixture(scope="module")
def press7(tmp_path_factory):
    out = tmp_path_factory.mktemp("press7") / "out"
    argv = ["retime", str(URDF), str(PRESS7 / "traj.csv"), "--out", str(out), "--no-plots"]
    job, result = run_job([*argv, "-q", "--ros2", "--controller", "kuka-rsi-12ms"])
    csv = read_trajectory(out / "retimed.csv")
    return out, result, csv.select(result.joints.names), job


def bag_messages(path):
    """topic -> [(log time [ns], message)] read with rosbags' AnyReader."""
    found: dict = {}
    with AnyReader([path], default_typestore=STORE) as reader:
        for con, stamp, raw in reader.messages():
            found.setdefault(con.topic, []).append((stamp, reader.deserialize(raw, con.msgtype)))
    return found


def test_the_bag_reads_back_with_anyreader_as_retimed_csv(press7):
    out, result, joints, _ = press7
    found = bag_messages(out / "ros2")
    ((_, traj),) = found["/joint_trajectory"]
    states = found["/joint_states"]
    n = joints.n_samples
    assert n == 4800 and len(states) == n and len(traj.points) == n + 1
    assert tuple(traj.joint_names) == result.robot.joint_names == joints.names
    positions = np.array([p.positions for p in traj.points])
    assert np.array_equal(positions[:n], joints.values)  # the very floats of retimed.csv
    assert np.array_equal([m.position for _, m in states], joints.values)
    # the last point is P_S, the next cycle's start
    ns = [p.time_from_start.sec * 10**9 + p.time_from_start.nanosec for p in traj.points]
    assert ns == [k * STEP_NS for k in range(n + 1)] and ns[-1] == 8_400_000_000
    assert np.allclose(positions[-1], positions[0], atol=1e-12)
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m in states]
    assert stamps == [t for t, _ in states] == ns[:n]
    grid = np.arange(n + 1) * (8.4 / n)
    vel, acc = result.joints.after.derivatives(grid, (1, 2))
    assert np.max(np.abs(np.array([p.velocities for p in traj.points]) - vel)) < 1e-9
    assert np.max(np.abs(np.array([p.accelerations for p in traj.points]) - acc)) < 1e-9
    assert np.max(np.abs(np.array([m.velocity for _, m in states]) - vel[:n])) < 1e-9
    # cross-check: the velocities are the slope of retimed.csv's positions (central differences)
    central = (np.roll(joints.values, -1, 0) - np.roll(joints.values, 1, 0)) / (2 * 8.4 / n)
    assert np.max(np.abs(central - vel[:n])) < 1e-3 * np.max(np.abs(vel))


def test_the_bag_reads_back_with_the_mcap_ros2_decoder(press7):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out, _, joints, _ = press7
    with open(out / "ros2" / "ros2.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        seen: dict = {}
        for schema, channel, _, msg in reader.iter_decoded_messages():
            assert (schema.encoding, channel.message_encoding) == ("ros2msg", "cdr")
            seen.setdefault((channel.topic, schema.name), []).append(msg)
    assert {k: len(v) for k, v in seen.items()} == {
        ("/joint_trajectory", "trajectory_msgs/msg/JointTrajectory"): 1,
        ("/joint_states", "sensor_msgs/msg/JointState"): 4800,
    }
    traj = seen["/joint_trajectory", "trajectory_msgs/msg/JointTrajectory"][0]
    assert np.array_equal([list(p.positions) for p in traj.points[:-1]], joints.values)
    states = seen["/joint_states", "sensor_msgs/msg/JointState"]
    assert np.array_equal([list(m.position) for m in states], joints.values)


def test_the_metadata_has_what_ros2_bag_info_needs(press7, tmp_path):
    meta = yaml.safe_load((press7[0] / "ros2" / "metadata.yaml").read_text())
    info = meta["rosbag2_bagfile_information"]
    assert info["version"] == 8 and info["storage_identifier"] == "mcap"
    assert info["message_count"] == 4801 and info["relative_file_paths"] == ["ros2.mcap"]
    assert info["duration"]["nanoseconds"] == 4799 * STEP_NS
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert topics["/joint_trajectory"]["topic_metadata"]["type"] == (
        "trajectory_msgs/msg/JointTrajectory"
    )
    assert topics["/joint_states"]["topic_metadata"]["type"] == "sensor_msgs/msg/JointState"
    assert [topics[n]["message_count"] for n in ("/joint_trajectory", "/joint_states")] == [1, 4800]
    assert {t["topic_metadata"]["serialization_format"] for t in topics.values()} == {"cdr"}
    for t in topics.values():  # a YAML string, as Humble reads it (version 9's list it cannot)
        qos = t["topic_metadata"]["offered_qos_profiles"]
        assert isinstance(qos, str)
        (profile,) = yaml.safe_load(qos)
        assert (profile["reliability"], profile["durability"], profile["depth"]) == (1, 2, 10)


def test_sqlite3_storage_and_a_named_topic(tmp_path):
    path = write_case(tmp_path, smooth_cycle(n=400, period=2.0, channels=2), SMALL_CELL)
    out = tmp_path / "out"
    argv = ["retime", str(path), "--out", str(out), "-q", "--no-plots", "--ros2"]
    job, result = run_job([*argv, "--ros2-storage", "sqlite3", "--ros2-topic", "/arm/goal"])
    # 521 points of 2 joints fit one shell argument: no note
    assert job.notes == () and (out / "retimed.trajectory.yaml").stat().st_size < 131072
    info = yaml.safe_load((out / "ros2" / "metadata.yaml").read_text())
    info = info["rosbag2_bagfile_information"]
    assert info["storage_identifier"] == "sqlite3" and info["version"] == 8
    assert info["relative_file_paths"] == ["ros2.db3"] and (out / "ros2" / "ros2.db3").is_file()
    found = bag_messages(out / "ros2")
    csv = read_trajectory(out / "retimed.csv")
    ((_, traj),) = found["/arm/goal"]
    assert tuple(traj.joint_names) == ("c0", "c1")  # robot-free: every column a joint
    assert np.array_equal([p.positions for p in traj.points[:-1]], csv.values)


SMALL_CELL = "line_period = 2.6\ndie_areas = [[40, 120], [220, 300]]\ntune = false\n"


def test_the_goal_yaml_is_the_trajectory_send_goal_takes(press7):
    out, result, joints, job = press7
    goal = yaml.safe_load((out / "retimed.trajectory.yaml").read_text())
    # 2.5 MB: more than one shell argument takes, which the run says before it starts
    assert (out / "retimed.trajectory.yaml").stat().st_size > 131072
    assert [n for n in job.notes if "more than the 128 KiB one shell argument" in n]
    traj = goal["trajectory"]
    assert traj["joint_names"] == list(joints.names)
    assert traj["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    points = traj["points"]
    assert len(points) == 4801
    assert np.array_equal([p["positions"] for p in points[:-1]], joints.values)
    assert points[-1]["time_from_start"] == {"sec": 8, "nanosec": 400_000_000}
    assert points[7]["time_from_start"] == {"sec": 0, "nanosec": 7 * STEP_NS}
    acc = result.joints.after(np.arange(4801) * 8.4 / 4800, 2)
    assert np.max(np.abs(np.array([p["accelerations"] for p in points]) - acc)) < 1e-9


def test_the_kuka_file_has_round_ps_over_rate_rows_in_degrees(press7):
    out, result, joints, _ = press7
    rows = np.loadtxt(out / "controller" / "kuka-rsi-12ms.csv", delimiter=",", skiprows=1)
    side = json.loads((out / "controller" / "kuka-rsi-12ms.json").read_text())
    assert rows.shape == (700, 8) and side["rows"] == 700  # round(8.4 / 0.012)
    assert side["whole"] is True and side["drift_per_stroke"] == 0.0
    assert set(side["units"].values()) == {"deg"}
    assert np.allclose(rows[:, 0], np.arange(700) * 0.012, atol=1e-12)
    # row 7 is at 0.084 s = retimed.csv's row 48 (48 x 1.75 ms): the same pose in degrees
    assert np.max(np.abs(rows[7, 1:] - np.degrees(joints.values[48]))) < 1e-8
    assert np.max(np.abs(rows[0, 1:] - np.degrees(joints.values[0]))) < 1e-8


def test_a_rate_that_does_not_divide_ps_states_the_drift_and_loops_without_a_seam(tmp_path):
    out = tmp_path / "out"
    argv = ["retime", str(URDF), str(PRESS7 / "traj.csv"), "--out", str(out), "--no-plots"]
    job, result = run_job([*argv, "-q", "--rate", "0.011", "--no-tune"])
    assert len(job.notes) == 1 and "drift +4 ms a stroke" in job.notes[0]
    assert "nearest period that is whole is 8.404 s (--line-period 8.404)" in job.notes[0]
    side = json.loads((out / "controller" / "rate-0.011.json").read_text())
    assert side["rows"] == 764  # round(8.4 / 0.011) = round(763.6)
    assert side["replay_period"] == pytest.approx(8.404, abs=1e-12)
    assert side["drift_per_stroke"] == pytest.approx(0.004, abs=1e-12)
    assert side["nearest_whole_period"] == pytest.approx(8.404, abs=1e-12) and not side["whole"]
    assert set(side["units"].values()) == {"rad"}
    rows = np.loadtxt(out / "controller" / "rate-0.011.csv", delimiter=",", skiprows=1)[:, 1:]
    # replayed in a loop, the third differences across the wrap are no larger than inside
    # the file; a file sampled at k T instead (its last row 7 ms, not 11, before the next
    # cycle) has a seam there
    naive = result.joints.after(np.arange(764) * 0.011)
    for found, smooth in ((rows, True), (naive, False)):
        inside = np.abs(np.diff(found, 3, axis=0)).max()
        wrap = np.abs(np.diff(np.vstack([found[-3:], found[:3]]), 3, axis=0)).max()
        assert (wrap <= inside) if smooth else (wrap > 10 * inside)


def test_the_drift_is_a_warning_on_stderr(tmp_path, capsys):
    path = write_case(tmp_path, smooth_cycle(n=400, period=2.0, channels=2), SMALL_CELL)
    argv = ["retime", str(path), "--out", str(tmp_path / "o"), "-q", "--no-plots"]
    assert main([*argv, "--rate", "0.007"]) in (0, 1)
    err = capsys.readouterr().err  # 2.6 / 0.007 = 371.4: 371 rows, 2.597 s, -3 ms a stroke
    assert "kinetime: warning: controller rate-0.007: P_S = 2.6 s" in err
    assert "371 rows replay in 2.597 s and drift -3 ms a stroke" in err


def write_states_bag(folder, names, times_ns, values, topic="/joint_states"):
    """A JointState bag written with rosbags directly (not kinetime's writer)."""
    types = STORE.types
    state, header, stamp = (
        types["sensor_msgs/msg/JointState"],
        types["std_msgs/msg/Header"],
        types["builtin_interfaces/msg/Time"],
    )
    with Writer(folder, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        con = w.add_connection(topic, "sensor_msgs/msg/JointState", typestore=STORE)
        for t, q in zip(times_ns, values, strict=True):
            h = header(stamp=stamp(sec=int(t) // 10**9, nanosec=int(t) % 10**9), frame_id="")
            msg = state(h, list(names), np.ascontiguousarray(q), np.zeros(0), np.zeros(0))
            w.write(con, int(t), STORE.serialize_cdr(msg, "sensor_msgs/msg/JointState"))
    return folder


def test_a_retime_from_a_bag_equals_the_retime_from_its_csv(tmp_path):
    cycle = read_trajectory(PRESS7 / "traj.csv")
    ns = np.arange(cycle.n_samples) * STEP_NS  # press7's t_M = 1.75 ms
    bag = write_states_bag(tmp_path / "bag", cycle.names, ns, cycle.values)
    common = ["--cell", str(PRESS7 / "cell.toml"), "-q", "--no-plots"]
    runs = {}
    for name, given in (("csv", PRESS7 / "traj.csv"), ("bag", bag), ("mcap", bag / "bag.mcap")):
        out = tmp_path / f"out-{name}"
        assert main(["retime", str(URDF), str(given), "--out", str(out), *common]) == 0
        runs[name] = (out / "retimed.csv").read_bytes()
    # the stamps k x 1.75 ms read back to the CSV's grid and values: the same file, byte for byte
    assert runs["bag"] == runs["csv"] and runs["mcap"] == runs["csv"]


def test_the_output_bag_reads_back_as_the_retimed_cycle(press7):
    out, _, joints, _ = press7
    for topic in ("/joint_states", "/joint_trajectory"):
        back = read_bag(out / "ros2", topic)
        assert back.names == joints.names and back.n_samples == 4800
        assert np.array_equal(back.values, joints.values)
        assert back.dt == pytest.approx(0.00175, rel=1e-12)


def smooth_at(s: np.ndarray) -> np.ndarray:
    """helpers.smooth_cycle's formula (period 3 s, 2 channels) at any times ``s`` [s]."""
    w = 2 * np.pi / 3.0
    return np.column_stack(
        [
            0.8 * np.sin(w * s + 0.3 * c) + 0.25 * np.sin(2 * w * s + 1.0 + c)
            + 0.05 * np.cos(3 * w * s + 0.5 * c)
            for c in range(2)
        ]
    )  # fmt: skip


def test_irregular_stamps_are_resampled_onto_one_uniform_cycle(tmp_path):
    rng = np.random.default_rng(3)
    t = np.arange(600) * 0.005 + rng.uniform(-0.3, 0.3, 600) * 0.005  # +-30% of a step
    t[0] = 0.0
    closed = np.append(t, 3.0)  # the next cycle's first sample closes it: P exactly 3 s
    bag = write_states_bag(tmp_path / "c", ("a", "b"), np.rint(closed * 1e9), smooth_at(closed))
    back = read_bag(bag)
    assert back.n_samples == 600 and back.dt == pytest.approx(0.005, rel=1e-12)
    assert np.max(np.abs(back.values - smooth_at(back.times))) < 1e-6
    # without it, the period is the fitted grid's 600 steps, as good as the jitter allows
    # (here 2.99984 s: 0.16 ms short, so the samples near the wrap are ~3e-4 off)
    bag = write_states_bag(tmp_path / "o", ("a", "b"), np.rint(t * 1e9), smooth_at(t))
    back = read_bag(bag)
    assert back.n_samples == 600 and back.period == pytest.approx(3.0, rel=1e-4)
    assert np.max(np.abs(back.values - smooth_at(back.times))) < 1e-3


def test_a_joint_that_turns_once_a_cycle_is_one_whole_cycle(tmp_path):
    t = np.arange(500) * 0.004  # P = 2 s
    w = 2 * np.pi / 2.0
    values = np.column_stack([w * t + 0.3 * np.sin(w * t), 0.5 * np.sin(w * t)])
    back = read_bag(write_states_bag(tmp_path / "b", ("turn", "arm"), t * 1e9, values))
    assert back.n_samples == 500 and np.array_equal(back.values, values)
    # the same stream half a turn short of the end is not a cycle
    err = pytest.raises(TrajectoryError, read_bag, write_states_bag(
        tmp_path / "h", ("turn", "arm"), t[:250] * 1e9, values[:250]
    ))  # fmt: skip
    assert "is not one whole cycle" in str(err.value)


def bag_error(argv, capsys) -> str:
    return one_line_exit_2(argv, capsys)


def test_bad_bags_are_refused_in_one_line_before_any_work(press7, tmp_path, capsys):
    cycle = read_trajectory(PRESS7 / "traj.csv")
    ns = np.arange(cycle.n_samples) * STEP_NS
    cell = ["--cell", str(PRESS7 / "cell.toml"), "--out", str(tmp_path / "o"), "-q"]
    run = lambda bag, *more: ["retime", str(URDF), str(bag), *cell, *more]  # noqa: E731
    both = press7[0] / "ros2"
    assert "several candidates" in bag_error(run(both), capsys)
    assert "--topic NAME" in bag_error(run(both), capsys)
    assert "has no topic '/nope'" in bag_error(run(both, "--topic", "/nope"), capsys)
    part = write_states_bag(tmp_path / "part", cycle.names, ns[:20], cycle.values[:20], "/o")
    assert "not one whole cycle" in bag_error(run(part, "--topic", "/o"), capsys)
    with Writer(tmp_path / "strings", version=8, storage_plugin=StoragePlugin.MCAP) as w:
        w.add_connection("/s", "std_msgs/msg/String", typestore=STORE)
    err = bag_error(run(tmp_path / "strings"), capsys)
    assert "holds no JointState or JointTrajectory topic (/s (std_msgs/msg/String))" in err
    assert "carries std_msgs/msg/String" in bag_error(
        run(tmp_path / "strings", "--topic", "/s"), capsys
    )
    half = write_states_bag(tmp_path / "half", cycle.names, ns[:2000], cycle.values[:2000])
    assert "is not one whole cycle" in bag_error(run(half), capsys)
    two = np.vstack([cycle.values, cycle.values])
    twice = write_states_bag(tmp_path / "twice", cycle.names, np.arange(8000) * STEP_NS, two)
    assert "holds more than one cycle" in bag_error(run(twice), capsys)
    (tmp_path / "plain").mkdir()
    assert "a folder without metadata.yaml" in bag_error(run(tmp_path / "plain"), capsys)
    assert "no such bag" in bag_error(run(tmp_path / "gone.mcap"), capsys)
    assert not (tmp_path / "o").exists()


def test_bad_export_options_are_refused_before_any_work(tmp_path, capsys):
    path = write_case(tmp_path, smooth_cycle(n=400, period=2.0, channels=2), SMALL_CELL)
    (tmp_path / "t").mkdir()
    plain = smooth_cycle(n=400, period=2.0, channels=2)
    task = write_case(tmp_path / "t", Trajectory(plain.dt, ("x", "z"), plain.values), SMALL_CELL)
    base = ["retime", str(path), "--out", str(tmp_path / "o"), "-q"]
    assert "--ros2-storage: writes the bag: give --ros2" in bag_error(
        [*base, "--ros2-storage", "sqlite3"], capsys
    )
    assert "not a ROS 2 topic name" in bag_error([*base, "--ros2", "--ros2-topic", "a b"], capsys)
    assert "not a controller preset" in bag_error([*base, "--controller", "fanuc"], capsys)
    assert "not both" in bag_error(
        [*base, "--rate", "0.004", "--controller", "kuka-rsi-4ms"], capsys
    )
    assert "fewer than 16" in bag_error([*base, "--rate", "0.5"], capsys)
    assert "'c7' is not a joint" in bag_error(
        [*base, "--rate", "0.004", "--controller-joints", "c1,c7"], capsys
    )
    assert "drop --topic" in bag_error([*base, "--topic", "/joint_states"], capsys)
    err = bag_error(["retime", str(task), "--out", str(tmp_path / "o"), "-q", "--ros2"], capsys)
    assert "all task channels" in err and "give the robot's URDF" in err
    assert not (tmp_path / "o").exists()


def test_controller_joints_reorder_the_file(tmp_path):
    path = write_case(tmp_path, smooth_cycle(n=400, period=2.0, channels=2), SMALL_CELL)
    out = tmp_path / "out"
    argv = ["retime", str(path), "--out", str(out), "-q", "--no-plots", "--rate", "0.01"]
    _, result = run_job([*argv, "--controller-joints", "c1,c0"])
    text = (out / "controller" / "rate-0.01.csv").read_text().splitlines()
    assert text[0] == "t,c1,c0" and len(text) == 1 + 260  # round(2.6 / 0.01)
    rows = np.loadtxt(text[1:], delimiter=",")
    expect = result.channels.after(np.arange(260) * 0.01)[:, ::-1]
    assert np.max(np.abs(rows[:, 1:] - expect)) < 1e-12


def test_retime_without_ros2_does_not_import_rosbags(tmp_path):
    import subprocess
    import sys

    path = write_case(tmp_path, smooth_cycle(n=400, period=2.0, channels=2), SMALL_CELL)
    code = (
        "import sys; from kinetime.cli import main; "
        f"main(['retime', {str(path)!r}, '--out', {str(tmp_path / 'o')!r}, '-q', '--no-plots']); "
        "print('rosbags' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert done.stdout.strip() == "False", done.stderr
