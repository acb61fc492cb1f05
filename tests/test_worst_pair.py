"""The worst pair of a search's sweep (:mod:`kinetime.cell.worst_pair`): its floors are lower
bounds, and what it finds is the whole sweep's worst, however it is told to start or stop and
wherever the other robot's placements come from."""

from __future__ import annotations

import numpy as np
import pytest


def test_the_worst_pair_is_the_whole_sweeps_worst(auto_line):
    """A shift's figure from the pairs whose sphere bound is below the worst found is the whole
    sweep's worst (every pair), at offsets near and far from contact."""
    from kinetime.cell.collision import sweep
    from kinetime.cell.worst_pair import worst_pair
    from kinetime.line.offsets import OffsetObjective

    line, results = auto_line
    pair = OffsetObjective(line, "tender", 9.0, results).others[0]
    for angle in (0.0, 60.0, 90.0, 180.0, 300.0):
        scene, place = _scene_at(pair, angle)
        whole = sweep(scene, pair.times, pair.margin, pair.rules, None, place, refine=False)
        worst = worst_pair(scene, pair.times, place, pair.margin, pair.rules)
        assert (worst.a, worst.b) == (whole.worst.a, whole.worst.b)
        assert worst.clearance == pytest.approx(whole.worst.clearance, abs=1e-12)


def test_the_floors_never_exceed_what_the_sweep_measures(auto_line):
    """At offsets near and far from contact: every pair's window floor is at or below its
    floor at every sample, and that at or below the pair's figure in the whole sweep; the
    windows' floor stays close (the first level prunes)."""
    from kinetime.cell.collision import sweep
    from kinetime.cell.worst_pair import Kept, PairFloors
    from kinetime.line.offsets import OffsetObjective

    line, results = auto_line
    pair = OffsetObjective(line, "tender", 9.0, results).others[0]
    for angle in (0.0, 90.0, 180.0, 300.0):
        scene, place = _scene_at(pair, angle)
        kept = Kept()
        floors = PairFloors(scene, place, pair.margin, pair.rules, kept)
        exact = floors.exact(np.ones(floors.needs.shape, dtype=bool))
        assert (floors.coarse <= exact).all()
        assert set(kept.centres) == set(kept.windows) == set(scene.robot)  # for the next shift
        again = PairFloors(scene, place, pair.margin, pair.rules, kept)
        assert np.array_equal(again.coarse, floors.coarse)
        whole = sweep(scene, pair.times, pair.margin, pair.rules, None, place, refine=False)
        labels = [t.label for t in scene.tracks]
        for p in whole.pairs:
            i, j = scene.robot.index(labels.index(p.a)), scene.others.index(labels.index(p.b))
            assert exact[i, j] <= p.clearance - p.margin + 1e-12
        assert np.median(exact - floors.coarse) < 0.05


def test_a_worst_pair_that_may_stop_below_a_level_bounds_the_worst(auto_line):
    """With ``enough`` above the worst, the figure is below ``enough`` and at or above the
    exact worst (an upper bound); with ``enough`` below it, the exact worst."""
    from kinetime.cell.worst_pair import worst_pair
    from kinetime.line.offsets import OffsetObjective

    line, results = auto_line
    pair = OffsetObjective(line, "tender", 9.0, results).others[0]
    checked = 0
    for angle in (0.0, 90.0, 180.0, 300.0):
        scene, place = _scene_at(pair, angle)
        args = (scene, pair.times, place, pair.margin, pair.rules)
        whole = worst_pair(*args)
        value = whole.clearance - whole.margin
        below = worst_pair(*args, None, value - 0.01)
        assert below.clearance - below.margin == pytest.approx(value, abs=1e-12)
        above = worst_pair(*args, None, value + 0.05)
        assert value - 1e-12 <= above.clearance - above.margin < value + 0.05
        checked += 1
    assert checked == 4


def _scene_at(pair, angle: float):
    """The robot and the other robot shifted by ``angle`` [deg] as one scene, and its
    placements at the pair's samples."""
    from kinetime.cell.scene import Scene

    shift = pair.base_shift + angle / 360.0 * pair.period

    def placements(t, only=None):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.concatenate([pair.placements(t), np.stack(pair._other_place(t, shift))])

    return Scene([*pair.tracks, *pair.other_tracks], placements), placements(pair.times)


