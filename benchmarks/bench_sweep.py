"""The standard II sweep of one line period of the shipped example (6215 poses; the robot, two
stations with both dies, two neighbours).

Budget: 1.0 s. Run: python benchmarks/bench_sweep.py
"""

from _common import ROOT, best_of

from kinetime.cell.collision import manager_minimum, sweep
from kinetime.cell.reader import read_cell
from kinetime.cell.scene import build_scene
from kinetime.method.trajectory import read_trajectory
from kinetime.robot.model import Robot
from kinetime.run.pipeline import retime


def main() -> None:
    example = ROOT / "examples" / "feeder5"
    cell = read_cell(example / "cell.toml")
    robot = Robot(ROOT / "robots" / "feeder5.urdf")
    result = retime(read_trajectory(example / "traj.csv"), cell, robot=robot)
    grid = result.grid

    def run():
        scene = build_scene(robot, result.joints.after, cell, cell.line_period)
        return sweep(scene, grid, cell.safety_margin, cell.pairs, cell.line_period)

    seconds = best_of(run, repeat=5)
    swept = run()
    print(
        f"sweep of one line period: {len(grid)} poses, {len(swept.pairs)} body pairs, "
        f"{swept.exact_queries} exact FCL queries: {seconds:.3f} s (budget 1.0 s); "
        f"min clearance {swept.worst.clearance:.4f} m ({swept.worst.a} ~ {swept.worst.b})"
    )

    scene = build_scene(robot, result.joints.after, cell, cell.line_period)
    seconds = best_of(lambda: manager_minimum(scene, grid), repeat=2)
    closest = manager_minimum(scene, grid).min()
    print(
        f"the same poses with coal's broad-phase managers (closest pair only, no per-pair "
        f"table): {seconds:.3f} s; closest {closest:.4f} m"
    )


if __name__ == "__main__":
    main()
