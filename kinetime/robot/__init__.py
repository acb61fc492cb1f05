"""The robot stage: a URDF as a Pinocchio model (:mod:`.model`), the task forms (:mod:`.tasks`),
the joints' roles in a retime (:mod:`.roles`) and the numerical IK of the solved joints
(:mod:`.ik`)."""

from .model import Joint, Robot
from .roles import Roles, resolve_roles
from .tasks import Task, make_task

__all__ = ["Joint", "Robot", "Roles", "Task", "make_task", "resolve_roles"]
