"""Mechanical work per cycle: per joint, the integral of |tau q'| over the cycle (what the drive
delivers, braking counted as work too) and of its positive part (motoring only: what a drive
without regeneration draws), and the mean power."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .profile import TorqueProfile


@dataclass(frozen=True)
class Energy:
    """One cycle's work per joint.

    Attributes:
        work: int |tau q'| dt per joint [J], shape (n_joints,).
        positive: int max(tau q', 0) dt per joint [J], shape (n_joints,).
        period: the cycle [s].
    """

    work: np.ndarray
    positive: np.ndarray
    period: float

    @property
    def total(self) -> float:
        """Every joint's work [J]."""
        return float(self.work.sum())

    @property
    def positive_total(self) -> float:
        """Every joint's motoring work [J] (no joint's braking paying for another's)."""
        return float(self.positive.sum())

    @property
    def mean_power(self) -> np.ndarray:
        """work / period per joint [W], shape (n_joints,)."""
        return self.work / self.period


def cycle_energy(profile: TorqueProfile) -> Energy:
    """The work of one cycle of ``profile`` (the periodic rectangle rule on its uniform
    grid: the trapezoid rule of a periodic integrand)."""
    power = profile.power
    return Energy(
        np.abs(power).sum(axis=0) * profile.step,
        np.maximum(power, 0.0).sum(axis=0) * profile.step,
        profile.period,
    )
