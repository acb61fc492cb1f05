"""The periodic refit's one multi-column solve (design matrix folded, a banded solve and a rank-4
correction) against scipy's own periodic interpolant, which solves a column at a time."""

import numpy as np
import pytest
from scipy.interpolate import make_interp_spline

from kinetime.errors import TimingError
from kinetime.method.spline import DEGREE, fit_periodic, periodic_knots


def _sites(rng, n):
    """Increasing sites with steps that vary tenfold, as retimed samples do."""
    return np.cumsum(0.001 + 0.01 * rng.random(n) ** 2)


@pytest.mark.parametrize("n, channels, seed", [(8, 1, 0), (40, 3, 1), (1500, 6, 2)])
def test_the_fit_equals_scipys_periodic_interpolant(n, channels, seed):
    rng = np.random.default_rng(seed)
    times = _sites(rng, n)
    period = times[-1] - times[0] + 0.004
    phase = 2 * np.pi * (times[:, None] - times[0]) / period
    values = np.sin(phase * np.arange(1, channels + 1)) + 0.1 * rng.normal(size=(n, channels))
    fit = fit_periodic(times, values, period)
    closed = np.vstack([values, values[:1]])
    ref = make_interp_spline(
        np.append(times, times[0] + period), closed, k=DEGREE, bc_type="periodic"
    )
    assert np.array_equal(fit.spline.t, ref.t)
    assert np.array_equal(fit.spline.t, periodic_knots(np.append(times, times[0] + period)))
    t = rng.uniform(-3 * period, 3 * period, 3000)
    for nu in range(4):
        want = ref(times[0] + (t - times[0]) % period, nu)
        scale = np.abs(want).max()
        assert np.abs(fit(t, nu) - want).max() <= 1e-9 * scale, nu
    assert np.abs(fit(times) - values).max() <= 1e-12  # through every sample


def test_a_winding_channel_gains_its_drift_each_cycle_and_keeps_its_derivatives():
    times = np.linspace(0.0, 1.0, 200, endpoint=False)
    angle = 2 * np.pi * times + 0.3 * np.sin(2 * np.pi * times)  # one turn a cycle
    fit = fit_periodic(times, angle, 1.0, drift=np.array([2 * np.pi]))
    t = np.array([0.25, 0.6])
    assert np.allclose(fit(t + 1.0)[:, 0] - fit(t)[:, 0], 2 * np.pi, atol=1e-12)
    assert np.allclose(fit(t + 1.0, 1), fit(t, 1), atol=1e-9)
    assert np.allclose(fit(times)[:, 0], angle, atol=1e-12)
    # its velocity is 2 pi (1 + 0.3 cos): the ramp's slope added to the periodic part's
    want = 2 * np.pi * (1 + 0.3 * np.cos(2 * np.pi * t))
    assert np.allclose(fit(t, 1)[:, 0], want, rtol=1e-6)


def test_too_few_samples_or_more_than_a_period_are_refused():
    with pytest.raises(TimingError, match="too few"):
        fit_periodic(np.arange(6.0), np.zeros(6), 10.0)
    with pytest.raises(TimingError, match="more than one period"):
        fit_periodic(np.arange(10.0), np.zeros(10), 9.0)
