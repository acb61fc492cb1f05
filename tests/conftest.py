"""Shared fixtures: the paper's sampling and a smooth synthetic cycle on it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kinetime.timing import DieArea, DistrictParams
from kinetime.trajectory import Trajectory

ROOT = Path(__file__).resolve().parents[1]

#: The paper's case (METHOD.md): n_M, P_M, windows, P_S and its district parameters.
N_PAPER = 4097
P_M_PAPER = 3.75
P_S_PAPER = 5.6881
WINDOWS_PAPER = [DieArea(531, 1846), DieArea(2306, 3552)]
PARAMS_PAPER = [DistrictParams(0.0, 3.2, 8.0, 8.0, 200), DistrictParams(0.0, 1.0, 8.0, 8.0, 0)]


def smooth_cycle(n: int = N_PAPER, period: float = P_M_PAPER, channels: int = 6) -> Trajectory:
    """A smooth periodic cycle of a few harmonics per channel, moving at every district end."""
    t = np.arange(n) * (period / n)
    w = 2 * np.pi / period
    cols = []
    for c in range(channels):
        cols.append(
            0.8 * np.sin(w * t + 0.3 * c)
            + 0.25 * np.sin(2 * w * t + 1.0 + c)
            + 0.05 * np.cos(3 * w * t + 0.5 * c)
        )
    return Trajectory(period / n, tuple(f"c{c}" for c in range(channels)), np.column_stack(cols))


@pytest.fixture
def paper_cycle() -> Trajectory:
    return smooth_cycle()
