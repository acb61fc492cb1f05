"""What kinetime writes can never touch an input (issue 26, items 6, 7, 10, 11, 12): output
paths refused up front with one line (exit 2, nothing written, every input's bytes unchanged),
no file written through a planted link, stale stages removed only when they are ours, the
viewer's host checked and its websocket closed to other sites' names, a line's pool workers
ending with it."""

from __future__ import annotations

import asyncio
import hashlib
import json
import os
import signal
import string
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import PAPER_CELL, ROOT
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kinetime.cli import main
from kinetime.errors import ConfigError
from kinetime.files import OutputFolder, check_not_an_input, shown
from kinetime.stage_files import STAGE_MARKER
from kinetime.view.server import allowed_name

URDF = ROOT / "robots" / "feeder5.urdf"
TRAJ = ROOT / "examples" / "feeder5" / "traj.csv"
#: Path names with newlines, terminal escapes, quotes, spaces, non-ASCII letters.
NAMES = st.text(
    alphabet=st.sampled_from([*string.ascii_letters, "\n", "\x1b", "\x07", "\t", " ", '"', "é"]),
    min_size=1,
    max_size=40,
).filter(lambda s: s not in (".", ".."))
#: The paper's parameters, as tests/test_outputs.py runs them (ignore = 200 moves 15.7 mm).
CELL = PAPER_CELL.replace("tune = false\n", "tune = false\nmax_die_move = [0.02, 0.02]\n")
BOUNDED = settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck))


def digest(*paths: Path) -> dict[Path, str]:
    """Every file's bytes (hashed) under ``paths``."""
    files = {}
    for p in paths:
        for f in [p] if p.is_file() else sorted(p.rglob("*")):
            if f.is_file() and not f.is_symlink():
                files[f] = hashlib.sha256(f.read_bytes()).hexdigest()
    return files


