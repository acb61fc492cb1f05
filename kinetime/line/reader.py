"""Reading the line file (``line.toml``): the line period, the presses in line order and the
robots that serve them.

Every key is checked as in the cell file (:mod:`~kinetime.cell.reader`): an unknown key, a wrong
type, a robot naming a press the line does not have, a press no robot serves, or two robots that
unload (or load) the same press is a :class:`~kinetime.errors.ConfigError` naming the file and
the key. Paths are relative to the file. A robot's table holds the cell file's keys for one
robot (base, tool, roles, die areas, districts, limits, pairs, ...) and its place in the line.
"""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

from ..cell.mesh import mesh_path
from ..cell.press import TablePress
from ..cell.reader import parse_cell, parse_station
from ..cell.toml import Table, load_toml
from ..errors import ConfigError, KinetimeError, short
from .model import Line, LineRobot

#: A robot's name: its output folder's (no path separators, no leading dot, printable).
_SAFE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,63}")
#: Names of the line's own outputs, which no robot's folder may take.
RESERVED = ("line.json", "line.txt", "plots")
#: A robot's keys that are the line's, not its cell's.
ROBOT_KEYS = ("name", "urdf", "trajectory", "unloads", "loads", "offset")
#: Cell keys a robot of a line may not set: the line says them.
LINE_OWNED = {
    "line_period": "the line's period is the line file's `period`",
    "stations": "presses belong to the line: list them under [[presses]]",
    "neighbours": "the line's other robots are each robot's neighbours",
}


def read_line(path: str | Path) -> Line:
    """Read and check a line file.

    Raises:
        ConfigError: naming the file and the offending key.
    """
    path = Path(path)
    doc = load_toml(path, "no such line file; give the path of a line.toml")
    return parse_line(doc, path)


def resolve_line_inputs(line: Line, cycles: dict | None = None) -> list[Path]:
    """The line's resolution stage, before any work: every robot's trajectory, limits file,
    URDF (model, tool, roles), meshes, pairs against the bodies of the line (its presses' dies,
    the other robots) and districts against its die areas, as
    :func:`~kinetime.run.inputs.resolve_robot_inputs` checks a retime's. Returns every file
    and package folder the line reads (the line file, every robot's URDF, trajectory, limits
    file and collision meshes, the presses' die meshes): an output folder must hold none.
    ``cycles``: the robots' cycles (:func:`line_cycles`), default read here.

    Raises:
        KinetimeError: the first input that is wrong, naming it (a robot's key as
            ``LINE: robot 'NAME', key``).
    """
    from ..method.limits import read_limits_file
    from ..run.inputs import resolve_robot_inputs

    trajectories = line_cycles(line) if cycles is None else cycles
    period = line.period or max(t.period for t in trajectories.values())
    files: list[Path] = [line.path, *line.package_dirs]
    for robot in line.robots:
        trajectory, cell = trajectories[robot.name], line.cell_for(robot.name, period)
        if abs(period - trajectory.period) <= 1e-9 * period:  # kept as it is (line.run)
            cell = replace(cell, tune=False, districts=())
        if cell.limits is not None:
            _checked(read_limits_file, cell.limits)
        others = tuple((r.name, r.urdf) for r in line.robots if r is not robot)
        try:
            found = resolve_robot_inputs(trajectory, cell, robot.urdf, line.package_dirs, others)
        except KinetimeError as exc:
            raise _robot_named(exc, line, robot) from None
        files += [robot.trajectory, *([cell.limits] if cell.limits else []), *found.files]
    return list(dict.fromkeys(files))


def line_cycles(line: Line) -> dict:
    """Every robot's own cycle (robot -> its :class:`~kinetime.method.trajectory.Trajectory`),
    each distinct CSV read once (a line's robots often run one).

    Raises:
        KinetimeError: naming the CSV that is wrong.
    """
    from ..method.trajectory import read_trajectory

    read, out = {}, {}
    for robot in line.robots:
        path = Path(robot.trajectory).resolve()
        if path not in read:
            read[path] = _checked(read_trajectory, robot.trajectory)
        out[robot.name] = read[path]
    return out


def _checked(read, path: Path):
    try:
        return read(path)
    except KinetimeError as exc:
        raise exc.naming(str(path)) from None


def _robot_named(exc: KinetimeError, line: Line, robot: LineRobot) -> KinetimeError:
    """The error about the line's robot: a key or an option as the robot's key in the file, the
    trajectory as its file."""
    src = exc.source or ""
    if src and "/" not in src and not src.endswith((".toml", ".csv", ".urdf", ".yaml", ".stl")):
        if src != "trajectory":
            exc.source = f"{line.path}: robot {robot.name!r}, {src.lstrip('-')}"
            exc.args = (f"{exc.source}: {exc.message}",)
    return exc.naming(str(robot.trajectory))


def is_line_file(path: str | Path) -> bool:
    """True when a TOML file is a line file (it has ``[[robots]]``), not a cell file."""
    try:
        return "robots" in load_toml(Path(path), "")
    except ConfigError:
        return False


