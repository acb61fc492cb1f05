"""The least vertical gap between a crank press's underside and a robot's highest points under
its die, at many phases at once, by branch and bound over blocks of samples.

At phase p the gap at sample t is ``top - s(p + w t) + lift - h(t)`` (``s`` the slide's travel,
``w`` the crank's rate, ``lift`` the die's placement height, ``h`` the robot's highest point under
the footprint). Over a block of consecutive samples the gap is at least ``top - max s + lift -
max h``: the slide's greatest travel over the block's crank angles
(:meth:`~.press.CrankPress.deepest`) and the block's highest point. Any sample's own gap is at
least the phase's least, so only the blocks whose floor is at most the least of the blocks'
first gaps can hold it: those are evaluated sample by sample, with the same arithmetic as the
full grid of phases by samples, and the minima are the full grid's to the last bit.
"""

from __future__ import annotations

import numpy as np

from .press import CrankPress

#: Samples per block.
BLOCK = 32
#: Taken off every block's floor [m]: the slide's rounding between a block's ends and inside.
ROUNDING = 1e-12


def least_gaps(
    press: CrankPress,
    phases_deg: np.ndarray,
    t: np.ndarray,
    high: np.ndarray,
    period: float,
    lift: float = 0.0,
) -> np.ndarray:
    """``min over t of (press.top - s(phase + w t) + lift - high)`` at each phase,
    (n_phases,) [m].

    Args:
        phases_deg: the crank's phase at t = 0 [deg], (n_phases,).
        t: the samples [s], increasing, (m,); high: the robot's highest point at each [m].
        period: the line period [s] (``w = 2 pi / period``).
    """
    rate_t = (2 * np.pi / period) * t
    phases = np.radians(phases_deg)
    m = len(t)
    blocks = np.arange(0, m, BLOCK)
    last = np.minimum(blocks + BLOCK, m) - 1
    tallest = np.maximum.reduceat(high, blocks)
    lo = phases[:, None] + rate_t[blocks][None, :]
    hi = phases[:, None] + rate_t[last][None, :]
    floors = (press.top - press.deepest(lo, hi)) + lift - tallest[None, :] - ROUNDING
    # a sample's own gap bounds the least from above: each block's first
    first = (press.top - press.slide(lo)) + lift - high[blocks][None, :]
    rows, cols = np.nonzero(floors <= first.min(axis=1)[:, None])
    # the kept blocks sample by sample (a short last block padded with its last sample)
    idx = np.minimum(blocks[cols][:, None] + np.arange(BLOCK)[None, :], last[cols][:, None])
    theta = phases[rows][:, None] + rate_t[idx]
    gaps = ((press.top - press.slide(theta)) + lift - high[idx]).min(axis=1)
    starts = np.nonzero(np.r_[True, rows[1:] != rows[:-1]])[0]
    out = np.full(len(phases), np.inf)
    out[rows[starts]] = np.minimum.reduceat(gaps, starts)
    return out
