"""The crank surrogate's branch and bound over blocks of samples (cell/stroke_floor.py) against
the full grid of phases by samples, and the slide's deepest travel over an interval."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from kinetime.cell.press import CrankPress
from kinetime.cell.stroke_floor import BLOCK, least_gaps


def full_grid(press, phases_deg, t, high, period, lift):
    """Every phase against every sample, as the surrogate had it before the blocks."""
    theta = np.radians(phases_deg)[:, None] + (2 * np.pi / period) * t[None, :]
    return ((press.top - press.slide(theta)) + lift - high).min(axis=1)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    m=st.integers(1, 5 * BLOCK + 3),
    stroke=st.floats(0.1, 1.2),
    rod_ratio=st.floats(0.05, 0.45),
    step=st.sampled_from([0.25, 1.0, 7.3, 90.0]),
    start=st.floats(-720.0, 720.0),
)
def test_least_gaps_equal_the_full_grid_to_the_last_bit(seed, m, stroke, rod_ratio, step, start):
    rng = np.random.default_rng(seed)
    period = rng.uniform(1.0, 20.0)
    t = np.sort(rng.uniform(0.0, period, m))
    # a robot's highest point: smooth, with a jump where it leaves the footprint and comes back
    high = 0.6 + 0.3 * np.sin(t * rng.uniform(0.3, 6.0)) + np.where(t > period / 2, 0.1, 0.0)
    press = CrankPress(stroke, rod_ratio, 1.8)
    phases = start + np.arange(0.0, 360.0, step)
    lift = rng.uniform(-0.2, 0.4)
    got = least_gaps(press, phases, t, high, period, lift)
    assert np.array_equal(got, full_grid(press, phases, t, high, period, lift))


def test_deepest_is_the_slides_largest_travel_over_each_interval():
    press = CrankPress(0.8, 0.25, 2.0)
    rng = np.random.default_rng(3)
    lo = rng.uniform(-10.0, 10.0, 400)
    hi = lo + rng.uniform(0.0, 6.0, 400)
    dense = np.array(
        [press.slide(np.linspace(a, b, 20001)).max() for a, b in zip(lo, hi, strict=True)]
    )
    got = press.deepest(lo, hi)
    assert np.all(got >= dense - 1e-15)  # never below any angle's travel in the interval
    assert np.abs(got - dense).max() < 1e-7  # and reached (to the dense grid's spacing)
    # an interval over bottom dead centre reaches the stroke, one short of it does not
    assert press.deepest(np.array([3.0]), np.array([3.3]))[0] == 0.8
    assert press.deepest(np.array([2.0]), np.array([3.0]))[0] < 0.8
