"""Standard II with exact geometry: FCL distances of known boxes, robot poses at known clearances,
the crank formula, time shifts and phases, penetrations, and bad cell files."""

import numpy as np
import pytest
from helpers import ROOT

from kinetime.cell.collision import sweep
from kinetime.cell.geometry import make_body, robot_bodies, solid_body
from kinetime.cell.press import CrankPress
from kinetime.cell.reader import Cell, Neighbour, PairRule, Pose, Solid, Station
from kinetime.cell.scene import Scene, Track, build_scene
from kinetime.method.spline import fit_periodic
from kinetime.robot.model import Robot

FEEDER5 = ROOT / "robots" / "feeder5.urdf"


def static_scene(bodies_a, bodies_b, poses_a, poses_b):
    tracks = [Track(b, "robot") for b in bodies_a] + [
        Track(b, "cell", "lower_die") for b in bodies_b
    ]

    def placements(times, only=None):
        out = np.zeros((len(tracks), len(times), 4, 4))
        for i, p in enumerate(list(poses_a) + list(poses_b)):
            out[i] = p(times) if callable(p) else p
        return out

    return Scene(tracks, placements)


def translation(x, y=0.0, z=0.0):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def test_boxes_at_known_offsets_give_their_analytic_distance():
    a = make_body("a", "a", "box", (1.0, 1.0, 1.0), np.eye(4))
    b = make_body("b", None, "box", (1.0, 2.0, 1.0), np.eye(4))
    times = np.linspace(0, 1, 11)
    for offset, expected in (
        ((5.0, 0, 0), 4.0),
        ((3.0, 4.0, 0), np.hypot(2.0, 2.5)),
        ((0, 0, 2.25), 1.25),
    ):
        s = static_scene([a], [b], [np.eye(4)], [translation(*offset)])
        res = sweep(s, times, 0.05)
        assert res.pairs[0].clearance == pytest.approx(expected, abs=1e-9)
        assert res.passed


def test_penetration_is_a_failure_with_its_depth_and_pair():
    a = make_body("arm", "arm", "box", (1.0, 1.0, 1.0), np.eye(4))
    b = make_body("press-1.lower_die", None, "box", (1.0, 1.0, 1.0), np.eye(4))
    s = static_scene([a], [b], [np.eye(4)], [translation(0.8)])
    res = sweep(s, np.linspace(0, 1, 5), 0.05)
    worst = res.worst
    assert not res.passed
    assert (worst.a, worst.b) == ("arm", "press-1.lower_die")
    assert worst.clearance == pytest.approx(-0.2, abs=1e-9)


def test_a_neighbour_overlap_is_found_at_the_right_time():
    # a sphere moving along x at 1 m/s passes a fixed box; closest (touching) at t = 2.5 s
    sphere = make_body("tool", "tool", "sphere", (0.25,), np.eye(4))
    box = make_body("boom", "boom", "box", (0.5, 0.5, 0.5), np.eye(4))

    def moving(times):
        out = np.tile(np.eye(4), (len(times), 1, 1))
        out[:, 0, 3] = times - 2.5
        out[:, 1, 3] = 0.5 + 0.25  # passes 0.25 m beside the box's face
        return out

    s = static_scene([sphere], [box], [moving], [np.eye(4)])
    times = np.linspace(0, 5, 37)  # the closest instant falls between samples
    res = sweep(s, times, 0.05, period=None)
    p = res.pairs[0]
    assert p.clearance == pytest.approx(0.25, abs=1e-6)
    assert abs(p.time - 2.5) < 0.14  # anywhere along the box's flat face (|x| <= 0.25 + ...)


def test_a_robot_pose_at_a_known_clearance_from_a_die():
    robot = Robot(FEEDER5)
    q = np.array([2.0, np.pi, 0.0, 0.0, 0.0])  # boom, forearm, wrist, tool along -x at z = 2.0
    bodies = robot_bodies(FEEDER5)
    # a die box whose top is 0.30 m below the boom's underside (boom 0.22 m thick at z = 2.0)
    centre = Pose((-0.8, 0.0, 2.0 - 0.11 - 0.30 - 0.25))
    die = solid_body(Solid("press-1.lower_die", (1.0, 3.0, 0.5), None, centre))
    links = [b.link for b in bodies]
    place = robot.link_placements(q[None, :], list(dict.fromkeys(links)))
    uniq = list(dict.fromkeys(links))

    def robot_pose(i):
        return place[uniq.index(bodies[i].link)]

    s = static_scene(bodies, [die], [robot_pose(i) for i in range(len(bodies))], [centre.matrix()])
    res = sweep(s, np.array([0.0, 1.0]), 0.05)
    boom = next(p for p in res.pairs if p.a == "boom")
    assert boom.clearance == pytest.approx(0.30, abs=1e-9)


def test_crank_formula_at_dead_centres_and_between():
    press = CrankPress(stroke=1.0, rod_ratio=0.2, top=2.5, phase_deg=0.0)
    r, rod = 0.5, 2.5
    assert press.underside(0.0, 4.0) == pytest.approx(2.5, abs=1e-12)  # top dead centre
    assert press.underside(2.0, 4.0) == pytest.approx(1.5, abs=1e-12)  # bottom, at P_S / 2
    # 90 deg: s = r + l - sqrt(l^2 - r^2)
    assert press.underside(1.0, 4.0) == pytest.approx(
        2.5 - (r + rod - np.sqrt(rod**2 - r**2)), abs=1e-12
    )
    # the phase: 90 deg at t = 0
    shifted = CrankPress(1.0, 0.2, 2.5, 90.0)
    assert shifted.underside(0.0, 4.0) == pytest.approx(press.underside(1.0, 4.0), abs=1e-12)


