"""kinetime's B-splines, banded solve, root finder and normal distribution against scipy's,
which they replace on the retime's path (importing scipy costs more than the search): equal bit
for bit where they do the same arithmetic, to rounding where the C library's differs."""

import math
import subprocess
import sys

import numpy as np
import pytest
from helpers import ROOT
from scipy.interpolate import BSpline as ScipyBSpline
from scipy.interpolate import make_interp_spline

from kinetime import lapack
from kinetime.bspline import BSpline, interpolate
from kinetime.method.spline import fit_periodic


def _sites(rng, n):
    """Increasing sites with steps that vary tenfold, as retimed samples do."""
    return np.cumsum(0.001 + 0.01 * rng.random(n) ** 2)


@pytest.mark.parametrize("n, channels, seed", [(6, 1, 0), (40, 3, 1), (1500, 6, 2), (5000, 2, 3)])
def test_interpolation_and_evaluation_equal_scipys_bit_for_bit(n, channels, seed):
    rng = np.random.default_rng(seed)
    x = _sites(rng, n)
    y = np.sin(x[:, None] * rng.uniform(5, 50, channels)) + rng.normal(size=(n, channels))
    ours, ref = interpolate(x, y, 5), make_interp_spline(x, y, k=5)
    assert np.array_equal(ours.t, ref.t) and np.array_equal(ours.c, ref.c)
    # inside, on the knots, at both ends and beyond them (extrapolated)
    where = np.concatenate(
        [rng.uniform(x[0] - 0.1, x[-1] + 0.1, 3000), x, [x[0], x[-1]]]
    )  # more than one chunk of points, unsorted
    for nu in range(6):
        assert np.array_equal(ours(where, nu), ref(where, nu)), nu
    together = ours.derivatives(where, (0, 2, 3))
    assert all(np.array_equal(v, ref(where, nu)) for v, nu in zip(together, (0, 2, 3), strict=True))
    assert all(v.flags.c_contiguous for v in together)  # a product with them sums as scipy's


def test_one_channel_a_scalar_and_periodic_evaluation_equal_scipys():
    rng = np.random.default_rng(4)
    x = _sites(rng, 300)
    y = np.cos(40 * x)
    ours, ref = interpolate(x, y, 5), make_interp_spline(x, y, k=5)
    assert ours(x[:10], 1).shape == (10,) and np.array_equal(ours(x[:10], 1), ref(x[:10], 1))
    assert np.array_equal(ours(0.37, 2), ref(0.37, 2)) and ours(0.37, 2).shape == ()
    ours_p = BSpline(ours.t, ours.c, 5, periodic=True)
    ref_p = ScipyBSpline(ref.t, ref.c, 5, extrapolate="periodic")
    far = rng.uniform(-10, 10, 2000)
    for nu in range(4):
        assert np.array_equal(ours_p(far, nu), ref_p(far, nu))


def test_derivative_splines_equal_scipys_and_the_direct_derivatives_to_rounding():
    rng = np.random.default_rng(5)
    x = _sites(rng, 800)
    y = np.sin(x[:, None] * [20.0, 35.0])
    ours, ref = interpolate(x, y, 5), make_interp_spline(x, y, k=5)
    where = np.sort(rng.uniform(x[0], x[-1], 4000))
    for nu in (1, 2, 3):
        d, r = ours.derivative(nu), ref.derivative(nu)
        assert d.k == 5 - nu and np.array_equal(d.t, r.t)
        assert np.array_equal(d.c, r.c[: len(d.c)])  # scipy pads with zeros
        direct = ref(where, nu)
        assert np.abs(d(where) - direct).max() <= 1e-9 * np.abs(direct).max()


def test_the_periodic_fit_evaluates_as_scipys_bspline_of_its_coefficients():
    rng = np.random.default_rng(6)
    times = _sites(rng, 700)
    period = times[-1] - times[0] + 0.004
    values = np.sin(2 * np.pi * (times[:, None] - times[0]) / period * [1, 2, 3])
    fit = fit_periodic(times, values, period)
    ref = ScipyBSpline(fit.spline.t, fit.spline.c, 5, extrapolate="periodic")
    t = rng.uniform(-3 * period, 3 * period, 3000)
    for nu in range(4):
        assert np.array_equal(fit(t, nu), ref(t % period, nu))


