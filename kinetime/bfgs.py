"""BFGS for small smooth problems whose cost and gradient are cheap (the warp's 10 coefficients):
scipy's BFGS step for step, without its per-step overhead."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .linesearch import wolfe_search


@dataclass(frozen=True)
class Minimum:
    """What :func:`minimise` found.

    Attributes:
        x: the last iterate, shape (n,) (read-only).
        value: the cost there.
        start_value: the cost at the start.
        iterations: BFGS iterations.
        evaluations: calls of the cost.
    """

    x: np.ndarray
    value: float
    start_value: float
    iterations: int
    evaluations: int


def minimise(
    fun: Callable[[np.ndarray], tuple[float, np.ndarray]],
    x0: np.ndarray,
    gtol: float = 1e-6,
    max_iterations: int | None = None,
) -> Minimum:
    """BFGS on ``fun(x) -> (value, gradient)`` from ``x0`` until ``max|gradient| <= gtol``:
    scipy's ``minimize(fun, x0, jac=True, method="BFGS")``, iterate for iterate, without its
    per-call overhead (about 0.2 ms a step, more than the warp's cost takes).

    Each step first tries the length scipy's line search tries first,
    ``min(1, 2.02 (f_k - f_{k-1}) / phi'(0))``, and keeps it when it meets the strong Wolfe
    conditions (c1 = 1e-4, c2 = 0.9): there MINPACK's search, which scipy's BFGS uses, stops
    at its first trial. Otherwise the step is scipy's own search's (:func:`_line_search`).
    The inverse-Hessian update is scipy's, operation for operation.

    Args:
        fun: the cost and its gradient, shape (n,), at x, shape (n,).
        x0: the start, shape (n,).
        gtol: the stop: the largest gradient component.
        max_iterations: at most this many steps (scipy's default, 200 n).

    Returns:
        a :class:`Minimum` (``x`` is the last iterate also when no step is found).
    """
    x = np.asarray(x0, dtype=float).ravel().copy()
    n = len(x)
    max_iterations = 200 * n if max_iterations is None else max_iterations
    f, g = fun(x)
    start, calls = f, 1
    identity = np.eye(n)  # scipy's is of ints: the same products and differences
    h = identity
    f_before = f + np.linalg.norm(g) / 2  # scipy's: the first trial step has length ~1
    k, largest = 0, np.abs(g).max()
    while largest > gtol and k < max_iterations:
        p = -np.dot(h, g)
        slope = np.dot(g, p)
        alpha = 1.0
        if slope != 0:
            alpha = min(1.0, 1.01 * 2 * (f - f_before) / slope)
            if alpha < 0:
                alpha = 1.0
        f_new, g_new = fun(x + alpha * p)
        calls += 1
        wolfe = (
            slope < 0
            and alpha >= 1e-100
            and f_new <= f + alpha * (1e-4 * slope)
            and abs(np.dot(g_new, p)) <= 0.9 * -slope
        )
        if not wolfe:
            step = _line_search(fun, x, p, g, f, f_before, (alpha, f_new, g_new))
            if step is None:
                break
            alpha, f_new, g_new, more = step
            calls += more
        s = alpha * p
        x, f_before, f = x + s, f, f_new
        y, g = g_new - g, g_new
        k += 1
        largest = np.abs(g).max()
        if largest <= gtol or alpha * np.linalg.norm(p) <= 0 or not np.isfinite(f):
            break
        rho_inv = np.dot(y, s)
        rho = 1000.0 if rho_inv == 0.0 else 1.0 / rho_inv
        a1 = identity - s[:, np.newaxis] * y[np.newaxis, :] * rho
        a2 = identity - y[:, np.newaxis] * s[np.newaxis, :] * rho
        h = np.dot(a1, np.dot(h, a2)) + (rho * s[:, np.newaxis] * s[np.newaxis, :])
    x.flags.writeable = False
    return Minimum(x, float(f), float(start), k, calls)


def _line_search(fun, x, p, g, f, f_before, tried):
    """scipy's BFGS line search along ``p`` from ``x`` (MINPACK's,
    :func:`~kinetime.linesearch.wolfe_search`, then Nocedal and Wright's zoom, scipy's own,
    where that fails): (length, value, gradient, new calls of ``fun``), or None when neither
    finds a step. ``tried`` is the first trial's (length, value, gradient), already computed;
    scipy's searches start there."""
    known = {(x + tried[0] * p).tobytes(): tried[1:]}
    calls = [0]

    def evaluate(z):
        key = z.tobytes()
        if key not in known:
            known[key] = fun(z)
            calls[0] += 1
        return known[key]

    def value(z):
        return evaluate(z)[0]

    def gradient(z):
        return evaluate(z)[1]

    slope0 = np.dot(g, p)
    first = 1.0
    if slope0 != 0:  # scipy's first trial (the one ``tried`` holds)
        first = min(1.0, 1.01 * 2 * (f - f_before) / slope0)
        if first < 0:
            first = 1.0
    found = wolfe_search(
        lambda a: value(x + a * p),
        lambda a: np.dot(gradient(x + a * p), p),
        f,
        slope0,
        first,
    )
    if found is not None:
        alpha, f_new = found
        return alpha, f_new, gradient(x + alpha * p), calls[0]
    import warnings

    from scipy.optimize import line_search  # the rare fallback: a second import's time

    kw = {"c1": 1e-4, "c2": 0.9, "amax": 1e100}
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "The line search algorithm", RuntimeWarning)
        found = line_search(value, gradient, x, p, g, f, f_before, **kw)
    alpha, f_new, g_new = found[0], found[3], found[5]
    if alpha is None:
        return None
    if g_new is None:
        g_new = gradient(x + alpha * p)
    return alpha, f_new, g_new, calls[0]
