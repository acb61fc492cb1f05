"""Progress lines of the long stages (the collision sweep, the press phases' and the
neighbours' shifts' searches): at most one a second, none in a stage's first second, each
ending in the seconds the stage has run. A stage without a ``say`` says nothing (``-q``). The
command's lines on stderr (:class:`RunLines`) are what ``say`` is in a run of ``kinetime``."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

from .errors import one_line

#: Seconds between two progress lines of one stage (and before its first).
PROGRESS_EVERY = 1.0


class Progress:
    """A stage's progress lines.

    Args:
        say: where the lines go (None: nowhere).
        every: seconds between two lines, and before the first (default PROGRESS_EVERY).
    """

    def __init__(self, say: Callable[[str], None] | None, every: float | None = None) -> None:
        self.say, self.every = say, PROGRESS_EVERY if every is None else every
        self.start = self.last = time.perf_counter()

    def tick(self, message: Callable[[], str]) -> None:
        """Say ``message()`` (made only when said) if a line is due."""
        now = time.perf_counter()
        if self.say is not None and now - self.last >= self.every:
            self.last = now
            self.say(f"{message()}, {now - self.start:.0f} s")


class RunLines:
    """A command's lines on stderr: a short line per stage once the run has taken about a
    second (always with -v; none with -q), each one line of plain text."""

    def __init__(self, quiet: bool, verbose: bool) -> None:
        self.quiet, self.verbose = quiet, verbose
        self.start = time.perf_counter()
        self.pending: list[str] = []

    def __call__(self, message: str) -> None:
        if self.quiet:
            return
        elapsed = time.perf_counter() - self.start
        line = f"kinetime: [{elapsed:6.2f} s] {one_line(message)}"
        if self.verbose or elapsed > 1.0:
            for p in self.pending:
                print(p, file=sys.stderr)
            self.pending.clear()
            print(line, file=sys.stderr)
        else:
            self.pending.append(line)
