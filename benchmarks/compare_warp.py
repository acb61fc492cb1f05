"""Path-exact baselines: smooth time warps of each district (C3 or C4 at its ends), evaluated
exactly by the chain rule on the original spline.

The warp itself (its shape, its increments and the optimiser of its coefficients) is kinetime's
own allocation, :mod:`kinetime.allocation.warp`; this module adds what the comparison needs
beyond it: the warp's time rates at any point and the warped velocity, acceleration and jerk.
"""

from __future__ import annotations

import numpy as np

from kinetime.allocation.warp import COEFFICIENTS as N_COEFFICIENTS
from kinetime.allocation.warp import LegendreBasis, WarpShape, nodes_on, optimise_district

__all__ = [
    "N_COEFFICIENTS",
    "district_nodes",
    "optimise_warp",
    "shape_mass",
    "warp_rates",
    "warp_weights",
    "warped_derivatives",
]

district_nodes = nodes_on


def warp_weights(n: int, coefficients=(), order: int = 3) -> np.ndarray:
    """The warp's allocation of a district's extra time over its ``n`` intervals (w >= 0,
    sum 1), as :meth:`kinetime.allocation.warp.WarpShape.weights` makes it."""
    return WarpShape(tuple(float(c) for c in coefficients), order).weights(n)


def shape_mass(coefficients, order: int = 3) -> float:
    """int_0^1 g(x) dx (Gauss-Legendre, 64 slices of 6 nodes)."""
    c = np.asarray(coefficients, dtype=float)
    x, w = nodes_on(0.0, 64, 1 / 64)
    return float(w @ LegendreBasis(x, len(c)).terms(c, order)[0])


def warp_rates(x: np.ndarray, extra: float, length: float, coefficients=(), order: int = 3):
    """T'(s), T''(s) [1/s], T'''(s) [1/s^2] of the warp at ``x = s / L``, each shaped like ``x``.

    Args:
        x: positions in the district, 0 .. 1.
        extra: E [s]; length: L [s].
    """
    c = np.asarray(coefficients, dtype=float)
    g0, g1, g2 = LegendreBasis(np.asarray(x, dtype=float), len(c)).terms(c, order)
    k = extra / shape_mass(coefficients, order)
    return 1 + k * g0 / length, k * g1 / length**2, k * g2 / length**3


def warped_derivatives(qs, qss, qsss, rates) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Velocity, acceleration and jerk of ``q(s(T))`` from the original's derivatives in s.

    Args:
        qs, qss, qsss: dq/ds, d2q/ds2, d3q/ds3 of the original, shape (m, n_columns).
        rates: T', T'', T''' at the same points, each shape (m,).
    """
    t1, t2, t3 = (r[:, None] for r in rates)
    v = qs / t1
    a = (qss * t1 - qs * t2) / t1**3
    j = (qsss * t1**2 - qs * t3 * t1 - 3 * t2 * qss * t1 + 3 * qs * t2**2) / t1**5
    return v, a, j


def optimise_warp(problem, district) -> np.ndarray:
    """The coefficients kinetime's warp allocation chooses for one district."""
    return np.asarray(optimise_district(problem, district).coefficients)
