"""The replay: frames as plain data (no browser), the live server, and a real browser."""

import os
import re
import shutil
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT

from kinetime.cell.reader import read_cell
from kinetime.method.trajectory import read_trajectory
from kinetime.robot.model import Robot
from kinetime.run.pipeline import retime
from kinetime.view.replay import Player, replay_of_result, standalone_html

EXAMPLE = ROOT / "examples" / "feeder5"
FEEDER5 = ROOT / "robots" / "feeder5.urdf"
CHROMIUM = next(
    (p for p in ("/usr/lib/chromium/chromium", shutil.which("chromium")) if p and Path(p).exists()),
    None,
)


#: Debian's Chromium, headless, rendering WebGL in software.
BROWSER_ARGS = [
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.fixture(scope="module")
def result():
    cell = read_cell(EXAMPLE / "cell.toml")
    return retime(read_trajectory(EXAMPLE / "traj.csv"), cell, robot=Robot(FEEDER5), tune=False)


@pytest.fixture(scope="module")
def replay(result):
    return replay_of_result(result, fps=20)


def node(replay, path):
    return [n.path for n in replay.nodes].index(path)


def test_frames_put_every_robot_body_where_pinocchio_puts_it(result, replay):
    robot = Robot(FEEDER5)
    k = [0, 17, 63]
    q = result.joints.after(replay.times[k])
    tool = robot.link_placements(q, ["tool"])[0]
    from kinetime.cell.geometry import robot_bodies

    local = next(b.local for b in robot_bodies(FEEDER5) if b.link == "tool")  # URDF origin
    fix = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1.0]])  # y-axis cylinder
    got = replay.transforms[k, node(replay, "kinetime/robot/tool")]
    assert np.allclose(got, tool @ local @ fix, atol=1e-12)
    boom = robot.link_placements(q, ["boom"])[0]
    local = np.eye(4)
    local[0, 3] = 0.6  # the boom box's centre in its link frame
    assert np.allclose(
        replay.transforms[k, node(replay, "kinetime/robot/boom")], boom @ local, atol=1e-12
    )


def test_upper_dies_at_the_crank_height_and_neighbours_at_their_shift(result, replay):
    cell = read_cell(EXAMPLE / "cell.toml")
    press = cell.stations[0].press
    t = replay.times
    z = replay.transforms[:, node(replay, "kinetime/press-1/press-1.upper_die"), 2, 3]
    assert np.allclose(z, press.underside(t, cell.line_period) + 0.35, atol=1e-12)  # box centre
    shift = cell.neighbours[0].time_shift
    own = Robot(FEEDER5).link_placements(
        result.joints.after((t + shift) % cell.line_period), ["tool"]
    )[0]
    nb = replay.transforms[:, node(replay, "kinetime/feeder-upstream/tool")]
    assert np.allclose(nb[:, :3, 3], own[:, :3, 3] + [-6.0, 0.0, 0.0], atol=1e-12)


def test_the_original_is_a_translucent_ghost_on_its_own_clock(result, replay):
    i = node(replay, "kinetime/original/tool")
    assert replay.nodes[i].opacity < 1
    q0 = result.joints.before(replay.times % result.timing.robot_period)
    ghost = Robot(FEEDER5).link_placements(q0, ["tool"])[0]
    assert np.allclose(replay.transforms[:, i, :3, 3], ghost[:, :3, 3], atol=1e-12)


def test_player_runs_in_real_time_on_an_injected_clock(replay):
    now = [0.0]
    sent = []

    def sleep(dt):
        now[0] += dt

    player = Player(
        replay, lambda path, tf: sent.append((now[0], path)), clock=lambda: now[0], sleep=sleep
    )
    frames = player.run(duration=2.0)
    step = replay.period / len(replay.times)
    assert frames == pytest.approx(2.0 / step, abs=1)
    assert len(sent) == frames * len(replay.nodes)
    assert sent[-1][0] < 2.0


def test_standalone_replay_is_one_small_file_without_network(replay):
    page = standalone_html(replay)
    assert len(page) < 5e6
    import re

    assert re.search(r'(src|href)="(https?:)?//', page) is None  # nothing fetched from a network
    assert page.count("<script") >= 2 and "embedded-json" in page


def test_the_standalone_page_needs_no_server_and_is_the_same_every_time(replay):
    children = Path(f"/proc/{os.getpid()}/task/{os.getpid()}/children")
    before = children.read_text()
    first = standalone_html(replay)
    assert children.read_text() == before  # no meshcat server was started
    assert standalone_html(replay) == first  # numbered ids: no uuid1 (MAC address, time)
    assert re.search(r"[0-9a-f]{8}-[0-9a-f]{4}-1[0-9a-f]{3}-", first) is None