def tree(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


def refused(capsys, argv: list[str], *needles: str) -> str:
    """Run the CLI: exit 2 and exactly one stderr line holding every needle."""
    code = main(argv)
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert code == 2 and len(lines) == 1, (code, err)
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


@pytest.fixture
def case(tmp_path):
    """The shipped example's cycle, robot-free, with the paper's parameters (no search)."""
    traj = tmp_path / "in" / "traj.csv"
    traj.parent.mkdir()
    traj.write_bytes(TRAJ.read_bytes())
    (traj.parent / "cell.toml").write_text(CELL)
    return traj


# -- check_not_an_input ------------------------------------------------------------------------


def test_an_output_is_refused_when_it_is_holds_or_lies_in_an_input(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "meshes").mkdir(parents=True)
    mesh = pkg / "meshes" / "link.stl"
    mesh.write_bytes(b"solid x\nendsolid x\n")
    with pytest.raises(ConfigError, match="is the input"):
        check_not_an_input(mesh, [mesh], "--html")
    with pytest.raises(ConfigError, match="holds the input"):
        check_not_an_input(tmp_path, [mesh], "--out")
    with pytest.raises(ConfigError, match="is the input"):  # the package folder itself
        check_not_an_input(pkg, [pkg], "--out")
    with pytest.raises(ConfigError, match="is inside the input folder"):
        check_not_an_input(pkg / "meshes" / "out", [pkg], "--out")
    check_not_an_input(tmp_path / "pkg2", [pkg, mesh], "--out")  # a shared prefix is not a parent
    check_not_an_input(tmp_path / "out", [pkg, mesh, None], "--out")


def test_links_are_followed_both_ways(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    mesh = real / "m.stl"
    mesh.write_text("x")
    (tmp_path / "to-real").symlink_to(real)
    (tmp_path / "to-mesh").symlink_to(mesh)
    with pytest.raises(ConfigError, match="holds the input"):  # the output names a link
        check_not_an_input(tmp_path / "to-real", [mesh], "--out")
    with pytest.raises(ConfigError, match="holds the input"):  # the input names a link
        check_not_an_input(real, [tmp_path / "to-mesh"], "--out")
    with pytest.raises(ConfigError, match="is the input"):
        check_not_an_input(tmp_path / "to-mesh", [mesh], "--html")


def test_a_missing_input_is_compared_by_its_path(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(ConfigError, match="holds the input"):
        check_not_an_input(out, [out / "gone" / "m.stl"], "--out")
    check_not_an_input(out, [tmp_path / "elsewhere" / "m.stl"], "--out")


def test_the_same_folder_by_another_mount_is_refused(tmp_path):
    """A bind mount: the same folder at two paths that no link resolution joins."""
    real, bound = tmp_path / "real", tmp_path / "bound"
    real.mkdir()
    bound.mkdir()
    (real / "m.stl").write_text("x")
    if subprocess.run(["mount", "--bind", str(real), str(bound)], capture_output=True).returncode:
        pytest.skip("cannot bind-mount here (needs root)")
    try:
        with pytest.raises(ConfigError, match="holds the input"):
            check_not_an_input(bound, [real / "m.stl"], "--out")
    finally:
        subprocess.run(["umount", str(bound)], check=True)


@BOUNDED
@given(depth=st.lists(NAMES, min_size=1, max_size=4), name=NAMES)
def test_any_input_under_the_output_is_refused_in_one_line(tmp_path_factory, depth, name):
    root = tmp_path_factory.mktemp("names")
    out = root / name
    inside = out.joinpath(*depth)
    beside = root / (name + "x") / depth[-1]
    with pytest.raises(ConfigError) as info:
        check_not_an_input(out, [beside, inside], "--out")
    assert "holds the input" in str(info.value) and len(str(info.value).splitlines()) == 1
    check_not_an_input(out, [beside], "--out")


@BOUNDED
@given(text=st.text(max_size=30))
def test_shown_is_one_printable_line_that_keeps_printable_text(text):
    out = shown(text)
    assert out.isprintable()
    if text.isprintable():
        assert out == text


# -- --out: names, links, stages ---------------------------------------------------------------


@settings(max_examples=12, deadline=None, suppress_health_check=list(HealthCheck))
@given(length=st.integers(239, 600), deep=st.booleans())
def test_an_output_name_too_long_is_one_line_and_writes_nothing(tmp_path_factory, length, deep):
    root = tmp_path_factory.mktemp("long")
    traj = root / "traj.csv"
    traj.write_bytes(TRAJ.read_bytes())
    (root / "cell.toml").write_text(PAPER_CELL)
    before = digest(root)
    # one name past what a stage name beside it allows, or a path past PATH_MAX (4096)
    out = root.joinpath(*(["d" * 200] * (4096 // 200 + 1)), "o") if deep else root / ("o" * length)
    code = main(["retime", str(traj), "--out", str(out), "-q"])
    assert code == 2
    assert digest(root) == before and tree(root) == {"traj.csv", "cell.toml"}


def test_an_output_name_too_long_says_so(case, tmp_path, capsys):
    out = tmp_path / ("o" * 300)
    refused(capsys, ["retime", str(case), "--out", str(out), "-q"], "--out", "300 bytes long")


@BOUNDED
@given(name=NAMES)
def test_an_output_under_a_file_is_one_line_whatever_its_name(tmp_path_factory, name):
    root = tmp_path_factory.mktemp("under")
    traj = root / "traj.csv"
    traj.write_bytes(TRAJ.read_bytes())
    (root / "cell.toml").write_text(PAPER_CELL)
    (root / "file").write_text("x")
    before = digest(root)
    out = root / "file" / name
    code = main(["retime", str(traj), "--out", str(out), "-q"])
    assert code == 2
    assert digest(root) == before and tree(root) == {"traj.csv", "cell.toml", "file"}


@pytest.mark.parametrize("plant", ["symlink", "hardlink", "fifo", "folder"])
def test_a_planted_lock_is_refused_and_the_trajectory_kept(case, capsys, plant):
    lock = case.parent / ".traj-retimed.lock"
    {
        "symlink": lambda: lock.symlink_to(case),
        "hardlink": lambda: os.link(case, lock),
        "fifo": lambda: os.mkfifo(lock),
        "folder": lambda: lock.mkdir(),
    }[plant]()
    before = digest(case.parent)
    names = {p.name for p in case.parent.iterdir()}
    refused(capsys, ["retime", str(case), "-q"], "--out", ".traj-retimed.lock")
    assert digest(case.parent) == before  # 364,767 bytes, not 6
    assert {p.name for p in case.parent.iterdir()} == names  # no folder, no stage


def _kill_while_staged(out: Path) -> Path:
    """Leave a stage as a SIGKILL would: reserved, then the lock let go with the stage kept."""
    folder = OutputFolder(out)
    folder.reserve()
    (folder.stage / "retimed.csv").write_text("half")
    root = folder.stage.parent
    os.close(folder._lock_fd)
    folder._lock_path.unlink()
    return root


def test_a_planted_stage_link_is_never_followed(tmp_path):
    elsewhere = tmp_path / "elsewhere"
    (elsewhere / "out").mkdir(parents=True)  # what the planted stage would hand over as "out"
    (elsewhere / "out" / "keep.txt").write_text("precious")
    (elsewhere / STAGE_MARKER).write_text("aside\n")
    work = tmp_path / "work"
    work.mkdir()
    (work / ".out.stage-evil").symlink_to(elsewhere)
    before = digest(elsewhere)
    with OutputFolder(work / "out") as folder:
        (folder.stage / "report.json").write_text("{}")
        folder.publish()
    assert digest(elsewhere) == before
    assert (work / ".out.stage-evil").is_symlink()  # not ours: left where it was
    assert tree(work / "out") == {"report.json"}


def test_stale_stages_are_removed_only_when_ours(tmp_path):
    out = tmp_path / "out"
    ours = _kill_while_staged(out)
    strange = tmp_path / ".out.stage-strange"  # a real folder without kinetime's marker
    strange.mkdir()
    (strange / "mine.txt").write_text("not kinetime's")
    with OutputFolder(out) as folder:
        folder.publish()
    assert not ours.exists()
    assert (strange / "mine.txt").read_text() == "not kinetime's"


def test_a_folder_set_aside_by_a_killed_publish_is_put_back(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.json").write_text('{"old": 1}')
    _kill_while_staged(out)  # an unpublished stage ("stage/out" too): never put in place
    aside = tmp_path / ".out.stage-old-x"
    aside.mkdir()
    (aside / STAGE_MARKER).write_text("aside\n")
    os.rename(out, aside / "out")  # killed between the two renames of a publish
    with OutputFolder(out):
        assert (out / "report.json").read_text() == '{"old": 1}'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.parametrize("name", ["*", "o[1]", "?"])
def test_a_name_with_glob_characters_clears_only_its_own_stages(tmp_path, name):
    other = _kill_while_staged(tmp_path / "other")  # another output's stale stage
    with OutputFolder(tmp_path / name) as folder:
        folder.publish()
    assert other.is_dir()


def test_an_output_link_to_another_output_leaves_no_stage_link(tmp_path):
    target = tmp_path / "target"
    target.mkdir()
    (target / "report.json").write_text('{"target": 1}')
    link = tmp_path / "link"
    link.symlink_to(target)
    with OutputFolder(link) as folder:
        (folder.stage / "report.json").write_text('{"new": 1}')
        folder.publish()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "target"]
    assert not link.is_symlink() and (link / "report.json").read_text() == '{"new": 1}'
    assert (target / "report.json").read_text() == '{"target": 1}'  # untouched


def test_every_published_stage_carried_no_marker_into_the_output(case, tmp_path):
    out = tmp_path / "out"
    assert main(["retime", str(case), "--out", str(out), "-q", "--no-plots"]) == 0
    assert tree(out) == {"retimed.csv", "report.json", "report.txt"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in", "out"]


# -- view --html and --host ----------------------------------------------------------------------


@pytest.fixture
def mesh_cell(tmp_path):
    """A feeder5 whose carriage collides as a mesh, a die mesh and a neighbour's URDF."""
    import trimesh

    folder = tmp_path / "cell"
    folder.mkdir()
    trimesh.creation.box((0.5, 0.6, 0.5)).export(folder / "carriage.stl")
    trimesh.creation.box((2.5, 2.0, 0.7)).export(folder / "die.stl")
    text = URDF.read_text().replace(
        '<box size="0.5 0.6 0.5"/>', '<mesh filename="carriage.stl"/>', 1
    )
    (folder / "robot.urdf").write_text(text)
    (folder / "neighbour.urdf").write_text(URDF.read_text())
    (folder / "cell.toml").write_text(
        PAPER_CELL
        + '[[stations]]\nname = "press-1"\n[stations.lower_die]\nmesh = "die.stl"\n'
        + '[[neighbours]]\nname = "nb"\nurdf = "neighbour.urdf"\nbase = [-6.0, 0.0, 0.0]\n'
    )
    (folder / "retimed.csv").write_text("t,D1,R2,D4,R5,R6\n0,0,0,0,0,0\n0.1,0,0,0,0,0\n")
    return folder


@pytest.mark.parametrize(
    "target, message",
    [
        ("carriage.stl", "is not a page kinetime wrote"),
        ("die.stl", "is the input"),
        ("neighbour.urdf", "is the input"),
        ("robot.urdf", "is the input"),
        ("cell.toml", "is the input"),
    ],
)
def test_view_html_never_replaces_an_input(mesh_cell, capsys, target, message):
    before = digest(mesh_cell)
    argv = ["view", str(mesh_cell / "robot.urdf"), str(mesh_cell / "retimed.csv")]
    argv += ["--cell", str(mesh_cell / "cell.toml"), "--html", str(mesh_cell / target)]
    refused(capsys, argv, "--html", message)
    assert digest(mesh_cell) == before


def test_view_html_through_a_link_is_refused(mesh_cell, tmp_path, capsys):
    page = tmp_path / "page.html"
    page.symlink_to(tmp_path / "nowhere.html")
    argv = ["view", str(mesh_cell / "robot.urdf"), str(mesh_cell / "retimed.csv")]
    refused(capsys, [*argv, "--html", str(page)], "--html", "symbolic link")
    assert not (tmp_path / "nowhere.html").exists()


def test_view_html_in_a_read_only_folder_is_bad_input(mesh_cell, tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(ro)])
    if done.returncode:
        pytest.skip("cannot mount a tmpfs here (needs root)")
    try:
        argv = ["view", str(mesh_cell / "robot.urdf"), str(mesh_cell / "retimed.csv")]
        refused(capsys, [*argv, "--html", str(ro / "sub" / "page.html")], "--html", "read-only")
        assert list(ro.iterdir()) == []
    finally:
        subprocess.run(["umount", str(ro)], check=True)


@BOUNDED
@given(name=NAMES)
def test_view_html_under_a_file_is_one_line_whatever_its_name(tmp_path_factory, name):
    root = tmp_path_factory.mktemp("page")
    (root / "file").write_text("x")
    retimed = root / "retimed.csv"
    retimed.write_text("t,D1\n0,0\n")
    code = main(["view", str(URDF), str(retimed), "--html", str(root / "file" / name)])
    assert code == 2 and tree(root) == {"file", "retimed.csv"}


def _line_folder(tmp_path: Path) -> tuple[Path, Path]:
    """A line-retimed/ folder whose line.json names a copy of the example line (its robots'
    URDFs copied beside it); the folder and the feeder's URDF."""
    src = tmp_path / "src"
    src.mkdir()
    for name in ("feeder5.urdf", "press7.urdf"):
        (src / name).write_bytes((ROOT / "robots" / name).read_bytes())
    text = (ROOT / "examples" / "line" / "line.toml").read_text()
    text = text.replace('"../../robots/', '"').replace('"../', f'"{ROOT}/examples/')
    (src / "line.toml").write_text(text)
    folder = tmp_path / "line-retimed"
    folder.mkdir()
    robots = {n: {"folder": n, "offset": 0.0} for n in ("feeder", "tender")}
    doc = {"line": str(src / "line.toml"), "period": {"line": 9.0}, "phases": {}}
    (folder / "line.json").write_text(json.dumps({**doc, "robots": robots}))
    return folder, src / "feeder5.urdf"


def test_view_line_html_never_replaces_a_robots_urdf(tmp_path, capsys):
    folder, urdf = _line_folder(tmp_path)
    before = digest(tmp_path)
    refused(capsys, ["view", "--line", str(folder), "--html", str(urdf)], "is the input")
    assert digest(tmp_path) == before


@pytest.mark.parametrize(
    "host, message",
    [
        ("", "is empty"),
        (" ", "is empty"),
        ("999.1.1.1", "not an address"),
        ("8.8.8.8", "cannot listen there"),
        ("127.0.0.1\n\x1b[2J", "not an address"),
    ],
)
def test_view_host_is_checked_before_any_server_starts(capsys, host, message):
    retimed = str(TRAJ)  # never read: the host is refused first
    refused(capsys, ["view", str(URDF), retimed, "--host", host], "--host", message)


def test_only_loopback_names_and_the_bound_address_may_reach_the_viewer():
    for name in ("localhost", "127.0.0.1", "127.8.9.1", "[::1]", "LOCALHOST", "a.localhost"):
        assert allowed_name(name, "127.0.0.1"), name
    for name in ("evil.example", "localhost.evil.example", "10.0.0.1", "", "0.0.0.0"):
        assert not allowed_name(name, "127.0.0.1"), name
    assert allowed_name("box.lan", "box.lan") and allowed_name("10.0.0.1", "0.0.0.0")
    assert not allowed_name("evil.example", "0.0.0.0")  # a name may be rebound; a literal not


def test_the_live_viewer_refuses_a_websocket_of_another_sites_name():
    """DNS rebinding: a page of evil.example whose name points at 127.0.0.1 gets 403."""
    from tornado.httpclient import HTTPClientError, HTTPRequest
    from tornado.websocket import websocket_connect

    from kinetime.view.server import start_server, stop

    vis = start_server()
    try:
        port = int(vis.window.web_url.rsplit(":", 1)[1].split("/")[0])
        url = f"ws://127.0.0.1:{port}/"

        async def status(headers: dict) -> int:
            try:
                conn = await websocket_connect(HTTPRequest(url, headers=headers))
            except HTTPClientError as exc:
                return exc.code
            conn.close()
            return 101

        local = {"Host": f"localhost:{port}", "Origin": f"http://localhost:{port}"}
        foreign = {"Host": f"evil.example:{port}", "Origin": f"http://evil.example:{port}"}
        mixed = {"Host": f"127.0.0.1:{port}", "Origin": f"http://evil.example:{port}"}
        got = [asyncio.run(status(h)) for h in ({}, local, foreign, mixed)]
        assert got == [101, 101, 403, 403]
    finally:
        stop(vis)


# -- a line's pool workers ---------------------------------------------------------------------


def _children(pid: int) -> set[int]:
    """The live (not zombie) processes whose parent is ``pid``."""
    found = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                found.add(int(entry.name))
    return found


def _alive(pid: int) -> bool:
    try:
        return (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_lines_workers_end_with_it_when_it_is_killed(tmp_path):
    line = ROOT / "examples" / "line" / "line.toml"
    argv = [sys.executable, "-m", "kinetime.cli", "line", str(line), "--workers", "2"]
    argv += ["--out", str(tmp_path / "out"), "-q", "--no-plots"]
    proc = subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        workers: set[int] = set()
        while len(workers) < 2 and time.monotonic() < deadline and proc.poll() is None:
            workers = _children(proc.pid)
            time.sleep(0.05)
        assert len(workers) >= 2, "the pool never started"
        time.sleep(0.5)  # the workers at work
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        deadline = time.monotonic() + 5
        while any(_alive(w) for w in workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        left = [w for w in workers if _alive(w)]
        for w in left:  # so a failure leaves nothing running
            os.kill(w, signal.SIGKILL)
        assert left == [], f"workers {left} outlived their parent"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_a_line_output_that_holds_a_die_mesh_is_refused(tmp_path, capsys):
    import trimesh

    folder, _ = _line_folder(tmp_path)
    line = tmp_path / "src" / "line.toml"
    out = tmp_path / "old-out"
    out.mkdir()
    (out / "line.json").write_text("{}")  # an earlier output, so one a run may replace
    trimesh.creation.box((2.5, 2.0, 0.7)).export(out / "die.stl")
    box = "size = [2.5, 2.0, 0.7]\ncenter = [-3.0, 0.0, 1.15]\n[presses.upper_die]"
    text = line.read_text().replace(box, f'mesh = "{out / "die.stl"}"\n[presses.upper_die]', 1)
    assert text != line.read_text()
    line.write_text(text)
    before = digest(tmp_path)
    refused(capsys, ["line", str(line), "--out", str(out), "-q"], "holds the input", "die.stl")
    assert digest(tmp_path) == before and tree(out) == {"line.json", "die.stl"}


def test_view_html_with_a_name_too_long_is_one_line(tmp_path, capsys):
    retimed = tmp_path / "retimed.csv"
    retimed.write_text("t,D1\n0,0\n")
    page = tmp_path / ("p" * 300 + ".html")
    refused(
        capsys, ["view", str(URDF), str(retimed), "--html", str(page)], "--html", "name is longer"
    )
    deep = tmp_path.joinpath(*(["d" * 200] * 21), "page.html")
    refused(capsys, ["view", str(URDF), str(retimed), "--html", str(deep)], "--html")
    assert tree(tmp_path) == {"retimed.csv"}
