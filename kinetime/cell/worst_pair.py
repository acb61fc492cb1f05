"""The worst pair of a search's sweep (the smallest clearance minus margin, unrefined) without
every pair's minimum.

A time-shift search needs only the sweep's worst pair. Every robot-other pair's bounding-sphere
bound (:class:`~kinetime.cell.screen.Screen`, one array operation per other body) less its
margin is a lower bound of what the sweep would report for it; the pair with the least bound is
swept first, and its figure bounds the worst from above. Only the bodies of the pairs whose
bound is at or below that figure are swept then: the rest can never be the worst, so the figure
is the one :func:`~kinetime.cell.collision.sweep` of the whole scene gives, at a fraction of its
pairs.
"""

from __future__ import annotations

import numpy as np

from .collision import MotionCache, PairResult, sweep
from .model import PairRule
from .rules import pair_rule
from .scene import Scene
from .screen import Screen


def pair_floors(
    scene: Scene, place: np.ndarray, margin: float, rules: tuple[PairRule, ...], known: dict
) -> np.ndarray:
    """Every robot-other pair's lower bound of its clearance minus margin over the samples [m],
    (len(scene.robot), len(scene.others)): the least signed distance of its bounding spheres
    less its margin (a penetration is never deeper than the spheres' overlap, which moving the
    bodies apart by it undoes); +inf for a pair a rule excludes.

    Args:
        known: robot track -> (motion, still) already made (see :class:`Screen`).
    """
    screen = Screen(scene, place, known)
    robot, others = scene.robot, scene.others
    centers, radii = screen.centers, screen.radii
    floors = np.empty((len(robot), len(others)))
    for j, b in enumerate(others):  # as Screen.against's spheres, not clipped at 0
        diff = centers[b][None] - centers[robot]
        gaps = np.sqrt(np.einsum("bin,bin->bn", diff, diff)).min(axis=1)
        floors[:, j] = gaps - radii[robot] - radii[b]
    for j, b in enumerate(others):
        for i, a in enumerate(robot):
            floors[i, j] -= pair_need(scene.tracks[a].label, scene.tracks[b].label, margin, rules)
    return floors


def pair_need(a: str, b: str, margin: float, rules: tuple[PairRule, ...]) -> float:
    """The clearance the pair of bodies labelled ``a`` and ``b`` needs [m]: its rule's margin,
    else ``margin``; +inf when a rule excludes it."""
    rule = pair_rule(a, b, rules)
    if rule is not None and rule.exclude:
        return np.inf
    return margin if rule is None or rule.margin is None else rule.margin


def worst_pair(
    scene: Scene,
    times: np.ndarray,
    place: np.ndarray,
    margin: float,
    rules: tuple[PairRule, ...],
    known: dict,
    enough: float = -np.inf,
) -> PairResult | None:
    """The worst pair of ``sweep(scene, times, margin, rules, place=place, refine=False)``
    (None when every pair is excluded): first the pair with the least bound, then the pairs
    whose bound is at or below the worst found.

    Args:
        scene: the robot's tracks first, then the other bodies.
        place: ``scene.placements(times)``, (n_bodies, n, 4, 4).
        known: robot track -> (motion, still), kept between calls whose robot tracks are
            placed the same way (filled here).
        enough: stop once the worst is shown below this [m] (:func:`sweep`'s): the figure is
            then an upper bound of the worst, below ``enough``.
    """
    floors = pair_floors(scene, place, margin, rules, known)
    if not (floors < np.inf).any():
        return None
    first = np.zeros(floors.shape, dtype=bool)
    first.flat[int(np.argmin(floors))] = True
    found = _sub_sweep(scene, times, place, margin, rules, known, first, enough)
    if found.clearance - found.margin < enough:
        return found
    rest = (floors <= found.clearance - found.margin) & ~first
    if rest.any():
        more = _sub_sweep(scene, times, place, margin, rules, known, rest, enough)
        found = min(found, more, key=lambda p: p.clearance - p.margin)
    return found


def _sub_sweep(scene, times, place, margin, rules, known, pairs: np.ndarray, enough) -> PairResult:
    """The worst pair of the sweep of every robot body of a pair in ``pairs`` (a mask,
    (len(scene.robot), len(scene.others))) against every other body of one."""
    rows, cols = np.nonzero(pairs)
    robot = [scene.robot[i] for i in sorted(set(rows.tolist()))]
    others = [scene.others[j] for j in sorted(set(cols.tolist()))]
    chosen = robot + others

    def placements(t, only=None):
        return scene.placements(t)[chosen]

    sub = Scene([scene.tracks[k] for k in chosen], placements)
    motions = MotionCache(range(len(robot)))
    motions.found = {n: known[a] for n, a in enumerate(robot) if a in known}
    found = sweep(
        sub, times, margin, rules, None, place[chosen], refine=False, motions=motions,
        enough=enough,
    )  # fmt: skip
    known.update({robot[n]: m for n, m in motions.found.items()})
    return found.worst
