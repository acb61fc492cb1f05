"""Limits per channel and joint (standard III): position range, v_max, a_max, j_max.

a_max, j_max from a MoveIt-style ``joint_limits.yaml`` where given (``max_acceleration``,
``max_jerk`` per name, honouring ``has_acceleration_limits`` / ``has_jerk_limits``); for every
name it does not cover, the original trajectory's own peak times :data:`DEFAULT_MARGIN`.
v_max from the file's ``max_velocity`` (``has_velocity_limits``; ``has_velocity_limits: false``
removes the URDF's), else the URDF's ``velocity``; a name neither gives has none. The position
range [lower, upper] is the URDF's (a continuous joint and a task channel have none).
The torque limit (standard III's effort check, :mod:`~kinetime.dynamics`) is the file's
``max_effort`` [N m, or N for a prismatic joint] (ros2_control's spelling, honouring
``has_effort_limits``; ``has_effort_limits: false`` removes the URDF's), else the URDF's
``effort``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from ..errors import ConfigError, short
from ..reading import parser_error, read_text

#: Without a limits file, a_max and j_max are the original's own peaks times this...
DEFAULT_MARGIN = 1.25
#: ...but at least this fraction of the largest peak (a channel the original barely moves).
STILL_FLOOR = 1e-2

#: A channel or joint is still when its original range is below this [m or rad]...
STILL_RANGE = 1e-6
#: ...or its original RMS jerk f2 is below this fraction of the median original f2 (the median:
#: one wild channel must not make the others still): what is left is noise (IK round-off, an
#: angle's last bits), and the standards do not judge it.
STILL_JERK = 1e-6


def still(span: np.ndarray, f2: np.ndarray) -> np.ndarray:
    """Which channels are still (see :data:`STILL_RANGE`, :data:`STILL_JERK`).

    Args:
        span: each channel's range over the original cycle [m or rad], shape (n_channels,).
        f2: each channel's original RMS jerk [unit/s^3], shape (n_channels,).

    Returns:
        shape (n_channels,), bool.
    """
    span, f2 = np.asarray(span, dtype=float), np.asarray(f2, dtype=float)
    scale = float(np.median(f2)) if f2.size else 0.0
    return (span < STILL_RANGE) | (f2 <= STILL_JERK * scale)


@dataclass(frozen=True)
class Limits:
    """Per-channel limits and where each came from.

    Attributes:
        a_max: channel name -> max |acceleration| [unit/s^2].
        j_max: channel name -> max |jerk| [unit/s^3].
        source: channel name -> "joint_limits.yaml" or "original peak x 1.25".
        v_max: name -> max |velocity| [unit/s], for the names that have one.
        v_source: name -> "joint_limits.yaml" or "URDF", for the names in ``v_max``.
        position: joint name -> (lower, upper) [m or rad], for the joints that have a range.
        enforce_range: whether leaving ``position`` fails standard III (else it is reported).
        effort: joint name -> the limits file's torque limit [N m or N] (inf: the file removes
            the URDF's), for the joints it gives one.
    """

    a_max: dict[str, float]
    j_max: dict[str, float]
    source: dict[str, str]
    v_max: dict[str, float] = field(default_factory=dict)
    v_source: dict[str, str] = field(default_factory=dict)
    position: dict[str, tuple[float, float]] = field(default_factory=dict)
    enforce_range: bool = True
    effort: dict[str, float] = field(default_factory=dict)


#: The retimed motion is "near" a limit within this fraction of the joint's range.
NEAR_LIMIT = 0.01
#: A value past its range by at most this [m or rad] is round-off, not outside it.
RANGE_TOLERANCE = 1e-9

#: ``limits_outside`` in a cell: an input outside a joint's range is refused, or reported.
LIMITS_OUTSIDE = ("refuse", "report")


#: The largest limits file [bytes].
MAX_LIMITS_BYTES = 4 * 2**20


def read_limits_file(path: str | Path) -> dict[str, dict[str, float]]:
    """Read a MoveIt ``joint_limits.yaml``: name -> {"v_max", "a_max", "j_max", "tau_max"}
    (those given).

    Raises:
        ConfigError: naming the file: not a regular file of at most MAX_LIMITS_BYTES, not YAML
            (or nested too deep), no ``joint_limits`` mapping, a joint given twice, a limit that
            is not a positive number.
    """
    path = Path(path)
    src = str(path)
    what = "a MoveIt joint_limits.yaml"
    doc = _load_yaml(read_text(path, MAX_LIMITS_BYTES, what=what), src)
    table = doc.get("joint_limits") if isinstance(doc, dict) else None
    if not isinstance(table, dict):
        raise ConfigError("has no 'joint_limits:' mapping of joint names", src)
    out: dict[str, dict[str, float]] = {}
    for name, entry in table.items():
        if not isinstance(entry, dict):
            raise ConfigError(f"joint_limits.{str(name)[:40]} is not a mapping", src)
        got = {}
        for key, flag, tag in (
            ("max_velocity", "has_velocity_limits", "v_max"),
            ("max_acceleration", "has_acceleration_limits", "a_max"),
            ("max_jerk", "has_jerk_limits", "j_max"),
            ("max_effort", "has_effort_limits", "tau_max"),
        ):
            if key in entry and entry.get(flag, True):
                value = entry[key]
                number = isinstance(value, (int, float)) and not isinstance(value, bool)
                if not (number and math.isfinite(value) and value > 0):
                    raise ConfigError(
                        f"joint_limits.{str(name)[:40]}.{key} = {short(value)} must be a positive "
                        "finite number",
                        src,
                    )
                got[tag] = float(value)
        if entry.get("has_velocity_limits") is False:  # MoveIt: no velocity limit, not the URDF's
            got["v_max"] = math.inf
        if entry.get("has_effort_limits") is False:  # no torque limit, not the URDF's either
            got["tau_max"] = math.inf
        out[str(name)] = got
    return out


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing a key given twice in one mapping (YAML says a mapping's
    keys are unique; PyYAML would keep the last silently)."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                continue
            key = self.construct_object(key_node)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"the key {short(key)} is given twice", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _load_yaml(text: str, src: str):
    try:
        return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader
    except yaml.YAMLError as exc:
        first = " ".join(str(exc).split())[:200] or type(exc).__name__
        raise ConfigError(f"is not valid YAML ({first})", src) from None
    except (RecursionError, MemoryError) as exc:
        raise parser_error(exc, src, "a joint_limits.yaml needs three levels") from None


def resolve_limits(
    names: tuple[str, ...],
    a_peak_before: np.ndarray,
    j_peak_before: np.ndarray,
    given: dict[str, dict[str, float]] | None = None,
    margin: float = DEFAULT_MARGIN,
    urdf_velocity: dict[str, float] | None = None,
    position: dict[str, tuple[float, float]] | None = None,
    enforce_range: bool = True,
) -> Limits:
    """Limits for every channel: the file's where it names one, else the original peak x margin
    (a_max, j_max), else the URDF's (v_max: ``urdf_velocity``, name -> [unit/s]; ``position``,
    joint name -> (lower, upper), as :class:`Limits` keeps them)."""
    given = given or {}
    v_max, v_source = {}, {}
    for name in names:
        if "v_max" in given.get(name, {}):
            if math.isfinite(given[name]["v_max"]):
                v_max[name], v_source[name] = given[name]["v_max"], "joint_limits.yaml"
        elif math.isfinite((urdf_velocity or {}).get(name, math.inf)):
            v_max[name], v_source[name] = float(urdf_velocity[name]), "URDF"
    a_max, j_max, source = {}, {}, {}
    a_floor = STILL_FLOOR * float(np.max(a_peak_before))
    j_floor = STILL_FLOOR * float(np.max(j_peak_before))
    for i, name in enumerate(names):
        entry = {k: v for k, v in given.get(name, {}).items() if k in ("a_max", "j_max")}
        a_max[name] = entry.get("a_max", max(float(a_peak_before[i]) * margin, a_floor))
        j_max[name] = entry.get("j_max", max(float(j_peak_before[i]) * margin, j_floor))
        if entry:
            source[name] = "joint_limits.yaml" + ("" if len(entry) == 2 else " + original peak")
        else:
            source[name] = f"original peak x {margin:g}"
    position = {n: r for n, r in (position or {}).items() if n in names}
    effort = {n: e["tau_max"] for n, e in given.items() if "tau_max" in e}
    return Limits(a_max, j_max, source, v_max, v_source, position, enforce_range, effort)


@dataclass(frozen=True)
class RangeCheck:
    """One name's values against its position range.

    Attributes:
        lower, upper: the range [m or rad].
        outside: how far the values leave it (0 inside) [m or rad].
        margin: the least distance to either end over the range's width (negative outside).
    """

    lower: float
    upper: float
    outside: float
    margin: float

    @property
    def near(self) -> bool:
        """Within :data:`NEAR_LIMIT` of the range's width of a limit (or outside)."""
        return self.margin < NEAR_LIMIT


def range_check(lower: float, upper: float, low: float, high: float) -> RangeCheck:
    """Values spanning [low, high] against the range [lower, upper] (all [m or rad])."""
    outside = max(lower - low, high - upper, 0.0)
    width = upper - lower
    margin = min(low - lower, upper - high) / width if width > 0 else -outside
    return RangeCheck(lower, upper, float(outside), float(margin))
