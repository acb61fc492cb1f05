"""Reading the cell file (``cell.toml``): the line period, die areas, district parameters, robot
roles and the stamping cell (stations with dies and presses, neighbour robots, margins).

Every key is checked; an unknown key, a wrong type or a value out of range is a
:class:`~kinetime.errors.ConfigError` naming the file and the key. Paths in the file are relative to
the file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..method.limits import LIMITS_OUTSIDE
from ..method.timing import DieArea, DistrictParams, NormalCurve
from .model import (
    MAX_DIE_MOVE,
    Cell,
    Neighbour,
    PairRule,
    Pose,
    Solid,
    Station,
)
from .payload import parse_payload
from .press import CrankPress, Press, TablePress
from .toml import Table, load_toml, short


def read_cell(path: str | Path) -> Cell:
    """Read and check a cell file.

    Raises:
        ConfigError: naming the file and the offending key.
    """
    path = Path(path)
    doc = load_toml(
        path, "no such cell file; give --cell FILE or put cell.toml beside the trajectory"
    )
    return parse_cell(doc, path)


def parse_cell(
    doc: dict,
    path: Path | None = None,
    where: str = "",
    also: tuple[str, ...] = (),
    hidden: tuple[str, ...] = (),
) -> Cell:
    """Check a parsed cell document (see :func:`read_cell`); paths are relative to ``path``;
    ``where`` prefixes the keys in messages (a line file's ``robots[0]``), whose list of known
    keys adds ``also`` and leaves out ``hidden``."""
    src = str(path) if path else "cell"
    root = path.parent if path else Path.cwd()
    top = Table(doc, where, src)
    line_period = top.number("line_period", positive=True)
    die_areas = _die_areas(top)
    districts = [_district(t) for t in top.tables("districts")]
    hold = _number_table(top, "hold")
    ik_seed = _number_table(top, "ik_seed")
    limits = top.string("limits")
    if limits is not None and not limits.strip():
        raise top.err("limits", '= "" names no file; name the joint_limits.yaml, or leave it out')
    base = _pose(top, "base", "base_rpy")
    margin = top.number("safety_margin", 0.05)
    if margin < 0:
        raise top.err("safety_margin", f"= {margin} must be >= 0 [m]")
    stations = tuple(parse_station(t, root) for t in top.tables("stations"))
    neighbours = tuple(_neighbour(t, i, root) for i, t in enumerate(top.tables("neighbours")))
    pairs = tuple(_pair(t) for t in top.tables("pairs"))
    cell = Cell(
        path=path,
        line_period=line_period,
        die_areas=tuple(die_areas),
        tune=top.boolean("tune", True),
        warp=top.boolean("warp", True),
        districts=tuple(districts),
        redundant=top.names("redundant"),
        hold=hold,
        tool=top.string("tool"),
        task=top.names("task"),
        limits=(root / limits) if limits else None,
        safety_margin=margin,
        base=base,
        stations=stations,
        neighbours=neighbours,
        pairs=pairs,
        ik_seed=ik_seed,
        max_die_move=_max_die_move(top),
        limits_outside=_limits_outside(top),
        payload=parse_payload(top.table("payload")),
        min_speed=_min_speed(top),
    )
    names = [s.name for s in stations] + [n.name for n in neighbours]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(
            f"the name {dup[0]!r} is used twice among stations and neighbours; name each once", src
        )
    top.finish(also, hidden)
    return cell


def _die_areas(top: Table) -> list[DieArea]:
    windows = top.get("die_areas", [])
    if not isinstance(windows, list):
        raise top.err("die_areas", "must be a list of [enter, exit] sample windows")
    out = []
    for w in windows:
        if not (
            isinstance(w, list)
            and len(w) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) for v in w)
        ):
            raise top.err(
                "die_areas", f"entry {short(w)} must be [enter, exit], two whole sample indices"
            )
        out.append(DieArea(int(w[0]), int(w[1])))
    return out


def _district(t: Table) -> DistrictParams:
    p = DistrictParams(
        mu=t.number("mu", 0.0),
        sigma=t.number("sigma", NormalCurve.sigma, positive=True),
        t_i=t.number("t_i", 8.0, positive=True),
        t_j=t.number("t_j", t.data.get("t_i", 8.0), positive=True),
        ignore=_whole(t, "ignore", 0),
    )
    t.finish()
    return p


def _limits_outside(top: Table) -> str:
    value = top.string("limits_outside", "refuse")
    if value not in LIMITS_OUTSIDE:
        raise top.err(
            "limits_outside",
            f"= {short(value)}; give one of {', '.join(map(repr, LIMITS_OUTSIDE))}",
        )
    return value


def _min_speed(top: Table) -> float | None:
    value = top.get("min_speed")
    if value is None:
        return None
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not number or not 0.0 < value < 1.0:
        raise top.err(
            "min_speed",
            f"= {short(value)} must be a fraction of the original's path speed, between 0 and "
            "1 (e.g. 0.2)",
        )
    return float(value)


def _max_die_move(top: Table) -> tuple[float, float]:
    value = top.get("max_die_move", list(MAX_DIE_MOVE))
    ok = isinstance(value, list) and len(value) == 2
    ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    if not ok or not all(np.isfinite(v) and v > 0 for v in value):
        raise top.err(
            "max_die_move",
            f"= {short(value)} must be [metres, radians], two positive numbers (e.g. [0.01, 0.01])",
        )
    return (float(value[0]), float(value[1]))


def _whole(t: Table, key: str, default: int) -> int:
    value = t.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise t.err(key, f"= {short(value)} must be a whole number >= 0")
    return value


def _number_table(top: Table, key: str) -> dict[str, float]:
    t = top.table(key)
    if t is None:
        return {}
    out = {k: t.number(k) for k in list(t.data)}
    t.finish()
    return out


def _pose(t: Table, key: str, rpy_key: str) -> Pose:
    xyz = t.vector(key, 3, [0.0, 0.0, 0.0])
    rpy = t.vector(rpy_key, 3, [0.0, 0.0, 0.0])
    return Pose(xyz, rpy)


def _solid(t: Table | None, name: str, root: Path, moving: bool) -> Solid | None:
    if t is None:
        return None
    mesh = t.string("mesh")
    if mesh is not None:
        mesh_path = root / mesh
        if not mesh_path.is_file():
            raise t.err(
                "mesh",
                f"= {short(mesh)}: no such file {mesh_path}; give a mesh path relative to the "
                "cell file",
            )
        pose = _pose(t, "xyz", "rpy")
        scale = t.number("scale", 1.0, positive=True)
        t.finish()
        return Solid(name, None, mesh_path, pose, scale)
    size = t.vector("size", 3, positive=True)
    if size is None:
        raise t.err("size", 'is missing: give size = [x, y, z] in [m] or mesh = "file.stl"')
    key = "center_xy" if moving else "center"
    center = t.vector(key, 2 if moving else 3)
    if center is None:
        raise t.err(key, "is missing: give the box centre in the world frame [m]")
    if moving:
        center = (center[0], center[1], 0.0)
    rpy = t.vector("rpy", 3, [0.0, 0.0, 0.0])
    t.finish()
    return Solid(name, size, None, Pose(center, rpy))


def _phase(t: Table) -> tuple[float, bool]:
    """A press's ``phase_deg`` [deg] and whether it is ``"auto"`` (chosen by the run; 0 until
    then)."""
    if t.data.get("phase_deg") == "auto":
        t.get("phase_deg")
        return 0.0, True
    return t.number("phase_deg", 0.0), False


def _press(t: Table | None) -> tuple[Press | None, bool]:
    """The station's press and whether its phase is ``"auto"``."""
    if t is None:
        return None, False
    phase, auto = _phase(t)
    kind = t.string("kind", "crank")
    if kind == "crank":
        ratio = t.number("rod_ratio", 0.2)
        if not 0 < ratio < 1:
            raise t.err("rod_ratio", f"= {ratio} must be in (0, 1) (crank radius / rod length)")
        press = CrankPress(
            stroke=t.number("stroke", positive=True),
            rod_ratio=ratio,
            top=t.number("top"),
            phase_deg=phase,
        )
        if press.stroke is None or press.top is None:
            raise t.err("stroke", "and top are needed for a crank press [m]")
    elif kind == "table":
        press = _table_press(t, phase)
        if auto and press.times is not None:
            raise t.err("phase_deg", '= "auto" needs a crank or an angle table, not times')
    else:
        raise t.err("kind", f"= {short(kind)} must be 'crank' or 'table'")
    t.finish()
    return press, auto