def _whole_sweeps(auto_line, angles):
    """At each of ``angles`` [deg]: the tender's scene beside the feeder shifted by it, a search
    sweep's arguments there and that sweep's pairs by their bodies' labels."""
    from kinetime.cell.collision import sweep
    from kinetime.line.offsets import OffsetObjective

    line, results = auto_line
    pair = OffsetObjective(line, "tender", 9.0, results).others[0]
    for angle in angles:
        scene, place = _scene_at(pair, angle)
        args = (scene, pair.times, pair.margin, pair.rules, None, place)
        yield scene, args, {(p.a, p.b): p for p in sweep(*args, refine=False).pairs}


ANGLES = (0.0, 60.0, 90.0, 180.0, 300.0)


def test_the_objective_placing_the_other_robot_lazily_is_the_whole_sweeps_worst(auto_line):
    """A shift's figure as the search makes it (the other robot's centres from a grid of its
    cycle, its FK only for the pairs swept) is the whole sweep's worst with every body placed,
    on every sample and on every 8th."""
    from kinetime.cell.collision import sweep
    from kinetime.line.offsets import OffsetObjective

    line, results = auto_line
    pair = OffsetObjective(line, "tender", 9.0, results).others[0]
    for angle in ANGLES:
        scene, place = _scene_at(pair, angle)
        for stride in (1, 8):
            whole = sweep(
                scene, pair.times[::stride], pair.margin, pair.rules, None, place[:, ::stride],
                refine=False,
            )  # fmt: skip
            value, labels, _ = pair(angle, stride)
            assert labels == (whole.worst.a, whole.worst.b)
            assert value == pytest.approx(whole.worst.clearance - whole.worst.margin, abs=1e-12)


def test_the_floors_from_the_other_robots_grid_are_below_its_exact_floors(auto_line):
    """Each pair's floor from the other robot's sphere centres on a grid of its cycle, grown
    by its chord there, is at or below the floor from its exact placements (the grown sphere
    holds the body at every time of the step), and within a few millimetres of it."""
    from kinetime.cell.worst_pair import PairFloors
    from kinetime.line.offsets import OffsetObjective

    line, results = auto_line
    pair = OffsetObjective(line, "tender", 9.0, results).others[0]
    for angle in ANGLES:
        scene, place = _scene_at(pair, angle)
        shift = pair.base_shift + angle / 360.0 * pair.period
        near = pair._near(pair.times, shift)
        every = np.ones((len(scene.robot), len(scene.others)), dtype=bool)
        exact = PairFloors(scene, place, pair.margin, pair.rules)
        lazy = [*place[: len(scene.robot)], *[None] * len(scene.others)]
        gridded = PairFloors(scene, lazy, pair.margin, pair.rules, near=near)
        assert (gridded.exact(every) <= exact.exact(every) + 1e-12).all()
        assert (gridded.coarse <= gridded.exact(every)).all()
        assert (exact.exact(every) - gridded.exact(every)).max() < 0.01
        assert np.abs(near.centres - exact.centers[scene.others]).max() <= near.grow.max()


def test_a_cap_changes_no_figure_below_it_and_leaves_the_worst(auto_line):
    """A search's sweep told to stop each pair once shown above a cap: every pair whose figure
    is below the cap has the same figure, every other stays above it, the worst is the same."""
    from kinetime.cell.collision import SEARCH_TOLERANCE, sweep

    for _scene, args, whole in _whole_sweeps(auto_line, (0.0, 180.0)):
        cap = float(np.median([p.clearance - p.margin for p in whole.values()]))
        capped = sweep(*args, refine=False, cap=cap)
        for p in capped.pairs:
            before = whole[p.a, p.b]
            if before.clearance - before.margin < cap - SEARCH_TOLERANCE:
                assert p.clearance == before.clearance
            else:
                assert p.clearance - p.margin >= cap - SEARCH_TOLERANCE
        assert capped.worst.clearance == sweep(*args, refine=False).worst.clearance


