"""kinetime: local variable-period retiming of cyclic feeder-robot trajectories.

The pipeline: read (:mod:`~kinetime.trajectory`), robot (:mod:`~kinetime.robot`), timing
(:mod:`~kinetime.timing`), refit (:mod:`~kinetime.refit`), IK (:mod:`~kinetime.robot.ik`),
search (:mod:`~kinetime.allocation.search`), standards (:mod:`~kinetime.standards`,
:mod:`~kinetime.cell.collision`).
Heavy libraries load only when a stage needs them.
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
        from . import timing

        return getattr(timing, name)
    if name == "KinetimeError":
        from .errors import KinetimeError

        return KinetimeError
    if name == "Robot":
        from .robot.model import Robot

        return Robot
    if name in ("Trajectory", "read_trajectory"):
        from . import trajectory

        return getattr(trajectory, name)
    if name == "read_cell":
        from .cell.reader import read_cell

        return read_cell
    if name == "retime":
        from .pipeline import retime

        return retime
    raise AttributeError(f"module 'kinetime' has no attribute {name!r}")
