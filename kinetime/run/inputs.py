"""The resolution stage: every input a robot's run reads, loaded and checked before any stage.

A retime (:mod:`~kinetime.run.job`) and a line (:mod:`~kinetime.line.reader`) call
:func:`resolve_robot_inputs` for each robot before the first progress line: its URDF (the model,
its tool, its joints' roles for the trajectory's columns, a joint-space cycle's joints
against their URDF ranges), its collision meshes, the
neighbours' URDFs and meshes, the dies' meshes, the ``[[pairs]]`` patterns against the bodies
there are and the ``[[districts]]`` against the die areas. What it loads is kept: the meshes
are read once (:func:`~kinetime.cell.geometry.robot_bodies` keeps them for the stages), and
the robot and its roles go to the run.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..cell.model import Cell
from ..method.trajectory import Trajectory


@dataclass(frozen=True)
class RobotInputs:
    """A robot's checked inputs.

    Attributes:
        robot: the model at its base with its tool, or None (the robot-free form).
        roles: its joints' roles for the trajectory, or None.
        files: every file the run reads besides the trajectory, the cell and the limits file:
            the URDFs, their collision meshes, the dies' meshes, the package folders.
    """

    robot: object
    roles: object
    files: tuple[Path, ...]


def resolve_robot_inputs(
    trajectory: Trajectory,
    cell: Cell,
    urdf: Path | None,
    package_dirs: tuple[Path, ...] = (),
    others: tuple[tuple[str, Path], ...] = (),
) -> RobotInputs:
    """Load and check every input of one robot's run (see the module's docstring).

    Args:
        trajectory: its cycle.
        cell: its cell (overrides applied).
        urdf: its URDF, or None.
        package_dirs: where ``package://`` URIs resolve.
        others: a line's other robots (name, URDF), whose bodies the pairs may name.

    Raises:
        KinetimeError: the first input that is wrong, naming it.
    """
    if urdf is None:
        _check_districts(trajectory, cell, None, None)
        return RobotInputs(None, None, tuple(_die_meshes(cell)))
    from ..cell.geometry import robot_bodies, solid_body
    from ..cell.rules import check_rules
    from ..cell.scene import neighbour_robot
    from .resolve import cell_roles, resolve_robot

    robot = resolve_robot(urdf, cell, package_dirs, trajectory.names)
    roles = cell_roles(robot, trajectory, cell)
    if roles.form != "task" and cell.limits_outside == "refuse":  # the joints as given
        from ..robot.joint_range import outside_range, refuse_outside
        from ..robot.roles import joint_matrix

        q = joint_matrix(robot, roles, trajectory.names, trajectory.values)
        refuse_outside(outside_range(robot, q, trajectory.times), "trajectory")
    bodies = robot_bodies(robot.document, robot.package_dirs)
    labels = [b.name for b in bodies]
    files = [robot.urdf, *(b.file for b in bodies if b.file is not None)]
    movers = [(nb.name, neighbour_robot(robot, nb)) for nb in cell.neighbours]
    for name, other in movers:
        bodies = robot_bodies(other.document, other.package_dirs)
        labels += [f"{name}/{b.name}" for b in bodies]
        files += [other.urdf, *(b.file for b in bodies if b.file is not None)]
    for name, other_urdf in others:
        labels += [f"{name}/{b.name}" for b in robot_bodies(other_urdf, robot.package_dirs)]
    for st in cell.stations:
        for die, moving in ((st.lower_die, False), (st.upper_die, True)):
            if die is not None:
                labels.append(solid_body(die, moving).name)
    if cell.stations or cell.neighbours or others:
        check_rules(labels, cell.pairs, str(cell.path or "cell"))
    _check_districts(trajectory, cell, robot, roles)
    files += _die_meshes(cell) + list(robot.package_dirs)
    return RobotInputs(robot, roles, tuple(dict.fromkeys(files)))


def _die_meshes(cell: Cell) -> list[Path]:
    return [
        d.mesh
        for st in cell.stations
        for d in (st.lower_die, st.upper_die)
        if d is not None and d.mesh is not None
    ]


def _check_districts(trajectory: Trajectory, cell: Cell, robot, roles) -> None:
    """The die areas and the ``[[districts]]`` plan a timing (Eq. (1)-(8)): windows in the
    cycle, as many entries as districts at most, ignored samples that fit. The windows are the
    cell's, else those of the stations' ``die_area_x`` where the tool's x is known without IK
    (an ``x`` column, or every joint given)."""
    from ..method.timing import die_areas_from_x, plan_timing

    windows = list(cell.die_areas)
    ranges = [(s.name, *s.die_area_x) for s in cell.stations if s.die_area_x is not None]
    if not windows and ranges:
        tool_x = _tool_x(trajectory, robot, roles)
        if tool_x is None:
            return
        windows = die_areas_from_x(tool_x, ranges)
    if not windows or cell.line_period is None:
        return  # refused by the stage that needs them, with its own message
    n, dt = trajectory.n_samples, trajectory.dt
    plan_timing(n, dt, float(cell.line_period), windows, list(cell.districts))


def _tool_x(trajectory: Trajectory, robot, roles):
    """The tool's x [m] at every sample, where no IK is needed; else None."""
    if "x" in trajectory.names:
        return trajectory.column("x")
    if robot is None or roles is None or roles.form != "joints":
        return None
    from ..robot.roles import joint_matrix

    q = joint_matrix(robot, roles, trajectory.names, trajectory.values)
    return robot.tool_poses(q)[0][:, 0]
