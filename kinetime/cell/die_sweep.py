"""The smallest clearance minus margin of a robot's bodies against one upper die at one press
phase, for the phase search (:mod:`~kinetime.cell.phase_choice`).

The robot's motion does not depend on the phase: only the die moves, up and down its stroke.
So each body's cover spheres (:func:`~kinetime.cell.screen.cover_spheres`) are placed once, in
the die's box frame, at every sample that can come near the die; a phase then costs, per sphere
and sample, the distance to the box at that sample's die height (a lower bound of the body's
distance to the die: the spheres cover the body, the box holds the die). A best-first branch
and bound over all (body, sample) candidates at once finds the minimum: the candidate with the
lowest bound is measured next (coal: a mesh's hull first, itself a lower bound, then the
exact mesh), and the first exact distance that comes out lowest is the minimum over the samples.
Only the pairs that bind are queried, not every pair's own minimum as the sweep of standard II
finds them.

A body that stands (nearly) still over a run of samples beside the die (a shoulder, a torso, a
head) is searched as one pose: the distance of a convex body (or a mesh's hull) to a convex die
translated along its stroke is a convex function of the die's height, so its least value over
the run's heights is found by a ternary search over them, sorted (O(log n) queries, not one a
sample); it bounds every sample of the run, less how far the body moved from that pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .distance import Distance
from .rules import pair_rule, rule_margin
from .scene import Track
from .screen import (
    body_motion,
    components,
    cover_spheres,
    motion_points,
    placed_components,
    still_runs,
)

#: The levels of a candidate's figure: the spheres' bound, a mesh hull's distance, exact.
SPHERES, HULL, EXACT = 0, 1, 2
#: Added to the radius of the sphere that holds a body's chain [m]: its bound then stays below
#: the chain's through rounding, so the chains refined as bodies come up lowest give the branch
#: and bound the order (and the result) of every chain made at once.
ENCLOSE = 1e-9
#: Samples per block of the enclosing spheres' floors.
BLOCK = 32


@dataclass(frozen=True)
class DieMinimum:
    """The binding (body, sample) of one phase.

    Attributes:
        value: the smallest clearance minus margin [m] (inf: no body checked).
        body: the robot body's label ("" when none).
        sample: its index into the sweep's times (-1 when none).
        queries: coal distance queries made.
    """

    value: float
    body: str
    sample: int
    queries: int


class DieSweep:
    """A robot's bodies against one upper die over the samples, at any phase.

    Args:
        tracks: the robot's bodies.
        place: their placements at ``times``, (n_bodies, n, 4, 4).
        die: the upper die's track (its body's local frame and box).
        die_pose: the die's placement at underside height 0 (4, 4).
        margin: the margin of pairs no rule names [m].
        rules: the robot's pair rules (the die's label "station.upper_die").
        among: the indices of the bodies to check (default all).
    """

    def __init__(
        self, tracks, place, die: Track, die_pose, margin: float, rules=(), among=None
    ) -> None:
        self.tracks, self.place, self.die, self.die_pose = tracks, place, die, die_pose
        frame_local, self.half = die.body.box
        frame = die_pose @ frame_local
        self.rot, self.origin = frame[:3, :3], frame[:3, 3]
        self.lift = self.rot[2]  # the box-frame components of a unit rise of the die
        self.bodies, self.needs, self.two_level = [], [], []
        self.coarse = []  # per checked body, one sphere holding its chain (:meth:`minimum`)
        for i in range(len(tracks)) if among is None else among:
            track = tracks[i]
            rule = pair_rule(track.label, die.label, rules)
            if rule is not None and rule.exclude:
                continue
            self.bodies.append(i)
            self.needs.append(rule_margin(rule, margin))
            # one sphere about the body's centre holding all of its chain's
            points, radii = cover_spheres(track.body)
            centre = track.body.center
            enclosing = np.linalg.norm(points - centre, axis=1) + radii
            self.coarse.append(
                (self._in_box(place[i], centre[None, :]), np.array([enclosing.max() + ENCLOSE]))
            )
            self.two_level.append(not (track.body.convex and die.body.convex))
        self.needs = np.asarray(self.needs, dtype=float)
        #: per checked body, whether it and the die are convex (:meth:`rising`'s tangent then
        #: bounds the distance)
        self.convex = [not two for two in self.two_level]
        # per checked body, made when first wanted (a phase's minimum wants a few bodies'):
        # its chain in the box frame, its path (cumulative motion [m]) and its still runs
        self._chains: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._paths: dict[int, np.ndarray] = {}
        self._runs: dict[int, tuple] = {}
        # each body's FCL transform at a sample made once, for every phase that measures it
        self.exact = Distance(place, {i: np.arange(place.shape[1]) for i in self.bodies})
        #: the last distance measured at each (body, sample) [m] and the underside then [m]: a
        #: distance changes by no more than the die moves, so it bounds any later phase's
        self.known: tuple[np.ndarray, np.ndarray] | None = None
        self._fixed: dict[int, np.ndarray] = {}
        self._blocks: tuple | None = None  # the enclosing spheres' boxes (:meth:`minimum`)

    def chain(self, row: int) -> tuple[np.ndarray, np.ndarray]:
        """Checked body ``row``'s cover spheres in the box frame, (k, 3, n), and radii (k,)."""
        if row not in self._chains:
            points, radii = cover_spheres(self.tracks[self.bodies[row]].body)
            self._chains[row] = (self._in_box(self.place[self.bodies[row]], points), radii)
        return self._chains[row]

    def path(self, row: int) -> np.ndarray:
        """Checked body ``row``'s path: how far its points can have moved by each sample [m]
        (the cumulative :func:`~.screen.body_motion`), (n,)."""
        if row not in self._paths:
            i = self.bodies[row]
            motion = body_motion(components(self.place[i]), motion_points(self.tracks[i].body))
            self._paths[row] = np.concatenate([[0.0], np.cumsum(motion)])
        return self._paths[row]

    def runs(self, row: int) -> tuple:
        """Checked body ``row``'s still runs [start, stop) and each sample's run (-1: none)."""
        if row not in self._runs:
            self._runs[row] = still_runs(self.path(row))
        return self._runs[row]

    def _in_box(self, place: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Points (k, 3) of a body placed at (n, 4, 4), in the die's box frame: (k, 3, n)."""
        rel = placed_components(place, points) - self.origin[None, :, None]
        return np.einsum("kmn,mj->kjn", rel, self.rot)

    def bounds(self, heights: np.ndarray, samples: np.ndarray | None = None) -> np.ndarray:
        """Lower bounds of every checked body's clearance minus margin at every sample (or at
        ``samples`` only, indices) with the underside at ``heights`` [m] (one per sample
        bounded) -> (n_checked, len(heights)). The box axes across the stroke (``lift`` 0: a
        vertical die's two horizontal axes) add the same excess at any phase: those terms are
        summed once (:meth:`_fixed_excess`), the others per phase."""
        return self._sphere_bounds(heights, None, samples)

    def least_bounds(self, low: np.ndarray, high: np.ndarray, samples: np.ndarray) -> np.ndarray:
        """Lower bounds of every checked body's clearance minus margin at ``samples`` over
        every underside height in ``[low, high]`` (one band per sample) -> (n_checked,
        len(samples)): each sphere's excess along a moving box axis is least at the height
        nearest its centre's, clamped to the band (per axis: a sum of the axes' least values
        bounds the least sum)."""
        return self._sphere_bounds(low, high, samples)

    def _sphere_bounds(self, low, high, samples) -> np.ndarray:
        """:meth:`bounds` at the heights ``low`` (``high`` None), or :meth:`least_bounds` over
        the bands ``[low, high]``."""
        out = np.empty((len(self.bodies), len(low)))
        for row in range(len(self.bodies)):
            out[row] = self._row_bound(row, low, high, samples) - self.needs[row]
        return out

    def _coarse_floors(self, heights: np.ndarray) -> np.ndarray:
        """Per checked body, a bound of its chain's least bound over every sample with the
        underside at ``heights`` (one per sample), less its margin, (n_checked,): its enclosing
        sphere's centre over each block of :data:`BLOCK` samples lies in a box of the die's
        frame and the die within its heights there, so per axis the least excess is the two
        intervals' gap (a sum of the axes' least values bounds the least sum)."""
        if self._blocks is None:
            local = np.concatenate([c for c, _ in self.coarse])  # (n_checked, 3, n)
            starts = np.arange(0, local.shape[2], BLOCK)
            self._blocks = (
                starts,
                np.minimum.reduceat(local, starts, axis=2),
                np.maximum.reduceat(local, starts, axis=2),
                np.concatenate([r for _, r in self.coarse]) + self.needs,
            )
        starts, lo, hi, reach = self._blocks
        h_lo, h_hi = np.minimum.reduceat(heights, starts), np.maximum.reduceat(heights, starts)
        total = np.zeros((lo.shape[0], len(starts)))
        for j in range(3):
            rise = self.lift[j] * np.stack([h_lo, h_hi])  # (2, n_blocks)
            gap = np.maximum(lo[:, j] - rise.max(axis=0), rise.min(axis=0) - hi[:, j])
            excess = np.maximum(gap - self.half[j], 0.0)
            total += excess * excess
        return np.sqrt(total).min(axis=1) - reach

    def _row_bound(self, row: int, low, high=None, samples=None) -> np.ndarray:
        """Body ``row``'s spheres' least distance to the box (:meth:`_sphere_bounds`'s row
        before the margin)."""
        local, radii = self.chain(row)
        fixed = self._fixed_excess(row)
        total = fixed.copy() if samples is None else fixed[:, samples]
        for j in range(3):
            if self.lift[j] == 0.0:
                continue
            along = local[:, j] if samples is None else local[:, j, samples]
            level = low if high is None else np.clip(along / self.lift[j], low, high)
            excess = np.maximum(np.abs(along - self.lift[j] * level) - self.half[j], 0.0)
            total += excess * excess
        return (np.sqrt(total) - radii[:, None]).min(axis=0)

    def touch_bands(self, top: float, bottom: float):
        """Where the cover spheres let the die come too near a body, in closed form, for a
        stroke along one box axis: a sphere is within its margin of the box at the underside
        heights of one open interval (its centre within the box's half-width plus what the
        other axes leave of the radius and margin). Returns ``(samples, high, low)``: the
        samples at which some sphere's interval meets ``[bottom, top)`` and none holds
        ``top``, the highest height of those intervals (the die clears every sphere above it)
        and the lowest (at or below the band's bottom); None for a stroke across box axes."""
        axes = np.nonzero(self.lift)[0]
        if len(axes) != 1:
            return None
        j = int(axes[0])
        n = self.place.shape[1]
        high, low = np.full(n, -np.inf), np.full(n, np.inf)
        at_top = np.zeros(n, dtype=bool)
        for row in range(len(self.bodies)):
            local, radii = self.chain(row)
            reach = (radii[:, None] + self.needs[row]) ** 2 - self._fixed_excess(row)
            width = self.half[j] + np.sqrt(np.maximum(reach, 0.0))
            ends = (local[:, j] - width) / self.lift[j], (local[:, j] + width) / self.lift[j]
            lo, hi = np.minimum(*ends), np.maximum(*ends)
            touch = reach > 0.0
            at_top |= np.any(touch & (lo < top) & (hi > top), axis=0)
            meets = touch & (hi > bottom) & (lo < top)
            high = np.maximum(high, np.where(meets, hi, -np.inf).max(axis=0))
            low = np.minimum(low, np.where(meets, lo, np.inf).min(axis=0))
        samples = np.nonzero(np.isfinite(high) & ~at_top)[0]
        return samples, high[samples], np.maximum(low[samples], bottom)

    def beside(self) -> np.ndarray:
        """The samples at which some body's cover spheres come within its margin of the die's
        box across the stroke (the box axes the stroke does not move), increasing: at the
        others :meth:`bounds` clears every body at any height."""
        near = np.zeros(self.place.shape[1], dtype=bool)
        for row in range(len(self.bodies)):
            radii = self.chain(row)[1]
            across = np.sqrt(self._fixed_excess(row)) - radii[:, None]
            near |= across.min(axis=0) - self.needs[row] < 0.0
        return np.nonzero(near)[0]

    def _fixed_excess(self, row: int) -> np.ndarray:
        """The squared excess of body ``row``'s spheres beyond the box along the axes the
        stroke does not move, (k, n) (made when first asked)."""
        if row not in self._fixed:
            local = self.chain(row)[0]
            total = np.zeros(local.shape[::2])
            for j in range(3):
                if self.lift[j] == 0.0:
                    excess = np.maximum(np.abs(local[:, j]) - self.half[j], 0.0)
                    total += excess * excess
            self._fixed[row] = total
        return self._fixed[row]

    def minimum(
        self, heights: np.ndarray, tolerance: float = 0.0, below: float | None = None
    ) -> DieMinimum:
        """The smallest clearance minus margin over the samples with the underside at
        ``heights`` [m] (n,), to ``tolerance`` [m]: best-first branch and bound from
        :meth:`bounds`. Every distance measured at a sample also bounds the body's other
        samples: a distance changes by no more than the body and the die move in between
        (their paths' lengths, ``reach``).

        With ``below``, only whether the minimum is below it is wanted: the search stops at
        the first exact figure below it (then an upper bound of the minimum), or once every
        bound is at or above it (the figure then the least bound, a lower bound)."""
        if not self.bodies:
            return DieMinimum(np.inf, "", -1, 0)
        start = self.exact.count
        shape = (len(self.bodies), len(heights))
        if self.known is None:
            self.known = (np.full(shape, -np.inf), np.zeros(shape))
        # each body's floor from its enclosing sphere first; its chain's bounds at every
        # sample once the body comes up lowest (rows of ``low`` are made then)
        least = self._coarse_floors(heights)  # each body's least bound
        chained = np.zeros(len(self.bodies), dtype=bool)
        low = np.empty(shape)
        level = np.zeros(shape, dtype=np.int8)
        best, where, searched = np.inf, (-1, -1), set()
        while below is None or best >= below:
            row = int(np.argmin(least))
            if not chained[row]:  # the enclosing sphere is never above the chain: refine
                self._chain_row(row, heights, low)
                chained[row], least[row] = True, low[row].min()
                continue
            k = int(np.argmin(low[row]))
            cap = best - tolerance if below is None else below
            if not low[row, k] < cap:
                if below is not None and low[row, k] < best:  # all at or above: a bound
                    label = self.tracks[self.bodies[row]].label
                    return DieMinimum(float(low[row, k]), label, k, self.exact.count - start)
                break
            runs, of = self.runs(row)
            run = of[k]
            if level[row, k] == SPHERES and run >= 0 and (row, run) not in searched:
                searched.add((row, run))
                k = self._search_run(row, runs[run], k, heights, low, level)
            d = self._measure(row, k, heights, low[row], level[row, k] == SPHERES)
            if level[row, k] == SPHERES and self.two_level[row]:
                level[row, k], low[row, k] = HULL, d
            else:
                level[row, k], low[row, k] = EXACT, np.inf
            least[row] = low[row].min()
            if level[row, k] == HULL:
                continue
            if d < best:
                best, where = d, (row, k)
        if where[0] < 0:
            return DieMinimum(np.inf, "", -1, self.exact.count - start)
        label = self.tracks[self.bodies[where[0]]].label
        return DieMinimum(float(best), label, where[1], self.exact.count - start)

    def _chain_row(self, row: int, heights: np.ndarray, low: np.ndarray) -> None:
        """Body ``row``'s bounds at every sample into ``low[row]``: its chain's, and what
        earlier phases measured, moved by the die since."""
        d, z = self.known[0][row], self.known[1][row]
        chain = self._row_bound(row, heights) - self.needs[row]
        np.maximum(chain, d - np.abs(heights - z) - self.needs[row], out=low[row])

    def _measure(self, row: int, k: int, heights, low_row: np.ndarray, hull: bool) -> float:
        """Body ``row``'s clearance minus margin at sample k (on its hull, or exact), kept for
        later phases, and the bounds ``low_row`` of its other samples raised by it: the die
        only translates along its stroke, so it is ``|dh|`` from where it was at k."""
        measured = self.distance(row, k, heights[k], hull=hull)
        self.known[0][row, k], self.known[1][row, k] = measured, heights[k]
        d = measured - self.needs[row]
        path = self.path(row)
        reach = np.abs(path - path[k]) + np.abs(heights - heights[k])
        np.maximum(low_row, d - reach, out=low_row)
        return d

    def _search_run(self, row: int, run, k: int, heights, low, level) -> int:
        """Bound every sample of body ``row``'s still ``run`` (start, stop) from its least
        distance with the body held at sample k's pose: a ternary search over the run's die
        heights (convex: on the body's hull where it is a mesh, so only a bound of it). The
        sample of the least distance, to measure next."""
        idx = np.arange(*run)
        order = idx[np.argsort(heights[idx], kind="stable")]
        memo: dict[int, float] = {}

        def f(i: int) -> float:
            if i not in memo:
                memo[i] = self.distance(row, k, heights[order[i]], hull=True)
            return memo[i]

        lo, hi = 0, len(order) - 1
        while hi - lo > 2:
            m1, m2 = lo + (hi - lo) // 3, hi - (hi - lo) // 3
            if f(m1) <= f(m2):
                hi = m2
            else:
                lo = m1
        i_least = min(range(lo, hi + 1), key=f)
        path = self.path(row)
        least = f(i_least) - np.abs(path[idx] - path[k])
        low[row, idx] = np.maximum(low[row, idx], least - self.needs[row])
        self.known[0][row, idx], self.known[1][row, idx] = least, heights[idx]
        if self.two_level[row]:  # bounded by the hull's: what is left to measure is the mesh
            level[row, idx] = np.maximum(level[row, idx], HULL)
        return int(order[i_least])

    def distance(self, row: int, k: int, height: float, hull: bool, result=None) -> float:
        """Coal's distance of checked body ``row`` at sample k to the die with its
        underside at ``height`` [m]: on the body's hull, or its exact geometry (a convex mesh's
        is its hull: GJK on the ``coal.Convex``, not the triangles' tree); its witnesses and
        normal (from the body to the die) in ``result``, a ``coal.DistanceResult``."""
        i, body, die = self.bodies[row], self.tracks[self.bodies[row]].body, self.die.body
        die_place = self.die_pose.copy()
        die_place[2, 3] += height
        tf_die = self.exact.transform(die_place @ die.local)
        tf = self.exact.sample_transform(i, body, k)
        on_hull = hull or not self.two_level[row]
        return self.exact.between(i, body, tf, -1, die, tf_die, hull=on_hull, result=result)

    def rising(self, row: int, k: int, height: float, hull: bool = False) -> tuple[float, float]:
        """:meth:`distance` (on the body's hull, or its exact geometry) and its rate in the
        underside's height (the normal's vertical component, body to die). On a convex pair
        (a hull and the die's box are) the distance is a convex function of the height, so
        the tangent bounds it from below."""
        import coal

        result = coal.DistanceResult()
        d = self.distance(row, k, height, hull, result)
        return d, float(result.normal[2])
