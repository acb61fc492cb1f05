"""The per-column extremes of tall arrays and the distinct values equal numpy's bit for bit."""

import numpy as np
import pytest

from kinetime.arrays import BLOCK, column_max, column_min, distinct, median, peak


@pytest.mark.parametrize("n", [1, 5, BLOCK - 1, BLOCK, BLOCK + 1, 3 * BLOCK, 4097])
@pytest.mark.parametrize("c", [1, 3, 10])
def test_extremes_equal_numpys(n, c):
    values = np.random.default_rng(n * 31 + c).normal(size=(n, c)) * 10.0 ** np.arange(c)
    assert np.array_equal(column_max(values), values.max(axis=0))
    assert np.array_equal(column_min(values), values.min(axis=0))
    assert np.array_equal(peak(values), np.abs(values).max(axis=0))


def test_a_view_a_nan_and_negative_zeros():
    rng = np.random.default_rng(5)
    values = rng.normal(size=(500, 6))
    view = values[::2, 1:4]  # not contiguous
    assert np.array_equal(peak(view), np.abs(view).max(axis=0))
    values[333, 2] = np.nan
    assert np.array_equal(column_max(values), values.max(axis=0), equal_nan=True)
    assert np.isnan(peak(values)[2]) and not np.isnan(peak(values)[[0, 1, 3]]).any()
    zeros = np.full((200, 2), -0.0)
    assert np.array_equal(np.signbit(peak(zeros)), [False, False])  # |-0| is 0


def test_no_columns_give_no_extremes():
    assert column_max(np.zeros((100, 0))).shape == peak(np.zeros((100, 0))).shape == (0,)


def test_an_empty_or_flat_array_is_refused():
    with pytest.raises(ValueError, match="n >= 1"):
        column_max(np.zeros((0, 3)))
    with pytest.raises(ValueError, match=r"\(n, c\)"):
        peak(np.zeros(5))


def test_distinct_values_are_numpys_unique():
    rng = np.random.default_rng(6)
    for values in (
        rng.integers(0, 50, 300),
        np.repeat(np.cumsum(rng.random(40)), 3),
        np.array([2.0, np.nan, 1.0, np.nan, 2.0]),
        np.zeros(0),
        np.array([[3, 1], [1, 2]]),
    ):
        assert np.array_equal(distinct(values), np.unique(values), equal_nan=True)


def test_the_median_is_numpys():
    rng = np.random.default_rng(9)
    for n in (1, 2, 7, 10, 101):
        values = rng.normal(size=n) * 1e3
        assert median(values) == np.median(values)
    assert median(np.array([1.0, 3.0])) == 2.0
    assert np.isnan(median(np.array([1.0, np.nan, 2.0])))
    with pytest.raises(ValueError, match="no values"):
        median(np.zeros(0))
