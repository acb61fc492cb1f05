"""Task forms: which tool channels are retimed and how they follow from a tool pose.

One class per form, each deriving from :class:`Task` (values, error, Jacobian rows, differences)
and registered in :data:`FORMS`; :func:`make_task` picks the form that accepts the channel names.
A new form is one module plus one line here.

- ``position`` (:mod:`.position`): ``x, y, z`` (or some) [m].
- ``planar`` (:mod:`.planar`): positions and one angle about the plane's normal [rad].
- ``full`` (:mod:`.full`): positions and the orientation, retimed as a rotation vector relative
  to the cycle's reference orientation (``rx, ry, rz``), read and written as ``roll, pitch, yaw``.
"""

from __future__ import annotations

from ...errors import RobotError
from .base import ANGLE, POSITION, TASK_CHANNELS, Task
from .full import FullTask
from .planar import PLANES, PlanarTask
from .position import PositionTask

#: Every task form by name; :func:`make_task` tries them in this order.
FORMS: dict[str, type[Task]] = {
    "position": PositionTask,
    "planar": PlanarTask,
    "full": FullTask,
}


def make_task(channels: tuple[str, ...] | list[str], planar_axis: int = -1) -> Task:
    """The task of CSV column names (a subset of TASK_CHANNELS, any order).

    Args:
        channels: the names.
        planar_axis: the world axis (0 x, 1 y, 2 z) a planar task turns about; -1: its angle's.

    Raises:
        RobotError: an unknown name, or a set no form accepts (listing what the forms accept).
    """
    unknown = [c for c in channels if c not in TASK_CHANNELS]
    if unknown:
        raise RobotError(
            f"task channel {unknown[0]!r} is unknown; task channels are {', '.join(TASK_CHANNELS)}",
            "--task",
        )
    ordered = tuple(c for c in TASK_CHANNELS if c in channels)
    for form in FORMS.values():
        task = form.from_names(ordered, planar_axis)
        if task is not None:
            return task
    raise RobotError(
        f"task {','.join(ordered)} fits no task form; give "
        + "; or ".join(form.accepts for form in FORMS.values()),
        "--task",
    )


__all__ = [
    "ANGLE",
    "FORMS",
    "PLANES",
    "POSITION",
    "TASK_CHANNELS",
    "FullTask",
    "PlanarTask",
    "PositionTask",
    "Task",
    "make_task",
]