def _table_press(t: Table, phase: float) -> TablePress:
    """A servo press's table: heights at strictly increasing angles (within one turn) or
    times (within one line period, checked when the period is known)."""
    angles, times, heights = t.get("angles_deg"), t.get("times"), t.get("heights")
    if heights is None or (angles is None) == (times is None):
        raise t.err("kind", "= 'table' needs heights and one of angles_deg or times")
    key = "angles_deg" if angles is not None else "times"
    xs = t.numbers(key, angles if angles is not None else times)
    ys = t.numbers("heights", heights)
    if not len(xs) == len(ys) >= 4:
        raise t.err("heights", "must be a list as long as angles_deg/times, at least 4 entries")
    if not np.all(np.diff(xs) > 0):
        raise t.err(key, "must increase strictly")
    if angles is not None and not xs[-1] - xs[0] < 360.0:
        raise t.err(key, f"= {short(angles)} spans {xs[-1] - xs[0]:g} deg; one turn is < 360")
    return TablePress(
        xs if angles is not None else None,
        xs if times is not None else None,
        ys,
        phase,
    )


def parse_station(t: Table, root: Path) -> Station:
    """A ``[[stations]]`` table (a line file's ``[[presses]]``): its dies and press."""
    name = t.string("name")
    if not name:
        raise t.err("name", "is missing: name every station")
    x = t.vector("die_area_x", 2)
    if x is not None and not x[0] < x[1]:
        raise t.err("die_area_x", f"= {list(x)} must be [x_min, x_max] with x_min < x_max")
    lower = _solid(t.table("lower_die"), f"{name}.lower_die", root, moving=False)
    upper = _solid(t.table("upper_die"), f"{name}.upper_die", root, moving=True)
    press, auto = _press(t.table("press"))
    if upper is not None and press is None:
        raise t.err("press", "is missing: an upper die moves with its press; give [stations.press]")
    if auto and upper is None:
        raise t.err("press", 'phase_deg = "auto" needs an upper die to keep clear of')
    t.finish()
    return Station(name, x, lower, upper, press, auto)


def _neighbour(t: Table, i: int, root: Path) -> Neighbour:
    urdf = t.string("urdf")
    urdf_path = (root / urdf) if urdf else None
    if urdf_path is not None and not urdf_path.is_file():
        raise t.err("urdf", f"= {short(urdf)}: no such file {urdf_path}")
    auto = t.data.get("time_shift") == "auto"
    shift = 0.0 if auto else t.number("time_shift", 0.0)
    t.used.add("time_shift")
    name = t.string("name", f"neighbour-{i + 1}")
    n = Neighbour(name, urdf_path, _pose(t, "base", "rpy"), shift, auto)
    t.finish()
    return n


def _pair(t: Table) -> PairRule:
    a, b = t.string("a"), t.string("b")
    if not a or not b:
        raise t.err("a", "and b are needed: the two body name patterns of the pair")
    margin = t.number("margin")
    if margin is not None and margin < 0:
        raise t.err("margin", f"= {margin} must be >= 0 [m]; to drop the pair, set exclude = true")
    exclude = t.boolean("exclude", False)
    if (margin is None) == (not exclude):
        raise t.err("margin", "or exclude = true: give exactly one")
    rule = PairRule(a, b, margin, exclude, t.string("reason", ""))
    t.finish()
    return rule
