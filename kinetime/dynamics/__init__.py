"""Joint torques, torque limits and energy per cycle (Pinocchio's RNEA from the URDF's
inertias, with the cell's payload): the model (:mod:`.model`), the batched RNEA
(:mod:`.torques`), a cycle's torques (:mod:`.profile`), its work (:mod:`.energy`), the torque
limits and standard III's effort check (:mod:`.effort`), the stage of a retime
(:mod:`.stage`) and its result (:mod:`.result`)."""

from .effort import effort_check, effort_limits
from .energy import Energy, cycle_energy
from .model import dynamic_model, has_inertia, payload_inertia
from .profile import TorqueProfile, carried_mask, torque_profile
from .result import Dynamics
from .stage import cycle_dynamics
from .torques import joint_torques

__all__ = [
    "Dynamics",
    "Energy",
    "TorqueProfile",
    "carried_mask",
    "cycle_dynamics",
    "cycle_energy",
    "dynamic_model",
    "effort_check",
    "effort_limits",
    "has_inertia",
    "joint_torques",
    "payload_inertia",
    "torque_profile",
]
