"""The worst pair of a search's sweep (the smallest clearance minus margin, unrefined) without
every pair's minimum.

A time-shift search needs only the sweep's worst pair. Every robot-other pair's bounding-sphere
bound (:class:`~kinetime.cell.screen.Screen`) less its margin is a lower bound of what the sweep
would report for it; the pair with the least bound is swept first, and its figure bounds the
worst from above. Only the bodies of the pairs whose bound is at or below that figure are swept
then: the rest can never be the worst, so the figure is the one
:func:`~kinetime.cell.collision.sweep` of the whole scene gives, at a fraction of its pairs. The
bounds themselves are made in two levels (:class:`PairFloors`): every pair's over windows of
samples first, at every sample only for the pairs that one leaves below the figure that matters.
The pairs swept after the first stop once shown above its figure (the sweep's ``cap``). The other
bodies may come as sphere centres that hold them within a margin (:class:`Near`: another robot
from a grid of its cycle), their placements then made only for the pairs swept.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .collision import MotionCache, PairResult, sweep
from .model import PairRule
from .rules import pair_rule, rule_margin
from .scene import Scene
from .screen import components, placed_from

#: Samples per window of the floors' first level (one sphere per body and window).
WINDOW = 16


class PairFloors:
    """Every robot-other pair's lower bound of its clearance minus margin over the samples [m]:
    the least signed distance of its bounding spheres less its margin (a penetration is never
    deeper than the spheres' overlap, which moving the bodies apart by it undoes); +inf for a
    pair a rule excludes.

    Made in two levels: for every pair at once, each body's sphere over each window of
    :data:`WINDOW` samples (its centre at the window's middle sample, its radius grown by how
    far the centre strays from it there), a lower bound of the floor (:attr:`coarse`); the
    floor itself (:meth:`exact`) only for the pairs asked, at every sample.

    Args:
        place: every track's placements at the samples, (n, 4, 4) each (an array of them, or
            a sequence: the robot's and the other's kept apart, not copied into one).
        kept: what stays the same between calls whose robot tracks are placed the same way
            (:class:`Kept`, filled here).
        near: the other tracks' centres where their placements are not made (:class:`Near`).
    """

    def __init__(
        self,
        scene: Scene,
        place,
        margin: float,
        rules: tuple[PairRule, ...],
        kept: Kept | None = None,
        near: Near | None = None,
    ) -> None:
        kept = Kept() if kept is None else kept
        self.robot, self.others = scene.robot, scene.others
        self.centers = _centres(scene, place, kept.centres, near)
        self.radii = np.array([t.body.radius for t in scene.tracks])
        self.grow = {} if near is None else dict(zip(self.others, near.grow, strict=True))
        self.needs = kept.needs_of(scene, margin, rules)
        mid, spread = _kept_windows(self.centers, scene.robot, kept.windows)
        grown = self.radii[:, None] + spread  # (n_bodies, n_windows)
        for b, grow in self.grow.items():
            grown[b] += _window_max(grow)
        self.coarse = np.empty(self.needs.shape)
        for j, b in enumerate(self.others):
            diff = mid[b][None] - mid[self.robot]
            gaps = np.sqrt(np.einsum("bin,bin->bn", diff, diff)) - grown[self.robot] - grown[b]
            self.coarse[:, j] = gaps.min(axis=1)
        self.coarse = _less(self.coarse, self.needs)
        self.values = np.full(self.needs.shape, np.nan)  # the floors made so far

    def exact(self, pairs: np.ndarray) -> np.ndarray:
        """The floors of the pairs in the mask ``pairs`` (len(robot), len(others)), +inf
        elsewhere (each made once)."""
        todo = pairs & np.isnan(self.values)
        for j in np.nonzero(todo.any(axis=0))[0]:
            rows = np.nonzero(todo[:, j])[0]
            a = [self.robot[i] for i in rows]
            b = self.others[j]
            diff = self.centers[b][None] - self.centers[a]
            gaps = np.sqrt(np.einsum("bin,bin->bn", diff, diff))
            gaps = (gaps if b not in self.grow else gaps - self.grow[b]).min(axis=1)
            gaps = gaps - self.radii[a] - self.radii[b]
            self.values[rows, j] = _less(gaps, self.needs[rows, j])
        return np.where(pairs, self.values, np.inf)


@dataclass
class Kept:
    """What :class:`PairFloors` keeps between the calls of a search whose robot tracks are
    placed the same way and whose other tracks carry the same labels.

    Attributes:
        centres: robot track -> its bounding sphere's centre at every sample, (3, n).
        windows: robot track -> its centre at every window's middle sample, (3, m), and how
            far it strays there, (m,).
        needs: every robot-other pair's margin (+inf where a rule excludes it), or None.
        motions: robot track -> (motion, still) (:class:`~.collision.MotionCache`'s).
    """

    centres: dict = field(default_factory=dict)
    windows: dict = field(default_factory=dict)
    needs: np.ndarray | None = None
    motions: dict = field(default_factory=dict)

    def needs_of(self, scene: Scene, margin: float, rules: tuple[PairRule, ...]) -> np.ndarray:
        """Every robot-other pair's :func:`pair_need`, (len(robot), len(others)), made once."""
        if self.needs is None:
            labels = [t.label for t in scene.tracks]
            self.needs = np.array(
                [[pair_need(labels[a], labels[b], margin, rules) for b in scene.others]
                 for a in scene.robot]
            )  # fmt: skip
        return self.needs


def _centres(scene: Scene, place, known: dict, near: Near | None) -> np.ndarray:
    """Every body's bounding sphere's centre at every sample, (n_bodies, 3, n) (as
    :class:`Screen`'s), the robot's from ``known`` where there (and kept there), the others'
    from ``near`` where given."""
    out = np.empty((len(scene.tracks), 3, len(place[0])))
    if near is not None:
        out[scene.others] = near.centres
    for i, track in enumerate(scene.tracks):
        if i in known:
            out[i] = known[i]
            continue
        if near is not None and i in scene.others:
            continue
        out[i] = placed_from(components(place[i]), track.body.center[None, :])[0]
        if i in scene.robot:
            known[i] = out[i]
    return out


def _kept_windows(centers: np.ndarray, robot, known: dict) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_windows` of every body, the robot's from ``known`` where there (and kept)."""
    fresh = [i for i in range(len(centers)) if i not in known]
    mid, stray = _windows(centers[fresh])
    out_mid = np.empty((len(centers), 3, mid.shape[2]))
    out_stray = np.empty((len(centers), mid.shape[2]))
    out_mid[fresh], out_stray[fresh] = mid, stray
    for i in range(len(centers)):
        if i in known:
            out_mid[i], out_stray[i] = known[i]
        elif i in robot:
            known[i] = out_mid[i], out_stray[i]
    return out_mid, out_stray


def _less(floors: np.ndarray, needs: np.ndarray) -> np.ndarray:
    """Floors less the pairs' margins; +inf where a rule excludes the pair (its need +inf)."""
    return np.where(np.isinf(needs), np.inf, floors - np.where(np.isinf(needs), 0.0, needs))


def _windows(centers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each body's centre at the middle sample of every window of :data:`WINDOW` samples,
    (n_bodies, 3, n_windows), and how far the centre strays from it in the window [m],
    (n_bodies, n_windows) (the last window padded with its last sample)."""
    n = centers.shape[2]
    m = -(-n // WINDOW)
    index = np.minimum(np.arange(m * WINDOW), n - 1)
    grouped = centers[:, :, index].reshape(len(centers), 3, m, WINDOW)
    mid = grouped[:, :, :, WINDOW // 2]
    stray = np.sqrt(((grouped - mid[..., None]) ** 2).sum(axis=1)).max(axis=2)
    return mid, stray * (1.0 + 1e-12) + 1e-12


def _window_max(values: np.ndarray) -> np.ndarray:
    """The largest of ``values`` (n,) over every window of :data:`WINDOW` samples, (m,)."""
    n = len(values)
    m = -(-n // WINDOW)
    return values[np.minimum(np.arange(m * WINDOW), n - 1)].reshape(m, WINDOW).max(axis=1)


@dataclass
class Near:
    """Where the other tracks are, for a search that places them only when their pairs are
    swept (another robot, whose FK at the samples costs as much as a sweep).

    Attributes:
        centres: each other track's bounding-sphere centre, (n_others, 3, n), within
            ``grow`` of where it is at each sample [m], (n_others, n).
        make: ``make(positions)``: the placements of the other tracks at those positions of
            the scene's others at the samples, (n, 4, 4) each.
    """

    centres: np.ndarray
    grow: np.ndarray
    make: Callable[[list[int]], list[np.ndarray]]


def pair_need(a: str, b: str, margin: float, rules: tuple[PairRule, ...]) -> float:
    """The clearance the pair of bodies labelled ``a`` and ``b`` needs [m]: its rule's margin,
    else ``margin``; +inf when a rule excludes it."""
    rule = pair_rule(a, b, rules)
    if rule is not None and rule.exclude:
        return np.inf
    return rule_margin(rule, margin)


def worst_pair(
    scene: Scene,
    times: np.ndarray,
    place,
    margin: float,
    rules: tuple[PairRule, ...],
    kept: Kept | None = None,
    enough: float = -np.inf,
    hint: tuple[tuple[str, str], float] | None = None,
    near: Near | None = None,
    cap: float = np.inf,
) -> PairResult | None:
    """The worst pair of ``sweep(scene, times, margin, rules, place=place, refine=False)``
    (None when every pair is excluded): first the pair with the least bound (or the pair of
    ``hint``), then the pairs whose bound is at or below the worst found.

    Args:
        scene: the robot's tracks first, then the other bodies.
        place: ``scene.placements(times)``: every track's, (n, 4, 4) each (an array of them,
            or a sequence).
        kept: what stays the same between calls whose robot tracks are placed the same way
            (:class:`Kept`, filled here).
        enough: stop once the worst is shown below this [m] (:func:`sweep`'s): the figure is
            then an upper bound of the worst, below ``enough``.
        hint: a pair's labels and a clearance minus margin it has at one of ``times`` [m]
            (the worst of a sweep of every few samples): that pair is swept first, and no pair
            whose bound is above that figure is swept.
        near: where the other tracks are, their placements made when swept (their entries
            of ``place`` None until then; :class:`Near`).
        cap: only whether the worst is below this matters [m] (a sign): after the first pair,
            no pair whose bound is above it is swept, and every pair's search (the first's
            too) stops once shown above it (a figure at or above ``cap`` is then one of the
            sweep's distances, an upper bound of the worst, not the worst).
    """
    kept = Kept() if kept is None else kept
    floors = PairFloors(scene, place, margin, rules, kept, near)
    if not (floors.needs < np.inf).any():
        return None
    first = _first(floors, scene, hint)
    place = _placed(scene, list(place), first, near)
    found = _sub_sweep(scene, times, place, margin, rules, kept.motions, first, enough, cap)
    if found.clearance - found.margin < enough:
        return found
    top = min(found.clearance - found.margin, np.inf if hint is None else hint[1], cap)
    rest = (floors.exact(floors.coarse <= top) <= top) & ~first
    if rest.any():
        place = _placed(scene, place, rest, near)
        more = _sub_sweep(scene, times, place, margin, rules, kept.motions, rest, enough, top)
        found = min(found, more, key=lambda p: p.clearance - p.margin)
    return found


def _placed(scene: Scene, place: list, pairs: np.ndarray, near: Near | None) -> list:
    """``place`` with the other tracks of the pairs in the mask ``pairs`` placed (by
    ``near.make``) where they are not yet."""
    todo = [j for j in np.nonzero(pairs.any(axis=0))[0] if place[scene.others[j]] is None]
    if todo:
        for j, placed in zip(todo, near.make([int(j) for j in todo]), strict=True):
            place[scene.others[j]] = placed
    return place


def _first(floors: PairFloors, scene: Scene, hint) -> np.ndarray:
    """The mask of the pair to sweep first: ``hint``'s where the scene has it and no rule
    excludes it, else the pair with the least floor (only a pair whose first level is at or
    below some pair's floor can hold it)."""
    first = np.zeros(floors.needs.shape, dtype=bool)
    labels = [t.label for t in scene.tracks]
    if hint is not None and hint[0][0] in labels and hint[0][1] in labels:
        a, b = labels.index(hint[0][0]), labels.index(hint[0][1])
        if a in floors.robot and b in floors.others:
            i, j = floors.robot.index(a), floors.others.index(b)
            if floors.needs[i, j] < np.inf:
                first[i, j] = True
                return first
    probe = first.copy()
    probe.flat[int(np.argmin(floors.coarse))] = True
    least = float(floors.exact(probe).min())
    first.flat[int(np.argmin(floors.exact(floors.coarse <= least)))] = True
    return first


def _sub_sweep(
    scene, times, place, margin, rules, known, pairs: np.ndarray, enough, cap=np.inf
) -> PairResult:
    """The worst pair of the sweep of the pairs in ``pairs`` (a mask, (len(scene.robot),
    len(scene.others))), each pair's search stopped once shown above ``cap`` [m]: the worst is
    exact where it is at most that."""
    rows, cols = np.nonzero(pairs)
    robot = [scene.robot[i] for i in sorted(set(rows.tolist()))]
    others = [scene.others[j] for j in sorted(set(cols.tolist()))]
    chosen = robot + others

    def placements(t, only=None):
        return scene.placements(t)[chosen]

    sub = Scene([scene.tracks[k] for k in chosen], placements)
    motions = MotionCache(range(len(robot)))
    motions.found = {n: known[a] for n, a in enumerate(robot) if a in known}
    placed = np.stack([place[k] for k in chosen])
    at = {k: n for n, k in enumerate(chosen)}
    only = {(at[scene.robot[i]], at[scene.others[j]]) for i, j in zip(rows, cols, strict=True)}
    found = sweep(
        sub, times, margin, rules, None, placed, refine=False, motions=motions, enough=enough,
        cap=cap, only=only,
    )  # fmt: skip
    known.update({robot[n]: m for n, m in motions.found.items()})
    return found.worst
