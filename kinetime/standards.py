"""Smoothness metrics and the optimal standards I and III (METHOD.md, step 7).

- f1 = sqrt((1/P) int a^2 dt), f2 = sqrt((1/P) int j^2 dt), each over the trajectory's own cycle P.
- Standard I: no sharp point on the velocity curve. On the uniform output grid the jerk stays within
  j_max, and no jerk sample stands far above its neighbourhood (the "sharpness": |j| over the local
  RMS of j in a window of +-SHARPNESS_WINDOW seconds).
- Standard II (the verdict; the sweep is :mod:`~kinetime.cell.collision`): every body pair's
  clearance at least its margin.
- Standard III: f1 and f2 not above the original's by more than F_TOLERANCE, |a| <= a_max,
  |j| <= j_max.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .limits import Limits
from .spline import PeriodicSpline, uniform_grid

#: Standard III: f1, f2 may rise by at most this fraction ("not significantly").
F_TOLERANCE = 0.05

#: Standard I: half-width of the neighbourhood a jerk sample is compared with [s].
SHARPNESS_WINDOW = 0.05

#: Standard I: a jerk sample above this many times its neighbourhood's RMS is a sharp point...
SHARPNESS_LIMIT = 4.5
#: ...unless the original is already that sharp there; then the retimed may be this much sharper.
SHARPNESS_SLACK = 1.2


@dataclass(frozen=True)
class Metrics:
    """Per-channel figures of one trajectory, each shape (n_channels,).

    Attributes:
        f1: RMS acceleration over the cycle [unit/s^2].
        f2: RMS jerk over the cycle [unit/s^3].
        a_peak: max |acceleration| [unit/s^2].
        j_peak: max |jerk| [unit/s^3].
        sharpness: max over the uniform grid of |j| / local RMS of j (dimensionless).
    """

    f1: np.ndarray
    f2: np.ndarray
    a_peak: np.ndarray
    j_peak: np.ndarray
    sharpness: np.ndarray

    def take(self, columns) -> Metrics:
        """The figures of some channels (an index array or a slice)."""
        return Metrics(*(getattr(self, f)[columns] for f in _FIELDS))

    @staticmethod
    def concatenate(parts: list[Metrics]) -> Metrics:
        """The figures of several groups of channels, one after the other."""
        return Metrics(*(np.concatenate([getattr(p, f) for p in parts]) for f in _FIELDS))


_FIELDS = ("f1", "f2", "a_peak", "j_peak", "sharpness")


def measure(spline: PeriodicSpline, dt: float) -> Metrics:
    """f1, f2, peaks and sharpness of a periodic spline; ``dt`` [s] is the grid for sharpness.

    RMS values are exact (Gauss-Legendre on every knot span, :meth:`PeriodicSpline.quadrature`);
    peaks are taken at those nodes and the knots; acceleration and jerk are evaluated once each.
    """
    nodes, weights = spline.quadrature()
    where = np.concatenate([nodes, spline.breakpoints()])
    m = len(nodes)
    acc, jerk = spline(where, 2), spline(where, 3)
    grid = uniform_grid(spline.period, dt)
    return Metrics(
        f1=np.sqrt(weights @ acc[:m] ** 2 / spline.period),
        f2=np.sqrt(weights @ jerk[:m] ** 2 / spline.period),
        a_peak=np.abs(acc).max(axis=0),
        j_peak=np.abs(jerk).max(axis=0),
        sharpness=sharpness(spline(grid, 3), dt),
    )


def sharpness(jerk: np.ndarray, dt: float) -> np.ndarray:
    """Max of |j_k| / RMS of j over the cyclic window k +- SHARPNESS_WINDOW, per channel.

    Args:
        jerk: jerk on a uniform cyclic grid, shape (n, n_channels).
        dt: the grid step [s].
    """
    n = jerk.shape[0]
    half = max(2, int(round(SHARPNESS_WINDOW / dt)))
    half = min(half, (n - 1) // 2)
    sq = jerk**2
    padded = np.concatenate([sq[-half:], sq, sq[:half]])
    csum = np.concatenate([np.zeros((1, sq.shape[1])), np.cumsum(padded, axis=0)])
    local = (csum[2 * half + 1 :] - csum[: -2 * half - 1]) / (2 * half + 1)
    floor = 1e-6 * np.mean(sq, axis=0) + 1e-300
    return np.max(np.abs(jerk) / np.sqrt(np.maximum(local, floor)), axis=0)


@dataclass(frozen=True)
class StandardResult:
    """One standard's verdict and the figures behind it (JSON-ready)."""

    passed: bool
    figures: dict

    def as_dict(self) -> dict:
        return {"pass": self.passed, **self.figures}


