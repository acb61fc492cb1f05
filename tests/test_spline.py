import numpy as np
import pytest
from helpers import P_S_PAPER, PARAMS_PAPER, WINDOWS_PAPER, smooth_cycle

from kinetime.method.refit import original_spline, refit
from kinetime.method.spline import fit_periodic, uniform_grid
from kinetime.method.standards import measure
from kinetime.method.timing import DistrictParams, plan_timing


def test_interpolates_and_is_c4_across_the_wrap():
    rng = np.random.default_rng(1)
    times = np.sort(rng.uniform(0, 2.0, 60))
    values = rng.normal(size=(60, 3))
    s = fit_periodic(times, values, 2.5)
    assert np.allclose(s(times), values, atol=1e-10)
    start, end = times[0], times[0] + 2.5
    eps = 1e-9
    for order in range(5):
        left = s.spline(end - eps, nu=order)
        right = s.spline(start + eps, nu=order)
        scale = np.abs(s(np.linspace(0, 2.5, 500), order)).max()
        assert np.allclose(left, right, atol=1e-5 * scale), order


def test_exact_rms_of_a_sampled_sine():
    # x = sin(w t): a = -w^2 sin, j = -w^3 cos; RMS over a period: w^2 / sqrt 2, w^3 / sqrt 2
    period, n = 2.0, 400
    w = 2 * np.pi / period
    t = np.arange(n) * period / n
    m = measure(fit_periodic(t, np.sin(w * t), period), period / n)
    assert m.f1[0] == pytest.approx(w**2 / np.sqrt(2), rel=1e-8)
    assert m.f2[0] == pytest.approx(w**3 / np.sqrt(2), rel=1e-7)
    assert m.j_peak[0] == pytest.approx(w**3, rel=1e-6)


def test_uniform_grid_covers_one_cycle():
    g = uniform_grid(5.6881, 3.75 / 4097)
    assert g[0] == 0 and g[-1] < 5.6881 and g[-1] + 3.75 / 4097 >= 5.6881
    assert len(uniform_grid(1.0, 0.1)) == 10


def test_dropping_samples_at_the_transfer_ends_cuts_the_jerk_peak():
    """The paper's observation: with sigma 3.2 the interval jumps at the district's ends leave
    sharp points; ignoring 200 samples on the die side of each end removes them."""
    traj = smooth_cycle()
    dt = traj.dt
    peaks = {}
    for ignore in (0, 200):
        params = [DistrictParams(0, 3.2, 8, 8, ignore), PARAMS_PAPER[1]]
        t = plan_timing(traj.n_samples, dt, P_S_PAPER, WINDOWS_PAPER, params)
        r = refit(traj.values, t)
        peaks[ignore] = measure(r.spline, dt).j_peak
        if ignore:
            assert len(r.ignored) == 400
            assert np.all(r.ignored_displacement > 0)
            assert np.all(r.ignored_displacement < 0.02)
    before = measure(original_spline(traj.values, dt), dt).j_peak
    assert np.all(peaks[0] > 100 * before)  # the sharp points
    assert np.all(peaks[0] > 50 * peaks[200])  # a large factor
    # kept samples keep their values at their new times
    t = plan_timing(traj.n_samples, dt, P_S_PAPER, WINDOWS_PAPER, PARAMS_PAPER)
    r = refit(traj.values, t)
    keep = np.setdiff1d(np.arange(traj.n_samples), r.ignored)
    assert np.allclose(r.spline(t.times[keep]), traj.values[keep], atol=1e-9)


def test_die_area_motion_is_the_original_motion():
    """Inside a die area away from ignored samples, the retimed curve is the original one shifted
    in time: velocity and acceleration agree."""
    traj = smooth_cycle()
    t = plan_timing(traj.n_samples, traj.dt, P_S_PAPER, WINDOWS_PAPER, [DistrictParams(0, 1.0)] * 2)
    r = refit(traj.values, t)
    o = original_spline(traj.values, traj.dt)
    k = np.arange(700, 1700)  # inside die area 531..1846
    shift = t.times[k[0]] - k[0] * traj.dt
    tt = k * traj.dt
    for order in (1, 2):
        ref = o(tt, order)
        assert np.allclose(r.spline(tt + shift, order), ref, atol=1e-6 * np.abs(ref).max())


def _scipy_periodic(times, values, period):
    from scipy.interpolate import make_interp_spline

    x = np.append(times, times[0] + period)
    return make_interp_spline(x, np.vstack([values, values[:1]]), k=5, bc_type="periodic")


@pytest.mark.parametrize("n, seed", [(7, 0), (9, 1), (60, 2), (1000, 3)])
def test_banded_fit_equals_scipys_periodic_fit_on_random_data(n, seed):
    rng = np.random.default_rng(seed)
    period = 2.5
    times = np.sort(rng.uniform(0, 2.0, n))
    values = rng.normal(size=(n, 4)) * [1.0, 10.0, 1e-3, 100.0]
    ours, ref = fit_periodic(times, values, period).spline, _scipy_periodic(times, values, period)
    assert np.array_equal(ours.t.shape, ref.t.shape)
    assert np.abs(ours.t - ref.t).max() <= 1e-12 * period
    scale = np.abs(ref.c).max(axis=0)
    assert np.all(np.abs(ours.c - ref.c).max(axis=0) <= 1e-12 * scale)


