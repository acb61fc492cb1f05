"""B-splines in numpy: what the refit and the search need of ``scipy.interpolate``.

Evaluation (values and derivatives, :class:`BSpline`), the non-zero basis functions at points
(:func:`basis`) and interpolation with not-a-knot ends (:func:`interpolate`), each done as
scipy does it, operation for operation (de Boor's recursion of scipy's ``_deBoor_D``, the
linear combination in the same order, the collocation matrix in LAPACK's banded storage solved
by ``dgbsv``), so the results equal scipy's bit for bit (tests/test_bspline.py). They are here
because importing ``scipy.interpolate`` costs 0.4-0.7 s, more than the whole search.
"""

from __future__ import annotations

import functools

import numpy as np

from .lapack import solve_banded

#: Points evaluated at once: the work arrays of a larger batch outgrow the caches (and fresh
#: memory costs page faults), so a batch of 2048 points is about twice as fast as 20000.
CHUNK = 2048
#: A spline keeps the knots as de Boor's recursion reads them (:func:`knot_table`) when it is
#: evaluated a second time on at least this share of its intervals' count in points; a first
#: evaluation, or fewer points, read the intervals they need.
TABLE_SHARE = 0.25


def intervals(t: np.ndarray, k: int, x: np.ndarray) -> np.ndarray:
    """For each ``x``, the ``l`` with ``t[l] <= x < t[l + 1]`` within ``k <= l < n``, the
    first or last interval outside (extrapolation), shape (m,); ``n = len(t) - k - 1``."""
    n = len(t) - k - 1
    return np.clip(np.searchsorted(t, x, side="right") - 1, k, n - 1)


def _within(t: np.ndarray, k: int, x: np.ndarray, ell: np.ndarray) -> bool:
    """Whether every point of row ``i`` of ``x`` (m, r) has the interval ``ell[i]``, as
    :func:`intervals` finds it (the first and last intervals reach beyond the knots)."""
    n = len(t) - k - 1
    lo = np.where(ell == k, -np.inf, t[ell])
    hi = np.where(ell == n - 1, np.inf, t[np.minimum(ell + 1, len(t) - 1)])
    return bool(np.all((x >= lo[:, None]) & (x < hi[:, None])))


