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
from numpy.polynomial import legendre
from scipy import optimize, special

from ..method.limits import still
from ..method.timing import DistrictParams
from .choice import Allocation, Choice, DistrictChoice
from .registry import register

if TYPE_CHECKING:
    from ..method.timing import District
    from ..run.problem import Problem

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
    x = np.linspace(0.0, 1.0, n_intervals + 1)
    if not coefficients:  # I_x(p + 1, p + 1): 0 at x = 0, 1 at x = 1
        w = np.diff(special.betainc(order + 1, order + 1, x))
    else:
        half = 0.5 / n_intervals
        nodes = ((0.5 * (x[1:] + x[:-1]))[:, None] + half * _NODES[None, :]).ravel()
        c = np.asarray(coefficients, dtype=float)
        z = _legendre(nodes, len(c), 0)[0] @ c
        # g up to a constant factor, which the normalisation cancels: exp(z - max z) <= 1
        # neither overflows for large coefficients nor loses the largest terms
        g = (nodes * (1 - nodes)) ** order * np.exp(z - z.max())
        w = half * (g.reshape(n_intervals, len(_NODES)) @ _WEIGHTS)
        w = w / w.sum()
    w.flags.writeable = False
    return w


def _legendre(x: np.ndarray, m: int, derivatives: int = 2) -> list[np.ndarray]:
    """P_1..P_m of ``u = 2x - 1`` and their first ``derivatives`` x-derivatives at ``x``
    (shape (k,)): a list of arrays of shape (k, m) (numpy's Legendre series; d/dx = 2 d/du)."""
    u = 2 * np.asarray(x, dtype=float) - 1
    terms = np.eye(m + 1)[:, 1:]  # the series of P_1..P_m, a column each
    return [
        legendre.legval(u, legendre.legder(terms, d) if d else terms).T * 2.0**d
        for d in range(derivatives + 1)
    ]


