"""A column constant over the cycle (a held joint) stays so under any retime: it adds nothing to
any candidate's score (its derivatives are the refit's rounding, not motion), so the search
chooses, and the f2 score counts, as they would without it."""

import numpy as np
from helpers import P_S_PAPER, WINDOWS_PAPER, smooth_cycle

from kinetime import retime
from kinetime.method.trajectory import Trajectory

DIE_AREAS = [(w.enter, w.exit) for w in WINDOWS_PAPER]


def _run(traj: Trajectory):
    from kinetime.method.timing import DieArea

    areas = [DieArea(a, b) for a, b in DIE_AREAS]
    return retime(traj, line_period=P_S_PAPER, die_areas=areas, allocation="normal")


def test_held_columns_change_neither_the_choice_nor_the_f2_score():
    moving = smooth_cycle(channels=3)
    n = len(moving.values)
    held = np.column_stack([np.full(n, 0.3), np.full(n, -1.6)])
    both = Trajectory(
        moving.dt, (*moving.names, "held0", "held1"), np.hstack([moving.values, held])
    )
    alone, with_held = _run(moving), _run(both)
    a, b = alone.search.report, with_held.search.report
    # the same shapes (a warp's optimised coefficients to the solver's rounding)
    assert [d.as_dict()["chosen_text"] for d in a.districts] == [
        d.as_dict()["chosen_text"] for d in b.districts
    ]
    assert abs(a.f2_score_chosen - b.f2_score_chosen) < 1e-9 * a.f2_score_chosen
    assert abs(a.f2_score_given - b.f2_score_given) < 1e-9 * a.f2_score_given
    out = with_held.output.values
    assert np.abs(out[:, :3] - alone.output.values).max() < 1e-9
    assert np.abs(out[:, 3:] - held[:1]).max() < 1e-10  # held, to the refit's rounding
