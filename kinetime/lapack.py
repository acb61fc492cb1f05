"""LAPACK's banded solve (``dgbsv``) for the B-spline fits, without importing scipy.

The fits need one LAPACK routine, and importing scipy for it costs more than the fits
themselves: 0.3 s with scipy 1.16 and 0.5-0.7 s with 1.17 (whose array-API layer imports
numpy.f2py and numpy.testing), a quarter of a whole ``kinetime retime``. numpy's wheels carry
LAPACK in OpenBLAS (the ``scipy-openblas`` build, symbols ``scipy_<routine>`` with the suffix
``64_`` for 64-bit integers), loaded as numpy is. :func:`solve_banded` calls its ``dgbsv``
through ctypes where numpy has it, else scipy.linalg's own wrapper of the same routine (a
numpy from conda or a distribution links another LAPACK).
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
from collections.abc import Iterator
from pathlib import Path

import numpy as np


@functools.cache
def _openblas() -> tuple[ctypes.CDLL, bool] | None:
    """numpy's scipy-openblas library and whether its integers are 64-bit, or None where numpy
    has no such build."""
    try:
        build = np.show_config(mode="dicts")["Build Dependencies"]["lapack"]
    except Exception:  # noqa: BLE001 - an older numpy: no such report
        return None
    if build.get("name") != "scipy-openblas":
        return None
    wide = "USE64BITINT" in str(build.get("openblas configuration", ""))
    root = Path(np.__file__).parent
    for folder in (root.parent / "numpy.libs", root / ".dylibs"):
        for path in sorted(folder.glob("*scipy_openblas*")):
            try:
                library = ctypes.CDLL(str(path))
                getattr(library, "scipy_dgbsv_64_" if wide else "scipy_dgbsv_")
            except (OSError, AttributeError):
                continue
            return library, wide
    return None


def _routine(name: str) -> tuple[object, bool] | None:
    """numpy's OpenBLAS routine ``name`` (``64_`` appended in a 64-bit-integer build) and
    whether its integers are 64-bit, or None where numpy has no such build or routine."""
    found = _openblas()
    if found is None:
        return None
    library, wide = found
    routine = getattr(library, name + ("64_" if wide else ""), None)
    return None if routine is None else (routine, wide)


@functools.cache
def _dgbsv() -> tuple[object, type] | None:
    """numpy's ``dgbsv`` and its integer type, or None where numpy has no scipy-openblas."""
    found = _routine("scipy_dgbsv_")
    if found is None:
        return None
    routine, wide = found
    return routine, ctypes.c_int64 if wide else ctypes.c_int32


@functools.cache
def _thread_calls() -> tuple[object, object] | None:
    """numpy's OpenBLAS ``(get_num_threads, set_num_threads)``, or None."""
    found = [_routine(f"scipy_openblas_{verb}_num_threads") for verb in ("get", "set")]
    if None in found:
        return None
    (get, _), (set_, _) = found
    get.restype, set_.argtypes = ctypes.c_int, [ctypes.c_int]
    return get, set_


@contextlib.contextmanager
def single_threaded() -> Iterator[None]:
    """numpy's BLAS on one thread inside, as it was after. A retime's parallel work is its
    own forked lanes (:mod:`~kinetime.forking`): BLAS threads would take the other lane's core
    for products of a few milliseconds, and OpenBLAS's threads spin a while after each (with two
    lanes, press7's search took 0.59 s instead of 0.47). Nothing is done where numpy's BLAS
    is another library."""
    calls = _thread_calls()
    if calls is None:
        yield
        return
    get, set_ = calls
    before = get()
    if before > 1:
        set_(1)
    try:
        yield
    finally:
        if before > 1:
            set_(before)


def solve_banded(lower: int, upper: int, band: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve ``A x = rhs`` for a banded ``A`` (LU with partial pivoting, LAPACK's ``dgbsv``).

    Args:
        lower, upper: the band's sub- and super-diagonals.
        band: ``A`` in LAPACK's (and scipy.linalg.solve_banded's) banded storage, shape
            (lower + upper + 1, n): ``band[upper + i - j, j] == A[i, j]``.
        rhs: shape (n,) or (n, k).

    Raises:
        ValueError: the shapes do not match (the band's rows, the right-hand side's length).
        numpy.linalg.LinAlgError: ``A`` is singular.
    """
    band = np.asarray(band, dtype=float)
    rhs = np.asarray(rhs, dtype=float)
    if band.ndim != 2 or band.shape[0] != lower + upper + 1 or rhs.ndim not in (1, 2):
        raise ValueError(f"a band of {lower + upper + 1} rows and a 1-D or 2-D right-hand side")
    if len(rhs) != band.shape[1]:
        raise ValueError(f"the right-hand side has {len(rhs)} rows, the matrix {band.shape[1]}")
    found = _dgbsv()
    if found is None:
        from scipy.linalg import solve_banded as scipy_solve

        return scipy_solve((lower, upper), band, rhs, check_finite=False)
    routine, integer = found
    n = band.shape[1]
    b = np.array(rhs, dtype=float, order="F", copy=True)
    columns = 1 if b.ndim == 1 else b.shape[1]
    rows = 2 * lower + upper + 1  # dgbsv's factors need ``lower`` more rows above
    work = np.zeros((rows, n), dtype=float, order="F")
    work[lower:] = band
    pivots = np.zeros(n, dtype=np.int64 if integer is ctypes.c_int64 else np.int32)
    info = integer(0)

    def ref(value: int):
        return ctypes.byref(integer(value))

    routine(
        ref(n),
        ref(lower),
        ref(upper),
        ref(columns),
        work.ctypes.data_as(ctypes.c_void_p),
        ref(rows),
        pivots.ctypes.data_as(ctypes.c_void_p),
        b.ctypes.data_as(ctypes.c_void_p),
        ref(max(n, 1)),
        ctypes.byref(info),
    )
    if info.value > 0:
        raise np.linalg.LinAlgError(f"singular banded matrix (pivot {info.value} is zero)")
    if info.value < 0:  # pragma: no cover - a wrong argument: a bug here
        raise ValueError(f"dgbsv: argument {-info.value} is invalid")
    return b
