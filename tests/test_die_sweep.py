"""The phase search's die sweep (:mod:`kinetime.cell.die_sweep`) against coal at every
sample: its branch and bound finds the same minimum with far fewer queries, a margin rule and an
exclusion are applied, and what one phase measured bounds the next phase's figures."""

from __future__ import annotations

import numpy as np

from kinetime.cell.die_sweep import DieSweep
from kinetime.cell.distance import Distance
from kinetime.cell.geometry import solid_body
from kinetime.cell.model import PairRule, Pose, Solid
from kinetime.cell.scene import Track

DIE = Solid("press-1.upper_die", (0.4, 0.4, 0.3), None, Pose((0.0, 0.0, 0.0)))


def _robot(n: int = 400):
    """Two boxes that swing under the die and back (a hand and a wrist), (2, n, 4, 4)."""
    t = np.linspace(0.0, 1.0, n, endpoint=False)
    hand = Track(solid_body(Solid("hand", (0.1, 0.1, 0.1), None, Pose((0, 0, 0)))), "robot")
    wrist = Track(solid_body(Solid("wrist", (0.3, 0.08, 0.08), None, Pose((0, 0, 0)))), "robot")
    place = np.tile(np.eye(4), (2, n, 1, 1))
    x = 0.8 * np.cos(2 * np.pi * t)
    place[0, :, 0, 3], place[0, :, 2, 3] = x, 0.5
    place[1, :, 0, 3], place[1, :, 2, 3] = x + 0.25, 0.55
    angle = np.pi * t
    place[1, :, 0, 0], place[1, :, 0, 1] = np.cos(angle), -np.sin(angle)
    place[1, :, 1, 0], place[1, :, 1, 1] = np.sin(angle), np.cos(angle)
    return (hand, wrist), place, t


def _brute(tracks, place, heights, needs):
    """Every body at every sample against the die, by coal: the least distance - need."""
    exact, die = Distance(), Track(solid_body(DIE, moving=True), "press-1", "upper_die")
    best = np.inf
    for i, (track, need) in enumerate(zip(tracks, needs, strict=True)):
        for k, z in enumerate(heights):
            pd = np.eye(4)
            pd[2, 3] = z
            best = min(best, exact(i, track.body, place[i, k], -1, die.body, pd) - need)
    return best


def test_minimum_is_the_exhaustive_one_with_fewer_queries():
    tracks, place, t = _robot()
    die = Track(solid_body(DIE, moving=True), "press-1", "upper_die")
    rules = (PairRule("wrist", "*.upper_die", 0.02, False, ""),)
    sweep = DieSweep(tracks, place, die, np.eye(4), 0.05, rules)
    for phase in (0.0, 0.3, 0.31, 0.7):
        heights = 0.62 + 0.3 * (1 + np.cos(2 * np.pi * (t + phase)))
        found = sweep.minimum(heights)
        expected = _brute(tracks, place, heights, (0.05, 0.02))
        assert abs(found.value - expected) < 1e-12
        assert found.queries < 0.1 * 2 * len(t)
    # a die held at 0.62 m: the hand's top at 0.55 m (0.07 m less its 0.05 m margin: 0.02),
    # the wrist's at 0.59 m (0.03 m less its rule's 0.02 m: 0.01, the minimum); coal's GJK
    # stops within ~1e-11 m (below the true distance, never above)
    low = sweep.minimum(np.full(len(t), 0.62))
    assert abs(low.value - 0.01) < 1e-10 and low.body == "wrist"


