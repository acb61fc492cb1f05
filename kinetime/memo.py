"""Results kept by their exact input, for work a run does twice over.

The search's verdict of the chosen parameters (:func:`~kinetime.allocation.verdict.judge`) is
exactly the final run's refit, IK of the output grid, joint fit and metrics. Each of those keeps
its last few results in a :class:`Recent`, keyed by a digest of its inputs' bytes
(:func:`digest`), and returns a repeat's result again. Only an input equal bit for bit is a
repeat, so a kept result is the one the work would make; its arrays are read-only.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import TypeVar

import numpy as np

T = TypeVar("T")


def digest(*parts) -> bytes:
    """A digest of arrays (dtype, shape and bytes) and other values (their repr), in order."""
    h = hashlib.blake2b(digest_size=20)
    for part in parts:
        if isinstance(part, np.ndarray):
            a = np.ascontiguousarray(part)
            h.update(f"{a.dtype.str}{a.shape}".encode())
            h.update(a.tobytes())
        else:
            h.update(repr(part).encode())
        h.update(b"|")
    return h.digest()


def frozen(*arrays: np.ndarray | None) -> None:
    """Make arrays read-only (None skipped): kept results are shared."""
    for a in arrays:
        if a is not None:
            a.flags.writeable = False


class Recent:
    """The last ``size`` results, by key.

    Args:
        size: how many results to keep.
    """

    def __init__(self, size: int = 4) -> None:
        self.size = size
        self.kept: OrderedDict[Hashable, object] = OrderedDict()

    def get(self, key: Hashable, make: Callable[[], T]) -> T:
        """The result kept for ``key``, else ``make()`` (then kept; the oldest dropped)."""
        if key in self.kept:
            self.kept.move_to_end(key)
            return self.kept[key]  # type: ignore[return-value]
        value = make()
        self.kept[key] = value
        while len(self.kept) > self.size:
            self.kept.popitem(last=False)
        return value