@functools.cache
def _table_rows(k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`knot_table`'s reads: the knots' offsets from ``ell`` (2k, 1), and for each level's
    widths the rows of those knots that give ``t[ell + i]`` and ``t[ell + i - j]``."""
    right = np.array([k + i - 1 for j in range(1, k + 1) for i in range(1, j + 1)], dtype=int)
    left = np.array([k + i - j - 1 for j in range(1, k + 1) for i in range(1, j + 1)], dtype=int)
    return np.arange(1 - k, k + 1)[:, None], right, left


def knot_table(t: np.ndarray, k: int, ell: np.ndarray | None = None) -> np.ndarray:
    """What de Boor's recursion reads of the knots on intervals ``ell`` (default: every one,
    ``k .. n - 1``), a column each: rows ``d = 0 .. 2k - 1`` hold ``t[l + d - k + 1]``; then for
    each level ``j = 1 .. k`` the ``j`` widths ``t[l + i] - t[l + i - j]``, ``i = 1 .. j``, inf
    where the knots repeat (a B-spline on repeated knots has the weight 0, as scipy skips it).
    Shape (2k + k (k + 1) / 2, len(ell))."""
    if ell is None:
        ell = np.arange(k, len(t) - k - 1)
    offsets, right, left = _table_rows(k)
    knots = np.take(t, ell + offsets)  # row d: t[ell + d - k + 1]
    widths = knots[right] - knots[left]
    widths[widths == 0] = np.inf
    return np.concatenate([knots, widths])


def basis(
    t: np.ndarray,
    k: int,
    x: np.ndarray,
    ell: np.ndarray,
    orders: tuple[int, ...] = (0,),
    table: np.ndarray | None = None,
) -> list[np.ndarray]:
    """Derivatives ``orders`` of the ``k + 1`` B-splines of degree ``k`` that do not vanish on
    the intervals ``ell`` (:func:`intervals`): for each order, ``B_(ell - k + a)`` at ``x`` in
    row ``a``, shape (k + 1, m), or (k + 1, r, m) for ``x`` of shape (r, m) whose column
    ``i`` lies in interval ``ell[i]`` (the knots are then read once a column). The orders share the
    recursion's first levels; ``table`` is :func:`knot_table` of ``t`` (for a spline evaluated
    more than once; else read here).

    De Boor's recursion, level ``j`` for all ``i`` at once: where scipy's loop over ``i`` adds
    ``w_i (t[ell + i] - x)`` to ``w_(i-1) (x - t[ell + i - 1 - j])``, the same two products are
    summed here (as a difference: ``x - a == -(a - x)`` exactly).
    """
    read = knot_table(t, k, ell) if table is None else np.take(table, ell - k, axis=1)
    if x.ndim == 2:  # the points of a column share its knots
        read = read[:, None, :]
    to_x = read[: 2 * k] - x  # to_x[d] = t[ell + d - k + 1] - x
    width, row = [None], 2 * k  # width[j][i - 1] = t[ell + i] - t[ell + i - j]
    for j in range(1, k + 1):
        width.append(read[row : row + j])
        row += j

    def levels(h: np.ndarray, first: int, last: int, nu: int) -> np.ndarray:
        for j in range(first, last + 1):
            new = np.empty((j + 1, *x.shape))
            if j <= k - nu:  # de Boor's step
                w = h / width[j]
                up, down = w * to_x[k : k + j], w * to_x[k - j : k]
                new[0] = up[0]
                np.subtract(up[1:], down[:-1], out=new[1:j])
                np.negative(down[-1], out=new[j])
            else:  # a derivative's step
                w = j * h / width[j]
                np.negative(w[0], out=new[0])
                np.subtract(w[:-1], w[1:], out=new[1:j])
                new[j] = w[-1]
            h = new
        return h

    shared = k - max(orders)
    common = levels(np.ones((1, *x.shape)), 1, shared, 0)
    return [levels(common, shared + 1, k, nu) for nu in orders]


class BSpline:
    """A B-spline of degree ``k`` with knots ``t`` and coefficients ``c`` (shape (n, ...)),
    evaluated as scipy's ``BSpline`` evaluates (extrapolating, or periodically).

    Args:
        t: knots, non-decreasing, shape (n + k + 1,).
        c: coefficients, shape (n,) or (n, channels).
        k: the degree.
        periodic: evaluate ``x`` at ``t[k] + (x - t[k]) mod (t[n] - t[k])``.
    """

    __slots__ = ("t", "c", "k", "periodic", "_rows", "_table")

    def __init__(self, t: np.ndarray, c: np.ndarray, k: int, periodic: bool = False) -> None:
        self.t, self.c, self.k, self.periodic = t, c, int(k), periodic
        self._rows = None  # made on first use: the coefficients channel by channel
        self._table: np.ndarray | bool | None = None  # the knots as the recursion reads them
        # (see TABLE_SHARE): None before a large evaluation, False after the first

    def __getstate__(self) -> tuple:
        return self.t, self.c, self.k, self.periodic  # not the caches: made again on first use

    def __setstate__(self, state: tuple) -> None:
        self.__init__(*state)

    def __call__(self, x: np.ndarray | float, nu: int = 0) -> np.ndarray:
        """Derivative ``nu`` at ``x``: shape ``x.shape + c.shape[1:]``."""
        return self.derivatives(x, (nu,))[0]

    def derivatives(self, x: np.ndarray | float, orders: tuple[int, ...]) -> list[np.ndarray]:
        """The derivatives ``orders`` at ``x``, each as :meth:`__call__` gives it, for less
        than a call each (0 beyond the degree; NaN at a NaN ``x``, as scipy gives them)."""
        if not orders or min(orders) < 0:
            raise ValueError(f"derivative orders must be 0 or more, not {orders}")
        if max(orders) > self.k:  # the higher ones vanish
            low = [nu for nu in orders if nu <= self.k] or [0]
            found = dict(zip(low, self.derivatives(x, tuple(low)), strict=True))
            return [found[nu] if nu in found else np.zeros_like(found[low[0]]) for nu in orders]
        x = np.asarray(x, dtype=float)
        shape = x.shape
        if x.size == 0:
            return [np.empty(shape + self.c.shape[1:]) for _ in orders]
        t, k = self.t, self.k
        if self.periodic:
            n = len(t) - k - 1
            x = t[k] + (x - t[k]) % (t[n] - t[k])
        # points in rows that each lie in one knot interval (the Gauss nodes of a span, say)
        # share the reads of the knots and coefficients; any other points go one by one
        x = x.reshape(len(x), -1) if x.ndim == 2 else x.reshape(-1, 1)
        ell = intervals(t, k, x[:, 0])
        if x.shape[1] > 1 and not _within(t, k, x, ell):
            x = x.reshape(-1, 1)
            ell = intervals(t, k, x[:, 0])
        width = x.shape[1]
        flat = x[:, 0] if width == 1 else np.ascontiguousarray(x.T)  # a row's points, a column
        if self._rows is None:
            self._rows = np.ascontiguousarray(self.c.reshape(len(self.c), -1).T)
        table = self._table if isinstance(self._table, np.ndarray) else None
        if table is None and len(ell) >= TABLE_SHARE * (len(t) - 2 * k - 1):
            if self._table is False:  # evaluated again: keep the knots as the recursion reads them
                table = self._table = knot_table(t, k)
            else:  # the first evaluation reads the intervals it needs
                self._table = False
        rows = self._rows
        # C order, as scipy gives it (a product with it then sums in the same order)
        out = [np.empty((x.size, len(rows))) for _ in orders]
        step = max(1, CHUNK // width)
        for lo in range(0, len(ell), step):
            part, where = flat[..., lo : lo + step], ell[lo : lo + step]
            first = where - k
            taken = [np.take(rows, first + a, axis=1) for a in range(k + 1)]
            if width > 1:
                taken = [c[:, None, :] for c in taken]
            bases = basis(t, k, part, where, orders, table)
            for values, b in zip(out, bases, strict=True):
                total = taken[0] * b[0]
                for a in range(1, k + 1):  # in scipy's order
                    total += taken[a] * b[a]
                # (columns, point in the row, row) -> (row, point, columns)
                total = total.T if width == 1 else total.transpose(2, 1, 0).reshape(-1, len(rows))
                values[lo * width : (lo + step) * width] = total
        lost = np.isnan(x).ravel()  # scipy finds no interval for them
        if lost.any():
            for values in out:
                values[lost] = np.nan
        return [values.reshape(shape + self.c.shape[1:]) for values in out]

    def derivative(self, nu: int = 1) -> BSpline:
        """The spline of derivative ``nu``: degree ``k - nu``, the knots less ``nu`` at each
        end, the coefficients differenced (as scipy's ``BSpline.derivative``). Cheaper to
        evaluate than :meth:`__call__` with ``nu``, it rounds differently: equal to about 1e-9
        relative for a jerk of densely sampled motion (both lose digits to cancellation)."""
        if not 0 <= nu <= self.k:
            raise ValueError(f"the derivative of order {nu} of a spline of degree {self.k}")
        t, c, k = self.t, self.c.reshape(len(self.c), -1), self.k
        for _ in range(nu):
            span = t[k + 1 : -1] - t[1 : len(t) - k - 1]
            with np.errstate(divide="ignore", invalid="ignore"):
                c = np.where(span[:, None] > 0, k * np.diff(c, axis=0) / span[:, None], 0.0)
            t, k = t[1:-1], k - 1
        return BSpline(t, c.reshape((len(c),) + self.c.shape[1:]), k, self.periodic)

    def columns(self, which) -> BSpline:
        """The spline of the coefficient columns ``which`` (a slice or indices)."""
        return BSpline(self.t, self.c[:, which], self.k, self.periodic)


def not_a_knot(x: np.ndarray, k: int) -> np.ndarray:
    """The knots of the interpolant of odd degree ``k`` through sites ``x`` with not-a-knot
    ends (the sites but the first and last ``(k + 1) / 2``, the ends ``k + 1`` times)."""
    half = (k + 1) // 2
    return np.concatenate([np.full(k + 1, x[0]), x[half:-half], np.full(k + 1, x[-1])])


def interpolate(x: np.ndarray, y: np.ndarray, k: int) -> BSpline:
    """The B-spline of odd degree ``k >= 3`` through ``(x, y)`` with not-a-knot ends, as
    scipy's ``make_interp_spline(x, y, k)`` makes it.

    Args:
        x: sites, strictly increasing, shape (n,), n > k.
        y: values, shape (n,) or (n, channels), finite.

    Raises:
        ValueError: too few or repeated sites, values that do not match them or are not finite,
            or a degree that is even or below 3.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if k < 3 or k % 2 == 0:
        raise ValueError(f"interpolation of an odd degree of at least 3, not {k}")
    if len(x) <= k or not np.all(np.diff(x) > 0):
        raise ValueError(f"interpolation needs more than {k} strictly increasing sites")
    if y.ndim not in (1, 2) or len(y) != len(x) or not np.all(np.isfinite(y)):
        raise ValueError(f"{len(x)} sites need as many finite values, not shape {y.shape}")
    t = not_a_knot(x, k)
    n = len(x)
    ell = intervals(t, k, x)
    (b,) = basis(t, k, x, ell)
    band = np.zeros((2 * k + 1, n))  # k sub- and k super-diagonals
    rows = np.arange(n)
    for a in range(k + 1):
        column = ell - k + a
        band[k + rows - column, column] = b[a]
    c = solve_banded(k, k, band, y.reshape(n, -1))
    return BSpline(t, np.ascontiguousarray(c.reshape(y.shape)), k)
