"""The compute time of a run's stages, as the report's ``timing`` gives it."""

from __future__ import annotations

import time


class Clock:
    """Laps of a run: each stage's time since the last lap [s], summed over repeats."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._t = time.perf_counter()
        self._start = self._t

    def lap(self, stage: str) -> None:
        """Add the time since the last lap (or the start) to ``stage``."""
        now = time.perf_counter()
        self.seconds[stage] = self.seconds.get(stage, 0.0) + now - self._t
        self._t = now

    def total(self) -> dict[str, float]:
        """Every stage's time, and "total": the time since the clock started [s]."""
        return {**self.seconds, "total": time.perf_counter() - self._start}
