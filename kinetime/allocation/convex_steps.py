"""The steps of the convex allocation (:mod:`.convex`): damped Gauss-Newton steps on the
districts' squared jerk, each a quadratic program solved by DAQP (a dual active-set QP solver).

Each step linearises the jerk around the last iterate (Gauss-Newton's normal matrix, the
gradient the integral's own, the weight ``phi``'s share included) and solves for the change of
the coefficients: the districts' extra times as equalities and, as working sets grown by cutting
planes (:class:`Rows`), ``0 <= u <= u_max`` on a grid, the columns' |a| and |j| limits (each
linearised: ``a = r''/phi^2 - r' phi'/phi^3``), the least stretch their |v| limits need, the
joints' torque limits (:mod:`.convex_torque`), and the presses' bounds on line times. Where that
QP has no solution, one elastic slack, priced high, keeps a step from outside those limits
solvable and leads back inside. A step is kept when it leaves less outside the limits (an excess
within :data:`INSIDE` is none), or from inside, stays inside and lowers the integral; the
damping adapts as Levenberg-Marquardt's does.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .convex_model import RowBlocks

if TYPE_CHECKING:
    from .convex_model import CycleModel

#: Gauss-Newton steps per district, at most.
MAX_STEPS = 30
#: Rounds of exact measurement where bounds bind, at most.
ROUNDS = 6
#: Steps in a row from outside the limits, each damped ten times more, that may leave no less
#: outside before the steps give up on the limits (a tier that cannot hold them).
OUTSIDE_TRIES = 4
#: Relative fall of the objective below which the steps stop.
TOLERANCE = 1e-5


#: A bounded line time this near its bound [s] enters a step's QP from the start.
WORKING = 0.002
#: What the steps hold the stretch above the |v| limits' least stretch by (above the QP's own
#: tolerance, which the limits' excess would otherwise sum over every node).
SPEED_MARGIN = 1e-5
#: A stretch this near 0 or its largest (on the grids) enters a step's QP from the start.
NEAR_STRETCH = 0.01
#: A (node, column)'s |a|, |j| or torque this near its cap, at a peak, enters a step's QP
#: from the start.
NEAR_LIMIT = 0.7
#: The share of each column's |a| and |j| limits the steps keep to (the final run measures the
#: refit).
LIMIT_SHARE = 0.95
#: What the limits and bounds may be left outside by (relative and [s], summed) and count as
#: kept: the QP's own rounding (its steps end on the bounds to within about 1e-8).
INSIDE = 1e-6
#: The price of the elastic slack of a step's limits, relative to the objective's gradient.
ELASTIC = 1e3


def optimise(
    model: CycleModel, start: np.ndarray, bounded: bool = True
) -> tuple[np.ndarray, int] | None:
    """The coefficients minimising the model's squared jerk from ``start`` within the jerk
    limits (and the presses' bounds when ``bounded``), and the QP steps taken; None when no
    step reaches them. From outside them, a step is kept when it leaves less outside; from
    inside, when it stays inside and the jerk's integral falls (Levenberg-Marquardt's damping)."""
    c, damping, steps, missed = start, 1e-6, 0, 0
    cost, excess = _judge(model, c, bounded)
    while steps < MAX_STEPS:
        steps += 1
        delta = _step(model, c, damping, bounded)
        if delta is None:
            break
        trial, over = _judge(model, c + delta, bounded)
        better = over < excess if excess > 0 else over == 0 and trial < cost
        if better:
            # converged: an all but undamped step inside that gains almost nothing
            done = excess == 0 and damping < 1e-5 and cost - trial < TOLERANCE * cost
            c, cost, excess, damping, missed = c + delta, trial, over, damping / 3.0, 0
            if done:
                break
        else:
            damping *= 10.0
            if damping > 1e2:  # no step along the gradient gains: a local minimum
                break
            missed = missed + 1 if excess > 0 else 0
            if missed >= OUTSIDE_TRIES:  # from outside, shorter steps get no nearer either
                break
    return None if excess > 0 else (c, steps)


#: What the steps keep, tier by tier until one is met: (the columns' |v|, |a| and |j| limits, the
#: joints' torque caps), with the torque caps strict, then relaxed, then none; then the
#: presses' bounds alone.
TIERS = ((True, "strict"), (True, "relaxed"), (True, None), (False, None))
#: What a tier left unmet is called in the report.
UNMET = {
    (True, "strict"): "the joints' torque limits everywhere",
    (True, "relaxed"): "the joints' torque limits where the original keeps them",
    (True, None): "the columns' limits",
}


def _judge(model: CycleModel, c: np.ndarray, bounded: bool) -> tuple[float, float]:
    """:meth:`CycleModel.judge`, an excess within :data:`INSIDE` taken as none."""
    cost, over = model.judge(c, bounded)
    return cost, over if over > INSIDE else 0.0


def solve(model: CycleModel) -> tuple[np.ndarray, int, list[str]]:
    """The coefficients, the QP steps taken and what could not be kept: the free optimum
    first; from it, the optimum within the columns' |v|, |a| and |j| limits, the joints' torque
    limits and the presses' bounds, the heights measured exactly where its bounds bind
    (:meth:`CycleModel.refine_binding`), in at most :data:`ROUNDS` rounds; where no step keeps
    the torque limits, relaxed ones, then none (:data:`TIERS`); where none keeps the columns'
    limits, the presses' bounds alone; where none keeps those, the free optimum."""
    c, steps = optimise(model, model.start(), bounded=False)
    unmet = []
    model.refine_binding(c)  # exact where the free optimum leaves or nears its bounds
    for tier in TIERS:
        if tier[1] and not model.has_torque:
            continue
        (model.limit_columns, model.limit_torque), at = tier, c
        for _ in range(ROUNDS):
            found = optimise(model, at, bounded=bool(len(model.low)))
            if found is None:
                break
            at, more = found
            steps += more
            if not model.refine_binding(at):
                break
        if found is not None:
            return at, steps, unmet
        unmet.append(UNMET.get(tier, "the presses' open windows"))
    model.limit_columns, model.limit_torque = False, None
    return c, steps, unmet


