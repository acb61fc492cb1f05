"""The strong-Wolfe line search of MINPACK-2 (Moré and Thuente 1994, ``dcsrch``/``dcstep``), as
scipy's BFGS runs it first (``line_search_wolfe1``): the warp's BFGS (:mod:`~kinetime.bfgs`)
takes scipy's steps without importing ``scipy.optimize`` (0.6 s, more than the whole search).

The step is kept in a bracket that shrinks by safeguarded cubic and quadratic interpolation of
the values and slopes tried; the same arithmetic in the same order as scipy's, so the same
trial steps bit for bit (tests/test_bfgs.py).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def wolfe_search(
    phi: Callable[[float], float],
    slope: Callable[[float], float],
    value0: float,
    slope0: float,
    step: float,
    c1: float = 1e-4,
    c2: float = 0.9,
    xtol: float = 1e-14,
    smallest: float = 1e-100,
    largest: float = 1e100,
    iterations: int = 100,
) -> tuple[float, float] | None:
    """A step ``a`` with ``phi(a) <= phi(0) + c1 a phi'(0)`` and ``|phi'(a)| <= c2 |phi'(0)|``,
    and ``phi(a)``; None where the search fails (scipy then tries another search).

    Args:
        phi, slope: the cost along the direction and its derivative, at a step.
        value0, slope0: both at 0 (``slope0 < 0``: a descent direction).
        step: the first step tried.
        xtol: the bracket's relative width at which the search gives up.
        smallest, largest: the bounds of the step.
        iterations: scipy's count: the start and the trials together.
    """
    if not (smallest <= step <= largest) or slope0 >= 0 or smallest > largest:
        return None
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        return _search(
            phi, slope, value0, slope0, step, c1, c2, xtol, smallest, largest, iterations
        )


def _search(phi, slope, f0, g0, stp, ftol, gtol, xtol, stpmin, stpmax, iterations):
    f0, g0 = np.float64(f0), np.float64(g0)  # divisions by 0 give inf, as in scipy's
    bracketed, stage = False, 1
    gtest = ftol * g0
    width = stpmax - stpmin
    width1 = width / 0.5
    stx = sty = 0.0
    fx = fy = f0
    gx = gy = g0
    stmin, stmax = 0, stp + 4.0 * stp
    for i in range(iterations):  # scipy's first iteration only starts; its last only tries
        if not np.isfinite(stp):
            return None
        f, g = phi(stp), slope(stp)
        if i == iterations - 1:
            return None
        ftest = f0 + stp * gtest
        if stage == 1 and f <= ftest and g >= 0:
            stage = 2
        if f <= ftest and abs(g) <= gtol * -g0:
            return stp, f
        if (
            (bracketed and (stp <= stmin or stp >= stmax))
            or (bracketed and stmax - stmin <= xtol * stmax)
            or (stp == stpmax and f <= ftest and g <= gtest)
            or (stp == stpmin and (f > ftest or g >= gtest))
        ):
            return None  # rounding, the bracket's width or a bound stops it
        if stage == 1 and f <= fx and f > ftest:  # on the modified function f - gtest a
            stx, fxm, gxm, sty, fym, gym, stp, bracketed = _step(
                stx,
                fx - stx * gtest,
                gx - gtest,
                sty,
                fy - sty * gtest,
                gy - gtest,
                stp,
                f - stp * gtest,
                g - gtest,
                bracketed,
                stmin,
                stmax,
            )
            fx, fy = fxm + stx * gtest, fym + sty * gtest
            gx, gy = gxm + gtest, gym + gtest
        else:
            stx, fx, gx, sty, fy, gy, stp, bracketed = _step(
                stx, fx, gx, sty, fy, gy, stp, f, g, bracketed, stmin, stmax
            )
        if bracketed:
            if abs(sty - stx) >= 0.66 * width1:  # too slow a shrink: bisect
                stp = stx + 0.5 * (sty - stx)
            width1, width = width, abs(sty - stx)
            stmin, stmax = min(stx, sty), max(stx, sty)
        else:
            stmin, stmax = stp + 1.1 * (stp - stx), stp + 4.0 * (stp - stx)
        stp = min(max(stp, stpmin), stpmax)
        if bracketed and (stp <= stmin or stp >= stmax or stmax - stmin <= xtol * stmax):
            stp = stx  # the best step so far
    return None


def _cubic_gamma(theta: float, da: float, db: float, clamp: bool = False) -> float:
    s = max(abs(theta), abs(da), abs(db))
    inside = (theta / s) ** 2 - (da / s) * (db / s)
    return s * np.sqrt(max(0, inside) if clamp else inside)


def _cubic_from_trial(so, fo, do, stp, fp, dp):
    """The minimiser of the cubic through (so, fo, do) and the trial (stp, fp, dp), as a step
    from the trial (``(fo - fp) / (stp - so)`` is ``dcstep``'s either way round: both signs
    flip exactly)."""
    theta = 3 * (fo - fp) / (stp - so) + do + dp
    gamma = _cubic_gamma(theta, do, dp)
    if stp > so:
        gamma = -gamma
    p = (gamma - dp) + theta
    q = ((gamma - dp) + gamma) + do
    return stp + p / q * (so - stp)


def _step(stx, fx, dx, sty, fy, dy, stp, fp, dp, bracketed, stpmin, stpmax):
    """A safeguarded step (``dcstep``) from the best step ``stx``, the bracket's other end
    ``sty`` and the trial ``stp`` (values f, slopes d); the updated interval and the new trial."""
    sgnd = np.sign(dp) * np.sign(dx)  # NaN where a slope is
    if fp > fx:  # a higher value: the minimum is bracketed; the cubic's or a blend with the
        # quadratic's minimiser
        theta = 3.0 * (fx - fp) / (stp - stx) + dx + dp
        gamma = _cubic_gamma(theta, dx, dp)
        if stp < stx:
            gamma = -gamma
        p = (gamma - dx) + theta
        q = ((gamma - dx) + gamma) + dp
        stpc = stx + p / q * (stp - stx)
        stpq = stx + ((dx / ((fx - fp) / (stp - stx) + dx)) / 2.0) * (stp - stx)
        stpf = stpc if abs(stpc - stx) <= abs(stpq - stx) else stpc + (stpq - stpc) / 2.0
        bracketed = True
    elif sgnd < 0.0:  # slopes of opposite signs: bracketed; the cubic's or the secant's step
        stpc = _cubic_from_trial(stx, fx, dx, stp, fp, dp)
        stpq = stp + (dp / (dp - dx)) * (stx - stp)
        stpf = stpc if abs(stpc - stp) > abs(stpq - stp) else stpq
        bracketed = True
    elif abs(dp) < abs(dx):  # the slope falls in size: the cubic's step where it points on
        theta = 3 * (fx - fp) / (stp - stx) + dx + dp
        gamma = _cubic_gamma(theta, dx, dp, clamp=True)
        if stp > stx:
            gamma = -gamma
        p = (gamma - dp) + theta
        q = (gamma + (dx - dp)) + gamma
        r = p / q
        if r < 0 and gamma != 0:
            stpc = stp + r * (stx - stp)
        else:
            stpc = stpmax if stp > stx else stpmin
        stpq = stp + (dp / (dp - dx)) * (stx - stp)
        if bracketed:
            stpf = stpc if abs(stpc - stp) < abs(stpq - stp) else stpq
            reach = stp + 0.66 * (sty - stp)
            stpf = min(reach, stpf) if stp > stx else max(reach, stpf)
        else:
            stpf = stpc if abs(stpc - stp) > abs(stpq - stp) else stpq
            stpf = min(max(stpf, stpmin), stpmax)
    elif bracketed:  # the slope does not fall: the cubic through the bracket's other end
        stpf = _cubic_from_trial(sty, fy, dy, stp, fp, dp)
    else:
        stpf = stpmax if stp > stx else stpmin
    if fp > fx:
        sty, fy, dy = stp, fp, dp
    else:
        if sgnd < 0:
            sty, fy, dy = stx, fx, dx
        stx, fx, dx = stp, fp, dp
    return stx, fx, dx, sty, fy, dy, stpf, bracketed
