"""Shared fixtures (the helpers they use live in ``helpers.py``)."""

from __future__ import annotations

import pytest
from helpers import smooth_cycle

from kinetime.method.trajectory import Trajectory


@pytest.fixture
def paper_cycle() -> Trajectory:
    return smooth_cycle()