class LegendreBasis:
    """Legendre terms P_1..P_m of ``2x - 1`` and their first two x-derivatives at fixed points
    ``x`` (shape (k,)), so that the shape g and its derivatives are matrix products in c."""

    def __init__(self, x: np.ndarray, m: int) -> None:
        x = np.asarray(x, dtype=float)
        self.v0, self.v1, self.v2 = _legendre(x, m)
        self.b, self.slope = x * (1 - x), 1 - 2 * x

    def blend(self, p: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """h = b^p and its first two x-derivatives at the points (independent of c)."""
        b, slope = self.b, self.slope
        h0, h1 = b**p, p * b ** (p - 1) * slope
        return h0, h1, p * (p - 1) * b ** (p - 2) * slope**2 - 2 * p * b ** (p - 1)

    def terms(self, c: np.ndarray, p: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """g, g', g'' (unnormalised) at the points, for coefficients c (m,) and order p."""
        e = np.exp(self.v0 @ c)
        d1, d2 = self.v1 @ c, self.v2 @ c
        h0, h1, h2 = self.blend(p)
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
    (scipy's BFGS on :class:`WarpCost`, with its exact gradient, until the largest gradient
    component is at most 1e-6); the closed-form blend where it finds nothing lower."""
    cost = WarpCost(problem, district, order)
    start = np.zeros(COEFFICIENTS)
    found = optimize.minimize(
        cost.value_and_gradient, start, jac=True, method="BFGS", options={"gtol": 1e-6}
    )
    best = found.x if found.fun < cost(start) else start
    return WarpShape(tuple(float(v) for v in best), order)


class WarpCost:
    """A district's jerk integral ``sum_c int j_c^2 dT / (P_M f2_c^2)`` under the warp of
    coefficients ``c`` (:data:`COEFFICIENTS`,), and its gradient, from the original spline's
    derivatives by the chain rule (see the module's description).

    The midpoint rule on the district's intervals. At node i, ``T' = 1 + kappa g``,
    ``T'' = kappa g' / L``, ``T''' = kappa g'' / L^2`` with ``kappa = E / (L int_0^1 g)``;
    with ``r2 = T'' / T'`` and ``r3 = T''' / T'`` the jerk of column c is
    ``(q'''_c + beta q'_c + delta q''_c) / T'^3`` where ``beta = 3 r2^2 - r3``,
    ``delta = -3 r2`` (:func:`warped_jerk`). So ``T' sum_c scale_c j_c^2`` is
    ``v M_i v / T'^5`` with ``v = (1, beta, delta)`` and ``M_i`` the scaled Gram matrix of
    ``(q''', q', q'')`` at the node (3 x 3), made once: no evaluation touches the columns.
    """

    def __init__(self, problem: Problem, district: District, order: int = ORDER) -> None:
        cols = problem.measured
        m = problem.metrics.take(cols)
        moving = ~still(m.span, m.f2)  # still columns weigh nothing
        scale = 1 / (problem.trajectory.period * m.f2[moving] ** 2)
        dt, n = problem.trajectory.dt, district.intervals
        start = district.start * dt
        s, weight = nodes_on(start, n, dt, per=NODES_PER_INTERVAL)
        q1, q2, q3 = (problem.original(s, k)[:, cols[moving]] for k in (1, 2, 3))
        q = np.stack([q3, q1, q2])  # (3, n_nodes, n_moving)
        gram = np.einsum("inc,jnc->ijn", q * scale, q)  # (3, 3, n_nodes)
        self._gram = (gram[0, 0], gram[0, 1], gram[0, 2], gram[1, 1], gram[1, 2], gram[2, 2])
        self.n, self.length, self.extra, self.order = n, n * dt, district.extra_time, order
        at = LegendreBasis((s - start) / self.length, COEFFICIENTS)
        self._h = at.blend(order)
        mass_v0, self._mass_h = _mass(order)
        #: v0, v1, v2 at the nodes and v0 at the mass nodes, (3 n_nodes + n_mass, m); column
        #: major, the faster layout for both of an evaluation's products
        self._basis = np.asfortranarray(np.concatenate([at.v0, at.v1, at.v2, mass_v0]))
        self._weight = (weight, weight / self.length, weight / self.length**2)

    def __call__(self, c: np.ndarray) -> float:
        return self.value_and_gradient(c)[0]

    def gradient(self, c: np.ndarray) -> np.ndarray:
        """dC/dc, shape (COEFFICIENTS,)."""
        return self.value_and_gradient(c)[1]

    def value_and_gradient(self, c: np.ndarray) -> tuple[float, np.ndarray]:
        """C and dC/dc, shape (COEFFICIENTS,), together (the optimiser's one evaluation a
        point)."""
        n = self.n
        z = self._basis @ c
        # g and int g both scaled by exp(-log int g) (scipy's logsumexp): kappa g and the
        # gradient do not change, and the exponentials stay near 1 where exp(z) would overflow
        # for large coefficients (an optimiser's trial step)
        log_total = special.logsumexp(z[3 * n :], b=self._mass_h)
        e, d1, d2 = np.exp(z[:n] - log_total), z[n : 2 * n], z[2 * n : 3 * n]
        mass = self._mass_h * np.exp(z[3 * n :] - log_total)
        total = mass.sum()
        kappa = self.extra / (self.length * total)
        h0, h1, h2 = self._h
        g0 = h0 * e
        g1 = (h1 + h0 * d1) * e
        g2 = (h2 + 2 * h1 * d1 + h0 * (d2 + d1 * d1)) * e
        t1 = 1 + kappa * g0
        inv = 1 / t1
        r2, r3 = (kappa / self.length * inv) * g1, (kappa / self.length**2 * inv) * g2
        beta, delta = 3 * r2 * r2 - r3, -3 * r2
        maa, mab, mad, mbb, mbd, mdd = self._gram
        half_b = mab + mbb * beta + mbd * delta  # dQ/dbeta / 2 with Q = v M v
        half_d = mad + mbd * beta + mdd * delta
        inv5 = inv * inv
        inv5 *= inv5 * inv
        per_node = (maa + beta * (half_b + mab) + delta * (half_d + mad)) * inv5
        w, w_l, w_l2 = self._weight
        value = float(w @ per_node)
        # d per_node / d(T', T'', T'''), weighted: through v, then through g (c) and kappa (c)
        qb, qd = (2 * inv5 * inv) * half_b, (2 * inv5 * inv) * half_d
        a1 = w * (qb * (r3 - 6 * r2 * r2) + 3 * qd * r2 - 5 * inv * per_node)
        a2 = w_l * (6 * r2 * qb - 3 * qd)
        a3 = -w_l2 * qb
        b0 = a1 * g0 + a2 * g1 + a3 * g2
        coef = np.concatenate([b0, a2 * g0 + 2 * a3 * g1, a3 * g0, (-b0.sum() / total) * mass])
        return value, kappa * (coef @ self._basis)


@lru_cache(maxsize=4)
def _mass(order: int) -> tuple[np.ndarray, np.ndarray]:
    """v0 at the nodes of ``int_0^1 g dx`` (64 panels of 6 Gauss nodes), shape (384, m), and
    the blend h0 times the weights there, shape (384,) (read-only)."""
    x, w = nodes_on(0.0, 64, 1 / 64)
    basis = LegendreBasis(x, COEFFICIENTS)
    out = (basis.v0, w * basis.blend(order)[0])
    for a in out:
        a.flags.writeable = False
    return out


def warped(problem: Problem, district: District) -> DistrictParams:
    """The district's optimised warp as parameters (no ignored sample)."""
    return DistrictParams(shape=optimise_district(problem, district), ignore=0)


def choose(problem: Problem, given: list[DistrictParams], dt_out: float, tune: bool) -> Choice:
    """Every district warped (``tune`` is not used: the warp is always optimised)."""
    from .choice import judged_choice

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