def test_too_few_or_repeated_sites_are_refused():
    with pytest.raises(ValueError, match="more than 5"):
        interpolate(np.arange(5.0), np.zeros(5), 5)
    with pytest.raises(ValueError, match="strictly increasing"):
        interpolate(np.array([0, 1, 1, 2, 3, 4, 5.0]), np.zeros(7), 5)


@pytest.mark.parametrize("lower, upper, n", [(2, 2, 500), (5, 5, 60), (1, 3, 9)])
def test_banded_solve_equals_scipys(lower, upper, n):
    from scipy.linalg import solve_banded

    rng = np.random.default_rng(n)
    band = rng.normal(size=(lower + upper + 1, n))
    band[upper] += 4.0  # the diagonal
    rhs = rng.normal(size=(n, 3))
    ref = solve_banded((lower, upper), band, rhs)
    assert np.array_equal(lapack.solve_banded(lower, upper, band, rhs), ref)
    assert np.array_equal(lapack.solve_banded(lower, upper, band, rhs[:, 0]), ref[:, 0])


def test_banded_solve_without_numpys_lapack_is_scipys(monkeypatch):
    """Where numpy carries no scipy-openblas (conda, a distribution's numpy), scipy solves."""
    rng = np.random.default_rng(1)
    band = rng.normal(size=(5, 50))
    band[2] += 4.0
    rhs = rng.normal(size=(50, 2))
    direct = lapack.solve_banded(2, 2, band, rhs)
    monkeypatch.setattr(lapack, "_dgbsv", lambda: None)
    assert np.array_equal(lapack.solve_banded(2, 2, band, rhs), direct)


def test_blas_runs_on_one_thread_inside_a_retime_and_as_before_after(monkeypatch):
    """kinetime's lanes are its parallelism: numpy's OpenBLAS is held to one thread while a
    retime runs (a decorator or a context), and given its threads back after, an error
    included; where numpy's BLAS is another library nothing is done."""
    calls = lapack._thread_calls()
    if calls is None:
        pytest.skip("numpy's BLAS here is not its own scipy-openblas")
    get, set_ = calls
    before = get()
    set_(2)
    try:

        @lapack.single_threaded()
        def inside():
            return get()

        assert inside() == 1 and get() == 2
        with pytest.raises(RuntimeError), lapack.single_threaded():
            assert get() == 1
            raise RuntimeError("a failing stage")
        assert get() == 2
    finally:
        set_(before)
    monkeypatch.setattr(lapack, "_thread_calls", lambda: None)
    with lapack.single_threaded():
        assert get() == before


def test_a_singular_banded_matrix_is_refused():
    band = np.ones((3, 4))
    band[:, 2] = 0.0  # column 2 of the matrix is zero
    with pytest.raises(np.linalg.LinAlgError):
        lapack.solve_banded(1, 1, band, np.ones(4))


@pytest.mark.parametrize(
    "f, a, b",
    [
        (lambda x: x**3 - 2 * x - 5, 2.0, 3.0),
        (lambda x: math.cos(x) - x, 0.0, 1.0),
        (lambda x: math.exp(x) - 1e-6, -20.0, 5.0),
        (lambda x: math.atan(50 * (x - 0.3)), -1.0, 1.0),
        (lambda x: x, 0.0, 1.0),  # a root at the bracket's end
    ],
)
def test_brentq_takes_scipys_steps(f, a, b):
    from scipy.optimize import brentq as scipy_brentq

    from kinetime.roots import brentq

    assert brentq(f, a, b) == scipy_brentq(f, a, b)
    assert brentq(f, a, b, xtol=1e-14) == scipy_brentq(f, a, b, xtol=1e-14)


