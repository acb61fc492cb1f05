"""A pair's branch and bound: a plateau drifting by rounding measured once, each run's own
slack by hand, and a far pair's one query equal to the search's answer."""

import numpy as np
import pytest

from kinetime.cell.collision import sweep
from kinetime.cell.distance import Distance
from kinetime.cell.geometry import make_body
from kinetime.cell.pair_search import NEAR, far_pair, make_pair, run_start, search_pair
from kinetime.cell.scene import Scene, Track
from kinetime.cell.screen import Screen


def _scene(poses):
    """A robot box and a lower die box, placed by ``poses(times) -> (2, n, 4, 4)``."""
    a = make_body("arm", "arm", "box", (0.2, 0.2, 0.2), np.eye(4))
    b = make_body("press-1.lower_die", None, "box", (0.4, 0.4, 0.3), np.eye(4))
    return Scene(
        [Track(a, "robot"), Track(b, "press-1", "lower_die")], lambda t, only=None: poses(t)
    )


def _context(scene, times):
    place = scene.placements(times)
    screen, exact = Screen(scene, place), Distance(place, {})
    for i in range(len(scene.tracks)):
        exact.runs[i] = np.concatenate([[0], np.cumsum(~screen.still[i])])
    return scene, place, exact, screen


def test_a_body_drifting_by_rounding_beside_a_die_is_measured_once():
    def poses(times):
        out = np.tile(np.eye(4), (2, len(times), 1, 1))
        # 0.5 - 0.1 - 0.2 = 0.2 m away, jittering by 1e-13 m from sample to sample
        out[0, :, 0, 3] = 0.5 + 1e-13 * (np.arange(len(times)) % 2)
        return out

    res = sweep(_scene(poses), np.linspace(0.0, 1.0, 400, endpoint=False), 0.05, period=1.0)
    assert res.pairs[0].clearance == pytest.approx(0.2, abs=1e-9)
    assert res.exact_queries < 20  # not one a sample (424 before the tolerance)


def test_each_run_has_its_own_slack():
    # the arm moves 3 mm, stands, 1 mm, stands, 0.5 mm, stands, then 4.5 mm back: its runs
    # start at samples 0, 1, 3, 6, 9; a run's slack is the most the arm moves over an interval
    # next to one of its samples (at the period's ends, the pair's largest step: 4.5 mm)
    xs = np.array([0.0, 0.003, 0.003, 0.004, 0.004, 0.004, 0.0045, 0.0045, 0.0045, 0.0])

    def poses(times):
        out = np.tile(np.eye(4), (2, len(times), 1, 1))
        out[0, :, 0, 3] = 0.5 + xs[: len(times)]
        return out

    context = _context(_scene(poses), np.arange(10.0))
    pair = make_pair(context, (0, 1, 0.05))
    pair._runs()
    assert list(pair.starts) == [0, 1, 3, 6, 9, 10]
    slack = pair._run_slack(pair.starts[:-1])
    assert slack == pytest.approx([0.0045, 0.003, 0.001, 0.0045, 0.0045], abs=1e-12)
    assert pair.slack == pytest.approx(0.0045, abs=1e-12)


def test_a_far_pair_is_the_searchs_answer_in_one_query():
    def poses(times):
        out = np.tile(np.eye(4), (2, len(times), 1, 1))
        out[0, :, 0, 3] = 1.5 + 0.2 * np.cos(2 * np.pi * times)  # nearest 1.3 - 0.3 = 1.0 m
        return out

    scene = _scene(poses)
    times = np.linspace(0.0, 1.0, 200, endpoint=False)
    context = _context(scene, times)
    bound = context[3].coarse(0, [1])[0]
    assert bound.min() > 0.05 + NEAR + 0.01
    searched = search_pair(make_pair(context, (0, 1, 0.05)), 0.1, False)
    before = context[2].count
    found = far_pair(context, (0, 1, 0.05), bound, 0.1, False)
    assert context[2].count - before == 1
    assert (found.best, found.best_k, found.on_mesh, found.refined, found.picks) == (
        searched.best,
        searched.best_k,
        searched.on_mesh,
        searched.refined,
        searched.picks,
    )
    assert bound.min() > 0.9
    assert found.best == pytest.approx(1.0, abs=1e-9)  # coal's box-box: the 1.0 m gap (fcl#508)


def test_run_start_by_hand():
    still_a = np.array([False, True, True, False, True])
    still_b = np.array([True, True, False, True, True])
    # moved at samples 1, 3 and 4 (either body): sample 3's run starts at 3, sample 2's at 1
    assert [run_start(still_a, still_b, k) for k in range(6)] == [0, 1, 1, 3, 4, 4]
