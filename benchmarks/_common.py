"""Shared bits of the benchmarks: the repository root and a best-of-N timer."""

from __future__ import annotations

import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def best_of(fn, repeat: int = 7) -> float:
    """The fastest of ``repeat`` runs of ``fn()`` [s] (after one warm-up run)."""
    fn()
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)
