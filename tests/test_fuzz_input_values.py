"""Generated bad inputs of issue 26's causes 3 and 4: files that are not regular or past their
size bound, parsers out of stack or memory, huge values, and values the README refuses, each
refused before any work with the contract of :func:`fuzz_cases.refused`."""

from __future__ import annotations

import json
import os
import re
import tempfile
from pathlib import Path

import pytest
from fuzz_cases import (
    EXAMPLE,
    FAST,
    URDF,
    case,
    refused,
    robot_args,
    with_tool_mesh,
)
from hypothesis import given
from hypothesis import strategies as st


# -- 3: files checked as regular files of bounded size; parsers' depth ----------------------------
@FAST
@given(which=st.sampled_from(["--cell", "--limits"]), kind=st.sampled_from(["fifo", "dev", "dir"]))
def test_a_cell_or_limits_file_that_is_not_a_regular_file_is_refused(capsys, which, kind):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        case(folder)
        target = {"dev": "/dev/zero", "dir": str(folder / "d")}.get(kind, str(folder / "f"))
        if kind == "fifo":
            os.mkfifo(target)
        elif kind == "dir":
            os.mkdir(target)
        refused(folder, robot_args(folder, which, target), capsys)


@FAST
@given(which=st.sampled_from(["urdf", "traj"]), kind=st.sampled_from(["fifo", "dev", "dir"]))
def test_a_urdf_or_trajectory_that_is_not_a_regular_file_is_refused(capsys, which, kind):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        case(folder)
        target = {"dev": Path("/dev/zero"), "dir": folder / "d"}.get(kind, folder / "f")
        if kind == "fifo":
            os.mkfifo(target)
        elif kind == "dir":
            target.mkdir()
        argv = robot_args(folder)
        argv[0 if which == "urdf" else 1] = str(target)
        line = refused(folder, argv, capsys)
        assert ("is a folder" if kind == "dir" else "not a regular file") in line


def _size_bounds() -> dict[str, tuple[str, int]]:
    """Each input kind: the file it is in the case, and its size bound [bytes]."""
    from kinetime.cell.mesh import MAX_MESH_BYTES
    from kinetime.method.limits import MAX_LIMITS_BYTES
    from kinetime.method.trajectory import (
        MAX_CELL_BYTES,
        MAX_HEADER_BYTES,
        MAX_SAMPLES,
        MAX_VALUES_PER_SAMPLE,
    )
    from kinetime.reading import MAX_TEXT_BYTES

    csv = MAX_VALUES_PER_SAMPLE * MAX_SAMPLES * MAX_CELL_BYTES + MAX_HEADER_BYTES
    return {
        "traj": ("traj.csv", csv),
        "urdf": ("feeder5.urdf", MAX_TEXT_BYTES),
        "cell": ("cell.toml", MAX_TEXT_BYTES),
        "limits": ("joint_limits.yaml", MAX_LIMITS_BYTES),
        "mesh": ("m.stl", MAX_MESH_BYTES),
    }


@FAST
@given(kind=st.sampled_from(sorted(_size_bounds())), extra=st.integers(1, 2**20))
def test_a_file_past_its_size_bound_is_refused_unread(capsys, kind, extra):
    """A sparse file past the bound: refused by its size, before a byte is read."""
    name, bound = _size_bounds()[kind]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        case(folder, with_tool_mesh("m.stl"))
        with open(folder / name, "ab") as f:
            f.truncate(bound + extra)
        line = refused(folder, robot_args(folder), capsys)
        assert name in line and "accepted" in line


@pytest.mark.parametrize("parser", ["toml", "yaml", "xml"])
def test_a_parser_out_of_memory_is_exit_2_naming_the_file(capsys, monkeypatch, parser):
    """A file within its size bound that a parser cannot hold in memory (a MemoryError is
    raised by the parser itself here: a real one would take the machine's memory)."""
    import xml.etree.ElementTree as ET

    import tomllib
    import yaml

    def no_memory(*_args, **_kwargs):
        raise MemoryError

    target, name = {"toml": (tomllib, "loads"), "yaml": (yaml, "load"), "xml": (ET, "fromstring")}[
        parser
    ]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        case(folder)
        monkeypatch.setattr(target, name, no_memory)
        line = refused(folder, robot_args(folder), capsys)
        file = {"toml": "cell.toml", "yaml": "joint_limits.yaml", "xml": "feeder5.urdf"}[parser]
        assert file in line and "more memory" in line