def test_below_answers_whether_the_minimum_falls_below_with_fewer_queries():
    """Asked only whether the minimum is below a figure, the sweep says so as the exhaustive
    minimum does (an exact figure below it, or a bound at or above it), at phases on either
    side, with fewer queries than the minimum itself takes."""
    tracks, place, t = _robot()
    die = Track(solid_body(DIE, moving=True), "press-1", "upper_die")
    saved = 0
    for phase in np.linspace(0.0, 1.0, 21, endpoint=False):
        heights = 0.62 + 0.3 * (1 + np.cos(2 * np.pi * (t + phase)))
        expected = _brute(tracks, place, heights, (0.05, 0.05))
        for below in (0.0, 0.05, expected + 1e-6, expected - 1e-6):
            full = DieSweep(tracks, place, die, np.eye(4), 0.05).minimum(heights)
            asked = DieSweep(tracks, place, die, np.eye(4), 0.05).minimum(heights, 0.0, below)
            assert (asked.value < below) == (expected < below)
            if asked.value < below:  # an exact figure: the minimum is no higher
                assert asked.value >= expected - 1e-12
            else:  # a bound: the minimum is no lower
                assert asked.value <= expected + 1e-12
            saved += full.queries - asked.queries
            assert asked.queries <= full.queries
    assert saved > 0


def test_heights_traced_on_a_mesh_are_the_scanned_ones():
    """A fork (two prongs, not convex: its hull spans the gap) swinging under the die: each
    sample's exact height traced down (Newton on the hull, then steps of the mesh's clearance)
    is the one the scan of levels and bisections finds, to TRACED, never below it."""
    import trimesh

    from kinetime.cell.die_heights import TRACED, DieHeights
    from kinetime.cell.geometry import make_body
    from kinetime.cell.mesh import mesh_shape

    prongs = [trimesh.creation.box((0.3, 0.05, 0.1)) for _ in range(2)]
    prongs[0].apply_translation((0.0, -0.1, 0.0))
    prongs[1].apply_translation((0.0, 0.1, 0.0))
    shape = mesh_shape(trimesh.util.concatenate(prongs))
    assert not shape.convex
    fork = Track(make_body("fork", "fork", "mesh", None, np.eye(4), shape), "robot")
    _, place, t = _robot()
    die = Track(solid_body(DIE, moving=True), "press-1", "upper_die")
    heights = DieHeights(DieSweep((fork,), place[:1], die, np.eye(4), 0.05), 1.2, 0.3)
    which = np.arange(len(heights.samples))
    spheres = heights.clear_above.copy()
    scans = []
    scan, heights._scanned = heights._scanned, lambda w: scans.append(len(w))
    heights.refine(which)  # every trace settles: the scan is not called on any sample
    heights._scanned = scan
    assert sum(scans) == 0
    traced = heights.clear_above.copy()
    heights.clear_above = spheres.copy()
    heights._scanned(which)
    hit = np.isfinite(traced)
    assert np.array_equal(hit, np.isfinite(heights.clear_above)) and hit.sum() > 20
    assert np.all(traced[hit] >= heights.clear_above[hit] - 1e-6)
    assert np.all(traced[hit] <= heights.clear_above[hit] + 2 * TRACED)
    assert np.all(traced[hit] <= spheres[hit])


def test_excluded_bodies_are_not_checked():
    tracks, place, t = _robot(100)
    die = Track(solid_body(DIE, moving=True), "press-1", "upper_die")
    rules = (PairRule("*", "press-1.upper_die", None, True, ""),)
    found = DieSweep(tracks, place, die, np.eye(4), 0.05, rules).minimum(np.full(100, 0.6))
    assert found.value == np.inf and found.sample == -1 and found.queries == 0


