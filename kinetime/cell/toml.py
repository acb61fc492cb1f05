"""A TOML file read strictly: typed getters that name the file and the key, and an error for every
key left unread. The cell reader (:mod:`~kinetime.cell.reader`) and the line reader
(:mod:`~kinetime.line.reader`) read through it.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, short
from ..reading import MAX_MAGNITUDE, MAX_TEXT_BYTES, parser_error, read_text
from .model import MAX_SIZE

#: The most tables of one array of tables (``[[stations]]``, ``[[neighbours]]``, ``[[pairs]]``,
#: ``[[districts]]``, a line's ``[[robots]]`` and ``[[presses]]``): a bound on the bodies a run
#: checks and on its work.
MAX_TABLES = 64

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


class Table:
    """A TOML table being read: typed getters, and an error for every key left unread."""

    def __init__(self, data: Any, where: str, src: str) -> None:
        if not isinstance(data, dict):
            raise ConfigError(f"{where} must be a table", src)
        self.data, self.where, self.src, self.used = data, where, src, set()

    def _key(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def err(self, key: str, msg: str) -> ConfigError:
        return ConfigError(f"{self._key(key)} {msg}", self.src)

    def get(self, key: str, default: Any = None) -> Any:
        self.used.add(key)
        return self.data.get(key, default)

    def number(self, key: str, default: Any = None, *, positive: bool = False) -> Any:
        value = self.get(key, default)
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
            raise self.err(key, f"= {short(value)} must be a finite number")
        if positive and not value > 0:
            raise self.err(key, f"= {short(value)} must be > 0")
        if abs(value) > MAX_MAGNITUDE:
            raise self.err(
                key, f"= {short(value)} is implausibly large (at most {MAX_MAGNITUDE:g})"
            )
        return float(value)

    def vector(self, key: str, length: int, default: Any = None, *, positive: bool = False) -> Any:
        value = self.get(key, default)
        if value is None:
            return None
        if not (isinstance(value, list) and len(value) == length):
            raise self.err(key, f"= {short(value)} must be a list of {length} numbers")
        out = self.numbers(key, value)
        if positive and not all(v > 0 for v in out):
            raise self.err(key, f"= {short(value)} must have every entry > 0 (a size)")
        if positive and max(out) > MAX_SIZE:
            raise self.err(
                key, f"= {short(value)} is implausibly large for a size [m] (at most {MAX_SIZE:g})"
            )
        return out

    def numbers(self, key: str, value: Any) -> tuple[float, ...]:
        """A list of finite numbers of plausible magnitude (not booleans, strings or lists)."""
        ok = isinstance(value, list) and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value
        )
        if not ok or not np.all(np.isfinite(value)):
            raise self.err(key, f"= {short(value)} must be a list of finite numbers")
        if value and max(abs(v) for v in value) > MAX_MAGNITUDE:
            raise self.err(
                key, f"= {short(value)} is implausibly large (at most {MAX_MAGNITUDE:g} in size)"
            )
        return tuple(float(v) for v in value)

    def names(self, key: str) -> tuple[str, ...] | None:
        value = self.get(key)
        if value is None:
            return None
        if isinstance(value, str):
            value = [v.strip() for v in value.split(",") if v.strip()]
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.err(key, f"= {short(value)} must be a list of names")
        if not value:
            raise self.err(key, "= [] names nothing; name at least one, or leave the key out")
        twice = [v for i, v in enumerate(value) if v in value[:i]]
        if twice:
            raise self.err(key, f"names {short(twice[0])} twice; name each once")
        return tuple(value)

    def string(self, key: str, default: str | None = None) -> str | None:
        value = self.get(key, default)
        if value is not None and not isinstance(value, str):
            raise self.err(key, f"= {short(value)} must be a string")
        return value

    def boolean(self, key: str, default: bool) -> bool:
        value = self.get(key, default)
        if not isinstance(value, bool):
            raise self.err(key, f"= {short(value)} must be true or false")
        return value

    def table(self, key: str) -> Table | None:
        value = self.get(key)
        return None if value is None else Table(value, self._key(key), self.src)

    def tables(self, key: str) -> list[Table]:
        value = self.get(key, [])
        if not isinstance(value, list):
            raise self.err(key, "must be an array of tables ([[" + key + "]])")
        if len(value) > MAX_TABLES:
            raise self.err(
                key,
                f"has {len(value)} [[{key}]] tables, more than the {MAX_TABLES} kinetime takes "
                "(each is a body, a rule or a robot the run checks at every sample); give fewer",
            )
        return [Table(v, f"{self._key(key)}[{i}]", self.src) for i, v in enumerate(value)]

    def finish(self, also: tuple[str, ...] = (), hidden: tuple[str, ...] = ()) -> None:
        """Refuse the first key nobody read, naming the closest known key.

        Args:
            also: keys read elsewhere that the message lists as known (a line robot's own).
            hidden: keys read here that the message leaves out (refused elsewhere).
        """
        unknown = sorted(set(self.data) - self.used - set(also))
        if unknown:
            import difflib

            names = sorted((self.used | set(also)) - set(hidden))
            close = difflib.get_close_matches(unknown[0], names, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            raise self.err(
                unknown[0],
                f"is not a known key ({hint}known here: {', '.join(names)}); remove or rename it",
            )


def load_toml(path: Path, missing: str) -> dict:
    """The parsed document of a TOML file.

    Args:
        path: the file.
        missing: what to say when there is no such file (the fix).

    Raises:
        ConfigError: the file is missing, unreadable or not valid TOML.
    """
    src = str(path)
    if not Path(path).exists() and not Path(path).is_symlink():
        raise ConfigError(missing, src)
    text = read_text(path, MAX_TEXT_BYTES, what="a TOML file")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        first = str(exc).splitlines()[0][:160] if str(exc) else "a syntax error"
        raise ConfigError(f"is not valid TOML ({first}); fix the syntax", src) from None
    except (RecursionError, MemoryError) as exc:
        raise parser_error(exc, src, "a cell or line file needs a few levels") from None
