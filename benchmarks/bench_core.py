"""The core retime (allocation, refit, resampling, metrics) of 4097 samples x 6 channels.

Each run retimes a cycle of its own (the values moved by 1e-9 per run), so what is timed is the
work, never a result kept from an earlier run of the same input. Budget: 50 ms. Run: python
benchmarks/bench_core.py
"""

import itertools

import numpy as np
from _common import best_of

from kinetime.method.timing import DieArea, DistrictParams
from kinetime.method.trajectory import Trajectory
from kinetime.run.pipeline import retime


def cycle() -> Trajectory:
    n, period = 4097, 3.75
    t = np.arange(n) * period / n
    w = 2 * np.pi / period
    cols = [np.sin(w * t + c) + 0.3 * np.sin(2 * w * t + 1 + c) for c in range(6)]
    return Trajectory(period / n, tuple(f"c{c}" for c in range(6)), np.column_stack(cols))


def main() -> None:
    traj = cycle()
    windows = [DieArea(531, 1846), DieArea(2306, 3552)]
    params = [DistrictParams(0, 3.2, 8, 8, 200), DistrictParams(0, 1.0, 8, 8, 0)]

    shifts = itertools.count(1)

    def run():
        moved = Trajectory(traj.dt, traj.names, traj.values + 1e-9 * next(shifts))
        return retime(moved, line_period=5.6881, die_areas=windows, districts=params, tune=False)

    seconds = best_of(run)
    print(f"core retime, 4097 samples x 6 channels: {seconds * 1e3:.1f} ms (budget 50 ms)")


if __name__ == "__main__":
    main()
