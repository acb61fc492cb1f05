"""What the dynamics stage finds: :class:`Dynamics`, the torques and the work of the original
and of the retimed cycle, with the torque limits; ``as_dict`` is report.json's ``dynamics``."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..cell.model import Payload
from .energy import Energy
from .profile import TorqueProfile


@dataclass(frozen=True)
class Dynamics:
    """Joint torques and energy of one retime, before and after.

    Attributes:
        names: the joints, in the robot's order.
        before: the original cycle's torques (over P_M, on the input's sample grid).
        after: the retimed cycle's (over P_S, on the output grid).
        energy_before, energy_after: each cycle's work.
        effort: joint -> torque limit [N m or N] (inf: none).
        effort_from: joint -> "URDF", "joint_limits.yaml" or "none".
        units: each joint's torque unit: "N m" (revolute, continuous) or "N" (prismatic).
        payload: what the tool carries (None: nothing).
    """

    names: tuple[str, ...]
    before: TorqueProfile
    after: TorqueProfile
    energy_before: Energy
    energy_after: Energy
    effort: dict[str, float]
    effort_from: dict[str, str]
    units: tuple[str, ...]
    payload: Payload | None = None

    def exceeds(self, profile: TorqueProfile) -> np.ndarray:
        """Which joints' peak |tau| in ``profile`` (:attr:`before` or :attr:`after`) is above
        their limit, shape (n_joints,) bool."""
        return profile.peak() > np.array([self.effort[n] for n in self.names])

    @property
    def original_exceeds(self) -> list[str]:
        """The joints whose original peak |tau| already exceeds their limit."""
        return [n for n, x in zip(self.names, self.exceeds(self.before), strict=True) if x]

    def as_dict(self) -> dict:
        """report.json's ``dynamics``: per joint, the torques [N m or N], their times [s], the
        limit and the work [J]; the cycle's energy [J] and mean power [W]; the payload."""
        b, a, eb, ea = self.before, self.after, self.energy_before, self.energy_after
        figures = {
            "tau_peak_before": b.peak(),
            "tau_peak_time_before": b.peak_time(),
            "tau_peak_after": a.peak(),
            "tau_peak_time_after": a.peak_time(),
            "tau_rms_before": b.rms(),
            "tau_rms_after": a.rms(),
            "work_before": eb.work,
            "work_after": ea.work,
            "positive_work_before": eb.positive,
            "positive_work_after": ea.positive,
            "mean_power_before": eb.mean_power,
            "mean_power_after": ea.mean_power,
        }
        joints = {}
        was, now = self.exceeds(b), self.exceeds(a)
        for i, name in enumerate(self.names):
            limit = self.effort[name]
            entry = {key: float(v[i]) for key, v in figures.items()}
            entry["effort"] = limit if math.isfinite(limit) else None
            entry["effort_from"] = self.effort_from[name]
            entry["unit"] = self.units[i]
            entry["original_exceeds"], entry["retimed_exceeds"] = bool(was[i]), bool(now[i])
            joints[name] = entry
        return {
            "joints": joints,
            "energy_per_cycle": _energy(eb, ea, "total"),
            "positive_energy_per_cycle": _energy(eb, ea, "positive_total"),
            "mean_power": {"before": eb.total / eb.period, "after": ea.total / ea.period},
            "original_exceeds": self.original_exceeds,
            "payload": None if self.payload is None else _payload(self.payload),
        }


def _energy(before: Energy, after: Energy, attr: str) -> dict:
    return {"before": getattr(before, attr), "after": getattr(after, attr)}


def _payload(p: Payload) -> dict:
    return {
        "mass": p.mass,
        "com": list(p.com),
        "inertia": None if p.inertia is None else [list(r) for r in p.inertia],
        "box": None if p.box is None else list(p.box),
        "carried": None if p.carried is None else [list(w) for w in p.carried],
    }
