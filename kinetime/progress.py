"""Progress lines of the long stages (the collision sweep, the press phases' and the
neighbours' shifts' searches): at most one a second, none in a stage's first second, each
ending in the seconds the stage has run. A stage without a ``say`` says nothing (``-q``)."""

from __future__ import annotations

import time
from collections.abc import Callable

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
