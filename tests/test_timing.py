import numpy as np
import pytest
from helpers import N_PAPER, P_M_PAPER, P_S_PAPER, PARAMS_PAPER, WINDOWS_PAPER

from kinetime.errors import TimingError
from kinetime.method.timing import DieArea, DistrictParams, NormalCurve, normal_weights, plan_timing

DT = P_M_PAPER / N_PAPER


def paper_timing(params=PARAMS_PAPER):
    return plan_timing(N_PAPER, DT, P_S_PAPER, WINDOWS_PAPER, params)


def test_paper_case_periods_and_extra_times():
    t = paper_timing()
    n_in = (1846 - 531) + (3552 - 2306)
    assert t.in_die_intervals == n_in == 2561
    p_d = P_S_PAPER - n_in * DT
    assert t.district_time == pytest.approx(p_d, abs=1e-15)
    # Eq. (8) by hand: dP_k = P_d n_k / (n_M - n_in) - n_k t_M
    assert [d.intervals for d in t.districts] == [460, 1076]
    assert [(d.start, d.end) for d in t.districts] == [(1846, 2306), (3552, 4097 + 531)]
    for d in t.districts:
        assert d.extra_time == pytest.approx(p_d * d.intervals / 1536 - d.intervals * DT, abs=1e-14)
    # The paper's rounded figures (it takes t_M = 3.75 / 4096): within a millisecond.
    assert t.district_time == pytest.approx(3.3434, abs=1e-3)
    assert t.districts[0].extra_time == pytest.approx(0.5801, abs=1e-3)
    assert t.districts[1].extra_time == pytest.approx(1.3570, abs=1e-3)


def test_increments_add_up_and_die_intervals_unchanged():
    t = paper_timing()
    assert sum(d.extra_time for d in t.districts) == pytest.approx(P_S_PAPER - P_M_PAPER, abs=1e-12)
    increments = t.intervals - DT
    assert abs(increments.sum() - (P_S_PAPER - P_M_PAPER)) < 1e-12
    assert abs(t.intervals.sum() - P_S_PAPER) < 1e-12
    in_die = np.r_[531:1846, 2306:3552]
    assert np.array_equal(t.intervals[in_die], np.full(len(in_die), DT))
    assert np.all(increments >= 0)
    assert t.times[0] == 0.0
    assert np.allclose(np.diff(t.times), t.intervals[:-1], rtol=0, atol=1e-15)


def test_symmetric_district_weights_are_symmetric():
    w = normal_weights(460, NormalCurve(0.0, 3.2, 8.0, 8.0))
    assert np.allclose(w, w[::-1], rtol=0, atol=1e-15)
    assert abs(w.sum() - 1) < 1e-14
    assert np.argmax(w) in (229, 230)
    w_shift = normal_weights(460, NormalCurve(2.0, 3.2, 8.0, 8.0))
    assert np.argmax(w_shift) == 287  # the slice holding x = 2: -8 + 287.5 * 16 / 460


def test_hand_computed_four_interval_district():
    # x = -2, -1, 0, 1, 2 with sigma 1: Phi = .0227501319, .1586552539, .5, .8413447461, .9772498681
    w = normal_weights(4, NormalCurve(0.0, 1.0, 2.0, 2.0))
    mass = 0.9772498681 - 0.0227501319
    expected = np.array([0.1359051220, 0.3413447461, 0.3413447461, 0.1359051220]) / mass
    assert np.allclose(w, expected, rtol=0, atol=1e-9)
    t = plan_timing(8, 0.5, 4.0 + 0.8, [DieArea(0, 4)], [DistrictParams(0.0, 1.0, 2.0, 2.0)])
    d = t.districts[0]
    assert (d.start, d.end, d.intervals) == (4, 8, 4)
    assert d.extra_time == pytest.approx(0.8)
    assert np.allclose(t.intervals, [0.5] * 4 + list(0.5 + 0.8 * expected), atol=1e-9)
    assert np.allclose(t.times, np.r_[0, np.cumsum(t.intervals)[:-1]])


def test_wrapping_window_and_order_of_districts():
    # one window that wraps: samples 90..9 of 100; the district is 10..90
    t = plan_timing(100, 0.01, 1.5, [DieArea(90, 10)])
    assert [(d.start, d.end) for d in t.districts] == [(10, 90)]
    assert np.all(t.intervals[np.r_[90:100, 0:10]] == 0.01)
    # the same window written past the wrap
    t2 = plan_timing(100, 0.01, 1.5, [DieArea(90, 110)])
    assert np.array_equal(t.intervals, t2.intervals)
    # districts follow the user's first window
    t3 = plan_timing(N_PAPER, DT, P_S_PAPER, WINDOWS_PAPER[::-1])
    assert [d.intervals for d in t3.districts] == [1076, 460]


