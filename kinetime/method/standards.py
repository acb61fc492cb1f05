"""Smoothness metrics and the optimal standards I and III (METHOD.md, step 7).

- f1 = sqrt((1/P) int a^2 dt), f2 = sqrt((1/P) int j^2 dt), each over the trajectory's own cycle P.
- Standard I: no sharp point on the velocity curve. On the uniform output grid the jerk stays within
  j_max, and no jerk sample stands far above its neighbourhood (the "sharpness": |j| over the local
  RMS of j in a window of +-SHARPNESS_WINDOW seconds).
- Standard II (the verdict; the sweep is :mod:`~kinetime.cell.collision`): every body pair's
  clearance at least its margin.
- Standard III: f1 and f2 not above the original's by more than F_TOLERANCE, |v| <= v_max,
  |a| <= a_max, |j| <= j_max, every joint inside its position range (unless the cell's
  ``limits_outside = "report"``: then leaving it is reported, not failed); the moving joints
  within ``limits.NEAR_LIMIT`` of their range's width of a limit are named (not the still ones:
  a held finger often rests on its limit).
- Still channels (the original's range under ``limits.STILL_RANGE``, or its f2 under
  ``limits.STILL_JERK`` of the median f2) carry noise, not motion: I and III do not judge them,
  but III fails when the retime makes one move (its range grows by more than STILL_RANGE).
- Standard III, with a robot whose URDF has inertias: every joint's peak |tau| within its
  torque limit (:func:`with_effort`; the torques are :mod:`~kinetime.dynamics`').
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .limits import RANGE_TOLERANCE, STILL_RANGE, Limits, range_check, still
from .spline import PeriodicSpline, Pieces, gauss_nodes, uniform_grid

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
        span: max - min of the values over the cycle [unit].
        v_peak: max |velocity| [unit/s].
        low: min of the values over the cycle [unit].
        high: max of the values over the cycle [unit].
    """

    f1: np.ndarray
    f2: np.ndarray
    a_peak: np.ndarray
    j_peak: np.ndarray
    sharpness: np.ndarray
    span: np.ndarray | None = None
    v_peak: np.ndarray | None = None
    low: np.ndarray | None = None
    high: np.ndarray | None = None

    @property
    def still(self) -> np.ndarray:
        """Which channels are still (noise, not motion), shape (n_channels,) bool; without a
        span (figures given by hand), by the jerk floor alone."""
        span = np.full(len(self.f2), np.inf) if self.span is None else self.span
        return still(span, self.f2)

    def take(self, columns) -> Metrics:
        """The figures of some channels (an index array or a slice)."""
        return Metrics(*(_part(getattr(self, f), columns) for f in _FIELDS))

    @staticmethod
    def concatenate(parts: list[Metrics]) -> Metrics:
        """The figures of several groups of channels, one after the other."""
        return Metrics(*(_joined([getattr(p, f) for p in parts]) for f in _FIELDS))


_FIELDS = ("f1", "f2", "a_peak", "j_peak", "sharpness", "span", "v_peak", "low", "high")


def _part(values: np.ndarray | None, columns):
    return None if values is None else values[columns]


def _joined(values: list) -> np.ndarray | None:
    return None if any(v is None for v in values) else np.concatenate(values)


