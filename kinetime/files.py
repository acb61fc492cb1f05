"""Atomic file output: every file kinetime writes appears whole or not at all, and an output
folder is replaced as one step.

An :class:`OutputFolder` is reserved before any stage runs (so a location that cannot be written
is a clear error up front), locked against a second run into the same folder, filled in a stage
folder beside it, and published by one exchange of the two folders: a reader sees the old
folder or the new one, whole, never a mix.
"""

from __future__ import annotations

import errno
import fcntl
import os
import shutil
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path

from .errors import ConfigError
from .stage_files import (
    STAGE_INFIX,
    copy_into,
    exchange,
    is_real_dir,
    name_max,
    new_stage,
    replace_in_two_steps,
    stage_kind,
)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _umask()


def shown(path: object) -> str:
    """A path (or any text) as one line of plain text: a control character, a newline or a
    terminal escape is spelt out as ``repr`` spells it, so a message stays one clean line."""
    text = str(path)
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and a rename.

    The temporary file is created new (``O_EXCL``: never a planted link) and written through
    its descriptor; the rename replaces ``path`` itself, never what a link there points to.
    """
    write_atomic(path, data=text.encode("utf-8"))


def write_atomic(
    path: Path, write: Callable[[Path], object] | None = None, *, data: bytes | None = None
) -> None:
    """Call ``write(tmp_path)`` (or write ``data``), then rename the temporary file onto ``path``.

    Args:
        path: the final file.
        write: writes the whole file to the path it is given (a new file, created with
            ``O_EXCL`` in the same folder).
        data: the whole content instead, written through the temporary file's descriptor.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    tmp = Path(tmp_name)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data or b"")
        if write is not None:
            write(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def check_not_an_input(output: Path, inputs: list[Path], option: str) -> None:
    """Refuse an output (a file, or a folder that will be replaced whole) that is an input,
    holds one, or lies inside an input folder (a package folder).

    Paths are compared resolved (links followed) and by device and inode where both exist (a
    hard link, a bind mount); a missing input is compared by its resolved path alone.

    Raises:
        ConfigError: naming the output and the input.
    """
    out = _real(output)
    out_id = _identity(output)
    out_parents = [(p, _identity(p)) for p in out.parents]

    def same(path: Path, ident) -> bool:
        return _real(path) == out or (ident is not None and ident == out_id)

    for given in inputs:
        if given is None:
            continue
        src = _real(given)
        what = None
        if same(given, _identity(given)):
            what = "is the input"
        elif any(same(p, _identity(p)) for p in src.parents):
            what = "holds the input"
        elif os.path.isdir(src):
            src_id = _identity(src)
            if any(p == src or (i is not None and i == src_id) for p, i in out_parents):
                what = "is inside the input folder"
        if what is not None:
            raise ConfigError(
                f"{shown(output)} {what} {shown(given)}, which would be overwritten or "
                "deleted; choose another output path",
                option,
            )


def _real(path) -> Path:
    """The absolute path with every link resolved (as far as it exists)."""
    try:
        return Path(path).resolve()
    except (OSError, ValueError, RuntimeError):  # a name too long, a NUL, a link loop
        return Path(os.path.abspath(path))


def _identity(path) -> tuple[int, int] | None:
    """(device, inode) of what ``path`` names, links followed; None if it cannot be seen."""
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return None
    return st.st_dev, st.st_ino


class OutputFolder:
    """An output folder being written: reserve it, fill :attr:`stage`, :meth:`publish` it.

    Use as a context manager: on leaving without :meth:`publish` (an error, Ctrl-C, SIGTERM)
    the stage is removed and the old folder is left as it was.

    The stage is ``.<name>.stage-XXXXXXXX/<name>`` beside the folder: its outer folder holds
    :data:`STAGE_MARKER`, so a later run removes a stage a killed run left only when it is a
    real folder of this user with kinetime's marker (never a planted link).

    Args:
        final: the folder the outputs go to.
        option: the option that named it, for messages ("--out").
    """

    def __init__(self, final: Path, option: str = "--out") -> None:
        self.final, self.option = Path(final), option
        self.stage: Path | None = None
        self._root: Path | None = None  # the marked folder that holds the stage
        self._lock_fd: int | None = None
        self._lock_path: Path | None = None
        self._made: list[Path] = []  # folders reserve() created, removed again if unpublished

    def __enter__(self) -> OutputFolder:
        self.reserve()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _error(self, message: str) -> ConfigError:
        return ConfigError(f"{shown(self.final)}: {message}", self.option)

    def reserve(self) -> None:
        """Check the location, take the lock, clear stale stages, make the stage folder.

        Raises:
            ConfigError: the path is a file, a dangling link, under a file, not writable,
                too long, or another run holds it.
        """
        try:
            self._check_location()
            self._made = _make_parents(self.final.parent)
            self._lock()
            self._clear_stale()
            self._root = new_stage(self.final, "stage")
            self.stage = self._root / self.final.name
            self.stage.mkdir()
        except ConfigError:
            self.close()
            raise
        except OSError as exc:
            self.close()
            raise self._error(f"cannot be written ({_reason(exc)}); choose another --out") from None

    def _check_location(self) -> None:
        final = self.final
        longest = name_max(final.parent) - len(STAGE_INFIX) - 10  # ".<name>.stage-XXXXXXXX"
        if len(os.fsencode(final.name)) > longest:
            raise self._error(
                f"the name is {len(os.fsencode(final.name))} bytes long, more than the "
                f"{longest} this file system leaves for it beside kinetime's stage folder; "
                "choose a shorter --out"
            )
        if final.is_symlink() and not final.exists():
            raise self._error("is a dangling symbolic link; remove it or choose another --out")
        if final.exists() and not final.is_dir():
            raise self._error("is a file, not a folder; choose another --out")
        if final.is_dir() and any(final.iterdir()) and not _is_output(final):
            raise self._error(
                "exists and is not an output folder of kinetime (no report.json or line.json "
                "in it), and would be replaced whole; choose a new folder, or empty that one"
            )

    def _lock(self) -> None:
        """Take ``.<name>.lock`` beside the folder (removed again on :meth:`close`); a link or
        anything but kinetime's small lock file there is refused, never opened through."""
        path = self.final.parent / f".{self.final.name}.lock"
        while True:
            fd = _open_lock(path, self._error)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                other = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
                os.close(fd)
                raise self._error(
                    f"another kinetime run (pid {shown(other)}) is writing this folder; wait for "
                    "it to finish or choose another --out"
                ) from None
            try:
                same = os.lstat(path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # the holder removed the file between our open and lock: again
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._lock_fd, self._lock_path = fd, path

    def _clear_stale(self) -> None:
        """Stage folders of this output left by a killed run (the lock is ours: none is live),
        only those that are ours; an old folder set aside by a run killed between its two
        renames is put back first."""
        final = self.final
        prefix = f".{final.name}{STAGE_INFIX}"
        with os.scandir(final.parent) as entries:
            stale = sorted(e.name for e in entries if e.name.startswith(prefix))
        for name in stale:
            old = final.parent / name
            kind = stage_kind(old)
            if kind is None:
                continue  # not a stage of ours: left alone
            inner = old / final.name
            if kind == "aside" and not os.path.lexists(final) and is_real_dir(inner):
                os.rename(inner, final)
            shutil.rmtree(old, ignore_errors=True)

    def publish(self) -> None:
        """Put the stage in place of the final folder as one step; the old one is removed.

        Raises:
            ConfigError: the outputs could not be moved into place (the stage is removed).
        """
        stage, final = self.stage, self.final
        try:
            if not final.exists():
                os.rename(stage, final)
            elif not exchange(stage, final):
                replace_in_two_steps(stage, final)
        except OSError as exc:
            if exc.errno not in (errno.EXDEV, errno.EBUSY):
                reason = _reason(exc)
                raise self._error(f"the outputs could not be moved into place ({reason})") from None
            copy_into(stage, final)  # a mount point: the folder itself cannot be replaced
        finally:
            # after an exchange the old outputs (or the link --out was) are in the stage's place
            shutil.rmtree(self._root, ignore_errors=True)
            self.stage = self._root = None

    def close(self) -> None:
        """Remove the stage (if not published) and the lock; an unpublished run leaves
        nothing behind, not even the folders it created for the output."""
        published = self._root is None and self._lock_fd is not None and self.final.exists()
        if self._root is not None:
            shutil.rmtree(self._root, ignore_errors=True)
            self.stage = self._root = None
        if self._lock_fd is not None:
            self._lock_path.unlink(missing_ok=True)  # while holding it: see _lock
            os.close(self._lock_fd)
            self._lock_fd = None
        if not published:
            for folder in reversed(self._made):
                try:
                    folder.rmdir()
                except OSError:
                    break


#: The most bytes a lock file holds (a pid and a newline); a bigger file is not a lock.
_LOCK_MAX = 64


def _open_lock(path: Path, error: Callable[[str], ConfigError]) -> int:
    """The lock file's descriptor, opened without following a link; refused when the path is
    a link, not a regular file, linked elsewhere too, or bigger than a pid."""
    flags = os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC
    try:
        fd = os.open(path, flags, 0o666 & ~_UMASK)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise error(
                f"its lock {shown(path.name)} is a symbolic link, not kinetime's lock; remove "
                "the link (kinetime never writes through one) or choose another --out"
            ) from None
        if exc.errno not in (errno.EISDIR, errno.ENXIO):
            raise
        fd = None
    st = os.fstat(fd) if fd is not None else None
    if st is None or not stat.S_ISREG(st.st_mode) or st.st_nlink != 1 or st.st_size > _LOCK_MAX:
        if fd is not None:
            os.close(fd)
        raise error(
            f"its lock {shown(path.name)} is not kinetime's lock (not a small file of its own); "
            "remove it or choose another --out"
        )
    return fd


def _is_output(folder: Path) -> bool:
    """A folder a kinetime run wrote (its report), so one that a new run may replace."""
    return (folder / "report.json").is_file() or (folder / "line.json").is_file()


def _make_parents(folder: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; the created ones, outermost first."""
    missing = []
    while not folder.exists():
        missing.append(folder)
        folder = folder.parent
    for f in reversed(missing):
        f.mkdir()
    return list(reversed(missing))


def _reason(exc: OSError) -> str:
    return exc.strerror.lower() if exc.strerror else type(exc).__name__
