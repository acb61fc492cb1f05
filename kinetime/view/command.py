"""``kinetime view``: read a retimed cycle (and the original) and replay it with its cell."""

from __future__ import annotations

import argparse
import math
import os
import stat
import sys
from dataclasses import replace
from pathlib import Path

from ..cell import Cell, read_cell
from ..cell.scene import build_scene
from ..errors import ConfigError
from ..files import check_not_an_input, shown, write_text_atomic
from ..method.spline import fit_periodic, winding
from ..method.trajectory import read_trajectory
from ..robot.model import Robot
from ..run.resolve import apply_overrides, resolve_robot
from .page import PAGE_MARK
from .replay import Player, build_replay, load, standalone_html
from .server import check_host, start_server, stop


def view(args: argparse.Namespace) -> int:
    """``kinetime view``: serve the replay live until Ctrl-C (or ``--seconds``), or write it
    as one standalone page (``--html``)."""
    _check_seconds(args.seconds)
    cell_path = _cell_path(args)
    cell = read_cell(cell_path) if cell_path is not None else Cell()
    inputs = [args.urdf, args.retimed, args.original, *cell_inputs(cell)]
    _check_where(args, inputs)
    return show(view_replay(args), args)


def view_line(args: argparse.Namespace) -> int:
    """``kinetime view --line DIR``: every press and robot of a line at once, on the line clock,
    from the folder ``kinetime line`` wrote; live, or one standalone page (``--html``).

    Args:
        args: ``line`` (the folder, a Path), ``html`` (Path or None), ``host``, ``seconds``
            (None: until Ctrl-C) and ``package_dir`` (list of Paths), as for :func:`view`.
    """
    from .line import line_inputs, line_replay

    _check_seconds(args.seconds)
    package_dirs = tuple(args.package_dir or ())
    if args.html is not None:
        _check_where(args, line_inputs(args.line))
    else:
        _check_where(args, [])
    return show(line_replay(args.line, package_dirs), args)


def _check_where(args: argparse.Namespace, inputs: list) -> None:
    """Up front: the page's path (with ``--html``), else the live viewer's ``--host``."""
    if args.html is not None:
        check_page_path(args.html, inputs)
    else:
        check_host(args.host)


def cell_inputs(cell: Cell) -> list[Path]:
    """The files a cell names: itself, its limits file, its die meshes, its neighbours' URDFs."""
    files = [cell.path, cell.limits]
    for st in cell.stations:
        files += [d.mesh for d in (st.lower_die, st.upper_die) if d is not None]
    files += [nb.urdf for nb in cell.neighbours]
    return [Path(f) for f in files if f is not None]


def _check_seconds(seconds: float | None) -> None:
    if seconds is not None and not (math.isfinite(seconds) and seconds > 0):
        raise ConfigError(f"{seconds} must be a positive number of seconds", "--seconds")


def check_page_path(path: Path, inputs: list) -> None:
    """The standalone page's path: a new file, or a page kinetime wrote before, in a folder
    that can be written, and none of ``inputs``.

    Raises:
        ConfigError: a folder, a link, a file that is not a kinetime page, an input, a name
            too long, or a folder that cannot be written (read-only, not a folder).
    """
    path = Path(path)
    try:
        check_not_an_input(path, inputs, "--html")
        if os.path.lexists(path):
            _check_old_page(path)
        _check_page_folder(path)
    except OSError as exc:
        reason = exc.strerror.lower() if exc.strerror else type(exc).__name__
        raise ConfigError(
            f"= {shown(path)} cannot be written ({reason}); choose another file", "--html"
        ) from None


def _check_old_page(path: Path) -> None:
    """An existing file at the page's path is replaced only if it is a kinetime page."""
    st = os.lstat(path)
    if stat.S_ISDIR(st.st_mode):
        example = shown(path / "replay.html")
        raise ConfigError(f"= {shown(path)} is a folder; give a file, e.g. {example}", "--html")
    if stat.S_ISLNK(st.st_mode):
        raise ConfigError(
            f"= {shown(path)} is a symbolic link; give the file itself or a new name", "--html"
        )
    head = b""
    if stat.S_ISREG(st.st_mode):
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
        try:
            head = os.read(fd, 512)
        finally:
            os.close(fd)
    if PAGE_MARK not in head:
        raise ConfigError(
            f"= {shown(path)} exists and is not a page kinetime wrote, so it is not replaced; "
            "give a new file name, or remove that file",
            "--html",
        )


def _check_page_folder(path: Path) -> None:
    """The nearest existing folder above the page must be a folder this user can write, with
    room in a file name for the temporary file beside the page."""
    from ..stage_files import name_max

    folder = path.absolute().parent
    while not os.path.lexists(folder):
        folder = folder.parent
    if not folder.is_dir():
        raise ConfigError(f"= {shown(path)}: {shown(folder)} is not a folder", "--html")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ConfigError(
            f"= {shown(path)}: the folder {shown(folder)} cannot be written (read-only or no "
            "permission); choose another file",
            "--html",
        )
    longest = name_max(folder) - 14  # the temporary ".<name>.XXXXXXXX.tmp" beside it
    if len(os.fsencode(path.absolute())) + 14 >= os.pathconf(folder, "PC_PATH_MAX"):
        raise ConfigError(f"= {shown(path)}: the path is too long; choose a shorter one", "--html")
    if len(os.fsencode(path.name)) > longest:
        raise ConfigError(
            f"= {shown(path)}: the name is longer than the {longest} bytes this file system "
            "allows for it; choose a shorter one",
            "--html",
        )


def show(replay, args: argparse.Namespace) -> int:
    """Write ``replay`` as one page to ``args.html``, or serve it live on ``args.host`` until
    Ctrl-C (or ``args.seconds``); returns the exit code."""
    if args.html is not None:
        try:
            write_text_atomic(args.html, standalone_html(replay))
        except OSError as exc:
            reason = exc.strerror.lower() if exc.strerror else type(exc).__name__
            raise ConfigError(
                f"= {shown(args.html)} could not be written ({reason}); choose another file",
                "--html",
            ) from None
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
    from ..run.problem import cycle_joints
    from ..run.resolve import cell_roles

    traj = read_trajectory(path)
    q = cycle_joints(traj, cell, robot, cell_roles(robot, traj, cell))
    spline = original_spline(q, traj.dt, winding(q, robot.angular()))
    bare = replace(cell, stations=(), neighbours=(), pairs=())
    return build_scene(robot, spline, bare, traj.period), traj.period
