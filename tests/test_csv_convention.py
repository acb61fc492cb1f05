"""The trajectory CSV conventions the README states: t need not start at 0, rows are samples."""

import numpy as np

from kinetime.method.trajectory import read_trajectory


def test_t_may_start_anywhere_only_its_step_counts(tmp_path):
    n, dt = 40, 0.01
    values = np.sin(2 * np.pi * np.arange(n) / n)
    for t0, name in ((0.0, "a.csv"), (7.3, "b.csv")):
        rows = "\n".join(f"{t0 + k * dt:.6f},{v:.12g}" for k, v in enumerate(values))
        (tmp_path / name).write_text("t,x\n" + rows + "\n")
    a, b = read_trajectory(tmp_path / "a.csv"), read_trajectory(tmp_path / "b.csv")
    assert abs(a.dt - dt) < 1e-12 and abs(b.dt - dt) < 1e-12  # the offset 7.3 s is dropped
    assert np.array_equal(a.values, b.values)
    assert b.times[0] == 0.0 and b.times[5] == 5 * b.dt  # row k (0-based) is at k t_M
    assert b.column("x")[5] == float(f"{values[5]:.12g}")