def test_a_still_body_beside_the_die_is_searched_as_one_pose():
    """A box standing beside the die (a shoulder by a press) while the die runs its stroke: its
    distance is the die's height's convex function, so a ternary search over the heights finds
    the exhaustive minimum in a few queries, not one a sample; a body that creeps (less than
    RUN_DRIFT over the run) is bounded by its drift: found as few queries to the phase search's
    tolerance, or exactly with more."""
    n = 600
    t = np.linspace(0.0, 1.0, n, endpoint=False)
    shoulder = Track(solid_body(Solid("shoulder", (0.1, 0.1, 0.1), None, Pose((0, 0, 0)))), "r")
    place = np.tile(np.eye(4), (1, n, 1, 1))
    place[0, :, 0, 3], place[0, :, 2, 3] = 0.35, 0.6  # 0.15 m beside the die's side face
    die = Track(solid_body(DIE, moving=True), "press-1", "upper_die")
    heights = 0.2 + 0.5 * (1 + np.cos(2 * np.pi * t))  # underside 0.2-1.2 m: passes 0.55-0.65
    sweep = DieSweep((shoulder,), place, die, np.eye(4), 0.05)
    found = sweep.minimum(heights)
    # beside the die while it passes: 0.35 - 0.05 - 0.2 = 0.1 m, less the 0.05 m margin
    assert abs(found.value - 0.05) < 1e-10
    assert abs(found.value - _brute((shoulder,), place, heights, (0.05,))) < 1e-12
    assert found.queries <= 40
    creeping = place.copy()
    creeping[0, :, 1, 3] = 1e-4 * t  # 0.1 mm over the cycle: one run
    sweep = DieSweep((shoulder,), creeping, die, np.eye(4), 0.05)
    exact = sweep.minimum(heights)  # to 0: every sample its drift leaves below is measured
    assert abs(exact.value - _brute((shoulder,), creeping, heights, (0.05,))) < 1e-12
    searched = DieSweep((shoulder,), creeping, die, np.eye(4), 0.05).minimum(heights, 1e-3)
    assert abs(searched.value - exact.value) <= 1e-3 and searched.queries <= 40


def test_still_runs_by_hand():
    from kinetime.cell.screen import still_runs

    path = np.concatenate([np.zeros(20), np.arange(1, 6) * 0.01, np.full(30, 0.05)])
    runs, of = still_runs(path, drift=1e-3, shortest=16)
    # the 20 still samples, then moving samples alone, then the last 31 (0.05 from index 24)
    assert runs == [(0, 20), (24, 55)]
    assert (of[:20] == 0).all() and (of[20:24] == -1).all() and (of[24:] == 1).all()


def test_beside_holds_every_sample_that_some_height_brings_near():
    """Outside :meth:`DieSweep.beside`, the spheres' bound clears every body at every height
    of the stroke (and coal agrees); inside, some height brings a body within its margin."""
    tracks, place, t = _robot()
    die = Track(solid_body(DIE, moving=True), "press-1", "upper_die")
    sweep = DieSweep(tracks, place, die, np.eye(4), 0.05)
    near = sweep.beside()
    far = np.setdiff1d(np.arange(len(t)), near)
    assert 0 < len(near) < len(t) and len(far) > 50  # the swing passes under the die and away
    lowest = np.full(len(t), np.inf)
    for h in np.linspace(0.0, 1.5, 151):  # the die from the floor to well above the bodies
        lowest = np.minimum(lowest, sweep.bounds(np.full(len(t), h)).min(axis=0))
    assert np.all(lowest[far] >= 0.0)
    assert np.all(lowest[near] < 0.0)  # every one it keeps is near at some height
    assert _brute(tracks, place[:, far], np.full(len(far), 0.55), (0.05, 0.05)) > 0


def test_enclosing_sphere_floors_are_never_above_the_chains_least_bound():
    """Each body's floor over blocks of samples (one sphere holding its chain, the die within
    each block's heights) bounds its chain's bound at every sample from below, so refining a
    body only once it comes up lowest keeps the branch and bound's order; the minimum is the
    one made with every chain at once (the eager sweep: every body's bounds up front)."""
    tracks, place, t = _robot(333)  # a short last block
    die = Track(solid_body(DIE, moving=True), "press-1", "upper_die")
    sweep = DieSweep(tracks, place, die, np.eye(4), 0.05)
    for phase in np.linspace(0.0, 1.0, 13, endpoint=False):
        heights = 0.62 + 0.3 * (1 + np.cos(2 * np.pi * (t + phase)))
        floors = sweep._coarse_floors(heights)
        chains = sweep.bounds(heights)
        assert np.all(floors <= chains.min(axis=1))
        assert np.all(floors > chains.min(axis=1) - 0.5)  # a floor, not -inf
        eager = _brute(tracks, place, heights, (0.05, 0.05))
        assert abs(sweep.minimum(heights).value - eager) < 1e-12