def test_brentq_refuses_a_bracket_without_a_sign_change():
    from kinetime.roots import brentq

    with pytest.raises(ValueError, match="different signs"):
        brentq(lambda x: x * x + 1, -1.0, 1.0)


def test_normal_distribution_equals_scipys_to_rounding():
    from scipy.special import ndtr as scipy_ndtr

    from kinetime.method.timing import ndtr

    # to 1e-197: beyond about -37, scipy's rounds to 0 where the C library's goes on
    z = np.concatenate([np.linspace(-30, 9, 20001), [0.0, -0.70710678, 0.70710678]])
    ref = scipy_ndtr(z)
    # scipy's (cephes') tail loses about z^2 eps to its exp(-z^2 / 2); the C library's does not
    assert np.all(np.abs(ndtr(z) - ref) <= 1e-15 * (1 + z**2) * ref)


def test_the_warp_blend_is_the_incomplete_beta_function():
    from scipy.special import betainc

    from kinetime.allocation.warp import _smoothstep

    x = np.linspace(0, 1, 1001)
    for order in (3, 4, 6):
        assert np.abs(_smoothstep(order, x) - betainc(order + 1, order + 1, x)).max() <= 1e-14


def test_rpy_is_urdfs_fixed_axis_rotation():
    from scipy.spatial.transform import Rotation

    from kinetime.cell.model import rpy_matrix

    rng = np.random.default_rng(2)
    for rpy in [*rng.uniform(-4, 4, (500, 3)), (0.0, 0.0, 1.5707963), (0.0, 0.0, 0.0)]:
        ref = Rotation.from_euler("xyz", rpy).as_matrix()
        assert np.array_equal(rpy_matrix(*rpy), ref)  # bit for bit: through the quaternion


