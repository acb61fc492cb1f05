"""A jerk-optimal time scaling of each district by sequential convex programming
(``--allocation convex``).

The district's path is kept: every sample keeps its value, only its time changes. Take the
original time ``s`` as the path parameter and write the time stretch ``u(s) = dt/ds - 1 >= 0``
(``u = 0``: the original timing, as in the die areas). Then

- the district's duration is ``L + integral u ds``: **linear in u**, so its extra time is one
  linear equality and the period is exact;
- with ``phi = 1 + u`` and ``'`` for d/ds, the jerk is
  ``j = r'''/phi^3 - 3 r'' phi'/phi^4 - r' phi''/phi^4 + 3 r' phi'^2/phi^5``, and the
  integral of ``j^2 dt`` is ``integral j^2 phi ds``.

``u`` is a clamped quintic B-spline on the district whose first and last four coefficients are
zero, so ``u`` and its first three derivatives vanish at both ends: the district joins the die
areas' timing C3. Each step linearises ``j`` in the coefficients around the last iterate (the
weight ``phi`` frozen: a Gauss-Newton step) and solves the quadratic program (the extra time as
an equality, ``0 <= u <= u_max`` at the intervals' midpoints, a damping term) with Clarabel;
a step is kept when the model's integral of squared jerk falls, and the damping adapts as
Levenberg-Marquardt's does. The squared-path-speed form of the same problem (``b = 1/phi^2``;
Verscheure et al. 2009, Lipp and Boyd 2014) is what ``CONVEX.md`` describes; in ``u`` the period
constraint is linear rather than convex, which keeps every step a plain QP.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from scipy.interpolate import BSpline

from .choice import Allocation, Choice, DistrictChoice
from .line_times import line_time_rows, open_bounds
from .registry import register

if TYPE_CHECKING:
    from ..method.timing import District, Timing
    from ..run.problem import Problem

#: Coefficients of ``u``'s B-spline on a district (its first and last four are zero).
COEFFICIENTS = 40
#: Degree of ``u``'s B-spline.
DEGREE = 5
#: Gauss-Newton steps per district, at most.
MAX_STEPS = 30
#: Relative fall of the objective below which the steps stop.
TOLERANCE = 1e-5


def basis(x: np.ndarray, orders: tuple[int, ...] = (0,)) -> list[np.ndarray]:
    """The free basis functions of ``u`` (and their derivatives ``orders`` in x) at ``x`` in
    [0, 1], each shape (len(x), COEFFICIENTS - 8)."""
    inner = np.linspace(0.0, 1.0, COEFFICIENTS - DEGREE + 1)
    knots = np.concatenate([np.zeros(DEGREE), inner, np.ones(DEGREE)])
    spline = BSpline(knots, np.eye(COEFFICIENTS), DEGREE)
    free = slice(4, COEFFICIENTS - 4)
    return [spline.derivative(m)(x)[:, free] if m else spline(x)[:, free] for m in orders]


@dataclass(frozen=True)
class StretchShape:
    """Increments ``w_I ~ u(x_I)`` at the interval midpoints ``x_I = (I - 1/2) / n_k``, with
    ``u`` the B-spline of :func:`basis` with these coefficients.

    Attributes:
        coefficients: ``u``'s free coefficients, in units of the district's mean stretch.
    """

    kind: ClassVar[str] = "convex"

    coefficients: tuple[float, ...] = ()

    def weights(self, n_intervals: int) -> np.ndarray:
        """w_I, shape (n_intervals,), >= 0, summing to 1."""
        x = (np.arange(n_intervals) + 0.5) / n_intervals
        u = np.maximum(basis(x)[0] @ np.asarray(self.coefficients, dtype=float), 0.0)
        return u / u.sum()

    def check(self, label: str) -> None:
        from ..errors import TimingError

        c = np.asarray(self.coefficients, dtype=float)
        if len(c) != COEFFICIENTS - 8 or not np.all(np.isfinite(c)):
            raise TimingError(
                f"{label}: a convex shape needs {COEFFICIENTS - 8} finite coefficients"
            )
        if not np.any(c > 0):
            raise TimingError(f"{label}: a convex shape's coefficients must not all be <= 0")

    def report(self) -> dict:
        return {"shape": list(self.coefficients)}

    def text(self) -> str:
        return f"convex time stretch ({COEFFICIENTS - 8} coefficients)"


class DistrictModel:
    """The district's squared jerk as a function of ``u``'s coefficients.

    Args:
        problem: the prepared original cycle.
        district: the district.
        scale: per measured column, what its integral of j^2 is divided by.
    """

    def __init__(self, problem: Problem, district: District, scale: np.ndarray) -> None:
        dt = problem.trajectory.dt
        n = district.intervals
        self.length, self.extra, self.ds = n * dt, district.extra_time, dt
        x = (np.arange(n) + 0.5) / n
        s = (district.start + x * n) * dt
        d1, d2, d3 = problem.original.derivatives(s, (1, 2, 3))
        cols = problem.measured
        self.r = (d1[:, cols], d2[:, cols], d3[:, cols])
        b0, b1, b2 = basis(x, (0, 1, 2))
        self.B = (b0, b1 / self.length, b2 / self.length**2)
        self.weight = 1.0 / np.asarray(scale, dtype=float)
        #: the extra time as ``area @ c == extra`` (the integral of u over the district)
        self.area = self.B[0].sum(axis=0) * dt

    def jerk(self, c: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
        """j at the nodes (n, cols), phi (n,), and dj / d(phi, phi', phi'') (each (n, cols))."""
        u, du, ddu = (B @ c for B in self.B)
        phi = 1.0 + u
        r1, r2, r3 = self.r
        p = phi[:, None]
        dp, ddp = du[:, None], ddu[:, None]
        j = r3 / p**3 - 3 * r2 * dp / p**4 - r1 * ddp / p**4 + 3 * r1 * dp**2 / p**5
        d_phi = -3 * r3 / p**4 + 12 * r2 * dp / p**5 + 4 * r1 * ddp / p**5 - 15 * r1 * dp**2 / p**6
        d_dphi = -3 * r2 / p**4 + 6 * r1 * dp / p**5
        d_ddphi = -r1 / p**4
        return j, phi, [d_phi, d_dphi, d_ddphi]

    def cost(self, c: np.ndarray) -> float:
        """Sum over the columns of integral j^2 dt over the district, each scaled."""
        j, phi, _ = self.jerk(c)
        return float(np.sum(phi[:, None] * j**2 * self.weight) * self.ds)

    def start(self) -> np.ndarray:
        """Coefficients of a smooth bump, sin^4 at the coefficients' Greville abscissae,
        meeting the extra time."""
        inner = np.linspace(0.0, 1.0, COEFFICIENTS - DEGREE + 1)
        knots = np.concatenate([np.zeros(DEGREE), inner, np.ones(DEGREE)])
        greville = np.convolve(knots[1:-1], np.ones(DEGREE) / DEGREE, "valid")[4:-4]
        c = np.sin(np.pi * greville) ** 4
        return c * (self.extra / float(self.area @ c))


#: A bounded line time within this of its bound [s] binds: its height is measured exactly.
BINDING = 0.01
#: Rounds of exact measurement where bounds bind, at most.
ROUNDS = 6

#: Default lowest squared path speed: the tool never slower than sqrt(B_MIN) of its original.
B_MIN = 1e-3


class CycleModel:
    """Every district's :class:`DistrictModel`, their coefficients side by side, and the line
    times the presses bound (:mod:`.line_times`).

    Args:
        problem: the prepared original cycle (its ``visits``: the samples under upper dies).
        timing: the reference timing (the given parameters'): the presses' open runs are those
            that hold each sample's time in it.
        scale: per measured column, what its integral of j^2 is divided by.
    """

    def __init__(self, problem: Problem, timing: Timing, scale: np.ndarray) -> None:
        self.districts = [DistrictModel(problem, d, scale) for d in timing.districts]
        sizes = [m.B[0].shape[1] for m in self.districts]
        self.blocks = np.cumsum([0, *sizes])
        self.timing, self.visits = timing, problem.visits
        bases = [m.B[0] for m in self.districts]
        self._rows = [line_time_rows(timing, bases, v.samples) for v in self.visits]
        self.refresh()

    def refresh(self) -> None:
        """The bounded line times from the visits' current heights: ``low <= times @ c <=
        high``, and which visit and sample each row is."""
        rows, low, high, which = [], [], [], []
        for i, (visit, (const, G)) in enumerate(zip(self.visits, self._rows, strict=True)):
            reference = self.timing.times[visit.samples]
            lo, hi = open_bounds(visit.press, self.timing.line_period, reference, visit.clear_above)
            keep = np.nonzero(np.isfinite(lo) & np.isfinite(hi))[0]
            rows.append(G[keep])
            low.append(lo[keep] - const[keep])
            high.append(hi[keep] - const[keep])
            which += [(i, k) for k in keep]
        width = int(self.blocks[-1])
        self.times = np.vstack(rows) if rows else np.zeros((0, width))
        self.low = np.concatenate(low) if low else np.zeros(0)
        self.high = np.concatenate(high) if high else np.zeros(0)
        self.which = which

    def refine_binding(self, c: np.ndarray) -> int:
        """The visits' heights measured exactly where ``c``'s line time is within
        :data:`BINDING` of its bound and not yet exact; returns how many were."""
        t = self.times @ c
        near = np.nonzero(np.minimum(t - self.low, self.high - t) < BINDING)[0]
        count = 0
        for i, visit in enumerate(self.visits):
            ask = np.array([self.which[r][1] for r in near if self.which[r][0] == i], dtype=int)
            ask = ask[~visit.exact[ask]]
            visit.refine(ask)
            count += len(ask)
        if count:
            self.refresh()
        return count

    def split(self, c: np.ndarray) -> list[np.ndarray]:
        return [c[a:b] for a, b in zip(self.blocks[:-1], self.blocks[1:], strict=True)]

    def cost(self, c: np.ndarray) -> float:
        return sum(m.cost(x) for m, x in zip(self.districts, self.split(c), strict=True))

    def start(self) -> np.ndarray:
        return np.concatenate([m.start() for m in self.districts])

    def within(self, c: np.ndarray) -> bool:
        """``c`` keeps every bounded line time within its bounds."""
        t = self.times @ c
        return bool(np.all(t >= self.low - 1e-9) and np.all(t <= self.high + 1e-9))


def optimise(
    model: CycleModel, b_min: float = B_MIN, start: np.ndarray | None = None
) -> tuple[np.ndarray, int, bool]:
    """The coefficients minimising the model's squared jerk within its bounds, the QP steps
    taken, and whether the presses' bounds were met (else they were dropped: none could be)."""
    u_max = 1.0 / np.sqrt(b_min) - 1.0
    for bounded in (True, False):
        c = model.start() if start is None else start
        cost, damping, steps = model.cost(c), 1e-6, 0
        outside = bounded and not model.within(c)  # the first step is then the first within
        while steps < MAX_STEPS:
            steps += 1
            delta = _step(model, c, damping, u_max, bounded)
            if delta is None:
                break
            trial = model.cost(c + delta)
            if trial < cost or outside:
                done = not outside and cost - trial < TOLERANCE * cost
                c, cost, damping, outside = c + delta, trial, damping / 3.0, False
                if done:
                    break
            else:
                damping *= 10.0
                if damping > 1e-2:  # steps refused in a row from a small damping
                    break
        if not outside:
            return c, steps, bounded
    return c, steps, False


def _jacobian(model: CycleModel, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The weighted jerk residuals at ``c`` and their Jacobian, block by block."""
    residuals, blocks = [], []
    for m, x in zip(model.districts, model.split(c), strict=True):
        j, phi, slopes = m.jerk(x)
        root = np.sqrt(phi[:, None] * m.weight * m.ds)  # (n, cols)
        J = sum((root * d)[:, :, None] * B[:, None, :] for d, B in zip(slopes, m.B, strict=True))
        blocks.append(J.transpose(1, 0, 2).reshape(-1, len(x)))
        residuals.append((root * j).T.ravel())
    from scipy.linalg import block_diag

    return np.concatenate(residuals), block_diag(*blocks)


def _step(model: CycleModel, c: np.ndarray, damping: float, u_max: float, bounded: bool):
    """The damped Gauss-Newton step from ``c`` (None when the QP is not solved)."""
    import clarabel
    from scipy import sparse

    residual, J = _jacobian(model, c)
    hessian = 2.0 * (J.T @ J)
    scale = float(np.trace(hessian)) / len(c)
    P = sparse.triu(hessian + 2.0 * damping * scale * np.eye(len(c))).tocsc()
    q = 2.0 * (J.T @ residual)
    values = sparse.block_diag([m.B[0] for m in model.districts], format="csr")
    areas = sparse.block_diag([m.area[None, :] for m in model.districts], format="csr")
    extra = np.array([m.extra for m in model.districts])
    u = values @ c
    blocks = [areas, -values, values]
    limits = [extra - areas @ c, u, u_max - u]
    if bounded and len(model.low):
        t = model.times @ c
        rows = sparse.csr_matrix(model.times)
        blocks += [rows, -rows]
        limits += [model.high - t, t - model.low]
    A = sparse.vstack(blocks).tocsc()
    b = np.concatenate(limits)
    cones = [clarabel.ZeroConeT(len(extra)), clarabel.NonnegativeConeT(len(b) - len(extra))]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    solution = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
    if str(solution.status) not in ("Solved", "AlmostSolved"):
        return None
    return np.asarray(solution.x)


def choose(problem: Problem, given: list, dt_out: float, tune: bool) -> Choice:
    """``--allocation convex``: every district's stretch optimised (see the module's
    description); ``tune`` is not used."""
    from .choice import judged_choice
    from .scoring import Window, largest_ignore, totals

    start = time.perf_counter()
    base = problem.timing(given)
    total_a2, total_j2 = totals(problem)
    model = CycleModel(problem, base, total_j2)
    c, steps, bounded = optimise(model)
    for _ in range(ROUNDS):
        if not bounded or not model.refine_binding(c):
            break
        c, more, bounded = optimise(model, start=c)
        steps += more
    chosen, rows = [], []
    for k, (d, x) in enumerate(zip(base.districts, model.split(c), strict=True)):
        params = replace(d.params, ignore=0, shape=StretchShape(tuple(map(float, x))))
        win = Window(problem, d, largest_ignore(problem, base, k))
        f = win.score(params)
        change = float(np.sum((f.j2 - win.orig_j2) / total_j2))
        chosen.append(params)
        rows.append(DistrictChoice(k, params, d.params, change, None, None))
    presses = (
        f"{len(model.low)} line times kept where the presses are open above the robot"
        if bounded
        else "the presses' open windows could not all be kept: left to standard II"
    )
    return judged_choice(
        problem,
        "convex",
        tuple(chosen),
        tuple(d.params for d in base.districts),
        dt_out,
        tuple(rows),
        steps,
        time.perf_counter() - start,
        "time stretch u = dt/ds - 1 a C3 quintic B-spline per district, minimising the "
        f"relative integral of squared jerk by Gauss-Newton QP steps (Clarabel); {presses}; "
        "no ignored samples",
    )


CONVEX = register(
    Allocation(
        "convex",
        "a jerk-optimal time stretch per district by sequential convex programming (Clarabel)",
        choose,
        needs_visits=True,
    )
)
