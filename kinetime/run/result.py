"""What a retime produces, as typed fields: :class:`RetimeResult` and the parts it is made of.

The report (:mod:`~kinetime.report`), the figures (:mod:`~kinetime.plots`) and the replay
(:mod:`~kinetime.view.replay`) read these fields; nothing rides in a dictionary under a private
key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..method.limits import Limits
from ..method.path_speed import PathSpeed
from ..method.refit import Refit
from ..method.spline import PeriodicSpline
from ..method.standards import Metrics, StandardResult
from ..method.timing import Timing
from ..method.trajectory import Trajectory

if TYPE_CHECKING:  # the heavy stages load only when a run needs them
    from ..allocation.die_move import DieAreaMove
    from ..cell.collision import SweepResult
    from ..cell.model import Cell
    from ..cell.phase_choice import PhaseChoice
    from ..cell.phases import DieAreaPhase
    from ..cell.scene import Scene
    from ..cell.shift_choice import ShiftChoice
    from ..dynamics.result import Dynamics
    from ..robot.model import Robot
    from ..robot.roles import Roles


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
class IKReport:
    """How well the output joints meet the retimed path (FK checked against it).

    Attributes:
        max_error: the largest IK residual at the output samples, as the solver measures it
            (position [m], rotation angle [rad]); at most ``tolerance`` unless a sample failed.
        max_error_between_samples: the same halfway between output samples (joint spline
            against channel spline) [m or rad].
        iterations: Gauss-Newton iterations the batched solve took.
        tolerance: the solver's convergence tolerance [m or rad].
        failures: samples where IK failed (a failure raises, so 0 in a finished run).
        fk_error: the largest error of the task channels (FK of the output joints against the
            retimed channels, angles as channels: roll, pitch, yaw) [m or rad].
    """

    max_error: float
    max_error_between_samples: float
    iterations: int
    tolerance: float
    failures: int = 0
    fk_error: float | None = None


@dataclass(frozen=True)
class CollisionCheck:
    """Standard II's inputs and findings: the scene, the sweep, the interference diagram.

    Attributes:
        scene: the bodies and their placements over the line period.
        sweep: the closest approach of every body pair.
        interference: per upper die, its underside and the highest robot point in its
            footprint over time (see :func:`~kinetime.cell.collision.interference`).
        cell: the cell as checked: ``"auto"`` presses at their chosen phases.
        phases: the choices of those phases, in station order.
        shifts: the choices of the ``"auto"`` neighbours' time shifts.
    """

    scene: Scene | None
    sweep: SweepResult
    interference: dict[str, dict[str, np.ndarray]]
    cell: Cell | None = None
    phases: tuple[PhaseChoice, ...] = ()
    shifts: tuple[ShiftChoice, ...] = ()


@dataclass(frozen=True)
class RetimeResult:
    """What one retime produced.

    Attributes:
        timing: the new time of every sample, with the districts and their parameters.
        refit: the retimed channels (task channels and redundant joints, or every column).
        output: the retimed cycle on the uniform grid: every joint, then the task channels.
        channels: metrics of the retimed channels.
        joints: metrics of every joint (robot runs), else None.
        limits: a_max, j_max of every measured channel and joint.
        standards: "I", "II", "III" -> verdict and figures ("II" only with a cell to check).
        units: channel or joint name -> "m", "rad" or "" (robot-free columns of unknown unit).
        die_areas_from: "cell" (windows given) or "die_area_x" (found from the stations).
        robot: the robot at its base, or None for a robot-free run.
        roles: its joints' roles, or None.
        ik: the FK check of the output joints, or None.
        collision: standard II's scene, sweep and interference data, or None.
        search: the step-7 choice (its parameters and report), or None when not searched.
        die_move: the largest move inside the die areas per channel and joint, and the limit.
        path_speed: the slowest path speed and the cell's ``min_speed``, or None.
        press_phases: per die area, its line times and its station's press then
            (:class:`~kinetime.cell.phases.DieAreaPhase`); empty without stations.
        dynamics: the joint torques and energy before and after (robot runs whose URDF has
            inertias), else None.
        seconds: compute time per stage [s], and "total".
        warnings: what the user should know about the input (e.g. a CSV rounded so coarsely
            that f2 measures the rounding, :mod:`~kinetime.method.rounding`).
    """

    timing: Timing
    refit: Refit
    output: Trajectory
    channels: Group
    joints: Group | None
    limits: Limits
    standards: dict[str, StandardResult]
    units: dict[str, str]
    die_areas_from: str = "cell"
    robot: Robot | None = None
    roles: Roles | None = None
    ik: IKReport | None = None
    collision: CollisionCheck | None = None
    search: Any = None
    die_move: DieAreaMove | None = None
    path_speed: PathSpeed | None = None
    press_phases: tuple[DieAreaPhase, ...] = ()
    dynamics: Dynamics | None = None
    seconds: dict[str, float] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()

    @property
    def passed(self) -> bool:
        """True when every standard holds, the die areas move within ``max_die_move`` and the
        path within ``min_speed``."""
        within = self.die_move is None or self.die_move.within
        within = within and (self.path_speed is None or self.path_speed.within)
        return within and all(s.passed for s in self.standards.values())

    @property
    def grid(self) -> np.ndarray:
        """The output times [s], shape (n_out,)."""
        return self.output.times
