"""The file-system steps under :class:`~kinetime.files.OutputFolder`: the marked stage folders
beside an output, which of them a later run may remove, the atomic exchange of two folders
(Linux ``renameat2``) and its fallbacks."""

from __future__ import annotations

import ctypes
import errno
import os
import shutil
import stat
import tempfile
from pathlib import Path

#: Stage and lock files beside an output folder ``out`` are ``.out.stage-*`` and ``.out.lock``.
STAGE_INFIX = ".stage-"


#: The file every stage folder holds: its content says "stage" or "aside" (an old folder set
#: aside during a publish without an atomic exchange).
STAGE_MARKER = ".kinetime-stage"


def new_stage(final: Path, kind: str) -> Path:
    """A new marked stage folder ``.<name>.stage-*`` beside ``final``."""
    root = Path(tempfile.mkdtemp(prefix=f".{final.name}{STAGE_INFIX}", dir=final.parent))
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC
    try:
        fd = os.open(root / STAGE_MARKER, flags, 0o600)
        with os.fdopen(fd, "w") as f:
            f.write(f"{kind}\n")
    except BaseException:
        shutil.rmtree(root, ignore_errors=True)
        raise
    return root


def stage_kind(folder: Path) -> str | None:
    """ "stage" or "aside" for a stage folder this user's kinetime made, else None (a link, a
    file, someone else's, or no marker)."""
    try:
        st = os.lstat(folder)
        if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid():
            return None
        fd = os.open(folder / STAGE_MARKER, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError:
        return None
    try:
        mark = os.fstat(fd)
        if not stat.S_ISREG(mark.st_mode) or mark.st_uid != os.getuid():
            return None
        kind = os.read(fd, 16).decode(errors="replace").strip()
    finally:
        os.close(fd)
    return kind if kind in ("stage", "aside") else None


def is_real_dir(path: Path) -> bool:
    try:
        return stat.S_ISDIR(os.lstat(path).st_mode)
    except OSError:
        return False


def name_max(folder: Path) -> int:
    """The longest file name [bytes] in ``folder`` (its nearest existing parent), else 255."""
    for f in (folder, *folder.parents):
        try:
            return os.pathconf(f, "PC_NAME_MAX")
        except (OSError, ValueError):
            continue
    return 255


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def exchange(a: Path, b: Path) -> bool:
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


def replace_in_two_steps(stage: Path, final: Path) -> None:
    """Without an atomic exchange: the old folder aside, the stage in, the old one removed."""
    aside = new_stage(final, "aside")
    os.rename(final, aside / final.name)
    os.rename(stage, final)
    shutil.rmtree(aside, ignore_errors=True)


def copy_into(stage: Path, final: Path) -> None:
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
