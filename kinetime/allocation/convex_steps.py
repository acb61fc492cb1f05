"""The steps of the convex allocation (:mod:`.convex`): damped Gauss-Newton steps on the
districts' squared jerk, each a quadratic program solved by DAQP (a dual active-set QP solver).

Each step linearises the jerk around the last iterate (the weight ``phi`` of the integral frozen),
and solves for the change of the coefficients: the districts' extra times as equalities, ``0 <= u
<= u_max`` on a grid, and, as working sets grown by cutting planes, the columns' |a| and |j|
limits (each linearised: ``a = r''/phi^2 - r' phi'/phi^3``), the least stretch their |v| limits
need, the joints' torque limits (:mod:`.convex_torque`), and the presses' bounds on line times.
One elastic slack, priced high, keeps a step from outside those limits solvable and leads back
inside. A step is kept when it leaves less outside the limits, or from inside, stays inside and
lowers the integral; the damping adapts as Levenberg-Marquardt's does.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .convex_model import RowBlocks

if TYPE_CHECKING:
    from .convex_model import CycleModel

#: Gauss-Newton steps per district, at most.
MAX_STEPS = 30
#: Rounds of exact measurement where bounds bind, at most.
ROUNDS = 6
#: Relative fall of the objective below which the steps stop.
TOLERANCE = 1e-5


#: A bounded line time this near its bound [s] enters a step's QP from the start.
WORKING = 0.002
#: The share of each column's |a| and |j| limits the steps keep to (the final run measures the
#: refit).
LIMIT_SHARE = 0.95
#: The price of the elastic slack of a step's limits, relative to the objective's gradient.
ELASTIC = 1e3


def optimise(
    model: CycleModel, start: np.ndarray, bounded: bool = True
) -> tuple[np.ndarray, int] | None:
    """The coefficients minimising the model's squared jerk from ``start`` within the jerk
    limits (and the presses' bounds when ``bounded``), and the QP steps taken; None when no
    step reaches them. From outside them, a step is kept when it leaves less outside; from
    inside, when it stays inside and the jerk's integral falls (Levenberg-Marquardt's damping)."""
    u_max = model.u_max
    c, damping, steps = start, 1e-6, 0
    cost, excess = model.judge(c, bounded)
    while steps < MAX_STEPS:
        steps += 1
        delta = _step(model, c, damping, u_max, bounded)
        if delta is None:
            break
        trial, over = model.judge(c + delta, bounded)
        better = over < excess if excess > 0 else over == 0 and trial < cost
        if better:
            # converged: an all but undamped step inside that gains almost nothing
            done = excess == 0 and damping < 1e-5 and cost - trial < TOLERANCE * cost
            c, cost, excess, damping = c + delta, trial, over, damping / 3.0
            if done:
                break
        else:
            damping *= 10.0
            if damping > 1e2:  # no step along the gradient gains: a local minimum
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
        j, phi, slopes = m.jerk(x)
        root = np.sqrt(phi[:, None] * m.weight * m.ds)  # (n, cols)
        J = np.einsum("knc,knm->ncm", np.asarray(slopes), m.B)  # (n, cols, m)
        weighted = (root[:, :, None] * J).reshape(-1, len(x))
        grams.append(weighted.T @ weighted)
        gradients.append(weighted.T @ (root * j).ravel())
        raw.append(J.reshape(-1, len(x)))
        jerks.append(j.ravel())
    return (
        block_diag(*grams),
        np.concatenate(gradients),
        np.concatenate(jerks),
        RowBlocks(raw),
    )


def _step(model: CycleModel, c: np.ndarray, damping: float, u_max: float, bounded: bool):
    """The damped Gauss-Newton step from ``c`` (None when the QP is not solved).

    Of the bounded line times only a working set enters the QP (those within
    :data:`WORKING` of a bound at ``c``); a step that leaves any other bound adds it and is
    solved again (cutting planes), so the QP keeps tens of rows, not thousands."""
    gram, gradient, jerk, dj = _jacobian(model, c)
    hessian = 2.0 * gram
    scale = float(np.trace(hessian)) / len(c)
    damped = np.triu(hessian + 2.0 * damping * scale * np.eye(len(c)))
    q = 2.0 * gradient
    values, areas, extra = model.grids, model.areas, model.extras
    u = values @ c
    fixed = ([_dense(areas), -_dense(values), _dense(values)], [extra - areas @ c, u, u_max - u])
    cap = LIMIT_SHARE * model.jerk_cap
    families = []
    if model.limit_columns:
        families.append((dj, -cap - jerk, cap - jerk, np.abs(jerk) > 0.7 * cap))
        acc, da, a_cap = model.accelerations(c)
        a_cap = LIMIT_SHARE * a_cap
        families.append((da, -a_cap - acc, a_cap - acc, np.abs(acc) > 0.7 * a_cap))
        stretch = model.speed_rows @ c
        lo, hi = model.speed_min - stretch, u_max - stretch
        families.append((model.speed_rows, lo, hi, np.ones(len(stretch), dtype=bool)))
    if model.limit_columns and model.limit_torque:
        tau, dtau, tau_cap = model.torques(c)
        families.append((dtau, -tau_cap - tau, tau_cap - tau, np.abs(tau) > 0.7 * tau_cap))
    if bounded and len(model.low):
        t = model.times @ c
        lo, hi = model.low - t, model.high - t
        families.append((model.times, lo, hi, np.minimum(-lo, hi) < WORKING))
    working = [near.copy() for *_, near in families]
    # elastic: one slack sigma >= 0 widens every working row, at a price that makes it the
    # last resort, so a step from outside the limits exists and leads back inside
    m = len(c)
    P = np.zeros((m + 1, m + 1))
    P[:m, :m] = damped + np.triu(damped, 1).T
    q = np.append(q, ELASTIC * (np.abs(q).max() + scale))
    while True:
        blocks = [np.hstack([b, np.zeros((len(b), 1))]) for b in fixed[0]]
        blocks.append(-np.eye(1, m + 1, m))
        limits = list(fixed[1]) + [np.zeros(1)]
        for (M, lo, hi, _), rows in zip(families, working, strict=True):
            part = _dense(M[rows])
            widen = -np.ones((len(part), 1))
            blocks += [np.hstack([part, widen]), np.hstack([-part, widen])]
            limits += [hi[rows], -lo[rows]]
        solution = _solve(P, q, blocks, limits, len(extra))
        if solution is None:
            return None
        delta, sigma = solution[:m], solution[m]
        added = False
        for (M, lo, hi, _), rows in zip(families, working, strict=True):
            moved = M @ delta
            left = ~rows & ((moved < lo - sigma - 1e-9) | (moved > hi + sigma + 1e-9))
            rows |= left
            added |= bool(left.any())
        if not added:
            return delta


def _dense(rows) -> np.ndarray:
    """Rows of a QP block as a dense array (the model keeps its constant rows sparse)."""
    return rows.toarray() if hasattr(rows, "toarray") else np.asarray(rows)


def _solve(P, q, blocks, limits, equalities: int):
    """DAQP's solution of min 1/2 x'Px + q'x with the first ``equalities`` rows of
    ``blocks @ x <= limits`` held as equalities (None when not solved); all dense.

    A dual active-set method on the dense problem: tens of unknowns against a thousand rows,
    warm in a few active rows; 2.7 ms a step on press7 where Clarabel's interior point took
    87 ms, to the same objective (within 2e-5, DAQP's the lower). The elastic slack has no
    curvature: DAQP's automatic proximal regularisation takes the singular Hessian."""
    import daqp

    A = np.vstack(blocks)
    upper = np.concatenate(limits)
    lower = np.full(len(upper), -1e30)
    lower[:equalities] = upper[:equalities]
    sense = np.zeros(len(upper), dtype=np.intc)
    sense[:equalities] = 5  # DAQP's equality
    x, _, flag, _ = daqp.solve(P, q, A, upper, lower, sense)
    return np.asarray(x) if flag in (1, 2) else None
