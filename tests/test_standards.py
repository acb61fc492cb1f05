"""Standards I-III and their figures, on values worked out by hand."""

import numpy as np
import pytest

from kinetime.cell.collision import PairResult, SweepResult
from kinetime.method.limits import Limits, resolve_limits
from kinetime.method.spline import fit_periodic
from kinetime.method.standards import (
    F_TOLERANCE,
    SHARPNESS_WINDOW,
    Metrics,
    measure,
    sharpness,
    standard_one,
    standard_three,
    standard_two,
)


def metrics(f1, f2, a_peak, j_peak, sharp):
    return Metrics(*(np.array(v, dtype=float) for v in (f1, f2, a_peak, j_peak, sharp)))


def test_f1_and_f2_of_a_sine_are_its_rms_acceleration_and_jerk():
    # x = A sin(w t): a = -A w^2 sin, j = -A w^3 cos; the RMS of either over a period is 1/sqrt 2
    period, amplitude = 2.0, 0.3
    w = 2 * np.pi / period
    t = np.arange(400) * period / 400
    m = measure(fit_periodic(t, amplitude * np.sin(w * t), period), period / 400)
    assert m.f1[0] == pytest.approx(amplitude * w**2 / np.sqrt(2), rel=1e-8)
    assert m.f2[0] == pytest.approx(amplitude * w**3 / np.sqrt(2), rel=1e-6)
    assert m.a_peak[0] == pytest.approx(amplitude * w**2, rel=1e-6)
    assert m.j_peak[0] == pytest.approx(amplitude * w**3, rel=1e-5)


def test_a_jerk_spike_has_the_sharpness_worked_out_by_hand():
    dt = 0.001
    half = int(round(SHARPNESS_WINDOW / dt))  # 50 samples each side
    jerk = np.ones((1000, 1))
    jerk[500] = 10.0
    # the spike's window holds 2 half + 1 samples: 2 half ones and one 100 (squared)
    local_rms = np.sqrt((2 * half + 100.0) / (2 * half + 1))
    assert sharpness(jerk, dt)[0] == pytest.approx(10.0 / local_rms, rel=1e-12)
    assert sharpness(np.ones((1000, 1)), dt)[0] == pytest.approx(1.0, rel=1e-12)


def test_standard_one_judges_sharpness_and_the_jerk_limit():
    names = ("a", "b", "c")
    before = metrics([1, 1, 1], [1, 1, 1], [1, 1, 1], [1, 1, 1], [2.0, 5.0, 2.0])
    after = metrics([1, 1, 1], [1, 1, 1], [1, 1, 1], [1.0, 1.0, 3.0], [4.4, 5.9, 2.0])
    limits = Limits({n: 10.0 for n in names}, {n: 2.0 for n in names}, {})
    result = standard_one(names, before, after, limits)
    # a: 4.4 <= 4.5 passes; b: an original as sharp as 5.0 allows 1.2 x 5.0 = 6.0; c: |j| 3 > 2
    assert result.figures["failing"] == ["c"]
    assert result.figures["channels"]["b"]["sharpness_allowed"] == pytest.approx(6.0)
    assert not result.passed


def test_standard_three_allows_five_percent_and_names_each_failing_figure():
    names = ("x", "y", "still")
    before = metrics([2.0, 1.0, 0.0], [10.0, 5.0, 0.0], [1, 1, 0], [1, 1, 0], [1, 1, 1])
    up = 1 + F_TOLERANCE
    after = metrics(
        [2.0 * up, 1.0, 0.0], [10.0 * up * 1.001, 5.0, 0.0], [1, 3, 0], [1, 1, 0], [1] * 3
    )
    two = {"x": 2.0, "y": 2.0, "still": 1.0}
    limits = Limits(two, two, {n: "test" for n in names})
    result = standard_three(names, before, after, limits)
    assert result.figures["failing"] == ["x.f2", "y.a_max"]  # x.f1 at exactly +5% passes
    assert result.figures["channels"]["still"]["f2_ratio"] is None  # no motion: no ratio


def test_default_limits_are_the_originals_peaks_with_the_margin_and_a_floor():
    limits = resolve_limits(
        ("a", "b"), np.array([4.0, 0.0]), np.array([40.0, 0.0]), {"b": {"a_max": 7.0}}
    )
    assert limits.a_max == {"a": 5.0, "b": 7.0}
    assert limits.j_max["a"] == 50.0 and limits.j_max["b"] == pytest.approx(0.4)  # 1% of 40
    assert limits.source["b"].startswith("joint_limits.yaml")


def test_standard_two_takes_the_pair_with_the_least_clearance_over_its_margin():
    pairs = [
        PairResult("tool", "p.lower_die", 0.02, 1.0, 0.0, False, True),  # 0.02 over its margin
        PairResult("boom", "p.upper_die", 0.06, 2.0, 0.05, False, True),  # 0.01 over
        PairResult("tool", "nb/tool", -0.3, 3.0, 0.05, True, True),  # excluded
    ]
    result = standard_two(SweepResult(pairs, 100, 12, 0.05))
    assert result.passed
    assert result.figures["pair"] == ["boom", "p.upper_die"]
    assert result.figures["min_clearance"] == 0.06 and result.figures["time"] == 2.0
    failing = SweepResult([PairResult("boom", "die", -0.01, 0.5, 0.05, False, True)], 10, 1, 0.05)
    assert standard_two(failing).figures["penetration"] == pytest.approx(0.01)
    assert standard_two(failing).figures["failing"] == [["boom", "die"]]
