"""The line's playback: every press and robot of a line-retimed folder on the line clock, in
plain data, in a real browser, live, and the errors of a missing or garbled folder."""

import argparse
import json
import subprocess
import sys
import urllib.request
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT
from test_viewer import BROWSER_ARGS, CHROMIUM

from kinetime.cell.geometry import robot_bodies
from kinetime.errors import ConfigError
from kinetime.line import read_line
from kinetime.line.run import run_line
from kinetime.method.spline import fit_periodic, winding
from kinetime.method.trajectory import read_trajectory, write_trajectory
from kinetime.view.command import view_line
from kinetime.view.line import line_replay

LINE = ROOT / "examples" / "line" / "line.toml"
#: meshcat's cylinders run along y, URDF's along z.
CYLINDER = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1.0]])
FPS = 10


def write_folder(result, folder: Path) -> Path:
    """A line-retimed folder as kinetime line writes it: line.json and each retimed.csv."""
    folder.mkdir(parents=True)
    robots = {}
    for robot in result.line.robots:
        (folder / robot.name).mkdir()
        write_trajectory(folder / robot.name / "retimed.csv", result.robots[robot.name].output)
        robots[robot.name] = {"folder": robot.name, "offset": robot.offset}
    doc = {
        "line": str(LINE.resolve()),
        "period": {"line": result.period},
        "phases": result.phases,
        "robots": robots,
    }
    (folder / "line.json").write_text(json.dumps(doc, indent=1))
    return folder


@pytest.fixture(scope="module")
def result():
    return run_line(read_line(LINE))


@pytest.fixture(scope="module")
def folder(result, tmp_path_factory):
    return write_folder(result, tmp_path_factory.mktemp("line") / "line-retimed")


@pytest.fixture(scope="module")
def replay(folder):
    return line_replay(folder, fps=FPS)


def index(replay, path):
    return [n.path for n in replay.nodes].index(path)


def csv_spline(folder, name, robot):
    """The robot's joints fitted from its retimed.csv, as a reader of the folder would."""
    traj = read_trajectory(folder / name / "retimed.csv")
    q = traj.select(robot.joint_names).values
    return fit_periodic(traj.times, q, 9.0, winding(q, robot.angular()))


def test_the_replay_holds_every_die_and_every_robot_body(result, replay):
    paths = {n.path for n in replay.nodes}
    for press in ("press-1", "press-2", "press-3"):
        assert {
            f"kinetime/{press}/{press}.lower_die",
            f"kinetime/{press}/{press}.upper_die",
        } <= paths
    for name, res in result.robots.items():
        bodies = robot_bodies(res.robot.urdf)
        assert {f"kinetime/{name}/{b.name}".replace("#", "_") for b in bodies} <= paths
    assert len(paths) == 6 + sum(len(robot_bodies(r.robot.urdf)) for r in result.robots.values())
    assert replay.period == 9.0 and len(replay.times) == 9 * FPS
    colours = {n.colour for n in replay.nodes if n.path.startswith("kinetime/feeder/")}
    assert len(colours) == 1 and colours != {
        n.colour for n in replay.nodes if n.path.startswith("kinetime/tender/")
    }


def test_every_robot_is_at_its_own_time_on_the_line_clock(result, folder, replay):
    """Robot r at line time t: FK of its spline at (t - o_r) mod P_S."""
    frames = [0, 23, 41, 77]
    t = replay.times[frames]
    for robot in result.line.robots:
        placed = result.robots[robot.name].robot  # the run's robot at its base
        spline = csv_spline(folder, robot.name, placed)
        own = (t - robot.offset) % 9.0
        for body in robot_bodies(placed.urdf):
            fix = CYLINDER if body.kind == "cylinder" else np.eye(4)
            fk = placed.link_placements(spline(own), [body.link])[0] @ body.local @ fix
            i = index(replay, f"kinetime/{robot.name}/{body.name}".replace("#", "_"))
            assert np.abs(replay.transforms[frames, i] - fk).max() < 1e-9
        tool = placed.link_placements(spline(own), ["tool"])[0][:, :3, 3]
        run = placed.link_placements(result.robots[robot.name].joints.after(own), ["tool"])
        assert np.abs(tool - run[0][:, :3, 3]).max() < 1e-6  # the CSV is the run's cycle
    assert result.line.robot("tender").offset == pytest.approx(2.2426)  # a real shift is tested


def test_upper_dies_follow_their_press_at_the_line_phase(result, replay):
    for station in result.line.presses:
        press = replace(station.press, phase_deg=result.phases[station.name])
        upper = index(replay, f"kinetime/{station.name}/{station.name}.upper_die")
        z = replay.transforms[:, upper, 2, 3]
        half = 0.5 * station.upper_die.size[2]
        assert np.abs(z - (press.underside(replay.times, 9.0) + half)).max() < 1e-12
        lower = index(replay, f"kinetime/{station.name}/{station.name}.lower_die")
        assert np.allclose(replay.transforms[:, lower, :3, 3], station.lower_die.pose.xyz)
    assert len({round(result.phases[p], 6) for p in result.phases}) == 3  # three distinct phases


