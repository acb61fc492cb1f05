"""A CSV written with too few digits: its rounding alone gives a jerk as large as the motion's,
and the retime says so (a newcomer's 6-decimal UR10 cycle failed standard I on rounding)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import PAPER_CELL, smooth_cycle

from kinetime import read_trajectory, retime
from kinetime.cell.reader import parse_cell
from kinetime.cell.toml import tomllib
from kinetime.method.rounding import jerk_floor, rounding_step
from kinetime.method.trajectory import Trajectory


def test_the_step_a_column_was_written_to():
    x = np.round(np.sin(np.linspace(0, 6, 500)), 6)
    assert rounding_step(x) == 1e-6
    assert rounding_step(np.round(x, 2)) == 1e-2
    assert rounding_step(np.sin(np.linspace(0, 6, 500))) == 0.0
    assert rounding_step(np.full(10, 0.123)) == 0.0


def test_the_jerk_floor_by_hand():
    # RMS of uniform rounding q/sqrt(12); the third difference of white noise: sqrt(20) x that
    assert jerk_floor(1e-6, 1e-3) == pytest.approx(1e-6 / np.sqrt(12) * np.sqrt(20) / 1e-9)
    noise = np.random.default_rng(0).uniform(-0.5e-6, 0.5e-6, 200_000)
    third = np.diff(noise, 3) / 1e-3**3
    assert np.sqrt(np.mean(third**2)) == pytest.approx(jerk_floor(1e-6, 1e-3), rel=0.02)


@pytest.mark.parametrize(("digits", "warned"), [(6, True), (12, False)])
def test_a_coarse_csv_is_named_in_a_warning(tmp_path, digits, warned):
    cycle = smooth_cycle(channels=2)
    written = Trajectory(cycle.dt, cycle.names, np.round(cycle.values, digits))
    path = tmp_path / "traj.csv"
    rows = ["t," + ",".join(written.names)] + [
        f"{k * written.dt:.12f}," + ",".join(f"{v:.{digits}f}" for v in row)
        for k, row in enumerate(written.values)
    ]
    path.write_text("\n".join(rows) + "\n")
    result = retime(read_trajectory(path), parse_cell(tomllib.loads(PAPER_CELL)))
    assert bool(result.warnings) == warned
    if warned:
        assert all("rounded to about 1e-06" in w for w in result.warnings)
        assert {w.split("'")[1] for w in result.warnings} == {"c0", "c1"}
