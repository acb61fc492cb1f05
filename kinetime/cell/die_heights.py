"""How high a moving upper die must stay at each sample of a robot's motion: the lowest underside
from which every higher one clears every robot body by its margin (the die comes down from
above: a die box lower than a body at the bottom of its stroke has passed through it on the way,
which the continuous check sees).

The height is found in two grades. The cover spheres of the die sweep
(:meth:`~kinetime.cell.die_sweep.DieSweep.bounds`, lower bounds of the distance) give a safe one
for every sample at once: in closed form for a die whose stroke moves one axis of its box
(each sphere is too near on one interval of heights, :meth:`~.die_sweep.DieSweep.touch_bands`),
else on the stroke scanned from the top in :data:`LEVELS` steps, then bisected. It errs high (on
press7 by 0.14 m on average). Where a bound binds, :meth:`DieHeights.refine` replaces it by
coal's exact height, each body traced down from the spheres' height. Users: the convex
allocation's bounds on line times (:mod:`kinetime.run.press_windows`) and a press's feasible
phases (:mod:`.phase_choice`).
"""

from __future__ import annotations

import numpy as np

from .die_sweep import DieSweep

#: Heights of the stroke scanned from the top, then bisection steps between two of them.
LEVELS, BISECTIONS = 64, 16
#: A trace whose next step is this short [m] has met the die (:meth:`DieHeights._traced`) ...
TRACED = 1e-5
#: ... or after this many steps of the trace.
TRACE_STEPS = 8


