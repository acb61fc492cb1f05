"""Standards I and III judge motion, not noise: still channels, and channels made to move."""

import numpy as np

from kinetime.method.limits import STILL_RANGE, resolve_limits, still
from kinetime.method.spline import fit_periodic
from kinetime.method.standards import measure, standard_one, standard_three

N, PERIOD = 1000, 2.0


def metrics(columns, period=PERIOD):
    t = np.arange(N) * period / N
    return measure(fit_periodic(t, np.column_stack(columns), period), period / N)


def cycle(period=PERIOD, scale=1.0):
    t = np.arange(N) * period / N
    return scale * (np.sin(2 * np.pi * t / period) + 0.2 * np.sin(4 * np.pi * t / period))


def test_a_still_channels_noise_is_not_judged_by_i_or_iii():
    before = metrics([cycle(), np.zeros(N)])
    # retimed: the moving channel slower (stretched), the still one with a round-off blip
    blip = np.zeros(N)
    blip[N // 2] = 1e-7  # under the 1e-6 range floor: still
    after = metrics([cycle(1.2 * PERIOD), blip], 1.2 * PERIOD)
    assert after.j_peak[1] > 0.05 * before.j_peak[0]  # its jerk is no small figure
    names = ("moving", "still")
    limits = resolve_limits(names, before.a_peak, before.j_peak)
    one = standard_one(names, before, after, limits)
    three = standard_three(names, before, after, limits)
    assert one.passed and three.passed
    assert one.figures["still"] == three.figures["still"] == ["still"]
    assert one.figures["worst"] == "moving"
    assert three.figures["channels"]["still"]["f2_ratio"] is None
    assert three.figures["channels"]["moving"]["f2_ratio"] < 1.0


def test_a_still_channel_the_retime_moves_fails_iii():
    before = metrics([cycle(), np.full(N, 0.3)])
    after = metrics([cycle(1.2 * PERIOD), 0.3 + 1e-3 * cycle(1.2 * PERIOD)], 1.2 * PERIOD)
    names = ("moving", "wrist")
    limits = resolve_limits(names, before.a_peak, before.j_peak)
    three = standard_three(names, before, after, limits)
    assert not three.passed and three.figures["failing"] == ["wrist.still"]
    moved = three.figures["channels"]["wrist"]["span_after"]
    assert abs(moved - 1e-3 * np.ptp(cycle())) < 1e-5 and moved > STILL_RANGE


def test_the_floor_follows_the_median_not_one_wild_channel():
    span = np.array([0.6, 0.05, 2e-7, 4.0])
    f2 = np.array([40.0, 30.0, 1e-3, 1e9])  # the last one: an angle near gimbal lock, say
    assert still(span, f2).tolist() == [False, False, True, False]
    # range under 1e-6, or f2 under 1e-6 of the median (35): both make a channel still
    assert still(np.array([1.0, 1.0, 1.0]), np.array([35.0, 35.0, 3e-5])).tolist() == [
        False,
        False,
        True,
    ]
