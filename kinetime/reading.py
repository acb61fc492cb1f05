"""Reading an input file: a regular file of bounded size, opened once, or a clear error.

Every file kinetime reads (a trajectory CSV, a cell or line file, a limits file, a URDF, a mesh)
goes through :func:`read_bytes` or :func:`read_text`: a folder, a FIFO, a socket or a device
(``/dev/zero``) is refused before it is opened for reading, and so is a file larger than the
bound its kind allows, so no read blocks or fills the memory.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from .errors import ConfigError, KinetimeError

#: The largest text input (a cell, line or limits file, a URDF) [bytes].
MAX_TEXT_BYTES = 16 * 2**20
#: The largest magnitude of any number an input gives (a trajectory's times and values, a cell
#: file's lengths, times and angles, a URDF's origins and limits, a mesh's vertices): larger is
#: a typo or a unit error, and breaks FCL's and Pinocchio's arithmetic.
MAX_MAGNITUDE = 1e6


def read_bytes(
    path: str | Path,
    limit: int,
    *,
    what: str = "file",
    error: type[KinetimeError] = ConfigError,
    bound: str = "",
    source: str | None = None,
) -> bytes:
    """The content of a regular file of at most ``limit`` bytes.

    Args:
        path: the file.
        limit: the most bytes accepted.
        what: what the file should be, for the message ("a trajectory CSV").
        error: the error type raised.
        bound: how to lift the bound, for the message of a file too large ("raise
            --max-samples"); empty: the bound is fixed.
        source: what the message names (default: the path).

    Raises:
        ``error``: missing, not a regular file, unreadable, or larger than ``limit``.
    """
    path = Path(path)
    src = source if source is not None else str(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise error(f"no such file; give {what}", src) from None
    except OSError as exc:
        raise error(f"cannot be read ({exc.strerror or exc}); give {what}", src) from None
    _check_kind(info.st_mode, what, error, src)
    _check_size(info.st_size, limit, what, error, bound, src)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise error(f"cannot be read ({exc.strerror or exc}); give {what}", src) from None
    with os.fdopen(fd, "rb") as f:
        info = os.fstat(f.fileno())  # the file opened, not one swapped in since the stat
        _check_kind(info.st_mode, what, error, src)
        try:
            data = f.read(limit + 1)
        except OSError as exc:
            raise error(f"cannot be read ({exc.strerror or exc})", src) from None
    _check_size(len(data), limit, what, error, bound, src)
    return data


def read_text(
    path: str | Path,
    limit: int = MAX_TEXT_BYTES,
    *,
    what: str = "file",
    error: type[KinetimeError] = ConfigError,
    bound: str = "",
    source: str | None = None,
    encoding: str = "utf-8",
) -> str:
    """The text of a regular file of at most ``limit`` bytes (see :func:`read_bytes`).

    Raises:
        ``error``: as :func:`read_bytes`, or the bytes are not text in ``encoding``.
    """
    data = read_bytes(path, limit, what=what, error=error, bound=bound, source=source)
    try:
        return data.decode(encoding)
    except UnicodeDecodeError:
        src = source if source is not None else str(path)
        raise error(f"is not UTF-8 text; give {what} saved as UTF-8", src) from None


def _check_kind(mode: int, what: str, error: type[KinetimeError], src: str) -> None:
    if stat.S_ISDIR(mode):
        raise error(f"is a folder; give {what}", src)
    if not stat.S_ISREG(mode):
        raise error(f"is not a regular file (a FIFO, socket or device); give {what}", src)


def _check_size(
    size: int, limit: int, what: str, error: type[KinetimeError], bound: str, src: str
) -> None:
    if size > limit:
        fix = f"; {bound}" if bound else f"; give a smaller {what.split(' ', 1)[-1]}"
        raise error(f"is {_size(size)}, more than the {_size(limit)} accepted{fix}", src)


def _size(n: int) -> str:
    return f"{n / 2**20:.3g} MB" if n >= 2**20 else f"{n} bytes"


def parser_error(
    exc: RecursionError | MemoryError,
    src: str,
    needs: str,
    error: type[KinetimeError] = ConfigError,
) -> KinetimeError:
    """The one-line error for a parser (TOML, YAML, XML) that ran out of stack or memory on a
    file within its size bound: nesting thousands deep, or an expansion (aliases) too large.

    Args:
        exc: what the parser raised.
        src: the file.
        needs: what the file's kind needs, for the fix ("a joint_limits.yaml needs three
            levels").
        error: the error type returned.
    """
    if isinstance(exc, RecursionError):
        return error(f"nests mappings, tables or lists too deep to read; {needs}", src)
    return error(f"takes more memory to read than there is; {needs}: give a smaller file", src)
