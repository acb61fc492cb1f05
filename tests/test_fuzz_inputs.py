"""Generated bad inputs of every cause of issue 26's input half: each is refused by the
resolution stage before any work, with the README's contract: exit 2, exactly one line on stderr
(printed before any progress line, so ``-v`` shows none), nothing written, every input's bytes
unchanged, never exit 3. Cases that crashed the process (a segfault) run in a subprocess with a
timeout."""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kinetime.cli import main

EXAMPLE = ROOT / "examples" / "feeder5"
URDF = (ROOT / "robots" / "feeder5.urdf").read_text()
FAST = settings(max_examples=6, deadline=None, suppress_health_check=list(HealthCheck))
#: The longest a refusal may take [s]: a read that blocks or a parse that runs away fails.
BOUNDED_S = 15.0
TRIANGLE = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0]]


def _case(folder: Path, urdf: str = URDF, cell: str | None = None, limits: str | None = None):
    """The feeder5 example in ``folder``, with the URDF, cell or limits text given."""
    for name in ("traj.csv", "cell.toml", "joint_limits.yaml"):
        shutil.copy(EXAMPLE / name, folder / name)
    (folder / "feeder5.urdf").write_text(urdf)
    if cell is not None:
        (folder / "cell.toml").write_text(cell)
    if limits is not None:
        (folder / "joint_limits.yaml").write_text(limits)