def test_a_hint_of_any_pair_leaves_the_worst(auto_line):
    """Told to sweep first a pair at a figure it has (the worst pair's, or another's), the
    worst pair is the one found without a hint; a search's sweep reports sampled times."""
    from kinetime.cell.collision import sweep
    from kinetime.cell.worst_pair import worst_pair
    from kinetime.line.offsets import OffsetObjective

    line, results = auto_line
    pair = OffsetObjective(line, "tender", 9.0, results).others[0]
    for angle in (0.0, 90.0, 300.0):
        scene, place = _scene_at(pair, angle)
        args = (scene, pair.times, place, pair.margin, pair.rules)
        plain = worst_pair(*args)
        pairs = sweep(scene, pair.times, pair.margin, pair.rules, None, place, refine=False).pairs
        assert all(np.isin(p.time, pair.times) for p in pairs)
        for other in (pairs[0], pairs[len(pairs) // 2]):
            hint = ((other.a, other.b), other.clearance - other.margin)
            hinted = worst_pair(*args, None, -np.inf, hint)
            assert (hinted.a, hinted.b, hinted.clearance) == (plain.a, plain.b, plain.clearance)


def test_a_sweep_of_some_pairs_gives_those_pairs_the_whole_sweeps_figures(auto_line):
    """``only``: the pairs asked, each with the figure, time and measure the sweep of every
    pair gives it, and no other pair."""
    from kinetime.cell.collision import sweep

    for scene, args, whole in _whole_sweeps(auto_line, (0.0, 180.0)):
        labels = [t.label for t in scene.tracks]
        every = [(a, b) for a in scene.robot for b in scene.others]
        only = set(every[::3]) | {every[-1]}
        some = sweep(*args, refine=False, only=only).pairs
        assert {(labels.index(p.a), labels.index(p.b)) for p in some} == only
        for p in some:
            same = whole[p.a, p.b]
            assert (p.clearance, p.time, p.measured) == (same.clearance, same.time, same.measured)


def test_a_robot_pairs_cached_bounds_answer_only_what_they_show(auto_line, monkeypatch):
    """A shift's figure cached as a bound answers a later call only where it shows what that
    call asks: one that stopped below an ``enough`` (an upper bound) never passes for a sign
    at or above a cap, and one shown at or above a cap answers calls with that cap or a lower
    one, never an exact call (a figure below its cap is exact)."""
    from types import SimpleNamespace

    import kinetime.cell.shift_choice as shift_choice
    from kinetime.line.offsets import OffsetObjective

    line, results = auto_line
    pair = OffsetObjective(line, "tender", 9.0, results).others[0]
    exact = -0.2  # the pair's worst at the shift, as a whole search finds it

    def stops_early(*args, **kwargs):  # the first figure shown below enough, else the exact
        enough = args[6]
        return SimpleNamespace(clearance=0.03 if enough > 0.03 else exact, margin=0.0, a="a",
                               b="b", time=0.0)  # fmt: skip

    monkeypatch.setattr(shift_choice, "worst_pair", stops_early)
    assert pair(10.0, 1, 0.05)[0] == 0.03  # below 0.05: an upper bound
    assert pair(10.0, 1, 0.0, 0.0)[0] == exact  # a sign asked: searched again, not 0.03
    clear = 0.3
    monkeypatch.setattr(
        shift_choice, "worst_pair",
        lambda *a, **k: SimpleNamespace(clearance=clear, margin=0.0, a="a", b="b", time=0.0),
    )  # fmt: skip
    assert pair(20.0, 1, 0.0, 0.0)[0] == clear
    count = pair.evaluations
    assert pair(20.0, 1, 0.0, -0.1)[0] == clear and pair.evaluations == count  # a lower cap
    clear = 0.25
    assert pair(20.0, 1, 0.0, 0.5)[0] == 0.25 and pair.evaluations == count + 1  # a higher one
    # below its cap, that figure is exact: kept for an exact call
    assert pair(20.0)[0] == 0.25 and pair.evaluations == count + 1
    clear = 0.6
    assert pair(30.0, 1, 0.0, 0.0)[0] == 0.6 and pair(30.0)[0] == 0.6  # a sign, then exact
    assert pair.evaluations == count + 3
