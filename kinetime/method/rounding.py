"""Is the trajectory CSV written with enough digits? A column rounded to a step ``q`` carries a
rounding error of RMS ``q / sqrt(12)``, and jerk, a third derivative, multiplies that by about
``sqrt(20) / t_M^3`` (the third difference of white noise): at 1 ms and 6 decimals that is over
1000 units/s^3, as much as a whole feeder's motion. f2 and the sharpness of standard I then
measure the rounding, not the motion. The retime says so, naming the columns and the fix.
"""

from __future__ import annotations

import numpy as np

#: Warn when the rounding's jerk is above this share of the column's f2.
FLOOR_SHARE = 0.1


def rounding_step(column: np.ndarray) -> float:
    """The decimal step a column was written to: the largest ``10**-k`` (k = 0..15) of which
    every value is a whole multiple (within a thousandth of the step); 0 when none is (a column
    written with more digits, or a constant one)."""
    column = np.asarray(column, dtype=float)
    if not len(column) or np.all(column == column[0]):
        return 0.0
    for k in range(16):
        step = 10.0**-k
        units = column / step
        if np.all(np.abs(units - np.round(units)) <= 1e-3) and np.abs(units).max() < 2**52:
            return step
    return 0.0


def jerk_floor(step: float, dt: float) -> float:
    """The RMS jerk that rounding to ``step`` alone gives at sample interval ``dt``."""
    return step / np.sqrt(12.0) * np.sqrt(20.0) / dt**3


def rounding_warnings(trajectory, problem) -> list[str]:
    """One line per input column (not a still one) whose rounding's jerk is over FLOOR_SHARE of
    its f2."""
    names = list(problem.channels) + list(problem.joint_names)
    still = problem.metrics.still
    out = []
    for k, name in enumerate(trajectory.names):
        if name not in names or still[names.index(name)]:  # a still column is noise anyway
            continue
        f2 = float(problem.metrics.f2[names.index(name)])
        step = rounding_step(trajectory.values[:, k])
        floor = jerk_floor(step, trajectory.dt)
        if f2 > 0 and step > 0 and floor > FLOOR_SHARE * f2:
            out.append(
                f"column {name!r} is rounded to about {step:.1g}: that alone gives an RMS jerk of "
                f"{floor:.3g} against its f2 of {f2:.3g}, so f2 and standard I's sharpness "
                "measure the rounding; write the CSV with more digits (e.g. 12 significant)"
            )
    return out