@FAST
@given(depth=st.integers(2000, 60000), kind=st.sampled_from(["toml", "yaml-list", "yaml-map"]))
def test_a_file_nested_too_deep_is_refused(capsys, depth, kind):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        if kind == "toml":
            case(folder, cell="line_period = 5.6881\nx = " + "[" * depth + "]" * depth + "\n")
        elif kind == "yaml-list":
            case(folder, limits="joint_limits: " + "[" * depth + "]" * depth + "\n")
        else:
            case(folder, limits="joint_limits: " + "{a: " * depth + "1" + "}" * depth + "\n")
        assert "too deep" in refused(folder, robot_args(folder), capsys)


@FAST
@given(width=st.integers(5, 9), levels=st.integers(5, 9))
def test_a_yaml_alias_bomb_is_cut_in_the_message(capsys, width, levels):
    lines = ["a0: &a0 [" + ", ".join(["lol"] * width) + "]"]
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "]")
    lines.append(f"joint_limits:\n  R2:\n    max_jerk: *a{levels - 1}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        case(folder, limits="\n".join(lines) + "\n")
        assert len(refused(folder, robot_args(folder), capsys)) < 400


@FAST
@given(
    key=st.sampled_from(["tune", "max_die_move", "safety_margin", "redundant"]),
    size=st.integers(10**4, 10**6),
    char=st.sampled_from("x\n\x1b"),
)
def test_a_huge_bad_value_is_cut_in_the_message(capsys, key, size, char):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cell = (EXAMPLE / "cell.toml").read_text()
        cell = re.sub(rf"^{key} = .*$", "", cell, flags=re.M)
        value = json.dumps(char * size)  # a TOML basic string
        case(folder, cell=f"{key} = {value}\n" + cell)
        line = refused(folder, robot_args(folder), capsys)
        assert key in line and len(line) < 400 and line.isprintable()


# -- 4: values the README refuses -----------------------------------------------------------------
@FAST
@given(lower=st.floats(0.5, 100), gap=st.floats(0.01, 10))
def test_a_urdf_joint_with_lower_above_upper_is_refused(capsys, lower, gap):
    urdf = re.sub(
        r'(<joint name="R2".*?<limit )lower="[^"]*" upper="[^"]*"',
        lambda m: f'{m.group(1)}lower="{lower + gap!r}" upper="{lower!r}"',
        URDF,
        count=1,
        flags=re.S,
    )
    assert urdf != URDF
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        case(folder, urdf)
        assert "above upper" in refused(folder, robot_args(folder), capsys)


@FAST
@given(value=st.sampled_from([1e300, float("nan"), -1e7]), axis=st.integers(0, 2))
def test_a_joint_origin_out_of_range_is_refused(capsys, value, axis):
    xyz = ["0", "0", "0"]
    xyz[axis] = repr(value)
    urdf = re.sub(
        r'(<joint name="R2".*?<origin xyz=")[^"]*',
        lambda m: m.group(1) + " ".join(xyz),
        URDF,
        count=1,
        flags=re.S,
    )
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        case(folder, urdf)
        assert "origin" in refused(folder, robot_args(folder), capsys)


@FAST
@given(
    text=st.sampled_from(
        [
            "joint_limits:\n  R2: {max_jerk: true}\n",
            "joint_limits:\n  R2: {max_acceleration: false}\n",
            "joint_limits:\n  R2: {max_jerk: .nan}\n",
            "joint_limits:\n  R2: {max_jerk: 10}\n  R2: {max_jerk: 20}\n",
            "joint_limits:\n  R2: {max_jerk: 10, max_jerk: 20}\n",
        ]
    )
)
def test_a_limits_file_with_a_bool_a_nan_or_a_joint_twice_is_refused(capsys, text):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        case(folder, limits=text)
        assert "joint_limits.yaml" in refused(folder, robot_args(folder), capsys)


@FAST
@given(n=st.integers(-(10**6), 15).map(str) | st.just("-0"))
def test_max_samples_below_the_least_is_refused(capsys, n):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        case(folder)
        assert "--max-samples" in refused(folder, robot_args(folder, "--max-samples", n), capsys)


@FAST
@given(task=st.permutations(["x", "z", "pitch"]), twice=st.sampled_from(["x", "z", "pitch"]))
def test_a_cell_task_naming_a_channel_twice_is_refused(capsys, task, twice):
    names = ", ".join(f'"{c}"' for c in [*task, twice])
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cell = (EXAMPLE / "cell.toml").read_text()
        case(folder, cell=cell.replace("tune = true", f"tune = true\ntask = [{names}]"))
        assert "twice" in refused(folder, robot_args(folder), capsys)


REFUSED_CELL_LINES = {
    'limits = ""': "names no file",
    'limits = "  "': "names no file",
    'tool = "R6"': "not a link",
    'tool = "tool_mount"': "the joint 'tool_mount' for the tool, not a link",  # a fixed joint
    'tool = "no_such_link"': "no frame 'no_such_link'",
    'redundant = ["D4", "D4"]': "twice",
}


@FAST
@given(line=st.sampled_from(sorted(REFUSED_CELL_LINES)))
def test_an_empty_limits_name_a_joint_as_tool_or_a_name_twice_is_refused(capsys, line):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cell = (EXAMPLE / "cell.toml").read_text()
        cell = re.sub(r"^(limits|redundant) = .*$", "", cell, flags=re.M)
        cell = cell.replace("tune = true", f"tune = true\n{line}")
        if "limits" not in line:
            cell = cell.replace("tune = true", 'tune = true\nlimits = "joint_limits.yaml"')
        if "redundant" not in line:
            cell = cell.replace("tune = true", 'tune = true\nredundant = ["D4", "R6"]')
        case(folder, cell=cell)
        assert REFUSED_CELL_LINES[line] in refused(folder, robot_args(folder), capsys)


@FAST
@given(kind=st.sampled_from(["itself", "missing", "driven", "csv"]))
def test_mimic_joints_are_honoured_or_refused_with_a_line(capsys, kind):
    # R5 is solved by IK (its master R2 moves too), R6 is a column of the CSV
    joint, master = {"itself": ("R5", "R5"), "missing": ("R5", "Q9")}.get(kind, (None, "R2"))
    joint = joint or ("R5" if kind == "driven" else "R6")
    mimic = f'<mimic joint="{master}" multiplier="1" offset="0"/>'
    urdf = re.sub(rf'(<joint name="{joint}"[^>]*>)', lambda m: m.group(1) + mimic, URDF, count=1)
    assert urdf != URDF
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        case(folder, urdf)
        assert "<mimic>" in refused(folder, robot_args(folder), capsys)


FINGERS = (
    '<link name="f1"/><link name="f2"/>'
    '<joint name="F1" type="prismatic"><parent link="tool"/><child link="f1"/>'
    '<axis xyz="0 1 0"/><limit lower="0" upper="0.05" effort="1" velocity="1"/></joint>'
    '<joint name="F2" type="prismatic"><parent link="tool"/><child link="f2"/>'
    '<axis xyz="0 1 0"/><limit lower="-0.05" upper="0.05" effort="1" velocity="1"/>'
    '<mimic joint="F1" multiplier="{m!r}" offset="{o!r}"/></joint>'
)


@FAST
@given(held=st.floats(0, 0.05), multiplier=st.floats(-1, 1), offset=st.floats(-0.01, 0.01))
def test_a_mimic_of_a_held_joint_is_honoured(held, multiplier, offset):
    """A gripper's second finger mimics the first, off the tool's chain and held: it is held
    at multiplier x the first's value + offset."""
    from kinetime.cell.model import Cell
    from kinetime.method.trajectory import read_trajectory
    from kinetime.run.inputs import resolve_robot_inputs

    urdf = URDF.replace("</robot>", FINGERS.format(m=multiplier, o=offset) + "</robot>")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        case(folder, urdf)
        cell = Cell(tool="tool", redundant=("D4", "R6"), hold={"F1": held})
        trajectory = read_trajectory(folder / "traj.csv")
        found = resolve_robot_inputs(trajectory, cell, folder / "feeder5.urdf")
    assert found.roles.held["F1"] == held
    assert found.roles.held["F2"] == pytest.approx(multiplier * held + offset, abs=1e-15)