def test_banded_fit_equals_scipys_on_the_example_retimed_at_the_papers_times():
    """The real trajectory's columns at the retimed (non-uniform) sample times of the paper's
    districts, kept samples only."""
    from helpers import ROOT

    from kinetime.method.trajectory import read_trajectory

    traj = read_trajectory(ROOT / "examples" / "feeder5" / "traj.csv")
    t = plan_timing(traj.n_samples, traj.dt, P_S_PAPER, WINDOWS_PAPER, PARAMS_PAPER)
    keep = np.setdiff1d(np.arange(traj.n_samples), t.ignored_samples())
    times, values = t.times[keep], traj.values[keep]
    ours = fit_periodic(times, values, P_S_PAPER).spline
    ref = _scipy_periodic(times, values, P_S_PAPER)
    assert np.abs(ours.t - ref.t).max() <= 1e-12 * P_S_PAPER
    scale = np.abs(ref.c).max(axis=0)
    assert np.all(np.abs(ours.c - ref.c).max(axis=0) <= 1e-12 * scale)
    grid = np.linspace(0, P_S_PAPER, 777)
    for order in range(4):
        r = ref(grid, nu=order)
        assert np.abs(ours(grid, nu=order) - r).max() <= 1e-10 * np.abs(r).max()


def test_pieces_are_exact_for_polynomials_of_their_degree():
    """Hermite's form from the derivatives at the breaks: a cubic (d = 1) and a quintic (d = 2)
    come back, with their slopes, at the Gauss nodes and anywhere between the breaks."""
    from kinetime.method.spline import Pieces, gauss_nodes

    rng = np.random.default_rng(7)
    breaks = np.cumsum(0.5 + rng.random(40))
    nodes, _ = gauss_nodes(breaks)
    anywhere = rng.uniform(breaks[0], breaks[-1], 300)
    for coefs in ([1.0, -2.0, 3.0, 0.5], [0.3, 1.0, -2.0, 3.0, -0.2, 0.01]):
        f = np.polynomial.Polynomial(coefs)
        d = (len(coefs) - 1) // 2
        ends = [
            np.stack([f.deriv(nu)(breaks), np.full_like(breaks, 2.0 * (nu == 0))], axis=1)
            for nu in range(d + 1)
        ]
        pieces = Pieces(breaks, ends)
        scale = np.abs(f(nodes)).max()
        assert np.abs(pieces.at_nodes()[:, 0] - f(nodes)).max() <= 1e-12 * scale
        assert np.abs(pieces.at_nodes()[:, 1] - 2.0).max() <= 1e-14
        slope = f.deriv()
        assert (
            np.abs(pieces.at_nodes(slopes=True)[:, 0] - slope(nodes)).max()
            <= 1e-11 * np.abs(slope(nodes)).max()
        )
        assert (
            np.abs(pieces.slopes(anywhere)[:, 0] - slope(anywhere)).max()
            <= 1e-11 * np.abs(slope(anywhere)).max()
        )
        assert np.abs(pieces.values(anywhere)[:, 0] - f(anywhere)).max() <= 1e-12 * scale
        assert np.abs(pieces.values(anywhere)[:, 1] - 2.0).max() <= 1e-14


def test_pieces_of_a_quintic_spline_are_its_values_to_rounding():
    """A quintic spline's acceleration and jerk from its pieces (d = 1, as the search scores
    candidates) and its position (d = 2, as :func:`measure` takes the span) equal the spline's
    own evaluation at the nodes to rounding."""
    from scipy.interpolate import make_interp_spline

    from kinetime.method.spline import Pieces, gauss_nodes

    rng = np.random.default_rng(8)
    x = np.cumsum(0.001 + 0.002 * rng.random(800))
    quintic = make_interp_spline(x, np.sin(30 * x)[:, None] * [1.0, 40.0], 5)
    breaks = x[50:700]
    nodes, _ = gauss_nodes(breaks)
    motion = Pieces(breaks, [quintic(breaks, 2), quintic(breaks, 3)])
    path = Pieces(breaks, [quintic(breaks, nu) for nu in (0, 1, 2)])
    for got, order in ((motion.at_nodes(), 2), (motion.at_nodes(True), 3), (path.at_nodes(), 0)):
        want = quintic(nodes, order)
        assert np.all(np.abs(got - want).max(axis=0) <= 1e-9 * np.abs(want).max(axis=0)), order
    grid = np.arange(breaks[0], breaks[-1], 0.0007)
    want = quintic(grid, 3)
    assert np.all(np.abs(motion.slopes(grid) - want).max(axis=0) <= 1e-9 * np.abs(want).max(axis=0))
    # at another spline's Gauss nodes (a candidate's joints, fitted on their own grid)
    other = np.sort(rng.uniform(breaks[0], breaks[-1], 500))
    away, _ = gauss_nodes(other)
    for got, order in ((motion.values(away), 2), (motion.slopes(away), 3)):
        want = quintic(away, order)
        assert np.all(np.abs(got - want).max(axis=0) <= 1e-9 * np.abs(want).max(axis=0)), order