def test_upper_die_follows_its_press_and_a_neighbour_its_time_shift_and_base():
    robot = Robot(FEEDER5)
    t = np.linspace(0, 2.0, 200, endpoint=False)
    q = np.column_stack(
        [2.0 + 0.2 * np.sin(np.pi * t), 1.5 + 0.5 * np.sin(np.pi * t), 0.3 + 0 * t, 0 * t, 0 * t]
    )
    joints = fit_periodic(t, q, 2.0)
    press = CrankPress(1.0, 0.2, 2.5, 30.0)
    cell = Cell(
        stations=(
            Station(
                "press-1",
                None,
                None,
                Solid("press-1.upper_die", (2.5, 2.0, 0.7), None, Pose((-3.0, 0.0, 0.0))),
                press,
            ),
        ),
        neighbours=(Neighbour("left", None, Pose((-6.0, 0.0, 0.0)), 0.5),),
    )
    scene = build_scene(robot, joints, cell, 2.0)
    times = np.array([0.0, 0.7, 1.6])
    place = scene.placements(times)
    roles = [tr.role for tr in scene.tracks]
    upper = roles.index("upper_die")
    assert np.allclose(place[upper, :, 2, 3], press.underside(times, 2.0), atol=1e-12)
    assert np.allclose(place[upper, :, 0, 3], -3.0)
    # the neighbour's tool at line time t is this robot's tool at t + 0.5, moved by its base
    tool_own = [
        i for i, tr in enumerate(scene.tracks) if tr.owner == "robot" and tr.body.link == "tool"
    ][0]
    tool_nb = [
        i for i, tr in enumerate(scene.tracks) if tr.owner == "left" and tr.body.link == "tool"
    ][0]
    later = scene.placements((times + 0.5) % 2.0)
    assert np.allclose(
        place[tool_nb, :, :3, 3], later[tool_own, :, :3, 3] + [-6.0, 0.0, 0.0], atol=1e-12
    )


def test_excluded_pairs_and_per_pair_margins_are_stated():
    a = make_body("tool", "tool", "box", (1.0, 1.0, 1.0), np.eye(4))
    b = make_body("press-1.lower_die", None, "box", (1.0, 1.0, 1.0), np.eye(4))
    s = static_scene([a], [b], [np.eye(4)], [translation(1.02)])  # 0.02 m apart
    assert not sweep(s, np.linspace(0, 1, 3), 0.05).passed
    rule = PairRule("tool", "*.lower_die", 0.0, False, "on the part")
    res = sweep(s, np.linspace(0, 1, 3), 0.05, (rule,))
    assert res.passed and res.pairs[0].margin == 0.0
    res = sweep(s, np.linspace(0, 1, 3), 0.05, (PairRule("tool", "*", None, True, "x"),))
    assert res.passed and res.pairs[0].excluded


def test_sweep_agrees_with_fcls_broad_phase_managers():
    """Two methods: the sweep's per-pair minima against coal's dynamic AABB tree managers
    finding the closest pair at every sample, on the shipped example's cell."""
    from kinetime.cell.collision import manager_minimum
    from kinetime.cell.reader import read_cell
    from kinetime.method.trajectory import read_trajectory
    from kinetime.run.pipeline import retime

    example = ROOT / "examples" / "feeder5"
    cell = read_cell(example / "cell.toml")
    res = retime(read_trajectory(example / "traj.csv"), cell, robot=Robot(FEEDER5), tune=False)
    scene = res.collision.scene
    swept = sweep(scene, res.grid, cell.safety_margin, (), cell.line_period)
    closest = min(p.clearance for p in swept.pairs)
    by_managers = manager_minimum(scene, res.grid).min()
    assert closest <= by_managers + 1e-9  # the sweep also looks between samples
    assert by_managers - closest < 2e-3  # ... and finds the same closest approach


def test_interference_diagram_equals_a_per_sample_reading_of_the_hulls():
    """The highest robot hull point inside each upper die's footprint, sample by sample in plain
    numpy, against the chunked and screened diagram data."""
    from kinetime.cell.reader import read_cell
    from kinetime.method.trajectory import read_trajectory
    from kinetime.run.pipeline import retime

    example = ROOT / "examples" / "feeder5"
    cell = read_cell(example / "cell.toml")
    res = retime(read_trajectory(example / "traj.csv"), cell, robot=Robot(FEEDER5), tune=False)
    scene, inter = res.collision.scene, res.collision.interference
    ks = np.arange(0, len(res.grid), 37)
    place = scene.placements(res.grid[ks])
    for i, track in enumerate(scene.tracks):
        if track.role != "upper_die":
            continue
        half = 0.5 * track.body.size
        expected = np.full(len(ks), np.nan)
        for n in range(len(ks)):
            frame = place[i, n] @ track.body.local
            for j in scene.robot:
                body = scene.tracks[j].body
                pts = body.points @ place[j, n, :3, :3].T + place[j, n, :3, 3]
                loc = (pts - frame[:3, 3]) @ frame[:3, :3]
                inside = np.all(np.abs(loc[:, :2]) <= half[:2], axis=1)
                if inside.any():
                    expected[n] = np.nanmax([expected[n], pts[inside, 2].max()])
        got = inter[track.body.name]["robot_top"][ks]
        assert np.array_equal(np.isnan(got), np.isnan(expected))
        assert np.nanmax(np.abs(got - expected)) < 1e-12
        assert np.isfinite(expected).sum() > 5  # the robot does reach under the die
