"""The sweep's span bounds and per-run slack against the exhaustive answer: a still column
beside an upper die riding a crank stroke (a plateau of equal distances over most of the
period), a block passing under the die and a lower die, every pair's distance measured by
coal at every sample."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from trimesh.creation import box

from kinetime.cell.collision import sweep
from kinetime.cell.distance import Distance
from kinetime.cell.geometry import make_body
from kinetime.cell.pair_search import make_pair
from kinetime.cell.scene import Scene, Track
from kinetime.cell.screen import Screen
from kinetime.cell.span_bound import SHORTEST_SPAN, SpanTree, sweeps_a_box

PERIOD, N = 4.0, 1600


def _scene() -> Scene:
    column = make_body("column", "column", "mesh", None, np.eye(4), box((0.2, 0.2, 1.2)))
    block = make_body("block", "block", "mesh", None, np.eye(4), box((0.2, 0.1, 0.1)))
    upper = make_body("press-1.upper_die", None, "box", (0.4, 0.4, 0.3), np.eye(4))
    lower = make_body("press-1.lower_die", None, "box", (0.4, 0.4, 0.3), np.eye(4))
    tracks = [
        Track(column, "robot"),
        Track(block, "robot"),
        Track(upper, "press-1", "upper_die"),
        Track(lower, "press-1", "lower_die"),
    ]

    def placements(times, only=None):
        out = np.tile(np.eye(4), (len(tracks), len(times), 1, 1))
        out[0, :, :3, 3] = (0.5, 0.0, 0.85)  # its top at 1.45 m, 0.2 m beside the die
        out[1, :, 0, 3] = 0.6 * np.sin(2 * np.pi * times / PERIOD)  # under the die, to and fro
        out[1, :, 2, 3] = 0.55 + 0.05 * np.cos(4 * np.pi * times / PERIOD)
        out[2, :, 2, 3] = 1.0 + 0.45 * (1 + np.cos(2 * np.pi * times / PERIOD + 0.3))
        out[3, :, :3, 3] = (0.0, -0.45, 0.15)
        return out

    return Scene(tracks, placements)


def _exhaustive(scene: Scene, times: np.ndarray, hull=False) -> dict[tuple[str, str], np.ndarray]:
    """Every robot-other pair's coal distance at every sample: on the exact geometry
    (the meshes' triangles), or as the sweep measures a convex mesh (its ``coal.Convex``)."""
    place, tracks, exact = scene.placements(times), scene.tracks, Distance()
    out = {}
    for a in scene.robot:
        for b in scene.others:
            ta, tb = tracks[a], tracks[b]
            d = [
                exact(a, ta.body, place[a, k], b, tb.body, place[b, k], hull=hull)
                for k in range(len(times))
            ]
            out[ta.label, tb.label] = np.array(d)
    return out


def test_every_pair_is_the_exhaustive_minimum_and_the_plateau_costs_few_queries():
    scene = _scene()
    times = np.arange(N) * (PERIOD / N)
    brute = _exhaustive(scene, times)
    res = sweep(scene, times, 0.05, period=PERIOD)
    assert len(res.pairs) == len(brute) == 4
    for p in res.pairs:
        sampled = brute[p.a, p.b].min()
        # refined between the samples: never above the sampled minimum, never below it by more
        # than the bodies move in one step (the block: 0.6 m * 2 pi / 1600 samples < 3 mm)
        assert p.exact, (p.a, p.b)  # every pair comes within margin + NEAR: refined
        assert sampled - 3e-3 <= p.clearance <= sampled + 1e-12, (p.a, p.b)
    plateau = next(p for p in res.pairs if (p.a, p.b) == ("column", "press-1.upper_die"))
    assert plateau.clearance == pytest.approx(0.2, abs=1e-9)  # 0.5 - 0.1 - 0.2
    assert (brute["column", "press-1.upper_die"] < 0.2 + 1e-9).sum() > N // 4  # a plateau
    # the plateau alone: a few span bounds and samples, not one query a sample
    alone = Scene(
        [scene.tracks[0], scene.tracks[2]], lambda t, only=None: scene.placements(t)[[0, 2]]
    )
    assert sweep(alone, times, 0.05, period=PERIOD).exact_queries < 40


def test_a_span_bound_never_exceeds_a_distance_in_its_span():
    scene = _scene()
    times = np.arange(N) * (PERIOD / N)
    place = scene.placements(times)
    brute = _exhaustive(scene, times, hull=True)  # the figures the sweep's search measures
    screen, exact = Screen(scene, place), Distance(place, {})
    for i in range(len(scene.tracks)):
        exact.runs[i] = np.concatenate([[0], np.cumsum(~screen.still[i])])
    for a, label in ((0, "column"), (1, "block")):
        pair = make_pair((scene, place, exact, screen), (a, 2, 0.05))
        assert sweeps_a_box(pair)
        pair._runs()
        firsts = pair.starts[:-1]
        tree = SpanTree(pair, firsts, np.inf, np.inf)
        low = np.full(len(firsts), -np.inf)
        spans = []
        for i in range(0, len(firsts), SHORTEST_SPAN):  # every span on the way to each run
            while tree.split(i, low):
                pass
        for (lo, hi), bound in tree.bounds.items():
            span = brute[label, "press-1.upper_die"][firsts[lo] : pair.starts[hi]]
            assert bound <= span.min() + 1e-12
            spans.append(bound)
        finite = [s for s in spans if np.isfinite(s)]
        if label == "column":  # held still: the root span's bound is the plateau's
            assert tree.bounds[0, len(firsts)] == pytest.approx(0.2, abs=1e-9)
        else:  # the block moves: no span is bounded as a whole
            assert not finite


def test_only_a_box_riding_the_vertical_is_swept():
    scene = _scene()
    times = np.arange(64) * (PERIOD / 64)
    place = scene.placements(times)
    screen, exact = Screen(scene, place), Distance(place, {})
    context = (scene, place, exact, screen)
    assert sweeps_a_box(make_pair(context, (0, 2, 0.05)))
    assert not sweeps_a_box(make_pair(context, (0, 3, 0.05)))  # the lower die stands still
    for kind, dims in (("box", (0.2, 0.2, 0.2)), ("sphere", (0.1,)), ("cylinder", (0.1, 0.2))):
        # GJK on a curved primitive stops within its tolerance; a box is bounded per sample:
        # no span bound from those
        arm = Track(make_body("arm", "arm", kind, dims, np.eye(4)), "robot")
        other = Scene([arm, *scene.tracks[1:]], scene.placements)
        context = (other, place, exact, Screen(other, place))
        assert not sweeps_a_box(make_pair(context, (0, 2, 0.05)))
    tilted = place.copy()
    tilted[2, :, :3, :3] = Rotation.from_quat([0.1, 0.0, 0.0, 1.0]).as_matrix()
    assert not sweeps_a_box(make_pair((scene, tilted, exact, Screen(scene, tilted)), (0, 2, 0.05)))
