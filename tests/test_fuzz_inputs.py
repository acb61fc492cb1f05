"""Generated bad inputs of issue 26's causes 1, 2, 5, 8 and 9: meshes, bodies, columns, package
names and paths, each refused by the resolution stage before any work with the contract of
:func:`fuzz_cases.refused`. Cases that crashed the process (a segfault) run in a subprocess with a
timeout. Causes 3 and 4 (files, parsers, values): tests/test_fuzz_input_values.py."""

from __future__ import annotations

import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from fuzz_cases import (
    BAD_NUMBER,
    EXAMPLE,
    FAST,
    TRIANGLE,
    URDF,
    ascii_stl,
    case,
    hashes,
    line_case,
    line_refused,
    refused,
    robot_args,
    with_tool_mesh,
)
from helpers import ROOT
from hypothesis import given
from hypothesis import strategies as st

from kinetime.cli import main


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
        case(folder, with_tool_mesh(uri))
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
        case(folder, with_tool_mesh("m.stl"))
        (folder / "m.stl").write_text(ascii_stl(vertices))
        line = refused(folder, robot_args(folder), capsys)
        assert "m.stl" in line and ("finite" in line or "from its origin" in line)


@FAST
@given(scale=st.sampled_from(["0 0 0", "0", "1 0 1", "nan 1 1", "1e300 1 1", "1 1"]))
def test_a_mesh_scale_of_zero_or_out_of_range_is_refused(capsys, scale):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        case(folder, with_tool_mesh("m.stl", f'scale="{scale}"'))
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
        case(folder, cell=cell)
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
        case(folder, cell=cell)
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
        case(folder, cell=cell)
        assert "[[districts]]" in refused(folder, robot_args(folder), capsys)


def test_a_neighbour_urdf_with_other_joints_is_refused_before_any_work(capsys):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        cell = (EXAMPLE / "cell.toml").read_text()
        cell = cell.replace(
            'name = "feeder-upstream"', 'name = "feeder-upstream"\nurdf = "p7.urdf"'
        )
        case(folder, cell=cell)
        shutil.copy(ROOT / "robots" / "press7.urdf", folder / "p7.urdf")
        assert "neighbour" in refused(folder, robot_args(folder), capsys)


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


# -- 5: work bounded before it starts -------------------------------------------------------------
@FAST
@given(columns=st.integers(101, 3000))
def test_too_many_columns_are_refused(capsys, columns):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        case(folder)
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
        case(folder, urdf)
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
        case(folder, URDF.replace("</robot>", joints + "</robot>"))
        line = refused(folder, robot_args(folder), capsys)
        assert f"has {held + 5} moving joints, more than the 64" in line


@FAST
@given(columns=st.integers(10**4, 10**5))
def test_a_header_of_a_hundred_thousand_columns_is_refused_in_bounded_time(capsys, columns):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        case(folder)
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
        case(folder)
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
        case(folder, cell=cell + tables)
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
        case(folder, with_tool_mesh("m.stl"))
        (folder / "m.stl").write_bytes(b"\0" * 80 + struct.pack("<I", n) + body.tobytes())
        assert "triangles" in refused(folder, robot_args(folder), capsys)


# -- 8, 9: package names; paths printed as one line of plain text ---------------------------------
@FAST
@given(uri=st.sampled_from(["package://../secret.stl", "package://./secret.stl", "package:///x"]))
def test_a_package_name_escaping_its_folder_is_refused(capsys, uri):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "pkgs").mkdir()
        case(folder, with_tool_mesh(uri))
        (folder / "secret.stl").write_text(ascii_stl(TRIANGLE))
        line = refused(folder, robot_args(folder, "--package-dir", str(folder / "pkgs")), capsys)
        assert "package" in line


@FAST
@given(name=st.text(alphabet=st.sampled_from("ab\n\r\x1b[2J\x07\t\x00"), min_size=1, max_size=12))
def test_a_path_with_control_characters_prints_one_plain_line(capsys, name):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        case(folder)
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
    case(tmp_path, urdf)
    before = hashes(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-c", CLI, "retime", *robot_args(tmp_path), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists() and hashes(tmp_path) == before
