"""kinetime: local variable-period retiming of cyclic feeder-robot trajectories.

The paper's method is :mod:`kinetime.method` (trajectory, die areas, timing, the periodic
spline, refit, standards, limits); a run is :mod:`kinetime.run` (problem, resolve, pipeline,
result, outputs, job); beside them the robot (:mod:`~kinetime.robot`), the time allocation and
its search (:mod:`~kinetime.allocation`), the cell (:mod:`~kinetime.cell`), the line
(:mod:`~kinetime.line`), the report, the figures and the viewer.
"""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = [
    "DieArea",
    "DistrictParams",
    "KinetimeError",
    "Robot",
    "Trajectory",
    "read_cell",
    "read_trajectory",
    "retime",
]


def __getattr__(name: str):
    if name in ("DieArea", "DistrictParams"):
        from .method import timing

        return getattr(timing, name)
    if name == "KinetimeError":
        from .errors import KinetimeError

        return KinetimeError
    if name == "Robot":
        from .robot.model import Robot

        return Robot
    if name in ("Trajectory", "read_trajectory"):
        from .method import trajectory

        return getattr(trajectory, name)
    if name == "read_cell":
        from .cell.reader import read_cell

        return read_cell
    if name == "retime":
        from .run.pipeline import retime

        return retime
    raise AttributeError(f"module 'kinetime' has no attribute {name!r}")
