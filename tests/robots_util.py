"""Helpers for robot tests: other people's URDFs and smooth joint-space cycles."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import numpy as np

from kinetime.trajectory import Trajectory, write_trajectory


def example_robot_data(relative: str) -> Path:
    """A URDF shipped by the example-robot-data package, found through its file list."""
    dist = importlib.metadata.distribution("example-robot-data")
    for f in dist.files or ():
        if str(f).replace("\\", "/").endswith(relative):
            return Path(dist.locate_file(f))
    raise FileNotFoundError(relative)


def joint_cycle(names, centre, amplitude, n=1200, period=2.4, phases=None) -> Trajectory:
    """A smooth periodic joint-space cycle: centre + amplitude * (sin + harmonic) per joint."""
    t = np.arange(n) * period / n
    w = 2 * np.pi / period
    phases = np.arange(len(names)) * 0.7 if phases is None else phases
    cols = [
        c + a * (np.sin(w * t + p) + 0.3 * np.sin(2 * w * t + 2 * p))
        for c, a, p in zip(centre, amplitude, phases, strict=True)
    ]
    return Trajectory(period / n, tuple(names), np.column_stack(cols))


def write_case(folder: Path, traj: Trajectory, cell: str) -> Path:
    path = folder / "traj.csv"
    write_trajectory(path, traj)
    (folder / "cell.toml").write_text(cell)
    return path