def standard_one(
    names: tuple[str, ...], before: Metrics, after: Metrics, limits: Limits
) -> StandardResult:
    """Standard I: no jerk spike and jerk within j_max, per channel."""
    worst, failing = None, []
    per = {}
    for i, name in enumerate(names):
        allowed = max(SHARPNESS_LIMIT, SHARPNESS_SLACK * float(before.sharpness[i]))
        ok = after.sharpness[i] <= allowed and after.j_peak[i] <= limits.j_max[name]
        per[name] = {
            "sharpness_before": float(before.sharpness[i]),
            "sharpness_after": float(after.sharpness[i]),
            "sharpness_allowed": allowed,
            "j_peak": float(after.j_peak[i]),
            "j_max": limits.j_max[name],
            "pass": bool(ok),
        }
        if not ok:
            failing.append(name)
        ratio = after.sharpness[i] / allowed
        if worst is None or ratio > worst[1]:
            worst = (name, ratio)
    return StandardResult(
        not failing,
        {
            "failing": failing,
            "worst": worst[0] if worst else None,
            "sharpness_limit": SHARPNESS_LIMIT,
            "window": SHARPNESS_WINDOW,
            "channels": per,
        },
    )


def standard_three(
    names: tuple[str, ...], before: Metrics, after: Metrics, limits: Limits
) -> StandardResult:
    """Standard III: f1, f2 not significantly above the original's; |a|, |j| within limits."""
    failing, per = [], {}
    f1_scale, f2_scale = float(np.max(before.f1)), float(np.max(before.f2))
    for i, name in enumerate(names):
        f1_ratio = _ratio(after.f1[i], before.f1[i], f1_scale)
        f2_ratio = _ratio(after.f2[i], before.f2[i], f2_scale)
        checks = {
            "f1": f1_ratio is None or f1_ratio <= 1 + F_TOLERANCE,
            "f2": f2_ratio is None or f2_ratio <= 1 + F_TOLERANCE,
            "a_max": after.a_peak[i] <= limits.a_max[name],
            "j_max": after.j_peak[i] <= limits.j_max[name],
        }
        per[name] = {
            "f1_ratio": f1_ratio,
            "f2_ratio": f2_ratio,
            "a_peak": float(after.a_peak[i]),
            "a_max": limits.a_max[name],
            "j_peak": float(after.j_peak[i]),
            "j_max": limits.j_max[name],
            "limits_from": limits.source[name],
            "pass": all(checks.values()),
        }
        failing += [f"{name}.{k}" for k, ok in checks.items() if not ok]
    return StandardResult(
        not failing, {"failing": failing, "f_tolerance": F_TOLERANCE, "channels": per}
    )


#: A channel whose original f1 (f2) is below this fraction of the largest one is still (a wrist
#: roll the original never moves, say); its ratio is not defined...
STILL = 1e-6
#: ...and it passes while its retimed f1 (f2) stays below this fraction of the largest original
#: (IK round-off and the refit between samples move it a little).
STILL_AFTER = 1e-2


def _ratio(after: float, before: float, scale: float) -> float | None:
    if before <= STILL * scale:
        return None if after <= STILL_AFTER * scale else float("inf")
    return float(after / before)


def standard_two(swept) -> StandardResult:
    """Standard II: every body pair's clearance at least its margin over one line period.

    Args:
        swept: a :class:`~kinetime.cell.collision.SweepResult`.
    """
    worst = swept.worst
    figures = {
        "min_clearance": None if worst is None else worst.clearance,
        "pair": None if worst is None else [worst.a, worst.b],
        "time": None if worst is None else worst.time,
        "margin": swept.margin if worst is None else worst.margin,
        "penetration": None if worst is None or worst.clearance >= 0 else -worst.clearance,
        "failing": [[p.a, p.b] for p in swept.pairs if not p.ok],
    }
    return StandardResult(swept.passed, figures)