def parse_line(doc: dict, path: Path) -> Line:
    """Check a parsed line document (see :func:`read_line`)."""
    src, root = str(path), path.parent
    top = Table(doc, "", src)
    period = _period(top)
    margin = top.number("safety_margin", 0.05)
    if margin < 0:
        raise top.err("safety_margin", f"= {margin} must be >= 0 [m]")
    presses = tuple(parse_station(t, root) for t in top.tables("presses"))
    if not presses:
        raise top.err("presses", "is missing: list the presses in line order as [[presses]]")
    for i, p in enumerate(presses):
        if isinstance(p.press, TablePress) and p.press.times is not None:
            raise top.err(
                f"presses[{i}].press",
                "is a table of times; a line phases its presses by crank angle: give "
                "kind = 'crank' or an angles_deg table",
            )
    _unique(top, "presses", [p.name for p in presses])
    dirs = top.names("package_dirs") or ()
    for d in dirs:
        if not (root / d).is_dir():
            raise top.err("package_dirs", f"= {short(d)}: no such folder {root / d}")
    robots = tuple(_robot(t, path, margin, dirs) for t in top.tables("robots"))
    if not robots:
        raise top.err("robots", "is missing: list the robots as [[robots]]")
    _unique(top, "robots", [r.name for r in robots])
    if all(r.auto_offset for r in robots):
        raise top.err(
            "robots",
            'all have offset = "auto": give one robot a fixed offset (the line clock\'s origin), '
            "e.g. offset = 0",
        )
    _check_service(top, presses, robots)
    gap = top.number("min_separation", 0.0)
    if gap < 0:
        raise top.err("min_separation", f"= {gap} must be >= 0 [s]")
    top.finish()
    return Line(path, period, presses, robots, margin, tuple(root / d for d in dirs), gap)


def _period(top: Table) -> float | None:
    if top.data.get("period") == "auto":
        top.get("period")
        return None
    value = top.number("period", positive=True)
    if value is None:
        raise top.err("period", 'is missing: give the line period in seconds, or "auto"')
    return value


def _robot(t: Table, path: Path, margin: float, dirs: tuple[str, ...] = ()) -> LineRobot:
    root = path.parent
    name = t.string("name")
    if not name:
        raise t.err("name", "is missing: name every robot")
    if name in RESERVED:
        raise t.err(
            "name", f"= {short(name)} is a file of the line's outputs; name the robot otherwise"
        )
    if not _SAFE_NAME.fullmatch(name):
        raise t.err(
            "name",
            f"= {short(name)}: a robot's name is its output folder's: use letters, digits, '-', "
            "'_' and '.', not starting with '.' (e.g. \"feeder-1\")",
        )
    urdf = _file(t, "urdf", root, "its URDF", tuple(root / d for d in dirs))
    trajectory = _file(t, "trajectory", root, "its own cycle's CSV")
    unloads, loads = t.string("unloads"), t.string("loads")
    for key, press in (("unloads", unloads), ("loads", loads)):
        if press is not None and not press.strip():
            raise t.err(key, f"= {short(press)} names no press; name one, or leave the key out")
    if unloads is None and loads is None:
        raise t.err("unloads", "and loads are both missing: name the press(es) the robot serves")
    if unloads is not None and unloads == loads:
        raise t.err("loads", f"= {short(loads)} is also the press it unloads; name two presses")
    auto = t.data.get("offset") == "auto"
    offset = 0.0 if auto else t.number("offset", 0.0)
    t.used.add("offset")
    for key, why in LINE_OWNED.items():
        if key in t.data:
            raise t.err(key, f"is not a robot's key: {why}")
    own = {k: v for k, v in t.data.items() if k not in ROBOT_KEYS}
    own.setdefault("safety_margin", margin)
    t.used.update(own)
    cell = parse_cell(own, path, t.where, ROBOT_KEYS, tuple(LINE_OWNED))
    if cell.die_areas and len(cell.die_areas) != len([p for p in (unloads, loads) if p]):
        served = ", ".join(p for p in (unloads, loads) if p)
        raise t.err(
            "die_areas",
            f"has {len(cell.die_areas)} windows but {short(name)} serves {served}: give one window "
            "per press it unloads or loads",
        )
    t.finish()
    return LineRobot(name, urdf, trajectory, unloads, loads, offset, cell, auto)


def _file(t: Table, key: str, root: Path, what: str, dirs: tuple[Path, ...] = ()) -> Path:
    """A file the line names, relative to the line file (a ``package://NAME/path`` in one of
    the line's ``package_dirs``, for the URDF)."""
    value = t.string(key)
    if not value:
        raise t.err(key, f"is missing: give {what}, relative to the line file")
    if value.startswith("package://") and dirs:
        try:
            return mesh_path(value, root / "line.toml", dirs, what="=")
        except KinetimeError as exc:
            raise t.err(key, exc.message) from None
    path = root / value
    if not path.is_file():
        raise t.err(
            key,
            f"= {short(value)}: no such file {path}; fix the path (absolute, or relative to "
            "the line file)",
        )
    return path


def _unique(top: Table, key: str, names: list[str]) -> None:
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise top.err(key, f"use the name {dup[0]!r} twice; name each once")


def _check_service(top: Table, presses, robots) -> None:
    """Every robot serves presses of the line; every press is served; no press has two
    unloaders or two loaders (two robots in one die at once by construction)."""
    names = [p.name for p in presses]
    for i, r in enumerate(robots):
        for key in ("unloads", "loads"):
            press = getattr(r, key)
            if press is not None and press not in names:
                raise top.err(
                    f"robots[{i}].{key}",
                    f"= {short(press)} is not a press of the line (presses: {', '.join(names)})",
                )
    for i, p in enumerate(presses):
        if not any(p.name in r.presses for r in robots):
            raise top.err(
                f"presses[{i}]",
                f"{p.name!r} is served by no robot; name it in a robot's unloads or loads, or "
                "remove it",
            )
        for key in ("unloads", "loads"):
            two = [r.name for r in robots if getattr(r, key) == p.name]
            if len(two) > 1:
                raise top.err(
                    "robots",
                    f"{two[0]!r} and {two[1]!r} both {key[:-1]} {p.name!r}: two robots would be "
                    "in one die at once; give each press one robot that unloads it and one that "
                    "loads it",
                )
