"""Array operations that numpy does slowly, or only after a costly import, done fast and with
numpy's exact results.

Per-column extremes of many samples of a few columns, shape (n, c): numpy reduces a C-ordered
(n, c) array along its first axis one row at a time, each a loop of only c elements: for 25,000
samples of 10 columns that is 0.8 ms, against 0.05 ms for the same numbers laid out (c, n).
Here the rows are read in blocks of :data:`BLOCK` (one loop of BLOCK * c elements each), and
the block's results reduced again: a max or min is exact, so the result is the one
``values.max(axis=0)`` gives, bit for bit (NaN included), but for the sign of a zero where
+0 and -0 tie (numpy's order of the comparisons decides it).

The distinct values and the median of an array (:func:`distinct`, :func:`median`): numpy 2's
``np.unique`` and ``np.median`` import ``numpy.ma`` on their first call (10-35 ms, inside the
retime).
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
    if whole == 0 or c == 0 or not values.flags.c_contiguous:
        return ufunc.reduce(values, axis=0)
    out = ufunc.reduce(values[:whole].reshape(-1, BLOCK * c), axis=0)
    out = ufunc.reduce(out.reshape(BLOCK, c), axis=0)
    if whole < n:
        out = ufunc(out, ufunc.reduce(values[whole:], axis=0))
    return out


def distinct(values: np.ndarray) -> np.ndarray:
    """The distinct values, increasing, as ``np.unique(values)`` gives them (NaNs as one, last)."""
    ordered = np.sort(np.asarray(values).ravel())
    keep = np.empty(len(ordered), dtype=bool)
    keep[:1] = True
    np.not_equal(ordered[1:], ordered[:-1], out=keep[1:])
    if len(ordered) and ordered.dtype.kind in "fc" and np.isnan(ordered[-1]):
        first_nan = int(np.argmax(np.isnan(ordered)))
        keep[first_nan + 1 :] = False
        keep[first_nan] = True
    return ordered[keep]


def median(values: np.ndarray) -> float:
    """``np.median`` of all the values (NaN if one is NaN); at least one value."""
    ordered = np.sort(np.asarray(values, dtype=float).ravel())
    if len(ordered) == 0:
        raise ValueError("the median of no values")
    if np.isnan(ordered[-1]):
        return float("nan")
    half = len(ordered) // 2
    if len(ordered) % 2:
        return float(ordered[half])
    return float((ordered[half - 1] + ordered[half]) / 2)
