"""One ``kinetime retime`` run's inputs, gathered from the command line and the cell file.

Everything is read and checked here, before any stage runs or any file is written.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..allocation.registry import DEFAULT_ALLOCATION
from ..cell import Cell, read_cell
from ..errors import ConfigError, KinetimeError
from ..files import check_not_an_input
from ..method.limits import read_limits_file
from ..method.timing import DieArea
from ..method.trajectory import MAX_SAMPLES, MIN_SAMPLES, Trajectory, read_trajectory
from ..ros.options import Exports, exports_from_args
from .inputs import resolve_robot_inputs
from .resolve import apply_overrides, output_step, require_line_period, resolve_limits


@dataclass(frozen=True)
class Job:
    """A checked retime request.

    Attributes:
        trajectory_path: the input CSV (never modified).
        trajectory: its cycle.
        cell: the cell file's content, command-line overrides applied.
        urdf: the robot, or None for the robot-free form.
        dt: output step [s], or None for the input's.
        limits: name -> {"a_max", "j_max"} from ``--limits``, else the cell's file (read here,
            once), else None.
        out_dir: where the outputs go.
        package_dirs: where ``package://`` URIs resolve.
        allocation: a registered allocation's name (``--allocation``; default "best").
        max_samples: the most input or output samples (``--max-samples``).
        robot: the :class:`~kinetime.robot.Robot` loaded from ``urdf`` (its tool, base),
            or None.
        roles: its joints' roles for the trajectory (checked), or None.
        exports: the ROS 2 and controller outputs to write (:mod:`~kinetime.ros`).
        notes: what the user should know about them (a controller file's drift).
    """

    trajectory_path: Path
    trajectory: Trajectory
    cell: Cell
    urdf: Path | None
    dt: float | None
    limits: dict[str, dict[str, float]] | None
    out_dir: Path
    package_dirs: tuple[Path, ...] = ()
    allocation: str = DEFAULT_ALLOCATION
    max_samples: int = MAX_SAMPLES
    robot: object = None
    roles: object = None
    exports: Exports = Exports()
    notes: tuple[str, ...] = ()

    def run(self, progress: Callable[[str], None] = lambda _m: None):
        """Run every stage; returns a :class:`~kinetime.run.result.RetimeResult`."""
        from .pipeline import retime

        try:
            return retime(
                self.trajectory,
                self.cell,
                robot=self.robot if self.robot is not None else self.urdf,
                roles=self.roles,
                dt=self.dt,
                limits=self.limits,
                allocation=self.allocation,
                package_dirs=self.package_dirs,
                max_samples=self.max_samples,
                progress=progress,
            )
        except KinetimeError as exc:  # "the trajectory" (or no input named) is this file
            raise exc.naming(str(self.trajectory_path)) from None


def parse_die_area(text: str) -> DieArea:
    """``"531:1846"`` -> DieArea(531, 1846)."""
    try:
        enter, exit_ = (int(v) for v in text.split(":"))
    except ValueError:
        raise ConfigError(
            f"{text!r} is not START:END with two whole sample indices, e.g. --die-area 531:1846",
            "--die-area",
        ) from None
    return DieArea(enter, exit_)


def job_from_args(args: argparse.Namespace) -> Job:
    """Read the inputs the command line names and check them together."""
    if len(args.inputs) > 2:
        raise ConfigError(
            f"{len(args.inputs)} inputs given ({', '.join(args.inputs)}), expected [URDF] "
            "TRAJ.csv: at most one URDF and one trajectory; retime each trajectory in its own run",
            "kinetime retime",
        )
    urdf = Path(args.inputs[0]) if len(args.inputs) == 2 else None
    traj_path = Path(args.inputs[-1])
    if urdf is not None:
        from ..robot.model import check_urdf_path

        check_urdf_path(urdf)
    max_samples = _max_samples(args)
    exports = exports_from_args(args)
    trajectory = read_cycle(traj_path, max_samples, getattr(args, "topic", None))
    cell, from_line = _cell(args, traj_path)
    step = output_step(trajectory, cell, args.dt, max_samples)  # cheap checks before any stage
    limits_path = getattr(args, "limits", None)
    limits = resolve_limits(cell, read_limits_file(limits_path) if limits_path else None)
    package_dirs = tuple(getattr(args, "package_dir", []) or [])
    if from_line is not None:  # a line's robot: its URDF and the line's package_dirs
        urdf = urdf if urdf is not None else from_line[0]
        package_dirs += tuple(from_line[1])
    if getattr(args, "html", False) and urdf is None:
        raise ConfigError("a replay needs a robot: give the URDF before the trajectory", "--html")
    for folder in package_dirs:
        if not Path(folder).is_dir():
            raise ConfigError(f"{str(folder)!r} is not a folder", "--package-dir")
    try:  # every input loaded and checked: the robot's, the neighbours', the dies', the rules
        found = resolve_robot_inputs(trajectory, cell, urdf, package_dirs)
    except KinetimeError as exc:
        if args.die_area and exc.source == "die_areas":  # the windows the command line gave
            exc.source, exc.args = "--die-area", (f"--die-area: {exc.message}",)
        raise exc.naming(str(traj_path)) from None
    out_dir = args.out if args.out is not None else traj_path.with_name(traj_path.stem + "-retimed")
    if out_dir.resolve() == traj_path.parent.resolve():
        raise ConfigError("the output folder is the input's folder; choose another --out", "--out")
    inputs = _input_files(traj_path, urdf, cell, limits_path) + list(found.files)
    check_not_an_input(out_dir, inputs + list(package_dirs), "--out")
    rows = round(require_line_period(cell) / step)
    notes = _export_notes(exports, trajectory, found.robot, cell, rows)
    return Job(
        trajectory_path=traj_path,
        trajectory=trajectory,
        cell=cell,
        urdf=urdf,
        dt=args.dt,
        limits=limits,
        out_dir=out_dir,
        package_dirs=package_dirs,
        allocation=getattr(args, "allocation", None) or DEFAULT_ALLOCATION,
        max_samples=max_samples,
        robot=found.robot,
        roles=found.roles,
        exports=exports,
        notes=notes,
    )


def _export_notes(
    exports: Exports, trajectory: Trajectory, robot, cell: Cell, rows: int
) -> tuple[str, ...]:
    """The ROS 2 and controller outputs checked against the run (see
    :func:`~kinetime.ros.write.check_exports`), loading them only when asked for."""
    if not exports.any:
        return ()
    from ..ros.write import check_exports

    joints = robot.joint_names if robot is not None else None
    return check_exports(exports, trajectory.names, joints, require_line_period(cell), rows)


def read_cycle(path: Path, max_samples: int, topic: str | None = None) -> Trajectory:
    """The input cycle: a ROS 2 bag (a rosbag2 folder or an ``.mcap`` file, its ``topic``;
    :mod:`~kinetime.ros.bag_reader`), else a trajectory CSV (any ``.csv`` path)."""
    suffix = path.suffix.lower()
    if suffix == ".mcap" or (suffix != ".csv" and path.is_dir()):
        from ..ros.bag_reader import read_bag

        return read_bag(path, topic, max_samples)
    if topic is not None:
        raise ConfigError(f"reads a ROS 2 bag, and {path} is a CSV; drop --topic", "--topic")
    return read_trajectory(path, max_samples)


def _max_samples(args: argparse.Namespace) -> int:
    """``--max-samples`` (default MAX_SAMPLES), at least MIN_SAMPLES."""
    given = getattr(args, "max_samples", None)
    max_samples = MAX_SAMPLES if given is None else given
    if max_samples < MIN_SAMPLES:
        raise ConfigError(
            f"= {max_samples} must be at least {MIN_SAMPLES} (default {MAX_SAMPLES})",
            "--max-samples",
        )
    return max_samples


def _cell(args: argparse.Namespace, traj_path: Path) -> tuple[Cell, tuple | None]:
    """The cell file (or a line's robot's cell) with the command line's overrides, and for a
    line's robot its URDF and the line's package_dirs (else None)."""
    cell_path = args.cell if args.cell is not None else traj_path.parent / "cell.toml"
    from_line = None
    if getattr(args, "robot", None) is not None or (args.cell is not None and _is_line(cell_path)):
        cell, *from_line = line_robot_cell(cell_path, getattr(args, "robot", None))
    elif args.cell is not None or cell_path.is_file():
        cell = read_cell(cell_path)
    else:
        cell = Cell()
    cell = apply_overrides(
        cell,
        line_period=args.line_period,
        die_areas=[parse_die_area(a) for a in args.die_area or ()],
        tune=False if getattr(args, "no_tune", False) else None,
        redundant=_names(getattr(args, "redundant", None)),
        tool=getattr(args, "tool", None),
        task=_names(getattr(args, "task", None)),
    )
    require_line_period(cell, str(cell_path))
    return cell, from_line


def _is_line(path: Path) -> bool:
    from ..line.reader import is_line_file

    return is_line_file(path)


def line_robot_cell(path: Path, name: str | None) -> tuple[Cell, Path, tuple[Path, ...]]:
    """One robot's cell from a line file (``--cell line.toml --robot NAME``): its presses,
    settings and the line's period ("auto": the slowest robot's own); its URDF, and the line's
    ``package_dirs``."""
    from ..cell.toml import load_toml
    from ..line.reader import read_line
    from ..line.run import line_period, own_periods

    if "robots" not in load_toml(Path(path), "no such line file; give --cell LINE.toml"):
        raise ConfigError(f"{path} is not a line file (no [[robots]]); drop --robot", "--robot")
    line = read_line(path)
    names = [r.name for r in line.robots]
    if name not in names:
        given = f"{name!r} is not one of its robots" if name else "is a line file"
        raise ConfigError(
            f"{given}: name the robot with --robot NAME ({', '.join(names)})", str(path)
        )
    robot = line.robots[names.index(name)]
    return line.cell_for(name, line_period(line, own_periods(line))), robot.urdf, line.package_dirs


def _names(text: str | None) -> tuple[str, ...] | None:
    """``"A, B"`` -> ("A", "B"); None or empty -> None."""
    if not text:
        return None
    return tuple(n.strip() for n in text.split(",") if n.strip()) or None


def _input_files(traj: Path, urdf: Path | None, cell: Cell, limits: Path | None) -> list[Path]:
    """Every file a run reads: the output folder must hold none of them."""
    files = [traj, urdf, cell.path, cell.limits, limits]
    for st in cell.stations:
        files += [d.mesh for d in (st.lower_die, st.upper_die) if d is not None]
    files += [nb.urdf for nb in cell.neighbours]
    return [f for f in files if f is not None]