class DieHeights:
    """The samples of a die sweep at which the die can come too near a robot body, and how high
    its underside must be at each.

    Args:
        sweep: the robot's bodies against the die (:class:`~.die_sweep.DieSweep`).
        top, bottom: the underside's highest and lowest over the stroke [m].

    Attributes:
        samples: the sweep's sample indices at which some body can come too near, increasing,
            shape (m,).
        clear_above: the height the underside must stay above at each [m], (m,).
        exact: which of them coal measured (the others are the spheres' safe bound).
    """

    def __init__(self, sweep: DieSweep, top: float, bottom: float) -> None:
        self.sweep, self.top, self.bottom = sweep, float(top), float(bottom)
        self._near = self.sweep.beside()
        self.samples, self.clear_above, self._floor = self._spheres()
        self.exact = np.zeros(len(self.samples), dtype=bool)

    def _clears(self, heights: np.ndarray, exact: np.ndarray | None = None) -> np.ndarray:
        """Whether the underside at ``heights`` (one per sample, (n,)) clears every body at
        each sample: by the spheres (where they can be near, :meth:`DieSweep.beside`), or
        where ``exact`` (sample indices) by coal (the spheres bounding only those samples)."""
        if exact is None:
            out = np.ones(len(heights), dtype=bool)
            if len(self._near):
                near = self._near
                out[near] = self.sweep.bounds(heights[near], near).min(axis=0) >= 0.0
            return out
        bound = self.sweep.bounds(heights[exact], exact)
        out = np.ones(len(exact), dtype=bool)
        for j, k in enumerate(exact):
            for row in np.nonzero(bound[:, j] < 0.0)[0]:
                d = self.sweep.distance(row, k, float(heights[k]), False)
                if d - self.sweep.needs[row] < 0.0:
                    out[j] = False
                    break
        return out

    def _spheres(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The samples the spheres bound, their heights, and the bottom of each one's band of
        heights too low (below it the spheres clear the body again, or the stroke ends): in
        closed form where the stroke moves one box axis (:meth:`DieSweep.touch_bands`), else
        on the levels (:meth:`_levels`)."""
        if not self.sweep.bodies:
            return np.zeros(0, dtype=int), np.zeros(0), np.zeros(0)
        band = self.sweep.touch_bands(self.top, self.bottom)
        return band if band is not None else self._levels()

    def _levels(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`_spheres` on :data:`LEVELS` levels of the stroke from the top, the first
        too low bisected with the one above."""
        n = self.sweep.place.shape[1]
        levels = np.linspace(self.top, self.bottom, LEVELS + 1)
        clear = np.full(n, levels[0])
        shut = np.full(n, np.nan)
        floor = np.full(n, self.bottom)
        free = self._clears(np.full(n, levels[0]))
        for level in levels[1:]:
            ok = self._clears(np.full(n, level))
            first = free & np.isnan(shut) & ~ok
            shut[first] = level
            clear[free & np.isnan(shut)] = level
            floor[np.isfinite(shut) & (floor == self.bottom) & ok & (level < shut)] = level
        samples = np.nonzero(np.isfinite(shut))[0]
        high = self._bisect(samples, shut[samples], clear[samples], None)
        return samples, high, floor[samples]

    def _bisect(self, samples, low, high, exact) -> np.ndarray:
        """Heights between ``low`` (too low) and ``high`` (clear) bisected at ``samples``."""
        n = self.sweep.place.shape[1]
        for _ in range(BISECTIONS):
            middle = 0.5 * (low + high)
            full = np.full(n, self.top)
            full[samples] = middle
            ok = self._clears(full, exact)
            ok = ok[samples] if exact is None else ok
            high, low = np.where(ok, middle, high), np.where(ok, low, middle)
        return high

    def refine(self, which: np.ndarray) -> None:
        """The heights at ``which`` (indices into :attr:`samples`) measured by coal: each body
        that the spheres let near the die traced down from the sample's height
        (:meth:`_traced`); where a trace does not settle, the spheres' levels scanned down to
        the band's bottom, the first too low bisected with the one above (:meth:`_scanned`).
        The highest height at which a body comes within its margin is the sample's; none
        does: the body is never hit, no bound."""
        which = which[~self.exact[which]]
        if not len(which):
            return
        near = self._near_bodies(which)
        unsettled = []
        for j, i in enumerate(which):
            k, high, found = int(self.samples[i]), float(self.clear_above[i]), -np.inf
            for row in np.nonzero(near[:, j])[0]:
                low = max(float(self._floor[i]), found)
                height = self._traced(row, k, high, low)
                if height is None:
                    unsettled.append(i)
                    break
                found = max(found, height)
            else:
                self.clear_above[i] = found
        self._scanned(np.array(unsettled, dtype=int))
        self.exact[which] = True

    def _near_bodies(self, which: np.ndarray) -> np.ndarray:
        """(bodies, len(which)): whether the spheres let each body near the die at some
        height between each sample's and its band's bottom."""
        samples = self.samples[which]
        band = self._floor[which], self.clear_above[which]
        return self.sweep.least_bounds(*band, samples) < 0.0

    def _traced(self, row: int, k: int, high: float, low: float) -> float | None:
        """The height at which body ``row`` at sample ``k`` meets its margin (to
        :data:`TRACED`) as the underside comes down from ``high`` (where it clears) to
        ``low``; -inf when it stays clear; None when :data:`TRACE_STEPS` steps do not settle it.

        Every step keeps the body clear at every height it passes. On a convex pair the
        distance is a convex function of the height, so the die may come down to where the
        tangent meets the margin (Newton's step from the clear side, which converges
        quadratically), and a distance that does not fall as the die comes down never falls
        below. A mesh is traced so on its hull first (never nearer than the mesh), then on the
        mesh by steps of its clearance over the margin (the distance moves no faster than the
        die: sphere tracing)."""
        convex = self.sweep.convex[row]
        height = self._newton(row, k, high, low, hull=not convex)
        if convex or height is None or height == -np.inf:
            return height
        for _ in range(TRACE_STEPS):
            gap = self.sweep.distance(row, k, height, False) - self.sweep.needs[row]
            if gap < TRACED:
                return height
            height -= gap
            if height < low:
                return -np.inf
        return None

    def _newton(self, row: int, k: int, high: float, low: float, hull: bool) -> float | None:
        """:meth:`_traced`'s Newton steps on a convex pair (the body's hull with ``hull``)."""
        height = high
        for _ in range(TRACE_STEPS):
            d, rate = self.sweep.rising(row, k, height, hull)
            gap = d - self.sweep.needs[row]
            if rate <= 0.0 and gap >= 0.0:
                return -np.inf
            step = gap / rate
            if step < TRACED:
                return height
            height -= step
            if height < low:
                return -np.inf
        return None

    def _scanned(self, which: np.ndarray) -> None:
        """The heights at ``which`` by coal on the spheres' levels from their height down to
        their band's bottom, the first that is too low bisected with the one above; none too
        low: the body is never hit, no bound."""
        if not len(which):
            return
        n = self.sweep.place.shape[1]
        samples, floor = self.samples[which], self._floor[which]
        high = self.clear_above[which].copy()
        low = np.full(len(which), np.nan)
        for level in np.linspace(self.top, self.bottom, LEVELS + 1)[1:]:
            ask = np.isnan(low) & (level < high) & (level > floor)
            if not ask.any():
                if level <= floor.min():
                    break
                continue
            full = np.full(n, self.top)
            full[samples[ask]] = level
            ok = self._clears(full, samples[ask])
            low[np.nonzero(ask)[0][~ok]] = level
            high[np.nonzero(ask)[0][ok]] = level
        hit = np.isfinite(low)
        high[hit] = self._bisect(samples[hit], low[hit], high[hit], samples[hit])
        high[~hit] = -np.inf  # never too near at any height of the stroke
        self.clear_above[which] = high
