"""Path-exact baselines: smooth time warps of each district, C3 (or C4) at its ends.

A district of ``n`` intervals of ``t_M`` (length ``L = n t_M``) gets extra time ``E``. A warp maps
original time ``s`` in ``[0, L]`` to new time ``T(s) = s + E W(s / L)`` with ``W`` a smooth blend,
``W(0) = 0``, ``W(1) = 1``, ``W' = g / int g >= 0``. The shape is

    g(x) = x^p (1 - x)^p exp(sum_k c_k P_k(2x - 1)),  k = 1 .. len(c),

with Legendre polynomials ``P_k``: ``p = 3`` makes ``g`` and its first two derivatives vanish at the
district ends, so ``T' = 1``, ``T'' = T''' = 0`` there and the retimed motion joins the die areas
with no jump of velocity, acceleration or jerk (C3); ``p = 4`` adds ``T'''' = 0`` (C4). With no
coefficients ``W`` is the regularised incomplete beta function ``I_x(p + 1, p + 1)`` (closed form).
Every sample keeps its value; only its time moves: interval ``I`` gets ``t_M + E w_I`` with
``w_I = W(I / n) - W((I - 1) / n)``. So this is an allocation in the sense of METHOD.md, and
:func:`warp_weights` has the shape of one (``w >= 0``, ``sum w == 1``).

The optimised warp chooses ``c`` (``N_COEFFICIENTS`` per district) to minimise the district's jerk
integral ``sum_c int j_c^2 dT / (P_M f2_c^2)`` over the measured columns (each column's jerk
relative to its original RMS jerk), with ``j`` from the chain rule on the original spline.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize
from scipy.special import betainc

#: Coefficients of the optimised warp's shape, per district.
N_COEFFICIENTS = 10

#: Gauss-Legendre nodes per original interval for the warp's integrals.
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(6)


class _Basis:
    """Legendre terms P_1..P_m of ``2x - 1`` and their first two x-derivatives at fixed points
    ``x`` (shape (k,)), so that the shape g and its derivatives are matrix products in c."""

    def __init__(self, x: np.ndarray, m: int) -> None:
        x = np.asarray(x, dtype=float)
        u = 2 * x - 1
        leg = np.polynomial.legendre
        self.v0, self.v1, self.v2 = (np.zeros((len(x), m)) for _ in range(3))
        for k, e in enumerate(np.eye(m + 1)[1:]):
            self.v0[:, k] = leg.legval(u, e)
            self.v1[:, k] = 2 * leg.legval(u, leg.legder(e))
            self.v2[:, k] = 4 * leg.legval(u, leg.legder(e, 2))
        self.b, self.slope = x * (1 - x), 1 - 2 * x

    def terms(self, c: np.ndarray, p: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """g, g', g'' (unnormalised) at the points, for coefficients c (m,) and order p."""
        e = np.exp(self.v0 @ c)
        d1, d2 = self.v1 @ c, self.v2 @ c
        b, slope = self.b, self.slope
        h0, h1 = b**p, p * b ** (p - 1) * slope
        h2 = p * (p - 1) * b ** (p - 2) * slope**2 - 2 * p * b ** (p - 1)
        return h0 * e, (h1 + h0 * d1) * e, (h2 + 2 * h1 * d1 + h0 * (d2 + d1**2)) * e


def _shape(x: np.ndarray, coefficients, order: int) -> np.ndarray:
    """g(x) (unnormalised), shape like ``x``."""
    c = np.asarray(coefficients, dtype=float)
    return _Basis(np.ravel(x), len(c)).terms(c, order)[0].reshape(np.shape(x))


def shape_mass(coefficients, order: int = 3) -> float:
    """int_0^1 g(x) dx (Gauss-Legendre, 64 slices of 6 nodes)."""
    x, w = district_nodes(0.0, 64, 1 / 64)
    return float(w @ _shape(x, coefficients, order))


