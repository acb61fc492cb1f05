"""A path-exact allocation: a smooth time warp of each district, C3 at its ends
(``--allocation warp``; the search of step 7 weighs it against the normal curve per district).

A district of ``n`` intervals of ``t_M`` (length ``L = n t_M``) gets extra time ``E``. The warp
maps original time ``s`` in ``[0, L]`` to new time ``T(s) = s + E W(s / L)``, with ``W`` a smooth
blend, ``W(0) = 0``, ``W(1) = 1``, ``W' = g / int g >= 0`` and the shape

    g(x) = x^p (1 - x)^p exp(sum_k c_k P_k(2x - 1)),  k = 1 .. len(c),

with Legendre polynomials ``P_k``. ``p = 3`` makes ``g`` and its first two derivatives vanish at
the district's ends, so ``T' = 1`` and ``T'' = T''' = 0`` there: the retimed motion joins the die
areas with no jump of velocity, acceleration or jerk, and no sample needs to be ignored (the die
areas keep every sample). With no coefficients ``W`` is the regularised incomplete beta function
``I_x(p + 1, p + 1)``. Interval ``I`` gets ``t_M + E w_I`` with ``w_I = W(I / n) - W((I - 1) / n)``
(METHOD.md's Eq. (6) with another shape). The coefficients (:data:`COEFFICIENTS` per district)
minimise the district's jerk integral ``sum_c int j_c^2 dT / (P_M f2_c^2)`` over the measured
columns, with ``j`` from the chain rule on the original spline (exact, no refit).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ..limits import still
from ..timing import DistrictParams
from .choice import Allocation, Choice, DistrictChoice
from .registry import register

if TYPE_CHECKING:
    from ..problem import Problem
    from ..timing import District

#: Coefficients of the warp's shape per district, and the order p of its blend (C3 ends).
COEFFICIENTS = 10
ORDER = 3
#: Gauss-Legendre nodes per original interval for the optimiser's jerk integral (one: the
#: midpoint rule; the verdict is judged exactly on the refit).
NODES_PER_INTERVAL = 1
#: Gauss-Legendre nodes per original interval for the warp's integrals.
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(6)


@dataclass(frozen=True)
class WarpShape:
    """A district's warp (see the module's description).

    Attributes:
        coefficients: the c_k, k = 1.. (none: the closed-form blend).
        order: p (3: C3 at the district's ends; 4: C4).
    """

    kind: ClassVar[str] = "warp"

    coefficients: tuple[float, ...] = ()
    order: int = ORDER

    def weights(self, n_intervals: int) -> np.ndarray:
        """w_I, shape (n_intervals,), ``w >= 0``, ``sum(w) == 1`` (read-only: made once for
        each warp and district, as the search, its verdict and the final run time it alike)."""
        return _warp_weights(self.coefficients, self.order, n_intervals)

    def check(self, label: str) -> None:
        from ..errors import TimingError

        if not np.all(np.isfinite(self.coefficients)) or self.order < 3:
            raise TimingError(f"{label}: warp coefficients must be finite and the order >= 3")

    def report(self) -> dict:
        return {"warp": list(self.coefficients), "order": self.order}

    def text(self) -> str:
        return f"C{self.order} warp, {len(self.coefficients)} coefficients (path exact)"


@lru_cache(maxsize=32)
def _warp_weights(coefficients: tuple[float, ...], order: int, n_intervals: int) -> np.ndarray:
    """:meth:`WarpShape.weights`, computed."""
    from scipy.special import betainc

    x = np.linspace(0.0, 1.0, n_intervals + 1)
    if not coefficients:
        blend = betainc(order + 1, order + 1, x)
        w = np.diff(blend) / (blend[-1] - blend[0])
    else:
        half = 0.5 / n_intervals
        nodes = (0.5 * (x[1:] + x[:-1]))[:, None] + half * _NODES[None, :]
        c = np.asarray(coefficients, dtype=float)
        g = LegendreBasis(nodes.ravel(), len(c)).terms(c, order)[0]
        w = half * (g.reshape(nodes.shape) @ _WEIGHTS)
        w = w / w.sum()
    w.flags.writeable = False
    return w


class LegendreBasis:
    """Legendre terms P_1..P_m of ``2x - 1`` and their first two x-derivatives at fixed points
    ``x`` (shape (k,)), so that the shape g and its derivatives are matrix products in c."""

    def __init__(self, x: np.ndarray, m: int) -> None:
        x = np.asarray(x, dtype=float)
        u, leg = 2 * x - 1, np.polynomial.legendre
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


def nodes_on(start: float, n: int, dt: float, per: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes [s] and weights [s], ``per`` on each of ``n`` intervals of ``dt``
    from ``start``, shapes (n * per,)."""
    gx, gw = np.polynomial.legendre.leggauss(per)
    edges = start + np.arange(n + 1) * dt
    where = (0.5 * (edges[1:] + edges[:-1]))[:, None] + 0.5 * dt * gx[None, :]
    return where.ravel(), np.tile(0.5 * dt * gw, n)


def warped_jerk(qs, qss, qsss, rates) -> np.ndarray:
    """The jerk of ``q(s(T))`` from the original's derivatives in ``s`` (each (m, n_columns))
    and the warp's T', T'', T''' at the same points (each (m,))."""
    t1, t2, t3 = (r[:, None] for r in rates)
    return (qsss * t1**2 - qs * t3 * t1 - 3 * t2 * qss * t1 + 3 * qs * t2**2) / t1**5


def optimise_district(problem: Problem, district: District, order: int = ORDER) -> WarpShape:
    """The warp of one district whose coefficients minimise its normalised jerk integral
    (BFGS on :class:`WarpCost`, with its exact gradient)."""
    from scipy.optimize import minimize

    cost = WarpCost(problem, district, order)
    zero = np.zeros(COEFFICIENTS)
    res = minimize(cost.value_and_gradient, zero, jac=True, method="BFGS", options={"gtol": 1e-6})
    best = res.x if res.fun < cost(zero) else zero
    return WarpShape(tuple(float(v) for v in best), order)


class WarpCost:
    """A district's jerk integral ``sum_c int j_c^2 dT / (P_M f2_c^2)`` under the warp of
    coefficients ``c`` (:data:`COEFFICIENTS`,), and its gradient, from the original spline's
    derivatives by the chain rule (see the module's description)."""

    def __init__(self, problem: Problem, district: District, order: int = ORDER) -> None:
        cols = problem.measured
        m = problem.metrics.take(cols)
        moving = ~still(m.span, m.f2)
        f2 = np.where(moving, m.f2, 1.0)
        self.scale = np.where(moving, 1 / (problem.trajectory.period * f2**2), 0.0)
        dt, n = problem.trajectory.dt, district.intervals
        start = district.start * dt
        s, self.weight = nodes_on(start, n, dt, per=NODES_PER_INTERVAL)
        self.q1, self.q2, self.q3 = (problem.original(s, k)[:, cols] for k in (1, 2, 3))
        self.length, self.extra, self.order = n * dt, district.extra_time, order
        self.at = LegendreBasis((s - start) / self.length, COEFFICIENTS)
        mass_x, self.mass_w = nodes_on(0.0, 64, 1 / 64)
        self.mass = LegendreBasis(mass_x, COEFFICIENTS)

    def _rates(self, c: np.ndarray):
        g0, g1, g2 = self.at.terms(c, self.order)
        k = self.extra / (self.mass_w @ self.mass.terms(c, self.order)[0])
        L = self.length
        return (1 + k * g0 / L, k * g1 / L**2, k * g2 / L**3), (g0, g1, g2), k

    def __call__(self, c: np.ndarray) -> float:
        rates, _, _ = self._rates(c)
        jerk = warped_jerk(self.q1, self.q2, self.q3, rates)
        return float((self.weight * rates[0]) @ (jerk**2 @ self.scale))

    def gradient(self, c: np.ndarray) -> np.ndarray:
        """dC/dc, shape (COEFFICIENTS,)."""
        return self.value_and_gradient(c)[1]

    def value_and_gradient(self, c: np.ndarray) -> tuple[float, np.ndarray]:
        """C and dC/dc together (the optimiser's one evaluation a point; C is bit for bit
        :meth:`__call__`'s)."""
        (t1, t2, t3), (g0, g1, g2), k = self._rates(c)
        q1, q2, q3 = self.q1, self.q2, self.q3
        a, b2, b3 = t1[:, None], t2[:, None], t3[:, None]
        num = q3 * a**2 - q1 * b3 * a - 3 * b2 * q2 * a + 3 * q1 * b2**2
        jerk = num / a**5
        dj1 = (2 * q3 * a - q1 * b3 - 3 * b2 * q2) / a**5 - 5 * num / a**6
        dj2 = (-3 * q2 * a + 6 * q1 * b2) / a**5
        dj3 = -q1 / a**4
        sj = 2 * jerk * self.scale
        per_node = jerk**2 @ self.scale
        value = float((self.weight * t1) @ per_node)
        a1 = per_node + t1 * np.sum(sj * dj1, axis=1)
        a2, a3 = t1 * np.sum(sj * dj2, axis=1), t1 * np.sum(sj * dj3, axis=1)
        dg0, dg1, dg2 = self._shape_gradient(c, g0, g1, g2)
        gm0 = self.mass.terms(c, self.order)[0]
        dk = -k * (self.mass_w * gm0) @ self.mass.v0 / (self.mass_w @ gm0)  # (m,)
        L = self.length
        dt1 = (np.outer(g0, dk) + k * dg0) / L
        dt2 = (np.outer(g1, dk) + k * dg1) / L**2
        dt3 = (np.outer(g2, dk) + k * dg2) / L**3
        w = self.weight
        return value, (w * a1) @ dt1 + (w * a2) @ dt2 + (w * a3) @ dt3

    def _shape_gradient(self, c, g0, g1, g2):
        """dg0/dc, dg1/dc, dg2/dc at the nodes, each (n_nodes, COEFFICIENTS)."""
        at, p = self.at, self.order
        e = np.exp(at.v0 @ c)[:, None]
        d1 = (at.v1 @ c)[:, None]
        b, slope = at.b[:, None], at.slope[:, None]
        h0, h1 = b**p, p * b ** (p - 1) * slope
        dg0 = g0[:, None] * at.v0
        dg1 = g1[:, None] * at.v0 + h0 * e * at.v1
        dg2 = g2[:, None] * at.v0 + (2 * h1 * at.v1 + h0 * (at.v2 + 2 * d1 * at.v1)) * e
        return dg0, dg1, dg2


def warped(problem: Problem, district: District) -> DistrictParams:
    """The district's optimised warp as parameters (no ignored sample)."""
    return DistrictParams(shape=optimise_district(problem, district), ignore=0)


def choose(problem: Problem, given: list[DistrictParams], dt_out: float, tune: bool) -> Choice:
    """Every district warped (``tune`` is not used: the warp is always optimised)."""
    from .verdict import judged_choice

    start = time.perf_counter()
    base = problem.timing(given)
    chosen = tuple(warped(problem, d) for d in base.districts)
    rows = tuple(
        DistrictChoice(k, p, d.params, None, None, None)
        for k, (p, d) in enumerate(zip(chosen, base.districts, strict=True))
    )
    return judged_choice(
        problem,
        "warp",
        chosen,
        tuple(d.params for d in base.districts),
        dt_out,
        rows,
        len(chosen),
        time.perf_counter() - start,
        "T(s) = s + E W(s/L), W' ~ x^3 (1-x)^3 exp(sum c_k P_k(2x - 1)): C3 at the district "
        "ends, every sample kept, coefficients minimising the district's jerk",
    )


WARP = register(
    Allocation("warp", "a path-exact C3 time warp per district, jerk-optimised", choose)
)
