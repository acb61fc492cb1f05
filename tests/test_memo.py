"""Results kept by their exact input (kinetime.memo): a repeat bit for bit is the same result,
anything else is computed; the kept results are read-only."""

import numpy as np
import pytest

from kinetime.memo import Recent, digest
from kinetime.method.spline import fit_periodic
from kinetime.method.standards import measure


def test_the_digest_sees_dtype_shape_bytes_and_order():
    a = np.arange(6.0)
    assert digest(a, 1.0) == digest(a.copy(), 1.0)
    assert digest(a, 1.0) != digest(a.reshape(2, 3), 1.0)
    assert digest(a, 1.0) != digest(a.astype(np.float32), 1.0)
    b = a.copy()
    b[3] = np.nextafter(b[3], 10)  # one ulp
    assert digest(a, 1.0) != digest(b, 1.0)
    assert digest(a, None) != digest(None, a)


def test_recent_keeps_the_last_few():
    made = []
    recent = Recent(2)
    for key in ("a", "b", "a", "c", "b"):
        recent.get(key, lambda k=key: made.append(k) or k.upper())
    # "a" kept (used again before "c" came), "b" dropped by "c" and made again
    assert made == ["a", "b", "c", "b"]
    assert recent.get("c", lambda: "new") == "C"


def test_a_repeated_fit_and_measure_are_the_same_read_only_results():
    t = np.linspace(0.0, 2.0, 200, endpoint=False)
    values = np.column_stack([np.sin(np.pi * t), np.cos(3 * np.pi * t)])
    fit = fit_periodic(t, values, 2.0)
    assert fit_periodic(t.copy(), values.copy(), 2.0) is fit
    assert not fit.spline.c.flags.writeable
    other = fit_periodic(t, values + 1e-12, 2.0)
    assert other is not fit and np.abs(other(t) - values - 1e-12).max() < 1e-9
    m = measure(fit, 0.01)
    assert measure(fit, 0.01) is m and measure(fit, 0.02) is not m
    # f1 of sin(pi t): the RMS of its acceleration, pi^2 / sqrt(2)
    assert m.f1[0] == pytest.approx(np.pi**2 / np.sqrt(2), rel=1e-6)
    with pytest.raises(ValueError):
        m.f1[0] = 0.0  # shared: read-only
