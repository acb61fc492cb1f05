"""The per-column extremes of tall arrays equal numpy's reductions bit for bit."""

import numpy as np
import pytest

from kinetime.columns import BLOCK, column_max, column_min, peak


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


def test_an_empty_or_flat_array_is_refused():
    with pytest.raises(ValueError, match="n >= 1"):
        column_max(np.zeros((0, 3)))
    with pytest.raises(ValueError, match=r"\(n, c\)"):
        peak(np.zeros(5))