def grey(png: bytes) -> np.ndarray:
    from io import BytesIO

    from PIL import Image

    return np.asarray(Image.open(BytesIO(png)).convert("L"), dtype=float)


def args_for(folder, html=None, seconds=None):
    return argparse.Namespace(
        line=folder, html=html, host="127.0.0.1", seconds=seconds, package_dir=[]
    )


@pytest.mark.skipif(
    CHROMIUM is None, reason="no Chromium on this machine (apt-get install chromium)"
)
def test_the_html_page_plays_in_a_real_browser_on_the_line_clock(result, folder, tmp_path):
    from playwright.sync_api import sync_playwright

    html = tmp_path / "line.html"
    assert view_line(args_for(folder, html)) == 0
    tender = result.robots["tender"].robot
    spline = csv_spline(folder, "tender", tender)
    body = ["meshcat", "kinetime", "tender", "crossbar_1"]
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=BROWSER_ARGS, headless=True)
        try:
            page = browser.new_page(viewport={"width": 900, "height": 600})
            page.goto(html.as_uri())
            page.wait_for_function(
                "(path) => window.viewer && viewer.scene_tree.find(path).object.children.length",
                arg=body,
                timeout=30000,
            )
            page.wait_for_timeout(1000)
            page.evaluate("() => { viewer.animator.pause(); viewer.set_dirty(); }")
            shown = grey(page.screenshot())
            page.evaluate(
                "() => { for (const who of ['feeder', 'tender']) "
                "viewer.scene_tree.find(['meshcat', 'kinetime', who]).object.visible = false; "
                "viewer.set_dirty(); }"
            )
            page.wait_for_timeout(300)
            assert np.mean(np.abs(shown - grey(page.screenshot())) > 10) > 0.002  # robots drawn
            for t in (1.0, 5.0):  # frames of the 30 fps replay
                m = page.evaluate(
                    """([t, path]) => { viewer.animator.seek(t); viewer.animator.pause();
                    viewer.scene.updateMatrixWorld(true);
                    const o = viewer.scene_tree.find(path).object;
                    const cell = viewer.scene_tree.find(['meshcat', 'kinetime']).object;
                    return cell.matrixWorld.clone().invert().multiply(o.matrixWorld).elements; }""",
                    [t, body],
                )
                got = np.array(m).reshape(4, 4).T
                link = next(b for b in robot_bodies(tender.urdf) if b.name == "crossbar#1")
                fk = tender.link_placements(spline([(t - 2.2426) % 9.0]), [link.link])[0, 0]
                assert np.abs(got[:3, 3] - (fk @ link.local)[:3, 3]).max() < 1e-6
        finally:
            browser.close()


def test_the_live_viewer_serves_the_line_and_stops(folder):
    code = (
        "import argparse, pathlib, sys; from kinetime.view.command import view_line; "
        f"sys.exit(view_line(argparse.Namespace(line=pathlib.Path({str(folder)!r}), html=None, "
        "host='127.0.0.1', seconds=4.0, package_dir=[])))"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        url = proc.stdout.readline().split("viewer at ")[1].split()[0]
        assert url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url, timeout=10) as page:
            assert page.status == 200 and b"meshcat" in page.read().lower()
        assert proc.wait(timeout=30) == 0
    finally:
        if proc.poll() is None:
            proc.kill()


def test_a_folder_without_line_json_is_a_config_error(folder, tmp_path):
    with pytest.raises(ConfigError, match="has no line.json; give the folder kinetime line"):
        line_replay(tmp_path)
    with pytest.raises(ConfigError, match="no such folder"):
        line_replay(tmp_path / "nowhere")


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda d, f: (d / "line.json").write_text("{not json"), "is not a readable JSON file"),
        (lambda d, f: (d / "line.json").write_text('{"line": "x"}'), "lacks or garbles 'period'"),
        (lambda d, f: (d / "tender" / "retimed.csv").unlink(), "no such file"),
        (lambda d, f: _retimed_without(d, "J3"), "has no column for joint\\(s\\) J3"),
    ],
)
def test_a_garbled_folder_is_a_config_error_naming_the_file(folder, tmp_path, damage, message):
    import shutil

    copy = tmp_path / "line-retimed"
    shutil.copytree(folder, copy)
    damage(copy, folder)
    with pytest.raises(ConfigError, match=message) as err:
        line_replay(copy)
    assert str(copy) in str(err.value) and "\n" not in str(err.value)


def _retimed_without(folder, joint):
    path = folder / "tender" / "retimed.csv"
    traj = read_trajectory(path)
    keep = [n for n in traj.names if n != joint]
    write_trajectory(path, traj.select(keep))


def test_the_page_may_not_overwrite_an_input(folder):
    with pytest.raises(ConfigError, match="would be overwritten"):
        view_line(args_for(folder, html=folder / "tender" / "retimed.csv"))
