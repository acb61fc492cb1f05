"""Acceleration and jerk limits a_max, j_max per channel (standard III).

From a MoveIt-style ``joint_limits.yaml`` where given (``max_acceleration``, ``max_jerk`` per name,
honouring ``has_acceleration_limits`` / ``has_jerk_limits``); for every name it does not cover, the
original trajectory's own peak times :data:`DEFAULT_MARGIN`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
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
    """

    a_max: dict[str, float]
    j_max: dict[str, float]
    source: dict[str, str]


#: The largest limits file [bytes].
MAX_LIMITS_BYTES = 4 * 2**20


def read_limits_file(path: str | Path) -> dict[str, dict[str, float]]:
    """Read a MoveIt ``joint_limits.yaml``: name -> {"a_max": .., "j_max": ..} (those given).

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
            ("max_acceleration", "has_acceleration_limits", "a_max"),
            ("max_jerk", "has_jerk_limits", "j_max"),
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
) -> Limits:
    """Limits for every channel: the file's where it names one, else the original peak x margin."""
    given = given or {}
    a_max, j_max, source = {}, {}, {}
    a_floor = STILL_FLOOR * float(np.max(a_peak_before))
    j_floor = STILL_FLOOR * float(np.max(j_peak_before))
    for i, name in enumerate(names):
        entry = given.get(name, {})
        a_max[name] = entry.get("a_max", max(float(a_peak_before[i]) * margin, a_floor))
        j_max[name] = entry.get("j_max", max(float(j_peak_before[i]) * margin, j_floor))
        if entry:
            source[name] = "joint_limits.yaml" + ("" if len(entry) == 2 else " + original peak")
        else:
            source[name] = f"original peak x {margin:g}"
    return Limits(a_max, j_max, source)
