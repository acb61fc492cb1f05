"""Other people's arms (example-robot-data) in a cell of two presses, as a new user writes it.

Each case is a press-tending cycle (wait, press i-1: in, down, pick, up, out; swing; press i the
same; back) built from joint via points; the die areas run from the stop above each die to the
stop after the pick. The cell names the tool as the URDF spells it, has two stations with box dies
and crank presses (each at its top dead centre mid die area) and no ``hold`` table. Each run
must exit 0 with standards I-III, and the test measures, by its own FK at the die-area samples'
new times (Eq. (1)-(8) from report.json), that the tool moved there by at most 10 mm / 0.01 rad.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass

import numpy as np
import pytest
from helpers import ROOT, example_robot_data
from scipy.interpolate import make_interp_spline
from scipy.spatial.transform import Rotation
from scipy.special import ndtr

from kinetime.allocation.convex import StretchShape
from kinetime.allocation.warp import WarpShape
from kinetime.cli import main
from kinetime.method.timing import DieArea, DistrictParams, plan_timing
from kinetime.method.trajectory import Trajectory, read_trajectory, write_trajectory
from kinetime.robot.model import Robot

sys.path.insert(0, str(ROOT / "examples"))
from cycles import hermite_cycle, smooth_cycle  # noqa: E402

#: The cycle's samples, period [s] and line period [s].
N, PERIOD, LINE_PERIOD = 1600, 4.0, 4.8
#: Where the via points fall [samples]: wait, then per press: above the die (the die area's
#: start), down, the pick, up (the die area's end); the swing passes the wait pose.
VIA = {"wait": 0, "above": 200, "down": 300, "up": 400, "out": 500, "mid": 800}
DIE_AREAS = [(200, 500), (1000, 1300)]
#: The largest move of the tool inside the die areas [m] and [rad].
MAX_DIE_MOVE = (0.01, 0.01)
#: Output step [s]: few output samples keep the mesh collision sweep short.
OUTPUT_DT = "0.02"


@dataclass(frozen=True)
class Case:
    """An arm, its tool as the URDF names it, its via points and its two stations.

    Attributes:
        urdf: path inside example-robot-data.
        tool: the tool frame's name ("" for the default).
        vias: name -> joint values of the arm's joints (``arm``) at the via points: wait,
            above_a, pick_a, above_b, pick_b.
        arm: the joints the CSV names (joint form) or the redundant ones (task form).
        die: lower die centres (x, y, z) [m] of press i-1 and press i, and the box size [m].
        press: upper die's top (underside at top dead centre) [m], stroke [m].
        task: the task channels of task-form input (with the ``arm`` columns), or () for joints.
        extra: further cell lines (the margin, a redundant joint).
    """

    urdf: str
    tool: str
    vias: dict
    arm: tuple[str, ...]
    die: tuple
    press: tuple[float, float]
    task: tuple[str, ...] = ()
    extra: str = ""


def cycle(case: Case, robot: Robot) -> np.ndarray:
    """Every joint over the cycle, shape (N, n_joints): the vias joined smoothly."""
    names = list(robot.joint_names)
    base = robot.neutral_values()

    def full(v):
        q = base.copy()
        q[[names.index(n) for n in case.vias["names"]]] = v
        return q

    v = case.vias
    plan = [
        (VIA["wait"], v["wait"], False),
        (VIA["above"], v["above_a"], True),
        (VIA["down"], v["pick_a"], True),
        (VIA["up"], v["pick_a"], True),
        (VIA["out"], v["above_a"], True),
        (VIA["mid"], v["wait"], False),
        (VIA["above"] + 800, v["above_b"], True),
        (VIA["down"] + 800, v["pick_b"], True),
        (VIA["up"] + 800, v["pick_b"], True),
        (VIA["out"] + 800, v["above_b"], True),
    ]
    knots = np.array([p[0] for p in plan], dtype=float)
    values = np.array([full(np.asarray(p[1], dtype=float)) for p in plan])
    dwell = np.array([p[2] for p in plan])
    return smooth_cycle(hermite_cycle(knots, values, dwell, np.arange(N, dtype=float), N), 12.0)


STATION = """
[[stations]]
name = "{name}"
[stations.lower_die]
size = [{sx}, {sy}, {sz}]
center = [{x}, {y}, {z}]
[stations.upper_die]
size = [{sx}, {sy}, {sz}]
center_xy = [{x}, {y}]
[stations.press]
kind = "crank"
stroke = {stroke}
rod_ratio = 0.2
top = {top}
phase_deg = {phase}
"""


def phases() -> list[float]:
    """Crank angles at t = 0 [deg] putting each press's top dead centre mid die area (in line
    time, with the default district parameters), as a user reads them off a first run."""
    timing = plan_timing(
        N, PERIOD / N, LINE_PERIOD, [DieArea(*w) for w in DIE_AREAS], [DistrictParams()] * 2
    )
    mids = [0.5 * (timing.times[a] + timing.times[b]) for a, b in DIE_AREAS]
    return [round(float(-360.0 * t / LINE_PERIOD) % 360.0, 1) for t in mids]


def write_case(case: Case, folder) -> tuple:
    urdf = example_robot_data(case.urdf)
    robot = Robot(urdf, case.tool or None)
    q = cycle(case, robot)
    if case.task:
        pos, rot = robot.tool_poses(q)
        rpy = np.unwrap(Rotation.from_matrix(rot).as_euler("xyz"), axis=0)
        channels = ("x", "y", "z", "roll", "pitch", "yaw")
        task = dict(zip(channels, np.column_stack([pos, rpy]).T, strict=True))
        cols = [task[c] for c in case.task] + [q[:, robot.joint_names.index(n)] for n in case.arm]
        traj = Trajectory(PERIOD / N, (*case.task, *case.arm), np.column_stack(cols))
    else:
        traj = Trajectory(
            PERIOD / N, case.arm, q[:, [robot.joint_names.index(n) for n in case.arm]]
        )
    write_trajectory(folder / "traj.csv", traj)
    (*centres, size), (top, stroke) = case.die, case.press
    stations = "".join(
        STATION.format(
            name=f"press-{k + 1}",
            x=c[0],
            y=c[1],
            z=c[2],
            sx=size[0],
            sy=size[1],
            sz=size[2],
            top=top,
            stroke=stroke,
            phase=ph,
        )
        for k, (c, ph) in enumerate(zip(centres, phases(), strict=True))
    )
    windows = ", ".join(f"[{a}, {b}]" for a, b in DIE_AREAS)
    tool = f'tool = "{case.tool}"\n' if case.tool else ""
    # the synthetic cycles move some joints faster than their URDF's velocity (the Kinova's
    # 0.63 rad/s): lifted, as these cases are about the URDFs' frames, joints and meshes
    free = "".join(f"  {j}: {{has_velocity_limits: false}}\n" for j in robot.joint_names)
    (folder / "limits.yaml").write_text("joint_limits:\n" + free)
    (folder / "cell.toml").write_text(
        f"line_period = {LINE_PERIOD}\ndie_areas = [{windows}]\n{tool}{case.extra}\n"
        f'limits = "limits.yaml"\n{stations}'
    )
    return urdf, robot, q


def new_times(doc: dict) -> np.ndarray:
    """Every original sample's new time [s] by Eq. (1)-(8), from report.json's districts."""
    n, dt = doc["period"]["samples"], doc["period"]["dt"]
    intervals = np.full(n, dt)
    for d in doc["districts"]:
        k, start = d["intervals"], d["start"]
        if d["allocation"] == "warp":  # the search chose the path-exact warp there
            w = WarpShape(tuple(d["warp"]), d["order"]).weights(k)
        elif d["allocation"] == "convex":  # ... or the convex stretch
            w = StretchShape(tuple(d["shape"])).weights(k)
        else:  # Eq. (5), (7) by hand
            x = -d["t_i"] + np.arange(k + 1) * (d["t_i"] + d["t_j"]) / k
            cdf = ndtr((x - d["mu"]) / d["sigma"])
            w = np.diff(cdf) / (cdf[-1] - cdf[0])
        intervals[(start + np.arange(k)) % n] = dt + d["extra_time"] * w
    return np.concatenate([[0.0], np.cumsum(intervals)[:-1]])


def die_area_move(robot: Robot, q: np.ndarray, out, doc: dict) -> tuple[float, float]:
    """The largest change of the tool's position [m] and orientation [rad] at the die-area
    samples: FK of the original joints against FK of the retimed joints at the new times."""
    result = read_trajectory(out / "retimed.csv")
    grid = np.append(result.times, doc["period"]["retimed"])
    joints = result.select(robot.joint_names).values
    spline = make_interp_spline(grid, np.vstack([joints, joints[:1]]), k=5, bc_type="periodic")
    samples = np.concatenate([np.arange(a, b + 1) for a, b in DIE_AREAS])
    p0, r0 = robot.tool_poses(q[samples])
    p1, r1 = robot.tool_poses(spline(new_times(doc)[samples]))
    turn = Rotation.from_matrix(np.einsum("nji,njk->nik", r0, r1)).magnitude()
    return float(np.linalg.norm(p1 - p0, axis=1).max()), float(turn.max())


KINOVA = tuple(f"j2s6s200_joint_{k}" for k in range(1, 7))
BAXTER_LEFT = ("left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2")

CASES = {
    # Unitree Z1: collision meshes; its tool flange is a fixed joint and a link both named
    # gripperStator; the jaw joint jointGripper is not in the CSV (held at its neutral value)
    "z1": Case(
        "z1_description/urdf/z1.urdf",
        "gripperStator",
        {
            "names": ("joint1", "joint2", "joint3", "joint4", "joint5", "joint6"),
            "wait": [1.5708, 1.6755, -1.6056, 0.9301, 0.0, 0.0],
            "above_a": [2.3562, 1.8817, -1.6548, 0.7731, 0.0, 0.0],
            "pick_a": [2.3562, 1.9348, -1.2809, 0.3462, 0.0, 0.0],
            "above_b": [0.7854, 1.8817, -1.6548, 0.7731, 0.0, 0.0],
            "pick_b": [0.7854, 1.9348, -1.2809, 0.3462, 0.0, 0.0],
        },
        ("joint1", "joint2", "joint3", "joint4", "joint5", "joint6"),
        ((-0.35, 0.35, 0.0), (0.35, 0.35, 0.0), (0.2, 0.2, 0.06)),
        (0.6, 0.45),
        extra="safety_margin = 0.01",
    ),
    # SO-100 desk arm, 5 axes: the joint "gripper" drives the jaw and the link "gripper" is the
    # tool; position-only task with the wrist joints redundant (task-form input)
    "so100": Case(
        "so_arm_description/urdf/so100.urdf",
        "gripper",
        {
            "names": ("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll"),
            "wait": [0.0, 1.3966, -1.2709, 0.6, 0.0],
            "above_a": [-0.6594, 1.9246, -1.5231, 1.0, 0.0],
            "pick_a": [-0.6594, 2.331, -1.5763, 1.1, 0.0],
            "above_b": [0.6594, 1.9246, -1.5231, 1.0, 0.0],
            "pick_b": [0.6594, 2.331, -1.5763, 1.1, 0.0],
        },
        ("wrist_flex", "wrist_roll"),
        ((-0.12, -0.22, 0.0), (0.12, -0.22, 0.0), (0.1, 0.1, 0.04)),
        (0.5, 0.35),
        task=("x", "y", "z"),
        extra='task = ["x", "y", "z"]\nredundant = ["wrist_flex", "wrist_roll"]\n'
        "safety_margin = 0.005",
    ),
    # Kinova Gen2 (j2s6s200): continuous joints, collision meshes, no tool named: the default
    # is the end effector link, not a finger tip (the fingers hang off fixed joints)
    "kinova": Case(
        "kinova_description/robots/kinova.urdf",
        "",
        {
            "names": KINOVA,
            "wait": [-0.0178, 2.9283, 4.9562, 0.0, 2.8, 0.0],
            "above_a": [-0.5572, 2.6947, 4.8811, 0.0, 2.8, 0.0],
            "pick_a": [-0.5572, 2.5019, 4.847, 0.0, 2.8, 0.0],
            "above_b": [0.5236, 2.6947, 4.8811, 0.0, 2.8, 0.0],
            "pick_b": [0.5236, 2.5019, 4.847, 0.0, 2.8, 0.0],
        },
        KINOVA,
        ((-0.3, 0.48, 0.03), (0.3, 0.48, 0.03), (0.2, 0.2, 0.06)),
        (0.75, 0.55),
        extra="safety_margin = 0.01",
    ),
    # Baxter, dual-arm: the left arm in 6-D task form with left_e0 redundant; the head, the
    # right arm and the fingers are off the tool's chain and held without a hold table
    "baxter": Case(
        "baxter_description/urdf/baxter.urdf",
        "left_gripper",
        {
            "names": BAXTER_LEFT,
            "wait": [-0.1807, -0.9302, 0.0, 1.7349, 0.4624, 0.2211, -0.605],
            "above_a": [0.1788, -0.7589, 0.08, 1.56, -0.0636, 0.1952, 0.0814],
            "pick_a": [0.18, -0.5891, 0.08, 1.4925, -0.1395, 0.0934, 0.1589],
            "above_b": [-0.5508, -0.6508, -0.08, 1.3272, 0.5621, 0.4159, -0.8698],
            "pick_b": [-0.5524, -0.4889, -0.08, 1.2558, 0.6973, 0.3432, -1.0165],
        },
        ("left_e0",),
        ((0.55, 0.95, -0.16), (0.9, 0.55, -0.16), (0.25, 0.25, 0.06)),
        (0.55, 0.5),
        task=("x", "y", "z", "roll", "pitch", "yaw"),
        extra='redundant = ["left_e0"]\nsafety_margin = 0.01',
    ),
}


def run_case(tmp_path, name: str) -> tuple[int, dict, tuple[float, float]]:
    case = CASES[name]
    urdf, robot, q = write_case(case, tmp_path)
    out = tmp_path / "out"
    traj = str(tmp_path / "traj.csv")
    code = main(
        ["retime", str(urdf), traj, "--out", str(out), "-q", "--no-plots", "--dt", OUTPUT_DT]
    )
    doc = json.loads((out / "report.json").read_text())
    moved = die_area_move(Robot(urdf, doc["robot"]["tool"]), q, out, doc)
    return code, doc, moved


#: What each report must say: the tool, the joints held (off the chain, or not in the CSV),
#: and the links not checked for collision (visual but no collision geometry).
EXPECT = {
    "z1": ("gripperStator", {"jointGripper"}, ["link01", "link05"]),
    "so100": ("gripper", {"gripper"}, ["gripper", "jaw"]),
    "kinova": ("j2s6s200_end_effector", set(), []),
    "baxter": (
        "left_gripper",
        {"head_pan", "l_gripper_l_finger_joint", "l_gripper_r_finger_joint"}
        | {f"right_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")}
        | {"r_gripper_l_finger_joint", "r_gripper_r_finger_joint"},
        ["display"]
        + [f"{side}_hand_{s}_link" for side in ("right", "left") for s in ("camera", "range")]
        + ["right_hand_accelerometer_link", "left_hand_accelerometer_link"],
    ),
}


#: The joints whose torque the original cycle already drives past the URDF's effort: Baxter's
#: shoulders s1 (50 N m) holding the arms out against gravity (the right arm held, the left
#: moving; the real arm's s1 gravity spring, which the URDF does not model, would carry part of
#: that). Standard III fails on them; the report flags the original's excess.
OVER_EFFORT = {"baxter": {"left_s1", "right_s1"}}


@pytest.mark.parametrize("name", list(CASES))
def test_real_arm_in_a_two_press_cell(tmp_path, name):
    code, doc, (metres, radians) = run_case(tmp_path, name)
    tool, held, unchecked = EXPECT[name]
    assert doc["robot"]["tool"] == tool
    assert set(doc["robot"]["held"]) == held
    assert sorted(doc["collision"]["unchecked_links"]) == sorted(unchecked)
    failing = {k: v.get("failing") for k, v in doc["standards"].items()}
    over = OVER_EFFORT.get(name, set())
    assert code == (1 if over else 0), failing
    assert set(doc["standards"]) == {"I", "II", "III"}
    assert doc["standards"]["I"]["pass"] and doc["standards"]["II"]["pass"]
    assert set(failing["III"]) == {f"{joint}.effort" for joint in over}
    assert all(doc["dynamics"]["joints"][joint]["original_exceeds"] for joint in over)
    assert doc["standards"]["II"]["min_clearance"] > 0
    assert metres <= MAX_DIE_MOVE[0] and radians <= MAX_DIE_MOVE[1], (metres, radians)
    assert doc["ik"]["failures"] == 0 and doc["ik"]["max_error"] <= doc["ik"]["tolerance"]
