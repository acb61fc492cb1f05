"""Atomic file output: every file kinetime writes appears whole or not at all, and an output
folder is replaced as one step.

An :class:`OutputFolder` is reserved before any stage runs (so a location that cannot be written
is a clear error up front), locked against a second run into the same folder, filled in a stage
folder beside it, and published by one exchange of the two folders: a reader sees the old
folder or the new one, whole, never a mix.
"""

from __future__ import annotations

import ctypes
import errno
import fcntl
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from .errors import ConfigError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _umask()
#: Stage and lock files beside an output folder ``out`` are ``.out.stage-*`` and ``.out.lock``.
STAGE_INFIX = ".stage-"


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and a rename."""
    write_atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def write_atomic(path: Path, write: Callable[[Path], object]) -> None:
    """Call ``write(tmp_path)``, then rename the temporary file onto ``path``.

    Args:
        path: the final file.
        write: writes the whole file to the path it is given.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def check_not_an_input(output: Path, inputs: list[Path], option: str) -> None:
    """Refuse an output (a file, or a folder that will be replaced whole) that is one of the
    inputs or holds one of them: :class:`ConfigError` naming both."""
    out = Path(output).resolve()
    for given in inputs:
        if given is None:
            continue
        src = Path(given).resolve()
        if src == out or out in src.parents:
            what = "is" if src == out else "holds"
            raise ConfigError(
                f"{output} {what} the input {given}, which would be overwritten; choose "
                "another output path",
                option,
            )


class OutputFolder:
    """An output folder being written: reserve it, fill :attr:`stage`, :meth:`publish` it.

    Use as a context manager: on leaving without :meth:`publish` (an error, Ctrl-C, SIGTERM)
    the stage is removed and the old folder is left as it was.

    Args:
        final: the folder the outputs go to.
        option: the option that named it, for messages ("--out").
    """

    def __init__(self, final: Path, option: str = "--out") -> None:
        self.final, self.option = Path(final), option
        self.stage: Path | None = None
        self._lock_fd: int | None = None
        self._lock_path: Path | None = None
        self._made: list[Path] = []  # folders reserve() created, removed again if unpublished

    def __enter__(self) -> OutputFolder:
        self.reserve()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _error(self, message: str) -> ConfigError:
        return ConfigError(f"{self.final}: {message}", self.option)

    def reserve(self) -> None:
        """Check the location, take the lock, clear stale stages, make the stage folder.

        Raises:
            ConfigError: the path is a file, a dangling link, under a file, not writable,
                too long, or another run holds it.
        """
        final = self.final
        if final.is_symlink() and not final.exists():
            raise self._error("is a dangling symbolic link; remove it or choose another --out")
        if final.exists() and not final.is_dir():
            raise self._error("is a file, not a folder; choose another --out")
        if final.is_dir() and any(final.iterdir()) and not _is_output(final):
            raise self._error(
                "exists and is not an output folder of kinetime (no report.json or line.json "
                "in it), and would be replaced whole; choose a new folder, or empty that one"
            )
        try:
            self._made = _make_parents(final.parent)
            self._lock()
            self._clear_stale()
            self.stage = Path(
                tempfile.mkdtemp(prefix=f".{final.name}{STAGE_INFIX}", dir=final.parent)
            )
        except ConfigError:
            self.close()
            raise
        except OSError as exc:
            self.close()
            raise self._error(f"cannot be written ({_reason(exc)}); choose another --out") from None

    def _lock(self) -> None:
        """Take ``.<name>.lock`` beside the folder (removed again on :meth:`close`)."""
        path = self.final.parent / f".{self.final.name}.lock"
        while True:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666 & ~_UMASK)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                other = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
                os.close(fd)
                raise self._error(
                    f"another kinetime run (pid {other}) is writing this folder; wait for it to "
                    "finish or choose another --out"
                ) from None
            try:
                same = os.stat(path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # the holder removed the file between our open and lock: again
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._lock_fd, self._lock_path = fd, path

    def _clear_stale(self) -> None:
        """Stage folders of this output left by a killed run (the lock is ours: none is live);
        an old folder set aside by a run killed between its two renames is put back first."""
        final = self.final
        for old in sorted(final.parent.glob(f".{final.name}{STAGE_INFIX}*")):
            if not final.exists() and (old / final.name).is_dir():
                os.rename(old / final.name, final)
            shutil.rmtree(old, ignore_errors=True)

    def publish(self) -> None:
        """Put the stage in place of the final folder as one step; the old one is removed.

        Raises:
            ConfigError: the outputs could not be moved into place (the stage is removed).
        """
        stage, final = self.stage, self.final
        try:
            os.chmod(stage, 0o777 & ~_UMASK)
            if not final.exists():
                os.rename(stage, final)
            elif not _exchange(stage, final):
                _replace_in_two_steps(stage, final)
        except OSError as exc:
            if exc.errno not in (errno.EXDEV, errno.EBUSY):
                reason = _reason(exc)
                raise self._error(f"the outputs could not be moved into place ({reason})") from None
            _copy_into(stage, final)  # a mount point: the folder itself cannot be replaced
        finally:
            shutil.rmtree(stage, ignore_errors=True)  # after an exchange: the old outputs
            self.stage = None

    def close(self) -> None:
        """Remove the stage (if not published) and the lock; an unpublished run leaves
        nothing behind, not even the folders it created for the output."""
        published = self.stage is None and self._lock_fd is not None and self.final.exists()
        if self.stage is not None:
            shutil.rmtree(self.stage, ignore_errors=True)
            self.stage = None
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


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_uint,
    ]
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(code, os.strerror(code), str(b))


def _replace_in_two_steps(stage: Path, final: Path) -> None:
    """Without an atomic exchange: the old folder aside, the stage in, the old one removed."""
    aside = Path(tempfile.mkdtemp(prefix=f".{final.name}{STAGE_INFIX}old-", dir=final.parent))
    os.rename(final, aside / final.name)
    os.rename(stage, final)
    shutil.rmtree(aside, ignore_errors=True)


def _copy_into(stage: Path, final: Path) -> None:
    """Replace the contents of a folder that cannot itself be renamed, file by file."""
    for old in final.iterdir():
        if old.is_dir() and not old.is_symlink():
            shutil.rmtree(old)
        else:
            old.unlink()
    for src in sorted(stage.rglob("*")):
        dst = final / src.relative_to(stage)
        if src.is_dir():
            dst.mkdir(parents=True, exist_ok=True)
        else:
            shutil.copy2(src, dst)
