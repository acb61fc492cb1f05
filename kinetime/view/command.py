"""``kinetime view``: read a retimed cycle (and the original) and replay it with its cell."""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace

from ..cell import Cell, read_cell
from ..cell.scene import build_scene
from ..errors import ConfigError
from ..files import check_not_an_input, write_text_atomic
from ..method.spline import fit_periodic, winding
from ..method.trajectory import read_trajectory
from ..robot.model import Robot
from ..run.resolve import apply_overrides, resolve_robot
from .replay import Player, build_replay, load, standalone_html
from .server import start_server, stop


def view(args: argparse.Namespace) -> int:
    """``kinetime view``: serve the replay live until Ctrl-C (or ``--seconds``), or write it
    as one standalone page (``--html``)."""
    _check_seconds(args.seconds)
    if args.html is not None:
        inputs = [args.urdf, args.retimed, args.original, _cell_path(args)]
        check_page_path(args.html)
        check_not_an_input(args.html, inputs, "--html")
    return show(view_replay(args), args)


def view_line(args: argparse.Namespace) -> int:
    """``kinetime view --line DIR``: every press and robot of a line at once, on the line clock,
    from the folder ``kinetime line`` wrote; live, or one standalone page (``--html``).

    Args:
        args: ``line`` (the folder, a Path), ``html`` (Path or None), ``host``, ``seconds``
            (None: until Ctrl-C) and ``package_dir`` (list of Paths), as for :func:`view`.
    """
    from .line import line_replay, read_line_folder

    _check_seconds(args.seconds)
    package_dirs = tuple(args.package_dir or ())
    if args.html is not None:
        check_page_path(args.html)
        check_not_an_input(args.html, read_line_folder(args.line).inputs, "--html")
    return show(line_replay(args.line, package_dirs), args)


def _check_seconds(seconds: float | None) -> None:
    if seconds is not None and not (math.isfinite(seconds) and seconds > 0):
        raise ConfigError(f"{seconds} must be a positive number of seconds", "--seconds")


def check_page_path(path) -> None:
    """The standalone page's path must name a file (a missing one is written)."""
    if path.is_dir():
        example = path / "replay.html"
        raise ConfigError(f"= {path} is a folder; give a file, e.g. {example}", "--html")


def show(replay, args: argparse.Namespace) -> int:
    """Write ``replay`` as one page to ``args.html``, or serve it live on ``args.host`` until
    Ctrl-C (or ``args.seconds``); returns the exit code."""
    if args.html is not None:
        write_text_atomic(args.html, standalone_html(replay))
        print(f"kinetime: wrote {args.html}")
        return 0
    vis = start_server(args.host)
    try:
        load(vis, replay)
        print(f"kinetime: viewer at {vis.url()} (Ctrl-C stops it)", flush=True)
        player = Player(replay, lambda path, tf: vis[path].set_transform(tf))
        player.run(args.seconds)
    except KeyboardInterrupt:
        print("kinetime: stopped", file=sys.stderr)
    finally:
        stop(vis)
    return 0


def view_replay(args: argparse.Namespace):
    """The replay ``kinetime view`` shows: the retimed cycle in its cell (the cell's tool, base
    and roles resolved as ``kinetime retime`` does), and the original as a ghost if given."""
    cell_path = _cell_path(args)
    cell = read_cell(cell_path) if cell_path is not None else Cell()
    cell = apply_overrides(cell, tool=args.tool)
    robot = resolve_robot(args.urdf, cell, tuple(args.package_dir))
    retimed = read_trajectory(args.retimed)
    missing = [j for j in robot.joint_names if j not in retimed.names]
    if missing:
        raise ConfigError(
            f"has no column for joint(s) {', '.join(missing)}; give the retimed.csv that "
            "kinetime retime wrote for this robot",
            str(args.retimed),
        )
    period = float(cell.line_period) if cell.line_period else retimed.period
    q = retimed.select(robot.joint_names).values
    joints = fit_periodic(retimed.times, q, period, winding(q, robot.angular()))
    scene = build_scene(robot, joints, cell, period)
    ghost = None
    if args.original is not None:
        ghost = original_scene(robot, args.original, cell)
    return build_replay(scene, period, ghost=ghost)


def _cell_path(args: argparse.Namespace):
    """``--cell``, else the cell.toml beside the original, else None."""
    if args.cell is None and args.original is not None:
        beside = args.original.parent / "cell.toml"
        return beside if beside.is_file() else None
    return args.cell


def original_scene(robot: Robot, path, cell: Cell):
    """The original cycle's robot alone (a ghost), with its period P_M [s]."""
    from ..method.refit import original_spline
    from ..robot.ik import IKSolver
    from ..robot.roles import resolve_roles
    from ..run.problem import original_joints

    traj = read_trajectory(path)
    roles = resolve_roles(robot, traj.names, cell.redundant, cell.hold, cell.task)
    q = original_joints(traj, robot, roles, IKSolver.for_roles(robot, roles), cell.ik_seed)
    spline = original_spline(q, traj.dt, winding(q, robot.angular()))
    bare = replace(cell, stations=(), neighbours=(), pairs=())
    return build_scene(robot, spline, bare, traj.period), traj.period
