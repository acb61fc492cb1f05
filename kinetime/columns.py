"""Per-column extremes of many samples of a few columns, shape (n, c), fast and exact.

numpy reduces a C-ordered (n, c) array along its first axis one row at a time, each a loop of
only c elements: for 25,000 samples of 10 columns that is 0.8 ms, against 0.05 ms for the same
numbers laid out (c, n). Here the rows are read in blocks of :data:`BLOCK` (one loop of
BLOCK * c elements each), and the block's results reduced again: a max or min is exact, so the
result is the one ``values.max(axis=0)`` gives, bit for bit (NaN included).
"""

from __future__ import annotations

import numpy as np

#: Rows reduced together as one row.
BLOCK = 64


def column_max(values: np.ndarray) -> np.ndarray:
    """``values.max(axis=0)`` of an (n, c) array, n >= 1: shape (c,)."""
    return _reduced(np.maximum, values)


def column_min(values: np.ndarray) -> np.ndarray:
    """``values.min(axis=0)`` of an (n, c) array, n >= 1: shape (c,)."""
    return _reduced(np.minimum, values)


def peak(values: np.ndarray) -> np.ndarray:
    """The largest magnitude per column, ``np.abs(values).max(axis=0)``: shape (c,)."""
    return np.abs(np.maximum(column_max(values), -column_min(values)))


def _reduced(ufunc: np.ufunc, values: np.ndarray) -> np.ndarray:
    values = np.asarray(values)
    if values.ndim != 2 or len(values) == 0:
        raise ValueError(f"an (n, c) array with n >= 1, not shape {values.shape}")
    n, c = values.shape
    whole = n // BLOCK * BLOCK
    if whole == 0 or not values.flags.c_contiguous:
        return ufunc.reduce(values, axis=0)
    out = ufunc.reduce(values[:whole].reshape(-1, BLOCK * c), axis=0)
    out = ufunc.reduce(out.reshape(BLOCK, c), axis=0)
    if whole < n:
        out = ufunc(out, ufunc.reduce(values[whole:], axis=0))
    return out
