"""Brent's root finder on a bracket: the press windows' edges (:mod:`~kinetime.cell.phases`)
and the line's die-area gaps (:mod:`~kinetime.line.timeline`).

Step for step scipy's ``brentq`` (Brent 1973 as Charles Harris wrote it in C: inverse quadratic
extrapolation while it shrinks the bracket fast enough, else bisection), so the roots equal
scipy's bit for bit (tests/test_roots.py), without the 0.4 s import of ``scipy.optimize``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

#: scipy's defaults: the absolute and relative tolerances and the most iterations.
XTOL, RTOL, MAX_ITERATIONS = 2e-12, 4 * float(np.finfo(float).eps), 100


def brentq(
    f: Callable[[float], float],
    a: float,
    b: float,
    xtol: float = XTOL,
    rtol: float = RTOL,
    iterations: int = MAX_ITERATIONS,
) -> float:
    """A root of ``f`` in ``[a, b]``, within ``xtol + rtol * |root|``.

    Raises:
        ValueError: ``f(a)`` and ``f(b)`` have the same sign, or a value is NaN.
        RuntimeError: not converged in ``iterations``.
    """

    def value(x: float) -> float:
        v = float(f(x))
        if math.isnan(v):
            raise ValueError(f"the function's value at x = {x} is NaN")
        return v

    xpre, xcur = float(a), float(b)
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = value(xpre), value(xcur)
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    if math.copysign(1, fpre) == math.copysign(1, fcur):  # signs, not a product that underflows
        raise ValueError("f(a) and f(b) must have different signs")
    for _ in range(iterations):
        if fpre != 0 and fcur != 0 and math.copysign(1, fpre) != math.copysign(1, fcur):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # interpolate
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # extrapolate
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):  # a good short step
                spre, scur = scur, stry
            else:
                spre = scur = sbis
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = value(xcur)
    raise RuntimeError(f"no root within {xtol} in {iterations} iterations")
