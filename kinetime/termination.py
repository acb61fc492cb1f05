"""A run stopped by SIGTERM or SIGHUP: the handler that turns the signal into an exception, so
the run unwinds (removing any stage folder) and exits 128 + the signal, and that exception found
behind another one a library raised while unwinding."""

from __future__ import annotations


class Terminated(BaseException):
    """SIGTERM or SIGHUP arrived: unwind (removing any stage folder) and exit 128 + signal."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(signum)


def terminate(signum: int, _frame) -> None:
    raise Terminated(signum)


def terminated_by(exc: BaseException) -> Terminated | None:
    """The :class:`Terminated` that ``exc`` was raised while handling, if any: a signal that
    unwinds through a library whose cleanup then fails (matplotlib's Agg renderer, stopped in
    a draw: "Invalid bounding box") is still the signal, not a bug."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, Terminated):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None