def measure(spline: PeriodicSpline, dt: float) -> Metrics:
    """f1, f2, peaks and sharpness of a periodic spline; ``dt`` [s] is the grid for sharpness.

    RMS values are exact (Gauss-Legendre on every knot span,
    :func:`~kinetime.method.spline.gauss_nodes`);
    peaks are taken at those nodes and the knots. The spline is evaluated at its knots only:
    its pieces (:class:`~kinetime.method.spline.Pieces`) give the nodes and the grid.
    """
    breaks = spline.breakpoints()
    _, weights = gauss_nodes(breaks)
    pos, vel, acc, jerk = spline.derivatives(breaks, (0, 1, 2, 3))
    path, motion = Pieces(breaks, [pos, vel, acc]), Pieces(breaks, [acc, jerk])
    pos_n, acc_n, jerk_n = path.at_nodes(), motion.at_nodes(), motion.at_nodes(slopes=True)
    grid = uniform_grid(spline.period, dt)
    low = np.minimum(pos_n.min(axis=0), pos.min(axis=0))
    high = np.maximum(pos_n.max(axis=0), pos.max(axis=0))
    return Metrics(
        f1=np.sqrt(weights @ acc_n**2 / spline.period),
        f2=np.sqrt(weights @ jerk_n**2 / spline.period),
        a_peak=np.maximum(_peak(acc_n), _peak(acc)),
        j_peak=np.maximum(_peak(jerk_n), _peak(jerk)),
        sharpness=sharpness(motion.slopes(breaks[0] + (grid - breaks[0]) % spline.period), dt),
        span=high - low,
        v_peak=np.maximum(_peak(path.at_nodes(slopes=True)), _peak(vel)),
        low=low,
        high=high,
    )


def _peak(values: np.ndarray) -> np.ndarray:
    """The largest magnitude of each column, shape (n_columns,)."""
    return np.abs(values).max(axis=0)