def _hashes(folder: Path) -> dict[str, str]:
    return {
        str(p): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def refused(folder: Path, argv: list[str], capsys) -> str:
    """Run ``kinetime retime`` on the case; assert the contract; its one stderr line."""
    before = _hashes(folder)
    names = set(os.listdir(folder))
    capsys.readouterr()
    start = time.perf_counter()
    code = main(["retime", *argv, "--out", str(folder / "out"), "--no-plots", "-v"])
    assert time.perf_counter() - start < BOUNDED_S
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("kinetime: error: "), err
    assert set(os.listdir(folder)) == names and _hashes(folder) == before
    return lines[0]


def robot_args(folder: Path, *extra: str) -> list[str]:
    return [str(folder / "feeder5.urdf"), str(folder / "traj.csv"), *extra]


def with_tool_mesh(uri: str, attributes: str = "") -> str:
    """The feeder5 URDF with its tool's collision a mesh ``uri``."""
    i = URDF.index('<link name="tool">')
    j = URDF.index("<collision>", i)
    k = URDF.index("</collision>", j) + len("</collision>")
    mesh = f'<collision><geometry><mesh filename="{uri}" {attributes}/></geometry></collision>'
    return URDF[:j] + mesh + URDF[k:]


def ascii_stl(vertices) -> str:
    rows = []
    for a, b, c in np.asarray(vertices, dtype=float).reshape(-1, 3, 3):
        corners = "".join("vertex " + " ".join(map(repr, map(float, v))) + "\n" for v in (a, b, c))
        rows.append(f"facet normal 0 0 1\nouter loop\n{corners}endloop\nendfacet\n")
    return "solid t\n" + "".join(rows) + "endsolid t\n"


BAD_NUMBER = st.sampled_from([float("nan"), float("inf"), -float("inf"), 1e300, -1e30, 2e6])


# -- 1, 2: the robot's and the dies' meshes, found before any work ------------------------------
@FAST
@given(
    kind=st.sampled_from(["missing", "folder", "fifo", "device", "empty", "junk", "extension"]),
    junk=st.binary(min_size=1, max_size=200),
)
def test_a_bad_robot_mesh_is_refused_before_any_work(capsys, kind, junk):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        uri = {"device": "/dev/zero", "extension": "m.xyz"}.get(kind, "m.stl")
        _case(folder, with_tool_mesh(uri))
        if kind == "folder":
            (folder / "m.stl").mkdir()
        elif kind == "fifo":
            os.mkfifo(folder / "m.stl")
        elif kind == "empty":
            (folder / "m.stl").write_bytes(b"")
        elif kind == "junk":
            (folder / "m.stl").write_bytes(b"\x00" + junk)
        elif kind == "extension":
            (folder / "m.xyz").write_text(ascii_stl(TRIANGLE))
        line = refused(folder, robot_args(folder), capsys)
        assert "feeder5.urdf" in line or "m.stl" in line


@FAST
@given(bad=BAD_NUMBER, where=st.integers(0, 8))
def test_a_mesh_with_a_non_finite_or_huge_vertex_is_refused(capsys, bad, where):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        vertices = np.array(TRIANGLE).ravel()
        vertices[where] = bad
        _case(folder, with_tool_mesh("m.stl"))
        (folder / "m.stl").write_text(ascii_stl(vertices))
        line = refused(folder, robot_args(folder), capsys)
        assert "m.stl" in line and ("finite" in line or "from its origin" in line)


@FAST
@given(scale=st.sampled_from(["0 0 0", "0", "1 0 1", "nan 1 1", "1e300 1 1", "1 1"]))
def test_a_mesh_scale_of_zero_or_out_of_range_is_refused(capsys, scale):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _case(folder, with_tool_mesh("m.stl", f'scale="{scale}"'))
        (folder / "m.stl").write_text(ascii_stl(TRIANGLE))
        assert "feeder5.urdf" in refused(folder, robot_args(folder), capsys)


@FAST
@given(points=st.lists(st.tuples(*[st.floats(-1, 1)] * 2), min_size=3, max_size=12))
def test_a_flat_mesh_gets_a_thin_hull_and_qhull_never_sees_it_flat(capfd, points):
    from kinetime.cell.geometry import make_body
    from kinetime.cell.mesh import load_mesh

    with tempfile.TemporaryDirectory() as tmp:
        flat = [(x, y, 0.25) for x, y in points]
        triangles = [c for i in range(1, len(flat) - 1) for c in (flat[0], flat[i], flat[i + 1])]
        path = Path(tmp) / "flat.stl"
        path.write_text(ascii_stl(triangles))
        try:
            mesh = load_mesh(path)
        except Exception as exc:  # no area: refused with one line, as the contract says
            assert type(exc).__name__ == "ConfigError" and "no area" in str(exc)
            return
        body = make_body("flat", "tool", "mesh", None, np.eye(4), mesh)
        assert body.hull is not None and np.all(np.isfinite(body.points))
        assert np.ptp(body.points[:, 2]) > 0  # thickened, not flat
    assert capfd.readouterr().err == ""  # qhull printed nothing


@FAST
@given(kind=st.sampled_from(["missing", "folder", "fifo", "nan", "huge"]))
def test_a_bad_die_mesh_is_refused_before_any_work(capsys, kind):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cell = (EXAMPLE / "cell.toml").read_text()
        die = '[stations.lower_die]\nmesh = "die.stl"\n'
        cell = re.sub(r"\[stations\.lower_die\]\nsize = \[[^]]*\]\ncenter = \[[^]]*\]\n", die, cell)
        _case(folder, cell=cell)
        if kind == "folder":
            (folder / "die.stl").mkdir()
        elif kind == "fifo":
            os.mkfifo(folder / "die.stl")
        elif kind in ("nan", "huge"):
            vertices = np.array(TRIANGLE).ravel()
            vertices[4] = float("nan") if kind == "nan" else 1e300
            (folder / "die.stl").write_text(ascii_stl(vertices))
        assert "die.stl" in refused(folder, robot_args(folder), capsys)


@FAST
@given(pattern=st.text(alphabet="abcxyz_/#", min_size=1, max_size=12))
def test_a_pairs_pattern_matching_no_body_is_refused_before_any_work(capsys, pattern):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cell = (EXAMPLE / "cell.toml").read_text().replace('a = "wrist"', f'a = "q{pattern}"')
        _case(folder, cell=cell)
        assert "matches no body" in refused(folder, robot_args(folder), capsys)


@FAST
@given(extra=st.integers(1, 4))
def test_more_districts_than_the_die_areas_leave_are_refused_before_any_work(capsys, extra):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cell = (EXAMPLE / "cell.toml").read_text()
        cell = cell.replace(
            "[[stations]]", "[[districts]]\nsigma = 2.0\n" * extra + "[[stations]]", 1
        )
        _case(folder, cell=cell)
        assert "[[districts]]" in refused(folder, robot_args(folder), capsys)


def test_a_neighbour_urdf_with_other_joints_is_refused_before_any_work(capsys):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cell = (EXAMPLE / "cell.toml").read_text()
        cell = cell.replace(
            'name = "feeder-upstream"', 'name = "feeder-upstream"\nurdf = "p7.urdf"'
        )
        _case(folder, cell=cell)
        shutil.copy(ROOT / "robots" / "press7.urdf", folder / "p7.urdf")
        assert "neighbour" in refused(folder, robot_args(folder), capsys)


LINE = ROOT / "examples" / "line" / "line.toml"


def line_case(folder: Path, urdf: str = URDF, edit=lambda text: text) -> Path:
    """The example line in ``folder``: its files copied there, the feeder's URDF ``urdf``."""
    text = LINE.read_text()
    for name in re.findall(r'(?:urdf|trajectory|limits) = "(\.\./[^"]+)"', text):
        copy = folder / name.replace("../", "").replace("/", "_")
        if not copy.exists():
            shutil.copy((LINE.parent / name).resolve(), copy)
        text = text.replace(f'"{name}"', f'"{copy.name}"')
    (folder / "robots_feeder5.urdf").write_text(urdf)
    (folder / "line.toml").write_text(edit(text))
    return folder / "line.toml"


def line_refused(folder: Path, path: Path, capsys) -> str:
    """Run ``kinetime line`` on the case; assert the contract; its one stderr line."""
    before, names = _hashes(folder), set(os.listdir(folder))
    capsys.readouterr()
    start = time.perf_counter()
    code = main(["line", str(path), "--out", str(folder / "out"), "--workers", "1", "-v"])
    assert time.perf_counter() - start < BOUNDED_S
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("kinetime: error: "), err
    assert set(os.listdir(folder)) == names and _hashes(folder) == before
    return lines[0]


@FAST
@given(kind=st.sampled_from(["missing", "fifo", "nan", "pattern", "robot-pattern"]))
def test_a_line_robots_bad_mesh_or_pattern_is_refused_before_any_work(capsys, kind):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        edit = {
            "pattern": lambda t: t.replace('a = "wrist"', 'a = "wristt"'),
            "robot-pattern": lambda t: t.replace('b = "*.lower_die"', 'b = "tender/nothing"', 1),
        }.get(kind, lambda t: t)
        path = line_case(folder, with_tool_mesh("m.stl"), edit)
        if kind == "fifo":
            os.mkfifo(folder / "m.stl")
        elif kind != "missing":
            vertices = np.array(TRIANGLE).ravel()
            vertices[1] = float("nan") if kind == "nan" else 0.0
            (folder / "m.stl").write_text(ascii_stl(vertices))
        line = line_refused(folder, path, capsys)
        assert ("matches no body" if "pattern" in kind else "m.stl") in line


# -- 3: files checked as regular files of bounded size; parsers' depth ----------------------------
@FAST
@given(which=st.sampled_from(["--cell", "--limits"]), kind=st.sampled_from(["fifo", "dev", "dir"]))
def test_a_cell_or_limits_file_that_is_not_a_regular_file_is_refused(capsys, which, kind):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _case(folder)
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
        _case(folder)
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
@given(kind=st.sampled_from(sorted(_size_bounds())), extra=st.integers(1, 2**30))
def test_a_file_past_its_size_bound_is_refused_unread(capsys, kind, extra):
    """A sparse file past the bound: refused by its size, before a byte is read."""
    name, bound = _size_bounds()[kind]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _case(folder, with_tool_mesh("m.stl"))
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
        _case(folder)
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
            _case(folder, cell="line_period = 5.6881\nx = " + "[" * depth + "]" * depth + "\n")
        elif kind == "yaml-list":
            _case(folder, limits="joint_limits: " + "[" * depth + "]" * depth + "\n")
        else:
            _case(folder, limits="joint_limits: " + "{a: " * depth + "1" + "}" * depth + "\n")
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
        _case(folder, limits="\n".join(lines) + "\n")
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
        _case(folder, cell=f"{key} = {value}\n" + cell)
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
        _case(folder, urdf)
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
        _case(folder, urdf)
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
        _case(folder, limits=text)
        assert "joint_limits.yaml" in refused(folder, robot_args(folder), capsys)


@FAST
@given(n=st.integers(-(10**6), 15).map(str) | st.just("-0"))
def test_max_samples_below_the_least_is_refused(capsys, n):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _case(folder)
        assert "--max-samples" in refused(folder, robot_args(folder, "--max-samples", n), capsys)


@FAST
@given(task=st.permutations(["x", "z", "pitch"]), twice=st.sampled_from(["x", "z", "pitch"]))
def test_a_cell_task_naming_a_channel_twice_is_refused(capsys, task, twice):
    names = ", ".join(f'"{c}"' for c in [*task, twice])
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cell = (EXAMPLE / "cell.toml").read_text()
        _case(folder, cell=cell.replace("tune = true", f"tune = true\ntask = [{names}]"))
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
        _case(folder, cell=cell)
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
        _case(folder, urdf)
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
        _case(folder, urdf)
        cell = Cell(tool="tool", redundant=("D4", "R6"), hold={"F1": held})
        trajectory = read_trajectory(folder / "traj.csv")
        found = resolve_robot_inputs(trajectory, cell, folder / "feeder5.urdf")
    assert found.roles.held["F1"] == held
    assert found.roles.held["F2"] == pytest.approx(multiplier * held + offset, abs=1e-15)


# -- 5: work bounded before it starts -------------------------------------------------------------
@FAST
@given(columns=st.integers(101, 3000))
def test_too_many_columns_are_refused(capsys, columns):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _case(folder)
        header = "t," + ",".join(f"c{i}" for i in range(columns))
        rows = [",".join([f"{k * 0.001:.3f}"] + ["0"] * columns) for k in range(20)]
        (folder / "traj.csv").write_text("\n".join([header, *rows]) + "\n")
        line = refused(folder, [str(folder / "traj.csv")], capsys)
        assert "columns" in line and "100" in line


@FAST
@given(boxes=st.integers(257, 600))
def test_too_many_collision_elements_are_refused(capsys, boxes):
    box = '<collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>'
    urdf = URDF.replace('<link name="tool">', '<link name="tool">' + box * boxes, 1)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _case(folder, urdf)
        assert "collision elements" in refused(folder, robot_args(folder), capsys)


@FAST
@given(held=st.integers(65, 400))
def test_too_many_moving_joints_off_the_chain_are_refused(capsys, held):
    """Joints off the tool's chain are held: the URDF's moving joints are bounded (64)."""
    joints = "".join(
        f'<link name="h{i}"/><joint name="hj{i}" type="revolute"><parent link="base_link"/>'
        f'<child link="h{i}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" '
        'velocity="1"/></joint>'
        for i in range(held)
    )
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _case(folder, URDF.replace("</robot>", joints + "</robot>"))
        line = refused(folder, robot_args(folder), capsys)
        assert f"has {held + 5} moving joints, more than the 64" in line


@FAST
@given(columns=st.integers(10**4, 10**5))
def test_a_header_of_a_hundred_thousand_columns_is_refused_in_bounded_time(capsys, columns):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _case(folder)
        header = "t," + ",".join(f"c{i}" for i in range(columns))
        (folder / "traj.csv").write_text(header + "\n" + ",".join(["0"] * (columns + 1)) + "\n")
        assert "traj.csv" in refused(folder, [str(folder / "traj.csv")], capsys)


def test_out_of_memory_past_a_lifted_bound_is_exit_2_naming_it(capsys, monkeypatch):
    """With --max-samples raised above the default the run may not fit the memory: exit 2
    naming the bound; at the default bound the same MemoryError is a bug (exit 3)."""
    import kinetime.run.pipeline

    def no_memory(*_args, **_kwargs):
        raise MemoryError

    monkeypatch.setattr(kinetime.run.pipeline, "prepare", no_memory)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _case(folder)
        argv = [str(folder / "traj.csv"), "--out", str(folder / "out"), "--no-plots"]
        assert main(["retime", *argv, "--max-samples", str(10**12)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--max-samples 1000000000000: out of memory" in err[0], err
        assert main(["retime", *argv]) == 3
        assert "internal error: MemoryError" in capsys.readouterr().err
        assert not (folder / "out").exists()


@FAST
@given(key=st.sampled_from(["neighbours", "stations", "pairs"]), count=st.integers(65, 2000))
def test_too_many_bodies_or_rules_are_refused(capsys, key, count):
    """Neighbours and stations are bodies checked at every sample, pairs rules over them."""
    table = {
        "neighbours": 'name = "n{i}"\nbase = [{i}.0, 9.0, 0.0]\n',
        "stations": 'name = "s{i}"\n[stations.lower_die]\nsize = [1, 1, 1]\ncenter = [0, 9, 0]\n',
        "pairs": 'a = "tool"\nb = "*.lower_die"\nmargin = 0.0\n',
    }[key]
    tables = "".join(f"[[{key}]]\n" + table.format(i=i) for i in range(count))
    cell = (EXAMPLE / "cell.toml").read_text()
    total = count + cell.count(f"[[{key}]]")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _case(folder, cell=cell + tables)
        line = refused(folder, robot_args(folder), capsys)
        assert f"{key} has {total} [[{key}]] tables, more than the 64" in line


def test_a_mesh_of_too_many_triangles_is_refused(capsys):
    from kinetime.cell.mesh import MAX_TRIANGLES

    n = MAX_TRIANGLES + 1
    rng = np.random.default_rng(0)
    tri = np.zeros((n, 12), dtype="<f4")
    tri[:, 3:] = rng.random((n, 9), dtype=np.float32)
    body = np.zeros(n, dtype=[("v", "<f4", 12), ("a", "<u2")])
    body["v"] = tri
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _case(folder, with_tool_mesh("m.stl"))
        (folder / "m.stl").write_bytes(b"\0" * 80 + struct.pack("<I", n) + body.tobytes())
        assert "triangles" in refused(folder, robot_args(folder), capsys)


# -- 8, 9: package names; paths printed as one line of plain text ---------------------------------
@FAST
@given(uri=st.sampled_from(["package://../secret.stl", "package://./secret.stl", "package:///x"]))
def test_a_package_name_escaping_its_folder_is_refused(capsys, uri):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "pkgs").mkdir()
        _case(folder, with_tool_mesh(uri))
        (folder / "secret.stl").write_text(ascii_stl(TRIANGLE))
        line = refused(folder, robot_args(folder, "--package-dir", str(folder / "pkgs")), capsys)
        assert "package" in line


@FAST
@given(name=st.text(alphabet=st.sampled_from("ab\n\r\x1b[2J\x07\t\x00"), min_size=1, max_size=12))
def test_a_path_with_control_characters_prints_one_plain_line(capsys, name):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _case(folder)
        line = refused(folder, [str(folder / ("t" + name.replace("\x00", "") + ".csv"))], capsys)
        assert line.isprintable()


# -- crashes of the C++ libraries, each in its own process ----------------------------------------
CLI = "import sys; from kinetime.cli import main; sys.exit(main(sys.argv[1:]))"


@pytest.mark.parametrize("kind", ["fixed-links", "nan-mesh"])
def test_what_crashed_pinocchio_or_fcl_is_refused_in_a_subprocess(tmp_path, kind):
    if kind == "fixed-links":
        chain = "".join(
            f'<link name="x{i}"/><joint name="xj{i}" type="fixed"><parent link="'
            f'{"tool" if i == 0 else f"x{i - 1}"}"/><child link="x{i}"/></joint>'
            for i in range(5000)
        )
        urdf = URDF.replace("</robot>", chain + "</robot>")
    else:
        urdf = with_tool_mesh("m.stl")
        (tmp_path / "m.stl").write_text(ascii_stl(np.array(TRIANGLE).ravel() * float("nan")))
    _case(tmp_path, urdf)
    before = _hashes(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-c", CLI, "retime", *robot_args(tmp_path), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists() and _hashes(tmp_path) == before
