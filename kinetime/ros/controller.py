"""A controller file: the retimed cycle resampled at a controller's cycle, in its joint order
and units, that loops without a seam.

A controller that replays N rows at its cycle T runs N T a stroke. N is round(P_S / T); the rows
are the spline at k P_S / N, so row N would be row 0 again and the loop has no seam (the spline
is periodic and C4 across the wrap). Where P_S is not a whole number of cycles, N T differs
from P_S: the replay drifts N T - P_S a stroke against the presses, and N T is the nearest line
period that is whole (``--line-period`` that to remove it).

The controllers and their presets are :mod:`.presets`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..method.trajectory import Trajectory, format_csv
from .motion import JointMotion
from .presets import Controller

#: |N T - P_S| below this [s] is no drift (the float rounding of P_S / T).
WHOLE_TOLERANCE = 1e-9
#: Fewest rows a controller file may have.
MIN_ROWS = 16


@dataclass(frozen=True)
class Cycle:
    """How N rows at the controller's cycle fit one line period.

    Attributes:
        rows: N = round(P_S / T), at least 1.
        line_period: P_S [s].
        replay_period: N T [s], what one replay of the file lasts.
    """

    rows: int
    line_period: float
    replay_period: float

    @property
    def drift(self) -> float:
        """N T - P_S [s]: how far the replay drifts against the presses every stroke."""
        return self.replay_period - self.line_period

    @property
    def whole(self) -> bool:
        """P_S is a whole number of controller cycles."""
        return abs(self.drift) <= WHOLE_TOLERANCE


def cycle_fit(controller: Controller, line_period: float) -> Cycle:
    """N, P_S and N T of ``controller`` at line period ``line_period`` [s].

    Raises:
        ConfigError: fewer than MIN_ROWS rows (a cycle too long for the period).
    """
    rows = max(round(line_period / controller.cycle), 1)
    if rows < MIN_ROWS:
        raise ConfigError(
            f"a controller cycle of {controller.cycle:g} s gives {rows} rows over P_S = "
            f"{line_period:g} s, fewer than {MIN_ROWS}; give a shorter --rate",
            "--rate",
        )
    return Cycle(rows, float(line_period), rows * controller.cycle)


def drift_note(controller: Controller, cycle: Cycle, option: str = "--line-period") -> str | None:
    """One line on the drift where P_S is not a whole number of cycles, else None (``option``:
    the one that sets the line period)."""
    if cycle.whole:
        return None
    return (
        f"controller {controller.name}: P_S = {cycle.line_period:.6g} s is not a whole number of "
        f"{controller.cycle * 1e3:g} ms cycles, so its {cycle.rows} rows replay in "
        f"{cycle.replay_period:.6g} s and drift {cycle.drift * 1e3:+.4g} ms a stroke against the "
        f"presses; the nearest period that is whole is {cycle.replay_period:.6g} s "
        f"({option} {cycle.replay_period:.6g})"
    )


@dataclass(frozen=True)
class ControllerFile:
    """The rows of a controller file.

    Attributes:
        controller: the controller.
        cycle: its fit to P_S.
        names: the joints, in the controller's order.
        units: per joint, "deg", "mm", "rad" or "m".
        values: row k is the spline at k P_S / N, in ``units``, shape (N, n_joints).
    """

    controller: Controller
    cycle: Cycle
    names: tuple[str, ...]
    units: tuple[str, ...]
    values: np.ndarray


def controller_file(motion: JointMotion, controller: Controller) -> ControllerFile:
    """The controller file of ``motion``'s joints, in its order (:meth:`JointMotion.select`
    picks and orders them)."""
    cycle = cycle_fit(controller, motion.period)
    times = np.arange(cycle.rows) * (motion.period / cycle.rows)
    values = motion.derivatives(times, (0,))[0]
    units = list(motion.units)
    if controller.degrees:
        scale = np.array([180.0 / np.pi if u == "rad" else 1e3 for u in units])
        values = values * scale
        units = ["deg" if u == "rad" else "mm" for u in units]
    return ControllerFile(controller, cycle, motion.names, tuple(units), values)


def format_rows(found: ControllerFile) -> str:
    """The CSV text: a header ``t`` and the joints, then row k at t = k T (the controller's
    clock), as ``retimed.csv`` is written (17 significant digits)."""
    return format_csv(Trajectory(found.controller.cycle, found.names, found.values))


def sidecar(found: ControllerFile, left_out: tuple[str, ...] = ()) -> str:
    """The JSON that says what the file is: controller, cycle [s], rows, its joints and the
    run's joints ``left_out`` of it, units per joint, P_S, the replay period N T, the drift a
    stroke [s] and the nearest whole period [s]."""
    c, fit = found.controller, found.cycle
    doc = {
        "controller": c.name,
        "about": c.about,
        "cycle": c.cycle,
        "rows": fit.rows,
        "joints": list(found.names),
        "joints_left_out": list(left_out),
        "units": dict(zip(found.names, found.units, strict=True)),
        "line_period": fit.line_period,
        "replay_period": fit.replay_period,
        "drift_per_stroke": 0.0 if fit.whole else fit.drift,
        "whole": fit.whole,
        "nearest_whole_period": fit.replay_period,
        "note": drift_note(c, fit) or "P_S is a whole number of cycles: no drift",
    }
    return json.dumps(doc, indent=2) + "\n"
