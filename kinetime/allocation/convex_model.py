"""The convex allocation's model (:mod:`.convex`): the stretch's basis, each district's jerk
as a function of its coefficients, and the cycle's line times with the presses' bounds on them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from scipy import sparse
from scipy.interpolate import BSpline

from .convex_torque import torque_terms
from .line_times import line_time_rows, open_bounds

if TYPE_CHECKING:
    from ..method.timing import District, Timing
    from ..run.problem import Problem

#: Coefficients of ``u``'s B-spline on a district (its first and last four are zero).
COEFFICIENTS = 80
#: Degree of ``u``'s B-spline.
DEGREE = 5
#: A bounded line time within this of its bound [s] binds: its height is measured exactly.
BINDING = 0.01
#: Coefficients that touch a point (a B-spline of degree DEGREE: DEGREE + 1).
WINDOW = DEGREE + 1
#: Points a knot span at which 0 <= u <= u_max is held.
PER_SPAN = 8
#: The slowest path speed of a stretch without the cell's ``min_speed``, a fraction of the
#: original's (the squared path speed b = 1 / (1 + u)^2 at least 1e-3).
SLOWEST = float(np.sqrt(1e-3))
#: The share of the largest stretch a ``min_speed`` allows that the steps hold ``u`` to (it is
#: held on a grid of PER_SPAN points a span; the intervals' midpoints lie between them).
STRETCH_SHARE = 0.99


def basis(x: np.ndarray, orders: tuple[int, ...] = (0,)) -> list[np.ndarray]:
    """The free basis functions of ``u`` (and their derivatives ``orders`` in x) at ``x`` in
    [0, 1], each shape (len(x), COEFFICIENTS - 8)."""
    inner = np.linspace(0.0, 1.0, COEFFICIENTS - DEGREE + 1)
    knots = np.concatenate([np.zeros(DEGREE), inner, np.ones(DEGREE)])
    spline = BSpline(knots, np.eye(COEFFICIENTS), DEGREE)
    free = slice(4, COEFFICIENTS - 4)
    return [spline.derivative(m)(x)[:, free] if m else spline(x)[:, free] for m in orders]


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
        spans = COEFFICIENTS - DEGREE
        #: ``u``'s basis where its bounds are held (PER_SPAN points a knot span)
        self.grid = basis((np.arange(spans * PER_SPAN) + 0.5) / (spans * PER_SPAN))[0]
        self.B = np.stack((b0, b1 / self.length, b2 / self.length**2))
        #: each node's window of the coefficients that touch it (a B-spline's local support):
        #: ``B[:, i, first[i] : first[i] + WINDOW]`` holds all of node i's nonzero entries
        self.first = np.minimum(
            np.argmax(np.any(self.B != 0, axis=0), axis=1), b0.shape[1] - WINDOW
        )
        self.local = np.take_along_axis(
            self.B, self.first[None, :, None] + np.arange(WINDOW), axis=2
        )
        self.weight = 1.0 / np.asarray(scale, dtype=float)
        #: each measured column's |a| and |j| limits, as the final run's standard III holds them
        self.a_max = np.array([problem.limits.a_max[name] for name in problem.names])
        self.j_max = np.array([problem.limits.j_max[name] for name in problem.names])
        #: the least stretch at each node that keeps every column with a |v| limit within it
        #: (|v| = |r'| / (1 + u)); 0 where the original's speed is within them
        v_max = np.array([problem.limits.v_max.get(name, np.inf) for name in problem.names])
        self.u_min = np.maximum(np.max(np.abs(self.r[0]) / v_max, axis=1, initial=0.0) - 1.0, 0)
        #: the extra time as ``area @ c == extra`` (the integral of u over the district)
        self.area = self.B[0].sum(axis=0) * dt
        #: the joints' torques at the nodes as functions of phi (None: no torque limits)
        self.torque_terms = torque_terms(problem, s)
        self._last_jerk: tuple[bytes | None, tuple] = (None, ())

    def torque(self, c: np.ndarray) -> tuple[np.ndarray, Chain]:
        """The limited joints' torques at the nodes (n, k) and their Jacobian in ``c``
        (:class:`Chain`, n * k rows, row-major like the torques flattened)."""
        tau, (d_phi, d_dphi) = self.torque_terms.torque(1.0 + self.B[0] @ c, self.B[1] @ c)
        return tau, Chain((d_phi, d_dphi), self.B[:2])

    def acceleration(self, c: np.ndarray) -> tuple[np.ndarray, Chain]:
        """a = r''/phi^2 - r' phi'/phi^3 at the nodes (n, cols) and its Jacobian in ``c``
        (:class:`Chain`, n * cols rows, row-major like a flattened)."""
        u, du = self.B[0] @ c, self.B[1] @ c
        r1, r2, _ = self.r
        p, dp = (1.0 + u)[:, None], du[:, None]
        a = r2 / p**2 - r1 * dp / p**3
        d_phi, d_dphi = -2 * r2 / p**3 + 3 * r1 * dp / p**4, -r1 / p**3
        return a, Chain((d_phi, d_dphi), self.B[:2])

    def jerk(self, c: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
        """j at the nodes (n, cols), phi (n,), and dj / d(phi, phi', phi'') (each (n, cols)),
        kept for the last ``c`` (a step judges a trial, then linearises at it)."""
        key = np.asarray(c, dtype=float).tobytes()
        if self._last_jerk[0] != key:
            self._last_jerk = (key, self._jerk(c))
        return self._last_jerk[1]

    def _jerk(self, c: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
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

    def gauss_newton(self, c: np.ndarray):
        """At ``c``: the Gauss-Newton normal matrix ``J'WJ`` and gradient ``J'Wj`` of
        :meth:`cost` (the weight ``phi`` frozen), the jerk at the nodes (n, cols) and its
        Jacobian (:class:`Chain`). Each node's row of J touches only its :attr:`local`
        window, so the normal matrix is summed from (WINDOW x WINDOW) blocks: n * WINDOW^2,
        not n * cols * len(c)^2."""
        j, phi, slopes = self.jerk(c)
        S = np.stack(slopes)  # (3, n, cols): dj / d(phi, phi', phi'')
        w = phi[:, None] * self.weight * self.ds  # (n, cols)
        inner = (S * w).transpose(1, 0, 2) @ S.transpose(1, 2, 0)  # (n, 3, 3)
        local = self.local.transpose(1, 2, 0)  # (n, WINDOW, 3)
        blocks = local @ inner @ local.transpose(0, 2, 1)  # (n, WINDOW, WINDOW)
        at = self.first[:, None] + np.arange(WINDOW)  # (n, WINDOW)
        m = len(c)
        flat = (at[:, :, None] * m + at[:, None, :]).ravel()
        gram = np.bincount(flat, blocks.ravel(), minlength=m * m).reshape(m, m)
        pulled = np.sum(S * (w * j), axis=2).T  # (n, 3)
        gradient = np.bincount(at.ravel(), (local @ pulled[:, :, None]).ravel(), minlength=m)
        # the weight phi's own share of the gradient: the model's gradient is exact
        gradient += 0.5 * (self.B[0].T @ np.sum(j**2 * self.weight, axis=1)) * self.ds
        return gram, gradient, j, Chain(tuple(slopes), self.B)

    def cost(self, c: np.ndarray) -> float:
        """Sum over the columns of integral j^2 dt over the district, each scaled."""
        return self.cost_of(*self.jerk(c)[:2])

    def cost_of(self, j: np.ndarray, phi: np.ndarray) -> float:
        """:meth:`cost` from the jerk and ``phi`` at the nodes (:meth:`jerk`)."""
        return float(np.sum(phi[:, None] * j**2 * self.weight) * self.ds)

    def start(self) -> np.ndarray:
        """Coefficients of a smooth bump, sin^4 at the coefficients' Greville abscissae,
        meeting the extra time."""
        inner = np.linspace(0.0, 1.0, COEFFICIENTS - DEGREE + 1)
        knots = np.concatenate([np.zeros(DEGREE), inner, np.ones(DEGREE)])
        greville = np.convolve(knots[1:-1], np.ones(DEGREE) / DEGREE, "valid")[4:-4]
        c = np.sin(np.pi * greville) ** 4
        return c * (self.extra / float(self.area @ c))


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
        #: the largest stretch: the path never slower than ``min_speed`` of its original speed
        speed = problem.min_speed
        self.u_max = 1.0 / SLOWEST - 1.0 if speed is None else STRETCH_SHARE * (1.0 / speed - 1)
        #: the steps keep every column's |v|, |a| and |j| limits (else only the integral counts)
        self.limit_columns = False
        #: the joints' torque caps the steps keep (with ``limit_columns``): None, "strict" or
        #: "relaxed" (:meth:`~.convex_torque.TorqueTerms.caps`)
        self.limit_torque: str | None = None
        bases = [m.B[0] for m in self.districts]
        self._rows = [line_time_rows(timing, bases, v.samples) for v in self.visits]
        #: the constant rows of every step's QP: ``u`` on its grids, the extra times
        self.grids = sparse.block_diag([m.grid for m in self.districts], format="csr")
        self.areas = sparse.block_diag([m.area[None, :] for m in self.districts], format="csr")
        self.extras = np.array([m.extra for m in self.districts])
        #: the stretch at the nodes where a |v| limit needs one: ``speed_rows @ c >= speed_min``
        self.speed_rows = sparse.block_diag(
            [m.B[0][m.u_min > 0] for m in self.districts], format="csr"
        )
        self.speed_min = np.concatenate([m.u_min[m.u_min > 0] for m in self.districts])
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
        :data:`BINDING` of its bound or beyond it, and not yet exact; returns how many were."""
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

    @property
    def has_torque(self) -> bool:
        """Whether the joints' torques are modelled (a robot with inertias and torque limits)."""
        return bool(self.districts) and all(m.torque_terms is not None for m in self.districts)

    def torques(self, c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every district's limited torques at its nodes (flattened), their Jacobian in ``c``
        (block by block) and their caps (flattened) as :attr:`limit_torque` says."""
        found = [m.torque(x) for m, x in zip(self.districts, self.split(c), strict=True)]
        caps = [m.torque_terms.caps(self.limit_torque).ravel() for m in self.districts]
        jac = RowBlocks([J for _, J in found])
        return np.concatenate([tau.ravel() for tau, _ in found]), jac, np.concatenate(caps)

    def accelerations(self, c: np.ndarray) -> tuple[np.ndarray, RowBlocks, np.ndarray]:
        """Every district's accelerations at its nodes (flattened), their Jacobian in ``c``
        (block by block) and their |a| limits (flattened)."""
        found = [m.acceleration(x) for m, x in zip(self.districts, self.split(c), strict=True)]
        caps = [np.tile(m.a_max, len(m.B[0])) for m in self.districts]
        jac = RowBlocks([J for _, J in found])
        return np.concatenate([a.ravel() for a, _ in found]), jac, np.concatenate(caps)

    @property
    def jerk_cap(self) -> np.ndarray:
        """Every (node, column)'s |j| limit, flattened as :func:`_jacobian` flattens j."""
        return np.concatenate([np.tile(m.j_max, len(m.B[0])) for m in self.districts])

    def judge(self, c: np.ndarray, bounded: bool) -> tuple[float, float]:
        """``c``'s cost (:meth:`cost`) and how far it is outside the |a| and |j| limits
        (relative, summed over the nodes), below the |v| limits' least stretch (summed), above
        the joints' torque limits (relative, summed; with :attr:`limit_torque`), those only
        when :attr:`limit_columns`, and, when ``bounded``, the presses' bounds [s] (0 inside
        them), each district's jerk computed once."""
        cost = over = 0.0
        for m, x in zip(self.districts, self.split(c), strict=True):
            j, phi, _ = m.jerk(x)
            cost += m.cost_of(j, phi)
            if self.limit_columns:
                over += float(np.sum(np.maximum(np.abs(j) / m.j_max - 1.0, 0.0)))
                a = m.acceleration(x)[0]
                over += float(np.sum(np.maximum(np.abs(a) / m.a_max - 1.0, 0.0)))
                short = (m.u_min - m.B[0] @ x)[m.u_min > 0]  # u >= 0 is held on the grid
                over += float(np.sum(np.maximum(short, 0.0)))
            if self.limit_columns and self.limit_torque:
                tau = m.torque(x)[0]
                cap = m.torque_terms.caps(self.limit_torque)
                over += float(np.sum(np.maximum(np.abs(tau) / cap - 1.0, 0.0)))
        if bounded and len(self.low):
            t = self.times @ c
            over += float(np.sum(np.maximum(self.low - t, 0) + np.maximum(t - self.high, 0)))
        return cost, over

    def split(self, c: np.ndarray) -> list[np.ndarray]:
        return [c[a:b] for a, b in zip(self.blocks[:-1], self.blocks[1:], strict=True)]

    def cost(self, c: np.ndarray) -> float:
        return sum(m.cost(x) for m, x in zip(self.districts, self.split(c), strict=True))

    def start(self) -> np.ndarray:
        return np.concatenate([m.start() for m in self.districts])


class Chain:
    """One district's Jacobian of a figure at its nodes that depends on ``phi`` and ``phi'``
    there (the acceleration, a torque), kept as its chain rule's factors: row (node, col) is
    ``sum_i coeffs[i][node, col] * bases[i][node]``, row-major. Its product with a step and the
    few rows a working set takes cost n * cols, not the n * cols * len(c) of the whole matrix.
    """

    def __init__(self, coeffs: tuple[np.ndarray, ...], bases) -> None:
        self.coeffs, self.bases = coeffs, bases
        n, self.width = coeffs[0].shape
        self.shape = (n * self.width, bases[0].shape[1])

    def __len__(self) -> int:
        return self.shape[0]

    def __getitem__(self, mask: np.ndarray) -> np.ndarray:
        node, col = np.divmod(np.flatnonzero(mask), self.width)
        pairs = zip(self.coeffs, self.bases, strict=True)
        parts = [c[node, col][:, None] * B[node] for c, B in pairs]
        return sum(parts[1:], parts[0])

    def __matmul__(self, x: np.ndarray) -> np.ndarray:
        parts = [c * (B @ x)[:, None] for c, B in zip(self.coeffs, self.bases, strict=True)]
        return sum(parts[1:], parts[0]).ravel()

    def dense(self) -> np.ndarray:
        """The whole matrix, (n * cols, len(c))."""
        return self[np.ones(len(self), dtype=bool)]


class RowBlocks:
    """A block-diagonal matrix kept as its blocks (each district's rows touch only its own
    coefficients; a block is an array or a :class:`Chain`): the rows a step's working set takes,
    and its product with a step."""

    def __init__(self, blocks: list[np.ndarray]) -> None:
        self.blocks = blocks
        self.rows = np.cumsum([0] + [len(b) for b in blocks])
        self.cols = np.cumsum([0] + [b.shape[1] for b in blocks])

    def __getitem__(self, mask: np.ndarray) -> np.ndarray:
        out = np.zeros((int(np.count_nonzero(mask)), int(self.cols[-1])))
        at = 0
        for k, block in enumerate(self.blocks):
            take = block[mask[self.rows[k] : self.rows[k + 1]]]
            out[at : at + len(take), self.cols[k] : self.cols[k + 1]] = take
            at += len(take)
        return out

    def __matmul__(self, x: np.ndarray) -> np.ndarray:
        parts = [b @ x[self.cols[k] : self.cols[k + 1]] for k, b in enumerate(self.blocks)]
        return np.concatenate(parts)
