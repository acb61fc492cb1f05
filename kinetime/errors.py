"""The error types of kinetime.

Every error the user can cause is a :class:`KinetimeError`. Its message is one line that says which
input is wrong, what was seen, what was expected, and how to fix it; the CLI prints it and exits 2.
"""

from __future__ import annotations

import reprlib
from typing import Any

_SHORT = reprlib.Repr()
_SHORT.maxlevel, _SHORT.maxlist, _SHORT.maxdict, _SHORT.maxstring, _SHORT.maxother = 3, 8, 6, 40, 40


def short(value: Any) -> str:
    """A bad value as a message may show it: its ``repr`` cut to 60 characters (a value nested
    deep or as large as the memory is never formatted whole)."""
    text = _SHORT.repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


class KinetimeError(Exception):
    """Root of every error kinetime raises on purpose.

    Args:
        message: one line: the input, what was seen, what was expected, the fix.
        source: the file or option the error is about, if any.
    """

    def __init__(self, message: str, source: str | None = None) -> None:
        self.source, self.message = source, message
        super().__init__(f"{source}: {message}" if source else message)

    def __reduce__(self):
        # through a process pool or a Dask cluster with every attribute, whatever __init__ takes
        return (_restore, (type(self), self.args, dict(self.__dict__)))

    def naming(self, source: str) -> KinetimeError:
        """The same error about ``source`` (a file's path) when it named the trajectory only
        generically ("trajectory") or named no input at all."""
        if self.source in (None, "trajectory"):
            self.source = source
            self.args = (f"{source}: {self.message}",)
        return self


#: The longest error line printed [characters]: a longer one keeps its start and its end (the
#: fix), cut in the middle.
MAX_LINE = 2000


def one_line(text: str) -> str:
    """``text`` as one line of plain text: every character that is not printable (a newline, a
    terminal's escape code, a NUL) written as Python's ``repr`` writes it (``\\n``, ``\\x1b``),
    so a path holding one can neither break an error line nor drive the terminal; at most
    :data:`MAX_LINE` characters."""
    if not text.isprintable():
        text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)
    if len(text) > MAX_LINE:
        text = f"{text[: MAX_LINE * 3 // 4]} ... {text[-MAX_LINE // 4 :]}"
    return text


def _restore(cls: type, args: tuple, state: dict) -> KinetimeError:
    err = Exception.__new__(cls)
    err.args = args
    err.__dict__.update(state)
    return err


class TrajectoryError(KinetimeError):
    """A trajectory CSV is malformed (header, numbers, spacing, length)."""


class TimingError(KinetimeError):
    """Die areas, districts or periods do not allow a stretch (Eq. (1)-(8))."""


class ConfigError(KinetimeError):
    """A cell file, limits file or command-line option is malformed."""


class RobotError(KinetimeError):
    """A URDF does not load, or joints, frames or task channels do not fit it."""


class IKError(KinetimeError):
    """Inverse kinematics failed at a sample.

    Attributes:
        time: the sample time [s].
        residual: the task-space residual norm at the end of the iterations.
        cause: "out of reach", "joint limit" or "singular".
    """

    def __init__(self, message: str, time: float, residual: float, cause: str) -> None:
        self.time = time
        self.residual = residual
        self.cause = cause
        super().__init__(message)
