"""A jerk-optimal time allocation, beyond the paper's normal curve.

Each district's increments follow :func:`~kinetime.timing.smooth_weights`: a smooth positive
shape with a few coefficients that starts and ends at zero with zero slope, so the district joins
the die-area timing smoothly and no sample needs to be ignored; the increments sum to the
district's extra time by construction. The coefficients minimise the district's integral of
squared jerk over all channels and joints (each relative to its original total), scored on the
same window refit as the search of step 7. Every sample keeps its value, like the paper.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
from scipy.optimize import minimize

from ..problem import Problem
from ..timing import DistrictParams
from .search import Choice, _largest_ignore, _params_dict, _totals, _whole_score, _Window

#: Coefficients of the smooth shape (Legendre degrees 0 .. N-1; degree 0 only scales).
COEFFICIENTS = 5
#: Iterations of the optimiser per district.
MAX_EVALUATIONS = 220


def optimise(problem: Problem, given: list[DistrictParams], dt_out: float) -> Choice:
    """The optimal allocation of every district (see the module's description)."""
    start = time.perf_counter()
    base = problem.timing(given)
    total_a2, total_j2 = _totals(problem)
    chosen, rows, evaluations = [], [], 0
    for k, d in enumerate(base.districts):
        win = _Window(problem, d, _largest_ignore(problem, base, k))

        def objective(c, win=win, d=d):
            nonlocal evaluations
            evaluations += 1
            p = replace(d.params, ignore=0, shape=(0.0, *map(float, c)))
            a2, j2, *_ = win.score(p)
            return float(
                np.sum((j2 - win.orig_j2) / total_j2) + 1e-3 * np.sum((a2 - win.orig_a2) / total_a2)
            )

        res = minimize(
            objective,
            np.zeros(COEFFICIENTS - 1),
            method="Powell",
            options={"maxfev": MAX_EVALUATIONS, "xtol": 1e-3, "ftol": 1e-6},
        )
        p = replace(d.params, ignore=0, shape=(0.0, *map(float, res.x)))
        chosen.append(p)
        rows.append({"district": k, "shape": list(p.shape), "f2_change": float(res.fun)})
    score = _whole_score(problem, chosen, dt_out)
    return Choice(
        tuple(chosen),
        {
            "allocation": "optimal",
            "candidates": evaluations,
            "candidates_with_ik": 0,
            "seconds": time.perf_counter() - start,
            "kept": "optimal",
            "f2_score_chosen": score,
            "f2_score_given": _whole_score(problem, [d.params for d in base.districts], dt_out),
            "predicted_standards_I_III": None,
            "districts": [
                {
                    "district": r["district"],
                    "chosen": {**_params_dict(p), "shape": r["shape"]},
                    "given": _params_dict(d.params),
                    "f2_change_chosen": r["f2_change"],
                    "f2_change_given": None,
                    "ignored_move_chosen": 0.0,
                }
                for r, p, d in zip(rows, chosen, base.districts, strict=True)
            ],
            "note": "increments w ~ sin^2(pi x) exp(sum c_k P_k(2x - 1)), minimising the "
            "relative integral of squared jerk over channels and joints; no ignored samples",
        },
    )
