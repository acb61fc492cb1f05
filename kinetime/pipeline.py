"""The whole retime, stage by stage: timing, refit, IK, metrics, standards, collision.

:func:`retime` is the Python API the ``kinetime retime`` command is a thin shell over.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .errors import ConfigError
from .limits import Limits, resolve_limits
from .refit import Refit, original_spline, refit
from .spline import PeriodicSpline, uniform_grid
from .standards import Metrics, StandardResult, measure, standard_one, standard_three
from .timing import DieArea, DistrictParams, Timing, plan_timing
from .trajectory import Trajectory


@dataclass(frozen=True)
class Group:
    """Metrics of a group of channels (task channels, or joints) before and after.

    Attributes:
        names: channel or joint names.
        before: the original cycle as a spline over P_M.
        after: the retimed cycle as a spline over P_S.
        metrics_before: f1, f2, peaks of ``before``.
        metrics_after: the same of ``after``.
    """

    names: tuple[str, ...]
    before: PeriodicSpline
    after: PeriodicSpline
    metrics_before: Metrics
    metrics_after: Metrics


@dataclass(frozen=True)
class RetimeResult:
    """What one retime produced.

    Attributes:
        timing: the new time of every sample, with the districts and their parameters.
        refit: the retimed channels (task channels and redundant joints, or every column).
        output: the retimed cycle on the uniform grid: every joint, then the task channels.
        channels: metrics of the retimed channels.
        joints: metrics of every joint (robot runs), else None.
        limits: a_max, j_max of every channel and joint.
        standards: "I", "II", "III" -> verdict and figures ("II" only with a cell to check).
        extra: further report sections (ik, collision, tuning, robot), JSON-ready.
        seconds: compute time per stage [s], and "total".
    """

    timing: Timing
    refit: Refit
    output: Trajectory
    channels: Group
    joints: Group | None
    limits: Limits
    standards: dict[str, StandardResult]
    extra: dict = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        """True when every standard holds."""
        return all(s.passed for s in self.standards.values())

    @property
    def grid(self) -> np.ndarray:
        """The output times [s], shape (n_out,)."""
        return self.output.times


class _Clock:
    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._t = time.perf_counter()
        self._start = self._t

    def lap(self, stage: str) -> None:
        now = time.perf_counter()
        self.seconds[stage] = self.seconds.get(stage, 0.0) + now - self._t
        self._t = now

    def total(self) -> dict[str, float]:
        return {**self.seconds, "total": time.perf_counter() - self._start}


def retime(
    trajectory: Trajectory,
    line_period: float,
    die_areas: list[DieArea] | tuple[DieArea, ...],
    districts: list[DistrictParams] | tuple[DistrictParams, ...] = (),
    *,
    dt: float | None = None,
    limits: dict[str, dict[str, float]] | None = None,
) -> RetimeResult:
    """Retime every column of ``trajectory`` as an independent axis (no robot).

    Args:
        trajectory: one cycle, uniformly sampled.
        line_period: P_S [s].
        die_areas: sample windows whose timing is kept.
        districts: per-district allocation parameters, in cycle order after ``die_areas[0]``.
        dt: output grid step [s]; default the input's t_M.
        limits: name -> {"a_max", "j_max"} from a limits file; others default to the original's
            peaks times the margin.
    """
    clock = _Clock()
    dt_out = _output_step(dt, trajectory.dt)
    timing = plan_timing(
        trajectory.n_samples, trajectory.dt, line_period, list(die_areas), list(districts)
    )
    clock.lap("timing")
    fitted = refit(trajectory.values, timing)
    before = original_spline(trajectory.values, trajectory.dt)
    clock.lap("refit")
    grid = uniform_grid(timing.line_period, dt_out)
    output = Trajectory(dt_out, trajectory.names, fitted.spline(grid))
    clock.lap("resample")
    group = make_group(trajectory.names, before, fitted.spline, trajectory.dt, dt_out)
    lim = resolve_limits(
        group.names, group.metrics_before.a_peak, group.metrics_before.j_peak, limits
    )
    standards = {
        "I": standard_one(group.names, group.metrics_before, group.metrics_after, lim),
        "III": standard_three(group.names, group.metrics_before, group.metrics_after, lim),
    }
    clock.lap("metrics")
    return RetimeResult(timing, fitted, output, group, None, lim, standards, {}, clock.total())


def make_group(
    names: tuple[str, ...],
    before: PeriodicSpline,
    after: PeriodicSpline,
    dt_before: float,
    dt_after: float,
) -> Group:
    """Measure a group of channels before and after."""
    return Group(names, before, after, measure(before, dt_before), measure(after, dt_after))


def _output_step(dt: float | None, dt_in: float) -> float:
    if dt is None:
        return dt_in
    if not (np.isfinite(dt) and dt > 0):
        raise ConfigError(f"--dt {dt} must be a positive step in seconds, e.g. --dt 0.001", "--dt")
    return float(dt)
