"""Playback of a whole press line (``kinetime view --line line-retimed/``): every press with its
dies and every robot at once, on the line clock.

The folder is what ``kinetime line`` writes: ``line.json`` (the line file, the line period P_S,
each press's phase at line time 0 and each robot's folder and offset) and ``<robot>/retimed.csv``
per robot (one cycle over P_S in the robot's own time). The scene runs in line time ``t``: the
presses at their line phases, robot ``r`` at its own time ``(t - o_r) mod P_S`` (``o_r``: its
offset; see :mod:`kinetime.line.model`). It is one :class:`~kinetime.cell.scene.Scene` (the
first robot as the scene's robot, the others as running robots), replayed by
:func:`~kinetime.view.replay.build_replay` like a single robot's cell.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..errors import ConfigError, KinetimeError
from .replay import FPS, Replay, build_replay

#: One colour per robot, in the line file's order (as in the timeline figure).
ROBOT_COLOURS = (0x1F77B4, 0xFF7F0E, 0x2CA02C, 0xD62728, 0x9467BD, 0x8C564B, 0xE377C2)
_RERUN = "give the folder kinetime line wrote (line-retimed/ beside the line file), or run it again"


@dataclass(frozen=True)
class LineFolder:
    """What a ``line-retimed/`` folder's ``line.json`` says.

    Attributes:
        folder: the folder.
        line: the line file.
        period: P_S [s].
        phases: press -> its phase at line time 0 [deg].
        robots: robot -> (its retimed.csv, its offset [s]).
    """

    folder: Path
    line: Path
    period: float
    phases: dict[str, float]
    robots: dict[str, tuple[Path, float]]

    @property
    def inputs(self) -> list[Path]:
        """Every file the playback reads (an output must not overwrite one)."""
        return [self.folder / "line.json", self.line, *(csv for csv, _ in self.robots.values())]


def read_line_folder(folder: Path) -> LineFolder:
    """Read ``folder/line.json``.

    Raises:
        ConfigError: the folder or its line.json is missing or garbled (one line, naming the file
            and the fix).
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise ConfigError(f"no such folder; {_RERUN}", str(folder))
    path = folder / "line.json"
    if not path.is_file():
        raise ConfigError(f"has no line.json; {_RERUN}", str(folder))
    src = str(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"is not a readable JSON file ({exc}); {_RERUN}", src) from None
    try:
        line = Path(doc["line"])
        period = float(doc["period"]["line"])
        phases = {str(k): float(v) for k, v in doc["phases"].items()}
        robots = {
            str(name): (folder / str(r["folder"]) / "retimed.csv", float(r["offset"]))
            for name, r in doc["robots"].items()
        }
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ConfigError(
            f"lacks or garbles {exc} (needs line, period.line, phases and robots with folder "
            f"and offset); {_RERUN}",
            src,
        ) from None
    if not (np.isfinite(period) and period > 0):
        raise ConfigError(f"period.line = {period} is not a positive number of seconds", src)
    numbers = {f"phases.{k}": v for k, v in phases.items()}
    numbers.update({f"robots.{k}.offset": o for k, (_, o) in robots.items()})
    for key, value in numbers.items():
        if not np.isfinite(value):
            raise ConfigError(f"{key} = {value} is not a finite number; {_RERUN}", src)
    line = line if line.is_absolute() else folder / line
    if not line.is_file():
        raise ConfigError(
            f"names the line file {line}, which does not exist; run kinetime line on the line "
            "file again, or put it back there",
            src,
        )
    return LineFolder(folder, line, period, phases, robots)


def line_inputs(folder: Path) -> list[Path]:
    """Every file a line's playback reads or that its line file names: line.json, the line
    file, each robot's retimed.csv, URDF, trajectory and limits, the dies' meshes (a page
    must overwrite none of them; a new page inside a package folder overwrites nothing)."""
    from ..line import read_line

    given = read_line_folder(folder)
    line = read_line(given.line)
    files = list(given.inputs)
    for r in line.robots:
        files += [r.urdf, r.trajectory, r.cell.path, r.cell.limits]
    for st in line.presses:
        files += [d.mesh for d in (st.lower_die, st.upper_die) if d is not None]
    return [Path(f) for f in files if f is not None]