def _listeners(port: int) -> set[str]:
    """The local addresses listening on ``port`` (IPv4 and IPv6), from /proc/net."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.rsplit(":", 1)
            if state == "0A" and int(hex_port, 16) == port:
                found.add(address)
    return found


def _start_view(tmp_path, *extra):
    retimed = tmp_path / "retimed.csv"
    from kinetime.method.trajectory import write_trajectory

    cell = read_cell(EXAMPLE / "cell.toml")
    res = retime(read_trajectory(EXAMPLE / "traj.csv"), cell, robot=Robot(FEEDER5), tune=False)
    write_trajectory(retimed, res.output)
    proc = subprocess.Popen(
        [sys.executable, "-m", "kinetime.cli", "view", str(FEEDER5), str(retimed), *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    line = proc.stdout.readline()
    return proc, line.split("viewer at ")[1].split()[0]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGKILL])
def test_the_live_viewer_listens_on_localhost_only_and_dies_with_kinetime(tmp_path, sig):
    proc, url = _start_view(tmp_path)
    port = int(url.split(":")[2].split("/")[0])
    try:
        assert url.startswith("http://127.0.0.1:")
        assert _listeners(port) == {"0100007F"}  # 127.0.0.1, not 0.0.0.0 nor [::]
        with urllib.request.urlopen(url, timeout=10) as page:
            assert page.status == 200
        proc.send_signal(sig)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    deadline = time.monotonic() + 10  # SIGKILL: the kernel tells the server its parent died
    while _listeners(port) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert _listeners(port) == set()


def test_kinetime_view_serves_and_stops_without_leaving_a_process(tmp_path):
    retimed = tmp_path / "retimed.csv"
    from kinetime.method.trajectory import write_trajectory

    res = retime(
        read_trajectory(EXAMPLE / "traj.csv"),
        read_cell(EXAMPLE / "cell.toml"),
        robot=Robot(FEEDER5),
        tune=False,
    )
    write_trajectory(retimed, res.output)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "kinetime.cli",
            "view",
            str(FEEDER5),
            str(retimed),
            "--cell",
            str(EXAMPLE / "cell.toml"),
            "--seconds",
            "6",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        url = line.split("viewer at ")[1].split()[0]
        with urllib.request.urlopen(url, timeout=10) as page:
            assert page.status == 200 and b"meshcat" in page.read().lower()
        assert proc.wait(timeout=30) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    time.sleep(0.5)
    with pytest.raises(OSError):
        urllib.request.urlopen(url, timeout=2)


@pytest.mark.skipif(
    CHROMIUM is None, reason="no Chromium on this machine (apt-get install chromium)"
)
def test_real_browser_renders_the_replay_and_poses_match_pinocchio(tmp_path, result, replay):
    from playwright.sync_api import sync_playwright

    html = tmp_path / "playback.html"
    html.write_text(standalone_html(replay))
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=BROWSER_ARGS, headless=True)
        try:
            page = browser.new_page(viewport={"width": 900, "height": 600})
            page.goto(html.as_uri())
            page.wait_for_function(
                "() => window.viewer && viewer.scene_tree.find("
                "['meshcat', 'kinetime', 'robot', 'tool']).object.children.length > 0",
                timeout=30000,
            )
            page.wait_for_timeout(1500)
            page.evaluate("() => { viewer.animator.pause(); viewer.set_dirty(); }")
            shown = page.screenshot()
            page.evaluate(
                "() => { for (const who of ['robot', 'original']) "
                "viewer.scene_tree.find(['meshcat', 'kinetime', who]).object.visible = false; "
                "viewer.set_dirty(); }"
            )
            page.wait_for_timeout(300)
            hidden = page.screenshot()
            from io import BytesIO

            from PIL import Image

            a = np.asarray(Image.open(BytesIO(shown)).convert("L"), dtype=float)
            b = np.asarray(Image.open(BytesIO(hidden)).convert("L"), dtype=float)
            assert np.mean(np.abs(a - b) > 10) > 0.002  # the robot covers a clear share of the view
            robot = Robot(FEEDER5)
            for k in (5, 40):
                t = float(replay.times[k])
                pose = page.evaluate(
                    """(t) => { viewer.animator.seek(t); viewer.animator.pause();
                    const path = ['meshcat', 'kinetime', 'robot', 'tool'];
                    const o = viewer.scene_tree.find(path).object;
                    viewer.scene.updateMatrixWorld(true);
                    const cell = viewer.scene_tree.find(['meshcat', 'kinetime']).object;
                    const inv = cell.matrixWorld.clone().invert();  // the cell's world frame
                    return inv.multiply(o.matrixWorld).elements; }""",
                    t,
                )
                m = np.array(pose).reshape(4, 4).T
                fk = robot.link_placements(result.joints.after([t]), ["tool"])[0, 0]
                assert np.abs(m[:3, 3] - fk[:3, 3]).max() < 1e-6
        finally:
            browser.close()


# -- the camera ---------------------------------------------------------------------------------


#: Reads the camera from the page: the point its controls look at and its position, in the
#: cell's world frame (the ``kinetime`` node's), and where the given world points land in the
#: view (normalised device coordinates, -1 .. 1 across the page).
CAMERA_JS = """(points) => {
    viewer.animator.pause(); viewer.render();
    const cell = viewer.scene_tree.find(['meshcat', 'kinetime']).object;
    viewer.scene.updateMatrixWorld(true);
    const toCell = cell.matrixWorld.clone().invert();
    const V = viewer.camera.position.constructor;
    const target = viewer.controls.target.clone();  // orbit controls look at this world point
    const camera = new V(); viewer.camera.getWorldPosition(camera);
    return {
        target: target.clone().applyMatrix4(toCell).toArray(),
        target_ndc: target.clone().project(viewer.camera).toArray(),
        camera: camera.applyMatrix4(toCell).toArray(),
        ndc: points.map(p => new V(...p).applyMatrix4(cell.matrixWorld)
            .project(viewer.camera).toArray()),
    };
}"""


def box_replay(centre, size, rotation=None):
    """A replay of one box body (a 'cell' of one part) at a pose, over 4 frames."""
    from kinetime.view.replay import Node, Replay

    tf = np.tile(np.eye(4), (4, 1, 1, 1))
    tf[:, 0, :3, :3] = np.eye(3) if rotation is None else rotation
    tf[:, 0, :3, 3] = centre
    tf[2, 0, 2, 3] += 0.1  # it moves up by 0.1 m in one frame
    node = Node("kinetime/cell/part", "box", tuple(size), None, 0xCC3311, 1.0)
    return Replay((node,), np.arange(4) * 0.25, tf, 1.0)


def corners(lower, upper):
    return [
        [x, y, z]
        for x in (lower[0], upper[0])
        for y in (lower[1], upper[1])
        for z in (lower[2], upper[2])
    ]


def test_the_bounding_box_holds_every_body_at_every_frame():
    from kinetime.view.camera import bounding_box

    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    lower, upper = bounding_box(box_replay((10.0, 5.0, 2.0), (1.0, 0.6, 0.4), rz))
    half_x = 0.5 * (c * 1.0 + s * 0.6)  # a box turned 30 deg about z
    half_y = 0.5 * (s * 1.0 + c * 0.6)
    assert lower == pytest.approx([10 - half_x, 5 - half_y, 1.8], abs=1e-12)
    assert upper == pytest.approx([10 + half_x, 5 + half_y, 2.3], abs=1e-12)  # the lifted frame


def test_the_camera_fits_the_box_exactly():
    from kinetime.view.camera import MARGIN, frame_box

    view = frame_box(np.array([9.5, 4.7, 1.8]), np.array([10.5, 5.3, 2.2]))
    assert view.target == pytest.approx([10.0, 5.0, 2.0])
    w = (view.position - view.target) / np.linalg.norm(view.position - view.target)
    right = np.cross(-w, [0, 0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, -w)
    tan_v = np.tan(np.radians(view.fov_deg) / 2)
    worst = 0.0
    for p in corners(view.lower, view.upper):
        rel = np.asarray(p) - view.position
        depth = -rel @ w
        worst = max(
            worst, abs(rel @ up) / (depth * tan_v), abs(rel @ right) / (depth * tan_v * 4 / 3)
        )
    assert worst == pytest.approx(1 / MARGIN, abs=1e-9)  # the tightest corner at the margin


def open_page(browser, tmp_path, replay, first_body):
    html = tmp_path / "playback.html"
    html.write_text(standalone_html(replay))
    page = browser.new_page(viewport={"width": 900, "height": 600})
    page.goto(html.as_uri())
    page.wait_for_function(
        "(path) => window.viewer && viewer.scene_tree.find(path).object.children.length > 0",
        arg=["meshcat", *first_body.split("/")],
        timeout=30000,
    )
    page.wait_for_timeout(500)
    return page


@pytest.mark.skipif(
    CHROMIUM is None, reason="no Chromium on this machine (apt-get install chromium)"
)
def test_real_browser_camera_looks_at_the_cells_bounding_box(tmp_path, replay):
    from playwright.sync_api import sync_playwright

    from kinetime.view.camera import bounding_box, frame_box

    small = box_replay((10.0, 5.0, 2.0), (1.0, 0.6, 0.4))  # a 1 m cell far from the origin
    cases = [(small, "kinetime/cell/part"), (replay, "kinetime/robot/tool")]
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=BROWSER_ARGS, headless=True)
        try:
            for rep, body in cases:
                lower, upper = bounding_box(rep)
                view = frame_box(lower, upper)
                page = open_page(browser, tmp_path, rep, body)
                seen = page.evaluate(CAMERA_JS, corners(lower, upper))
                page.close()
                assert seen["target"] == pytest.approx(0.5 * (lower + upper), abs=1e-6)
                assert seen["target_ndc"][:2] == pytest.approx([0.0, 0.0], abs=1e-6)
                assert seen["camera"] == pytest.approx(view.position, abs=1e-6)
                ndc = np.array(seen["ndc"])[:, :2]
                assert np.abs(ndc).max() <= 1.0  # the whole box is in view ...
                assert np.abs(ndc).max() > 0.8  # ... and fills it on its tighter side
                assert np.all(np.array(seen["ndc"])[:, 2] < 1.0)  # before the far plane
        finally:
            browser.close()
