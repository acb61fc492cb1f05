"""One resolution of a retime's inputs for every entry point.

The cell file says most of a run; the command line (or the Python API's keyword arguments)
overrides some of it. :func:`apply_overrides` is the one place that does so, and
:func:`resolve_robot` the one place that places a robot with the cell's ``tool`` and
``base``/``base_rpy``, so ``kinetime retime``, ``kinetime view`` and :func:`kinetime.retime`
see the same robot, roles and limits.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from ..cell.model import Cell
from ..errors import ConfigError, TimingError
from ..method.timing import DieArea, DistrictParams
from ..method.trajectory import MIN_SAMPLES, Trajectory


def apply_overrides(
    cell: Cell,
    *,
    line_period: float | None = None,
    die_areas: list[DieArea] | tuple[DieArea, ...] | None = None,
    districts: list[DistrictParams] | tuple[DistrictParams, ...] | None = None,
    tune: bool | None = None,
    redundant: tuple[str, ...] | None = None,
    tool: str | None = None,
    task: tuple[str, ...] | None = None,
) -> Cell:
    """The cell with every given (not None, not empty) override in place of the file's value."""
    given = {
        "line_period": line_period,
        "die_areas": tuple(die_areas) if die_areas else None,
        "districts": tuple(districts) if districts is not None else None,
        "tune": tune,
        "redundant": tuple(redundant) if redundant else None,
        "tool": tool or None,
        "task": tuple(task) if task else None,
    }
    return replace(cell, **{k: v for k, v in given.items() if v is not None})


def require_line_period(cell: Cell, source: str | None = None) -> float:
    """P_S [s] of the cell; raises :class:`ConfigError` (naming ``source``, else the cell's
    file) when neither the file nor an option gives it."""
    if cell.line_period is None:
        where = source or (str(cell.path) if cell.path else "cell")
        raise ConfigError(
            "no line period given; pass --line-period S or set line_period in cell.toml", where
        )
    return float(cell.line_period)


def resolve_robot(
    robot, cell: Cell, package_dirs: tuple[Path, ...] = (), columns: tuple[str, ...] = ()
):
    """The robot of a run, with the cell's tool frame and base where the caller set none.

    Args:
        robot: a URDF path, or a :class:`~kinetime.robot.Robot` (its own tool or base, when
            given explicitly, win over the cell's).
        cell: the cell (overrides applied).
        package_dirs: where ``package://`` URIs resolve (URDF paths only).
        columns: the trajectory's column names: with no tool named anywhere, the tool is the
            last link of the chain they drive (:func:`~kinetime.robot.tool.default_tool`).

    Returns:
        A :class:`~kinetime.robot.Robot` standing at its base in the world.
    """
    from ..robot.model import Robot

    if not isinstance(robot, Robot):
        return Robot(robot, cell.tool, tuple(package_dirs), cell.base.matrix(), tuple(columns))
    if cell.tool is not None and not robot.tool_given and cell.tool != robot.tool_name:
        robot = robot.with_tool(cell.tool)
    elif cell.tool is None and not robot.tool_given and columns:
        robot = robot.with_default_tool(tuple(columns))
    if not robot.base_given and cell.base != type(cell.base)():
        robot = robot.with_base(cell.base.matrix())
    return robot


def cell_roles(robot, trajectory: Trajectory, cell: Cell):
    """The joints' roles of a run as every entry point resolves them (``retime``, ``line``,
    ``view --original``): from the CSV's columns (a joint off the tool's chain held at its
    CSV value) and the cell's ``redundant``, ``hold`` and ``task``."""
    from ..robot.roles import resolve_roles

    return resolve_roles(
        robot, trajectory.names, cell.redundant, cell.hold, cell.task, trajectory.values
    )


def resolve_limits(cell: Cell, limits: dict | None) -> dict | None:
    """The limits table of a run: the given one, else the cell's file read once, else None."""
    if limits is not None or cell.limits is None:
        return limits
    from ..method.limits import read_limits_file

    return read_limits_file(cell.limits)


def output_step(trajectory: Trajectory, cell: Cell, dt: float | None, max_samples: int) -> float:
    """The output grid step [s]: the step nearest ``dt`` (default the input's t_M) that divides
    the line period into whole samples, so that a controller replaying the file row by row runs
    exactly P_S a cycle (the file's last row is one step before P_S). The cheap checks that need
    no stage come first: P_S >= P_M, and an output grid of a sane size.

    Raises:
        TimingError: P_S < P_M.
        ConfigError: a step that is not a positive number, or a grid of fewer than
            MIN_SAMPLES or more than ``max_samples`` samples.
    """
    period = require_line_period(cell)
    if period < trajectory.period * (1 - 1e-12):
        raise TimingError(
            f"line period P_S = {period:.6g} s is shorter than the robot's P_M = "
            f"{trajectory.period:.6g} s; retiming only stretches: give P_S >= P_M"
        )
    step = trajectory.dt if dt is None else dt
    if not (np.isfinite(step) and step > 0):
        raise ConfigError(f"--dt {dt} must be a positive step in seconds, e.g. --dt 0.001", "--dt")
    samples = period / step
    if not MIN_SAMPLES <= samples <= max_samples:
        raise ConfigError(
            f"a step of {step:.6g} s gives {samples:.6g} output samples over P_S = {period:.6g} s; "
            f"choose a step for {MIN_SAMPLES} to {max_samples} samples (--dt; more with "
            "--max-samples)",
            "--dt" if dt is not None else "line_period",
        )
    return period / max(round(samples), MIN_SAMPLES)