@pytest.mark.parametrize(
    "windows, message",
    [
        ([DieArea(531, 5000)], "outside the cycle"),
        # past the wrap it would be sample 903, inside [531, 1846]: out of range, not an overlap
        ([DieArea(531, 1846), DieArea(2351, 5000)], "outside the cycle"),
        ([DieArea(-1, 10)], "outside the cycle"),
        ([DieArea(100, 500), DieArea(400, 900)], "overlap"),
        ([DieArea(0, 2000), DieArea(2000, 0)], "no district"),
        ([DieArea(10, 10)], "spans no interval"),
        ([], "no die area"),
    ],
)
def test_bad_windows(windows, message):
    with pytest.raises(TimingError, match=message):
        plan_timing(N_PAPER, DT, P_S_PAPER, windows)


def test_line_period_shorter_than_robot_period_is_refused():
    with pytest.raises(TimingError, match="shorter than the robot"):
        plan_timing(N_PAPER, DT, 3.0, WINDOWS_PAPER)


def test_ignore_that_swallows_a_die_area_is_refused():
    with pytest.raises(TimingError, match="ignore drops"):
        plan_timing(
            100, 0.01, 1.5, [DieArea(0, 10), DieArea(50, 60)], [DistrictParams(ignore=6)] * 2
        )


def test_ignored_samples_are_on_the_die_side():
    t = paper_timing()
    ignored = t.ignored_samples()
    assert np.array_equal(ignored, np.r_[1647:1847, 2306:2506])


def test_an_exit_past_the_wrap_of_a_shorter_cycle_is_out_of_range():
    """Issue 10 item 13: ``--die-area 2351:5000`` on 4000 samples is out of range."""
    windows = [DieArea(531, 1846), DieArea(2351, 5000)]
    with pytest.raises(TimingError, match=r"window \[2351, 5000\] is outside the cycle's samples"):
        plan_timing(4000, 0.001, 6.0, windows)
    # written past the wrap and stopping before the next enter, it is a valid wrapping window
    t = plan_timing(4000, 0.001, 6.0, [DieArea(1846, 2351), DieArea(2500, 4400)])
    assert [(d.start, d.end) for d in t.districts] == [(2351, 2500), (400, 1846)]


def test_die_area_arithmetic_across_the_wrap():
    n = 100
    plain, below, past = DieArea(20, 30), DieArea(90, 10), DieArea(90, 110)
    assert [w.unwrapped_exit(n) for w in (plain, below, past)] == [30, 110, 110]
    assert [w.length(n) for w in (plain, below, past)] == [10, 20, 20]
    assert np.array_equal(below.samples(n), np.r_[90:100, 0:11])
    assert np.array_equal(below.samples(n), past.samples(n))
    inside = below.contains(np.arange(n), n)
    assert np.array_equal(np.nonzero(inside)[0], np.r_[0:11, 90:100])
    assert plain.contains(130, n) and not plain.contains(31, n)
    t = plan_timing(n, 0.01, 1.5, [plain, DieArea(60, 70)])
    assert [plain.borders(d.start, d.end, n) for d in t.districts] == [True, True]
    assert np.array_equal(t.die_area_samples(), np.r_[20:31, 60:71])
    # the time of a sample past the wrap is one line period after that of its sample
    assert t.time_of(n + 20) == pytest.approx(t.times[20] + 1.5, abs=1e-15)
    assert t.districts[1].end == 120 and t.districts[1].end_sample(n) == 20


def test_district_params_are_a_shape_and_ignored_samples():
    p = DistrictParams(0.5, 3.2, 8.0, 8.0, 200)
    assert p.shape == NormalCurve(0.5, 3.2, 8.0, 8.0) and p.ignore == 200
    assert DistrictParams(sigma=1.5) == DistrictParams(shape=NormalCurve(sigma=1.5))
    assert p.report() == {"mu": 0.5, "sigma": 3.2, "t_i": 8.0, "t_j": 8.0, "ignore": 200}
    with pytest.raises(TypeError, match="not both"):
        DistrictParams(sigma=2.0, shape=NormalCurve())
    with pytest.raises(TimingError, match="sigma = -1.0 must be > 0"):
        plan_timing(100, 0.01, 1.5, [DieArea(0, 10)], [DistrictParams(sigma=-1.0)])