def sharpness(jerk: np.ndarray, dt: float) -> np.ndarray:
    """Max of |j_k| / RMS of j over the cyclic window k +- SHARPNESS_WINDOW, per channel.

    Args:
        jerk: jerk on a uniform cyclic grid, shape (n, n_channels).
        dt: the grid step [s].
    """
    n = jerk.shape[0]
    half = max(2, int(round(SHARPNESS_WINDOW / dt)))
    half = min(half, (n - 1) // 2)
    floor = 1e-6 * np.mean(jerk**2, axis=0) + 1e-300
    # a channel a row: the running sums and the maximum run along contiguous memory (the
    # same sums, in the same order, as along the columns)
    sq = np.ascontiguousarray(jerk.T) ** 2
    padded = np.concatenate([sq[:, -half:], sq, sq[:, :half]], axis=1)
    csum = np.zeros((sq.shape[0], padded.shape[1] + 1))
    np.cumsum(padded, axis=1, out=csum[:, 1:])
    local = (csum[:, 2 * half + 1 :] - csum[:, : -2 * half - 1]) / (2 * half + 1)
    # max |j| / sqrt(local) as sqrt(max j^2 / local): one square root a channel
    return np.sqrt(np.max(sq / np.maximum(local, floor[:, None]), axis=1))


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
    """Standard I: no jerk spike and jerk within j_max, per channel that moves."""
    worst, failing = None, []
    per = {}
    is_still = before.still
    for i, name in enumerate(names):
        allowed = max(SHARPNESS_LIMIT, SHARPNESS_SLACK * float(before.sharpness[i]))
        ok = bool(is_still[i]) or (
            after.sharpness[i] <= allowed and after.j_peak[i] <= limits.j_max[name]
        )
        per[name] = {
            "sharpness_before": float(before.sharpness[i]),
            "sharpness_after": float(after.sharpness[i]),
            "sharpness_allowed": allowed,
            "j_peak": float(after.j_peak[i]),
            "j_max": limits.j_max[name],
            "still": bool(is_still[i]),
            "pass": bool(ok),
        }
        if not ok:
            failing.append(name)
        ratio = after.sharpness[i] / allowed
        if not is_still[i] and (worst is None or ratio > worst[1]):
            worst = (name, ratio)
    return StandardResult(
        not failing,
        {
            "failing": failing,
            "worst": worst[0] if worst else None,
            "sharpness_limit": SHARPNESS_LIMIT,
            "window": SHARPNESS_WINDOW,
            "still": [n for n, s in zip(names, is_still, strict=True) if s],
            "channels": per,
        },
    )


def standard_three(
    names: tuple[str, ...], before: Metrics, after: Metrics, limits: Limits
) -> StandardResult:
    """Standard III: f1, f2 not significantly above the original's; |v|, |a|, |j| within
    limits; every joint inside its range; a still channel stays still."""
    failing, per, near, outside = [], {}, [], {}
    is_still = before.still
    for i, name in enumerate(names):
        if is_still[i]:
            spans = before.span is not None and after.span is not None
            moved = float(after.span[i] - before.span[i]) if spans else 0.0
            checks = {"still": moved <= STILL_RANGE}
            f1_ratio = f2_ratio = None
        else:
            f1_ratio = float(after.f1[i] / before.f1[i])
            f2_ratio = float(after.f2[i] / before.f2[i])
            checks = {
                "f1": f1_ratio <= 1 + F_TOLERANCE,
                "f2": f2_ratio <= 1 + F_TOLERANCE,
                "a_max": after.a_peak[i] <= limits.a_max[name],
                "j_max": after.j_peak[i] <= limits.j_max[name],
            }
            if name in limits.v_max and after.v_peak is not None:
                checks["v_max"] = bool(after.v_peak[i] <= limits.v_max[name])
        per[name] = {
            "f1_ratio": f1_ratio,
            "f2_ratio": f2_ratio,
            **_velocity_figures(name, i, before, after, limits),
            "a_peak": float(after.a_peak[i]),
            "a_max": limits.a_max[name],
            "j_peak": float(after.j_peak[i]),
            "j_max": limits.j_max[name],
            "limits_from": limits.source[name],
            "still": bool(is_still[i]),
            "span_before": None if before.span is None else float(before.span[i]),
            "span_after": None if after.span is None else float(after.span[i]),
        }
        rng = _range_figures(name, i, after, limits)
        if rng is not None:
            per[name].update(rng)
            near += [name] if rng["near_limit"] and not is_still[i] else []  # held: no motion
            if rng["outside_range"] > RANGE_TOLERANCE:
                outside[name] = rng["outside_range"]
                if limits.enforce_range:
                    checks["range"] = False
        per[name]["pass"] = all(checks.values())
        failing += [f"{name}.{k}" for k, ok in checks.items() if not ok]
    return StandardResult(
        not failing,
        {
            "failing": failing,
            "f_tolerance": F_TOLERANCE,
            "still": [n for n, s in zip(names, is_still, strict=True) if s],
            "near_limits": near,
            "outside_range": outside,
            "range_enforced": limits.enforce_range,
            "channels": per,
        },
    )


def with_effort(three: StandardResult, effort: dict[str, dict]) -> StandardResult:
    """Standard III with the joint torques' check (figures per joint with a torque limit,
    :func:`~kinetime.dynamics.effort.effort_check`): a retimed peak |tau| above its joint's
    limit fails III as ``"<joint>.effort"``."""
    failing = three.figures["failing"] + [f"{n}.effort" for n, e in effort.items() if not e["pass"]]
    return StandardResult(not failing, {**three.figures, "failing": failing, "effort": effort})


def _velocity_figures(name: str, i: int, before: Metrics, after: Metrics, limits: Limits) -> dict:
    """|v| peaks before and after [unit/s], v_max and where it came from (None without one)."""
    if after.v_peak is None:
        return {}
    return {
        "v_peak_before": None if before.v_peak is None else float(before.v_peak[i]),
        "v_peak": float(after.v_peak[i]),
        "v_max": limits.v_max.get(name),
        "v_max_from": limits.v_source.get(name),
    }


def _range_figures(name: str, i: int, after: Metrics, limits: Limits) -> dict | None:
    """The retimed values against the name's position range (None without one)."""
    if name not in limits.position or after.low is None:
        return None
    lower, upper = limits.position[name]
    found = range_check(lower, upper, float(after.low[i]), float(after.high[i]))
    return {
        "range": [lower, upper],
        "low": float(after.low[i]),
        "high": float(after.high[i]),
        "outside_range": found.outside,
        "limit_margin": found.margin,
        "near_limit": found.near,
    }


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