def _jacobian(model: CycleModel, c: np.ndarray):
    """At ``c``: the Gauss-Newton normal matrix and gradient of the weighted squared jerk
    (J'J and J'r, block diagonal by district), and the jerk at every (node, column) of every
    district (flattened) with its Jacobian (:class:`RowBlocks`)."""
    from scipy.linalg import block_diag

    grams, gradients, jerks, raw = [], [], [], []
    for m, x in zip(model.districts, model.split(c), strict=True):
        gram, gradient, j, jac = m.gauss_newton(x)
        grams.append(gram)
        gradients.append(gradient)
        raw.append(jac)
        jerks.append(j.ravel())
    return (
        block_diag(*grams),
        np.concatenate(gradients),
        np.concatenate(jerks),
        RowBlocks(raw),
    )


@dataclass
class Rows:
    """A family of a step's QP rows, ``lo <= M @ delta <= hi``, of which only a working set
    enters (``working``, from the rows near their bounds; cutting planes add the others a step
    leaves, at the peaks of how far it leaves them); ``elastic`` rows are widened by the step's
    slack; ``width``: the rows are (node, column) pairs of so many columns, row-major."""

    M: object
    lo: np.ndarray
    hi: np.ndarray
    working: np.ndarray
    elastic: bool = True
    width: int = 1

    def block(self, slack: bool) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """The working rows as ``(A, lower, upper)`` blocks of ``lower <= A @ delta <=
        upper`` (of ``A @ (delta, sigma)`` with the ``slack`` sigma: an elastic row's two
        sides widened by it, one row each)."""
        part, lo, hi = _dense(self.M[self.working]), self.lo[self.working], self.hi[self.working]
        if not slack:
            return [(part, lo, hi)]
        if not self.elastic:
            return [(np.hstack([part, np.zeros((len(part), 1))]), lo, hi)]
        widen, free = np.ones((len(part), 1)), np.full(len(part), np.inf)
        return [(np.hstack([part, -widen]), -free, hi), (np.hstack([part, widen]), lo, free)]

    def add_left(self, delta: np.ndarray, sigma: float) -> bool:
        """Add the rows outside the working set that ``delta`` leaves; whether any were."""
        moved, give = self.M @ delta, (sigma if self.elastic else 0.0) + 1e-9
        out = np.maximum(self.lo - moved, moved - self.hi)
        left = ~self.working & (out > give) & _peaks(out, self.width)
        self.working |= left
        return bool(left.any())


def _families(model: CycleModel, c: np.ndarray, jerk, dj, bounded: bool) -> list[Rows]:
    """The step's row families at ``c``: ``0 <= u <= u_max`` on the grids; with
    :attr:`~CycleModel.limit_columns` the columns' |j| and |a| limits and the |v| limits' least
    stretch; the joints' torque limits; when ``bounded``, the presses' bounds on line times."""
    u_max = model.u_max
    u = model.grids @ c
    lo, hi = np.minimum(-u, 0.0), np.maximum(u_max - u, 0.0)
    families = [Rows(model.grids, lo, hi, np.minimum(-lo, hi) < NEAR_STRETCH, elastic=False)]
    if model.limit_columns:
        width = len(model.districts[0].j_max)
        families.append(_limited(dj, jerk, LIMIT_SHARE * model.jerk_cap, width))
        acc, da, a_cap = model.accelerations(c)
        families.append(_limited(da, acc, LIMIT_SHARE * a_cap, width))
        stretch = model.speed_rows @ c
        lo, hi = model.speed_min + SPEED_MARGIN - stretch, u_max - stretch
        families.append(Rows(model.speed_rows, lo, hi, np.ones(len(stretch), dtype=bool)))
    if model.limit_columns and model.limit_torque:
        tau, dtau, tau_cap = model.torques(c)
        families.append(_limited(dtau, tau, tau_cap, dtau.blocks[0].width))
    if bounded and len(model.low):
        t = model.times @ c
        lo, hi = model.low - t, model.high - t
        families.append(Rows(model.times, lo, hi, np.minimum(-lo, hi) < WORKING))
    return families


