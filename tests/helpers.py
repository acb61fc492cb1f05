"""Test helpers: the paper's case, smooth synthetic cycles, other people's URDFs."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import numpy as np

from kinetime.method.timing import DieArea, DistrictParams
from kinetime.method.trajectory import Trajectory, write_trajectory

ROOT = Path(__file__).resolve().parents[1]

#: The paper's case (METHOD.md): n_M, P_M, windows, P_S and its district parameters.
N_PAPER = 4097
P_M_PAPER = 3.75
P_S_PAPER = 5.6881
WINDOWS_PAPER = [DieArea(531, 1846), DieArea(2306, 3552)]
#: A cell file with the paper's timing and district parameters, as given (no search).
PAPER_CELL = """line_period = 5.6881
die_areas = [[531, 1846], [2306, 3552]]
tune = false
[[districts]]
sigma = 3.2
ignore = 200
[[districts]]
sigma = 1.0
"""
#: The per-channel keys of report.json that DESIGN.md promises.
METRIC_KEYS = frozenset(
    f"{m}_{when}" for m in ("f1", "f2", "a_peak", "j_peak") for when in ("before", "after")
)
PARAMS_PAPER = [DistrictParams(0.0, 3.2, 8.0, 8.0, 200), DistrictParams(0.0, 1.0, 8.0, 8.0, 0)]


def smooth_cycle(n: int = N_PAPER, period: float = P_M_PAPER, channels: int = 6) -> Trajectory:
    """A smooth periodic cycle of a few harmonics per channel, moving at every district end."""
    t = np.arange(n) * (period / n)
    w = 2 * np.pi / period
    cols = []
    for c in range(channels):
        cols.append(
            0.8 * np.sin(w * t + 0.3 * c)
            + 0.25 * np.sin(2 * w * t + 1.0 + c)
            + 0.05 * np.cos(3 * w * t + 0.5 * c)
        )
    return Trajectory(period / n, tuple(f"c{c}" for c in range(channels)), np.column_stack(cols))


def example_robot_data(relative: str) -> Path:
    """A URDF shipped by the example-robot-data package, found through its file list."""
    dist = importlib.metadata.distribution("example-robot-data")
    for f in dist.files or ():
        if str(f).replace("\\", "/").endswith(relative):
            return Path(dist.locate_file(f))
    raise FileNotFoundError(relative)


def joint_cycle(names, centre, amplitude, n=1200, period=2.4, phases=None) -> Trajectory:
    """A smooth periodic joint-space cycle: centre + amplitude * (sin + harmonic) per joint."""
    t = np.arange(n) * period / n
    w = 2 * np.pi / period
    phases = np.arange(len(names)) * 0.7 if phases is None else phases
    cols = [
        c + a * (np.sin(w * t + p) + 0.3 * np.sin(2 * w * t + 2 * p))
        for c, a, p in zip(centre, amplitude, phases, strict=True)
    ]
    return Trajectory(period / n, tuple(names), np.column_stack(cols))


def write_case(folder: Path, traj: Trajectory, cell: str) -> Path:
    path = folder / "traj.csv"
    write_trajectory(path, traj)
    (folder / "cell.toml").write_text(cell)
    return path


def feeder5_problem():
    """The shipped feeder5 example prepared (its cell, trajectory, robot and roles), and its
    cell."""
    from kinetime.cell import read_cell
    from kinetime.method.trajectory import read_trajectory
    from kinetime.robot.model import Robot
    from kinetime.robot.roles import resolve_roles
    from kinetime.run.problem import prepare
    from kinetime.run.resolve import resolve_limits

    example = ROOT / "examples" / "feeder5"
    cell = read_cell(example / "cell.toml")
    traj = read_trajectory(example / "traj.csv")
    robot = Robot(ROOT / "robots" / "feeder5.urdf")
    roles = resolve_roles(robot, traj.names, cell.redundant, cell.hold, cell.task, traj.values)
    return prepare(traj, cell, robot, roles, resolve_limits(cell, None)), cell


def _link(name: str, mass: float | None, com: float, inertia: float) -> str:
    if mass is None:
        return f'<link name="{name}"/>'
    return (
        f'<link name="{name}"><inertial><origin xyz="{com} 0 0"/><mass value="{mass}"/>'
        f'<inertia ixx="{inertia}" iyy="{inertia}" izz="{inertia}" ixy="0" ixz="0" iyz="0"/>'
        "</inertial></link>"
    )


def planar_arm(path, links, axis="0 -1 0", effort=100.0):
    """A serial arm in the x-z plane: ``links`` is [(length, mass or None, com, inertia)];
    each joint turns about ``axis`` (-y: a positive angle raises the link), the tool at the
    last link's end."""
    parts = ['<robot name="arm">', '<link name="base"/>']
    parent, offset = "base", 0.0
    for k, (length, mass, com, inertia) in enumerate(links, start=1):
        parts.append(_link(f"link{k}", mass, com, inertia))
        parts.append(
            f'<joint name="j{k}" type="revolute"><parent link="{parent}"/>'
            f'<child link="link{k}"/><origin xyz="{offset} 0 0"/><axis xyz="{axis}"/>'
            f'<limit lower="-3" upper="3" effort="{effort}" velocity="10"/></joint>'
        )
        parent, offset = f"link{k}", length
    parts.append('<link name="tool"/>')
    parts.append(
        f'<joint name="tool_joint" type="fixed"><parent link="{parent}"/><child link="tool"/>'
        f'<origin xyz="{offset} 0 0"/></joint></robot>'
    )
    path.write_text("\n".join(parts))
    from kinetime.robot.model import Robot

    return Robot(path, tool="tool")


def one_line_exit_2(argv, capsys, starts: str = "kinetime: error: ") -> str:
    """``kinetime argv`` exits 2 with one line on stderr beginning ``starts``; that line."""
    from kinetime.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(starts)
    return err