@pytest.mark.parametrize("example", ["feeder5", "press7"])
def test_the_shipped_examples_retime_without_importing_scipy(tmp_path, example):
    """press7's warp needs line searches (scipy.optimize's, were they not kinetime's); nor
    does numpy.ma come in (numpy 2's unique and median import it: kinetime.arrays)."""
    code = (
        "import sys\n"
        "from kinetime.cli import main\n"
        f"code = main(['retime', 'robots/{example}.urdf', 'examples/{example}/traj.csv', "
        f"'--out', {str(tmp_path / 'out')!r}, '-q', '--no-plots'])\n"
        "print(code, sorted(m for m in sys.modules if m.split('.')[0] == 'scipy'"
        " or m == 'numpy.ma' or m.startswith('numpy.ma.')))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert done.stdout.split() == ["0", "[]"], done.stdout + done.stderr


def test_edges_are_scipys_nan_beyond_the_degree_and_bad_shapes():
    x = np.linspace(0.0, 1.0, 30)
    y = np.sin(5 * x)[:, None] * [1.0, 2.0]
    ours, ref = interpolate(x, y, 5), make_interp_spline(x, y, k=5)
    where = np.array([0.1, np.nan, 0.5, 1.0, 1.5])
    for nu in (0, 3, 5):
        assert np.array_equal(ours(where, nu), ref(where, nu), equal_nan=True)
    assert not ours(where, 6).any()  # the sixth derivative of a quintic
    with pytest.raises(ValueError, match="order 6"):
        ours.derivative(6)
    with pytest.raises(ValueError, match="30 sites"):
        interpolate(x, y[:20], 5)
    with pytest.raises(ValueError, match="finite"):
        interpolate(x, np.where(x > 0.5, np.nan, x), 5)
    band = np.ones((5, 40))
    with pytest.raises(ValueError, match="3 rows"):
        lapack.solve_banded(2, 2, band, np.arange(3.0))
    with pytest.raises(ValueError, match="right-hand side"):
        lapack.solve_banded(2, 2, band, np.ones((40, 2, 2)))


def test_brentq_compares_signs_not_a_product_and_refuses_nan():
    from scipy.optimize import brentq as scipy_brentq

    from kinetime.roots import brentq

    tiny = lambda x: 1e-170 * (x - 0.3)  # noqa: E731 - products of its values underflow
    assert brentq(tiny, 0.0, 1.0) == scipy_brentq(tiny, 0.0, 1.0)
    with pytest.raises(ValueError, match="different signs"):
        brentq(lambda x: 1e-170 * (x + 1), 0.0, 1.0)
    with pytest.raises(ValueError, match="NaN"):
        brentq(lambda x: math.nan if x > 0.9 else -0.7, 0.0, 1.0)


def test_a_pickled_spline_leaves_its_caches_behind():
    """A spline sent to another process (a line's Dask workers) carries its knots and
    coefficients, not the tables its evaluation made."""
    import pickle

    x = np.linspace(0.0, 1.0, 4000)
    spline = interpolate(x, np.sin(x)[:, None] * np.ones(10), 5)
    fresh = len(pickle.dumps(spline))
    before = spline(x, 2)
    spline(x, 3)  # a second large evaluation keeps the knot table
    assert isinstance(spline._table, np.ndarray)
    copy = pickle.loads(pickle.dumps(spline))
    assert len(pickle.dumps(spline)) == fresh
    assert np.array_equal(copy(x, 2), before) and copy.periodic == spline.periodic


@pytest.mark.parametrize("periodic", [False, True])
def test_points_a_row_per_knot_span_equal_scipys_bit_for_bit(periodic):
    """Gauss nodes given a row per span share their span's knots and coefficients: the values
    are scipy's at the same points, bit for bit; rows that cross a knot, or hold a NaN, are
    evaluated point by point, as scipy does."""
    rng = np.random.default_rng(11)
    x = _sites(rng, 900)
    ref = make_interp_spline(x, rng.normal(size=(900, 5)), 5)
    ref = ScipyBSpline(ref.t, ref.c, 5, extrapolate="periodic" if periodic else True)
    ours = BSpline(ref.t, ref.c, 5, periodic=periodic)
    breaks = np.unique(ref.t)
    u = np.polynomial.legendre.leggauss(4)[0]
    rows = 0.5 * (breaks[1:] + breaks[:-1])[:, None] + 0.5 * np.diff(breaks)[:, None] * u
    for nu in range(6):
        got = ours(rows, nu)
        assert got.shape == (*rows.shape, 5)
        assert np.array_equal(got, ref(rows.ravel(), nu).reshape(got.shape)), nu
    crossing = rng.uniform(x[0] - 0.1, x[-1] + 0.1, (300, 3))
    crossing[7, 1] = np.nan
    assert np.array_equal(ours(crossing, 2), ref(crossing, 2), equal_nan=True)


def test_the_knot_table_is_kept_from_a_second_large_evaluation():
    """A spline evaluated once (a search candidate's) reads only the knots it needs; one
    evaluated again on many points keeps them read; the values are the same each time."""
    rng = np.random.default_rng(12)
    x = _sites(rng, 2000)
    ref = make_interp_spline(x, rng.normal(size=(2000, 3)), 5)
    ours = BSpline(ref.t, ref.c, 5)
    few, many = x[100:110], rng.uniform(x[0], x[-1], 3000)
    states = []
    for points in (few, many, few, many, many):
        assert np.array_equal(ours(points, 3), ref(points, 3))
        states.append(type(ours._table).__name__)
    assert states == ["NoneType", "bool", "bool", "ndarray", "ndarray"]


def test_a_derivative_of_the_full_degree_and_empty_points_are_scipys():
    """The derivative spline of degree 0 evaluates as scipy's; no points give empty values."""
    rng = np.random.default_rng(13)
    x = _sites(rng, 60)
    y = rng.normal(size=(60, 2))
    ours, ref = interpolate(x, y, 5), make_interp_spline(x, y, 5)
    z = rng.uniform(x[0], x[-1], 30)
    assert np.array_equal(ours.derivative(5)(z), ref.derivative(5)(z))
    assert ours(np.zeros((0, 4)), 2).shape == (0, 4, 2)
    assert ours(np.zeros((3, 0)), 1).shape == (3, 0, 2)
