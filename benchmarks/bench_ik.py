"""Numerical IK of feeder5 for 6000 samples along a smooth path (warm-started, batched).

Budget: 0.3 s. Run: python benchmarks/bench_ik.py
"""

import numpy as np
from _common import ROOT, best_of

from kinetime.robot.ik import IKSolver
from kinetime.robot.model import Robot


def main() -> None:
    robot = Robot(ROOT / "robots" / "feeder5.urdf")
    task = robot.default_task()
    n = 6000
    t = np.linspace(0, 1, n, endpoint=False)
    q = np.column_stack(
        [
            2.0 + 0.3 * np.sin(2 * np.pi * t),
            2.3 + 0.5 * np.sin(2 * np.pi * t),
            0.5 + 0.2 * np.cos(2 * np.pi * t),
            -0.4 + 0.3 * np.sin(4 * np.pi * t),
            0.3 * np.cos(2 * np.pi * t),
        ]
    )
    targets = robot.task_values(q, task)
    solver = IKSolver(robot, task, ("D1", "R2", "R5"))
    seeds = np.roll(q, 1, axis=0)  # warm start: the previous sample's solution
    seeds[:, [2, 4]] = q[:, [2, 4]]
    seconds = best_of(lambda: solver.solve(targets, seeds, t), repeat=5)
    res = solver.solve(targets, seeds, t)
    print(
        f"IK of feeder5, {n} samples warm-started from the previous one: {seconds:.3f} s "
        f"({res.iterations} iterations, max residual {res.residual.max():.1e}; budget 0.3 s)"
    )
    start = robot.mid_values()
    fixed = np.full_like(q, np.nan)
    fixed[:, [2, 4]] = q[:, [2, 4]]
    seconds = best_of(lambda: solver.solve_path(targets, fixed, start, t), repeat=5)
    print(f"IK of feeder5, {n} samples with no seeds (continuation + batch): {seconds:.3f} s")


if __name__ == "__main__":
    main()
