"""One ``kinetime retime`` run's inputs, gathered from the command line and the cell file.

Everything is read and checked here, before any stage runs or any file is written.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from .cell.reader import Cell, read_cell
from .errors import ConfigError
from .limits import read_limits_file
from .timing import DieArea
from .trajectory import Trajectory, read_trajectory


@dataclass(frozen=True)
class Job:
    """A checked retime request.

    Attributes:
        trajectory_path: the input CSV (never modified).
        trajectory: its cycle.
        cell: the cell file's content, command-line overrides applied.
        urdf: the robot, or None for the robot-free form.
        dt: output step [s], or None for the input's.
        limits: name -> {"a_max", "j_max"} from ``--limits`` (else the cell's file serves).
        out_dir: where the outputs go.
        package_dirs: where ``package://`` URIs resolve.
        allocation: "normal" or "optimal" (``--allocation``).
    """

    trajectory_path: Path
    trajectory: Trajectory
    cell: Cell
    urdf: Path | None
    dt: float | None
    limits: dict[str, dict[str, float]] | None
    out_dir: Path
    package_dirs: tuple[Path, ...] = ()
    allocation: str = "normal"

    def run(self, progress: Callable[[str], None] = lambda _m: None):
        """Run every stage; returns a :class:`~kinetime.pipeline.RetimeResult`."""
        from .pipeline import retime

        robot = None
        if self.urdf is not None:
            from .robot.model import Robot

            robot = Robot(
                self.urdf,
                self.cell.tool,
                self.package_dirs,
                self.cell.base.matrix(),
                columns=self.trajectory.names,
            )
        return retime(
            self.trajectory,
            self.cell,
            robot=robot,
            dt=self.dt,
            limits=self.limits,
            allocation=self.allocation,
            progress=progress,
        )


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
            f"{len(args.inputs)} inputs given, expected [URDF] TRAJ.csv", "kinetime retime"
        )
    urdf = Path(args.inputs[0]) if len(args.inputs) == 2 else None
    traj_path = Path(args.inputs[-1])
    if urdf is not None and not urdf.is_file():
        raise ConfigError("no such URDF file; give the robot's .urdf first", str(urdf))
    if getattr(args, "html", False) and urdf is None:
        raise ConfigError("a replay needs a robot: give the URDF before the trajectory", "--html")
    trajectory = read_trajectory(traj_path)
    cell_path = args.cell if args.cell is not None else traj_path.parent / "cell.toml"
    if args.cell is not None or cell_path.is_file():
        cell = read_cell(cell_path)
    else:
        cell = Cell()
    overrides = {}
    if args.line_period is not None:
        overrides["line_period"] = args.line_period
    if args.die_area:
        overrides["die_areas"] = tuple(parse_die_area(a) for a in args.die_area)
    if getattr(args, "no_tune", False):
        overrides["tune"] = False
    if getattr(args, "redundant", None):
        overrides["redundant"] = tuple(n.strip() for n in args.redundant.split(",") if n.strip())
    if getattr(args, "tool", None):
        overrides["tool"] = args.tool
    if getattr(args, "task", None):
        overrides["task"] = tuple(n.strip() for n in args.task.split(",") if n.strip())
    cell = replace(cell, **overrides)
    if cell.line_period is None:
        raise ConfigError(
            "no line period given; pass --line-period S or set line_period in cell.toml",
            str(cell_path),
        )
    limits_path = getattr(args, "limits", None)
    limits = read_limits_file(limits_path) if limits_path else None
    if cell.limits is not None and limits is None:
        read_limits_file(cell.limits)  # checked now, before any stage runs
    out_dir = args.out if args.out is not None else traj_path.with_name(traj_path.stem + "-retimed")
    if out_dir.resolve() == traj_path.parent.resolve():
        raise ConfigError("the output folder is the input's folder; choose another --out", "--out")
    return Job(
        trajectory_path=traj_path,
        trajectory=trajectory,
        cell=cell,
        urdf=urdf,
        dt=args.dt,
        limits=limits,
        out_dir=out_dir,
        package_dirs=tuple(getattr(args, "package_dir", []) or []),
        allocation=getattr(args, "allocation", "normal"),
    )