def _peaks(values: np.ndarray, width: int) -> np.ndarray:
    """Which of ``values`` (flattened (nodes, width), row-major) are peaks along the nodes,
    column by column: no lower than either neighbour."""
    v = values.reshape(-1, width)
    pad = np.pad(v, ((1, 1), (0, 0)), constant_values=-np.inf)
    return ((v >= pad[:-2]) & (v >= pad[2:])).ravel()


def _limited(M, value: np.ndarray, cap: np.ndarray, width: int) -> Rows:
    """The rows ``|value + M @ delta| <= cap`` of a figure at (node, column), ``width``
    columns: from the start, its peaks above :data:`NEAR_LIMIT` of the cap."""
    near = _peaks(np.abs(value), width) & (np.abs(value) > NEAR_LIMIT * cap)
    return Rows(M, -cap - value, cap - value, near, width=width)


def _step(model: CycleModel, c: np.ndarray, damping: float, bounded: bool):
    """The damped Gauss-Newton step from ``c`` (None when the QP is not solved).

    Of each family of rows (:func:`_families`) only a working set enters the QP (those near a
    bound at ``c``); a step that leaves any other bound adds it and is solved again (cutting
    planes), so the QP keeps tens of rows, not thousands."""
    gram, gradient, jerk, dj = _jacobian(model, c)
    hessian = 2.0 * gram
    scale = float(np.trace(hessian)) / len(c)
    damped = hessian + 2.0 * damping * scale * np.eye(len(c))
    families = _families(model, c, jerk, dj, bounded)
    equal = (_dense(model.areas), model.extras - model.areas @ c)
    q = 2.0 * gradient
    found = _planes(damped, q, equal, families)  # no slack: the QP positive definite
    if found is not None:
        return found
    # elastic: one slack sigma >= 0 widens every elastic row, at a price that makes it the
    # last resort, so a step from outside the limits exists and leads back inside
    m = len(c)
    P = np.zeros((m + 1, m + 1))
    P[:m, :m] = damped
    q = np.append(q, ELASTIC * (np.abs(q).max() + scale))
    return _planes(P, q, equal, families, slack=True)


def _planes(P, q, equal, families: list[Rows], slack: bool = False):
    """The QP's solution by cutting planes: the equalities ``equal``, each family's working
    rows; solved again with the rows a solution leaves added (None when not solved). With
    ``slack`` the last unknown is the elastic slack sigma >= 0."""
    m = len(q) - slack
    column = np.zeros((len(equal[1]), int(slack)))
    fixed = [(np.hstack([equal[0], column]), equal[1], equal[1])]
    if slack:
        fixed.append((np.eye(1, m + 1, m), np.zeros(1), np.full(1, np.inf)))  # sigma >= 0
    while True:
        blocks = fixed + [b for rows in families for b in rows.block(slack)]
        solution = _solve(P, q, blocks, len(equal[1]))
        if solution is None:
            return None
        delta, sigma = solution[:m], solution[m] if slack else 0.0
        if not any([rows.add_left(delta, sigma) for rows in families]):
            return delta


def _dense(rows) -> np.ndarray:
    """Rows of a QP block as a dense array (the model keeps its constant rows sparse)."""
    return rows.toarray() if hasattr(rows, "toarray") else np.asarray(rows)


def _solve(P, q, blocks, equalities: int):
    """DAQP's solution of min 1/2 x'Px + q'x with ``lower <= A @ x <= upper`` for the
    ``(A, lower, upper)`` blocks, the first ``equalities`` rows held as equalities (None when
    not solved); all dense.

    A dual active-set method on the dense problem: tens of unknowns against hundreds of rows,
    warm in a few active rows; 2.7 ms a step on press7 where Clarabel's interior point took
    87 ms, to the same objective (within 2e-5, DAQP's the lower). Its setup costs about one
    triangular solve per row: the working sets keep the rows few. The elastic slack has no
    curvature: DAQP's automatic proximal regularisation takes the singular Hessian (in outer
    iterations: three times the time of a problem without it)."""
    import daqp

    A = np.vstack([b[0] for b in blocks])
    lower = np.maximum(np.concatenate([b[1] for b in blocks]), -1e30)
    upper = np.minimum(np.concatenate([b[2] for b in blocks]), 1e30)
    sense = np.zeros(len(upper), dtype=np.intc)
    sense[:equalities] = 5  # DAQP's equality
    x, _, flag, _ = daqp.solve(P, q, A, upper, lower, sense)
    return np.asarray(x) if flag in (1, 2) else None