def warp_weights(n: int, coefficients=(), order: int = 3) -> np.ndarray:
    """The warp's allocation of a district's extra time over its ``n`` intervals.

    Args:
        n: n_k, the district's intervals.
        coefficients: the shape's Legendre coefficients c_1.. (empty: the closed-form blend).
        order: p, 3 for C3 at the district ends, 4 for C4.

    Returns:
        w, shape (n,), ``w >= 0``, ``sum(w) == 1``: interval I's share of the extra time.
    """
    x = np.linspace(0.0, 1.0, n + 1)
    if len(coefficients) == 0:
        blend = betainc(order + 1, order + 1, x)
        return np.diff(blend) / (blend[-1] - blend[0])
    half = 0.5 / n
    nodes = (0.5 * (x[1:] + x[:-1]))[:, None] + half * _NODES[None, :]
    w = half * (_shape(nodes, coefficients, order) @ _WEIGHTS)
    return w / w.sum()


def warp_rates(x: np.ndarray, extra: float, length: float, coefficients=(), order: int = 3):
    """T'(s), T''(s) [1/s], T'''(s) [1/s^2] of the warp at ``x = s / L``, each shaped like ``x``.

    Args:
        x: positions in the district, 0 .. 1.
        extra: E [s]; length: L [s].
    """
    c = np.asarray(coefficients, dtype=float)
    g0, g1, g2 = _Basis(np.asarray(x, dtype=float), len(c)).terms(c, order)
    mass = shape_mass(coefficients, order)
    k = extra / mass
    return 1 + k * g0 / length, k * g1 / length**2, k * g2 / length**3


def warped_derivatives(qs, qss, qsss, rates) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Velocity, acceleration and jerk of ``q(s(T))`` from the original's derivatives in ``s``.

    Args:
        qs, qss, qsss: dq/ds, d2q/ds2, d3q/ds3 of the original, shape (m, n_columns).
        rates: T', T'', T''' at the same points, each shape (m,).
    """
    t1, t2, t3 = (r[:, None] for r in rates)
    v = qs / t1
    a = (qss * t1 - qs * t2) / t1**3
    j = (qsss * t1**2 - qs * t3 * t1 - 3 * t2 * qss * t1 + 3 * qs * t2**2) / t1**5
    return v, a, j


def district_nodes(
    start_time: float, n: int, dt: float, nodes: int = 6
) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes [s] and weights [s], ``nodes`` on each of ``n`` intervals of ``dt``
    from ``start_time``, shapes (n * nodes,)."""
    gx, gw = np.polynomial.legendre.leggauss(nodes)
    edges = start_time + np.arange(n + 1) * dt
    half = 0.5 * dt
    where = (0.5 * (edges[1:] + edges[:-1]))[:, None] + half * gx[None, :]
    return where.ravel(), np.tile(half * gw, n)


def optimise_warp(original, columns, scale, start_time, n, dt, extra, order=3) -> np.ndarray:
    """The coefficients minimising the district's normalised jerk integral.

    Args:
        original: the original cycle's spline (``PeriodicSpline``) of every column.
        columns: the measured columns, index array.
        scale: per measured column, 1 / (P_M f2_before^2) [s^5 / unit^2] (0 for a still
            column), shape (n_columns,).
        start_time: the district's start in the original [s]; n: its intervals; dt: t_M [s].
        extra: its extra time E [s].

    Returns:
        c, shape (N_COEFFICIENTS,).
    """
    s, weight = district_nodes(start_time, n, dt, nodes=3)
    derivs = [original(s, k)[:, columns] for k in (1, 2, 3)]
    length = n * dt
    at = _Basis((s - start_time) / length, N_COEFFICIENTS)
    mass_x, mass_w = district_nodes(0.0, 64, 1 / 64)
    mass = _Basis(mass_x, N_COEFFICIENTS)

    def cost(c: np.ndarray) -> float:
        g0, g1, g2 = at.terms(c, order)
        k = extra / (mass_w @ mass.terms(c, order)[0])
        rates = (1 + k * g0 / length, k * g1 / length**2, k * g2 / length**3)
        _, _, j = warped_derivatives(*derivs, rates)
        return float((weight * rates[0]) @ (j**2 @ scale))

    zero = np.zeros(N_COEFFICIENTS)
    res = minimize(cost, zero, method="BFGS", options={"gtol": 1e-6, "maxiter": 300})
    return res.x if res.fun < cost(zero) else zero