@dataclass(frozen=True)
class _Runner:
    """One robot of the playback: its model at its base and its joints over P_S."""

    name: str
    robot: object
    joints: object
    offset: float


def _runner(line, name: str, given: LineFolder, package_dirs: tuple[Path, ...]) -> _Runner:
    """Robot ``name`` at its base, its joints fitted periodic from its retimed.csv."""
    from ..method.spline import fit_periodic, winding
    from ..method.trajectory import read_trajectory
    from ..run.resolve import resolve_robot

    if name not in given.robots:
        raise ConfigError(
            f"has no robot {name!r}, which {given.line} names; {_RERUN}",
            str(given.folder / "line.json"),
        )
    csv, offset = given.robots[name]
    cell = line.cell_for(name, given.period, given.phases)
    robot = resolve_robot(line.robot(name).urdf, cell, package_dirs)
    if not csv.is_file():
        raise ConfigError(f"no such file; {_RERUN}", str(csv))
    try:
        retimed = read_trajectory(csv)
    except KinetimeError as exc:
        raise exc.naming(str(csv)) from None
    missing = [j for j in robot.joint_names if j not in retimed.names]
    if missing:
        raise ConfigError(
            f"has no column for joint(s) {', '.join(missing)} of robot {name!r}; {_RERUN}",
            str(csv),
        )
    if abs(retimed.period - given.period) > retimed.dt or retimed.times[-1] >= given.period:
        raise ConfigError(
            f"is one cycle of {retimed.period:.6g} s, but the line's period is "
            f"{given.period:.6g} s; {_RERUN}",
            str(csv),
        )
    q = retimed.select(robot.joint_names).values
    joints = fit_periodic(retimed.times, q, given.period, winding(q, robot.angular()))
    return _Runner(name, robot, joints, offset)


def line_scene(folder: Path, package_dirs: tuple[Path, ...] = ()):
    """The line as one scene in line time, and the robots' names in line order.

    Returns:
        (:class:`~kinetime.cell.scene.Scene`, P_S [s], robot names); the scene's "robot" tracks
        are the first robot's.
    """
    from ..cell.model import Cell
    from ..cell.scene import RunningRobot, build_scene
    from ..line import read_line

    given = read_line_folder(folder)
    line = read_line(given.line)
    runners = [_runner(line, r.name, given, tuple(package_dirs)) for r in line.robots]
    stations = []
    for st in line.presses:  # every press at its phase at line time 0
        if st.press is not None:
            phase = given.phases.get(st.name, st.press.phase_deg)
            st = replace(st, press=replace(st.press, phase_deg=phase), auto_phase=False)
        stations.append(st)
    cell = Cell(path=line.path, line_period=given.period, stations=tuple(stations))
    first, rest = runners[0], runners[1:]
    others = tuple(RunningRobot(r.name, r.robot, r.joints, -r.offset) for r in rest)
    scene = build_scene(
        first.robot, first.joints, cell, given.period, others=others, time_shift=-first.offset
    )
    return scene, given.period, [r.name for r in runners]


def line_replay(folder: Path, package_dirs: tuple[Path, ...] = (), fps: int = FPS) -> Replay:
    """The replay of a whole line from its ``line-retimed/`` folder, on the line clock.

    Every body is at ``kinetime/<owner>/<body>``: a robot's under its name, a die under its
    press's; each robot has its own colour.

    Args:
        folder: the folder ``kinetime line`` wrote.
        package_dirs: where the URDFs' ``package://`` URIs resolve.
        fps: frames per second.

    Raises:
        ConfigError: the folder, its line.json or a robot's retimed.csv is missing or garbled.
    """
    scene, period, names = line_scene(Path(folder), package_dirs)
    replay = build_replay(scene, period, fps)
    colour = {n: ROBOT_COLOURS[i % len(ROBOT_COLOURS)] for i, n in enumerate(names)}
    nodes = []
    for node in replay.nodes:
        owner = node.path.split("/")[1]
        if owner == "robot":  # build_scene's name for its first robot
            path = node.path.replace("kinetime/robot/", f"kinetime/{names[0]}/", 1)
            node = replace(node, path=path)
            owner = names[0]
        if owner in colour:
            node = replace(node, colour=colour[owner])
        nodes.append(node)
    return Replay(tuple(nodes), replay.times, replay.transforms, replay.period)
