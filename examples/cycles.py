"""Building blocks of the example cycles: via points joined smoothly, on a cycle of samples."""

from __future__ import annotations

import numpy as np


def hermite_cycle(
    knots: np.ndarray, values: np.ndarray, dwell: np.ndarray, t: np.ndarray, period: int
) -> np.ndarray:
    """Cyclic quintic Hermite through via points: C2, zero acceleration at the via points.

    Args:
        knots: via-point times in samples, increasing, within one cycle.
        values: via-point values, shape (n_via, n_channels).
        dwell: via points where the velocity is zero; elsewhere central differences, zero for
            a channel that turns or rests there.
        t: where to evaluate [samples].
        period: the cycle [samples].
    """
    n = len(knots)
    kk = np.concatenate([knots[-1:] - period, knots, knots[:1] + period])
    vv = np.vstack([values[-1:], values, values[:1]])
    vel = (vv[2:] - vv[:-2]) / (kk[2:] - kk[:-2])[:, None]
    # no overshoot: zero velocity where a channel turns or rests at a via point
    vel[(vv[1:-1] - vv[:-2]) * (vv[2:] - vv[1:-1]) <= 0] = 0.0
    vel[dwell] = 0.0
    out = np.empty((len(t), values.shape[1]))
    for i in range(n):
        a, b = knots[i], knots[(i + 1) % n] + (period if i == n - 1 else 0)
        sel = ((t - a) % period) < (b - a)
        h = b - a
        s = ((t[sel] - a) % period) / h
        h00 = 1 - 10 * s**3 + 15 * s**4 - 6 * s**5
        h10 = s - 6 * s**3 + 8 * s**4 - 3 * s**5
        h01 = 10 * s**3 - 15 * s**4 + 6 * s**5
        h11 = -4 * s**3 + 7 * s**4 - 3 * s**5
        p0, p1 = values[i], values[(i + 1) % n]
        v0, v1 = vel[i], vel[(i + 1) % n]
        out[sel] = (
            h00[:, None] * p0 + h10[:, None] * h * v0 + h01[:, None] * p1 + h11[:, None] * h * v1
        )
    return out


def smooth_cycle(values: np.ndarray, sigma: float) -> np.ndarray:
    """Circular Gaussian smoothing of a cycle's samples (sigma in samples): C-infinity, periodic."""
    n = len(values)
    freq = np.fft.rfftfreq(n)
    gain = np.exp(-0.5 * (2 * np.pi * freq * sigma) ** 2)
    return np.fft.irfft(np.fft.rfft(values, axis=0) * gain[:, None], n=n, axis=0)


def check_limits(robot, q: np.ndarray, dt: float) -> None:
    """Stop with a message when a joint leaves its range or exceeds its velocity limit.

    Args:
        robot: a :class:`kinetime.robot.model.Robot`.
        q: joint samples, shape (n, n_joints), in the robot's joint order.
        dt: the sample step [s].
    """
    speed = np.abs(np.gradient(q, dt, axis=0)).max(axis=0)
    for i, j in enumerate(robot.joints):
        if q[:, i].min() < j.lower or q[:, i].max() > j.upper:
            raise SystemExit(f"{j.name} leaves its limits [{j.lower}, {j.upper}]")
        if speed[i] > j.velocity:
            raise SystemExit(
                f"{j.name} peaks at {speed[i]:.2f}, over its velocity limit {j.velocity}"
            )
