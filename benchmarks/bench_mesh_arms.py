"""Example-robot-data arms with collision meshes in a cell of two presses and two neighbours.

Target: timing.total at most 3 s per arm (tune off: the given district parameters), the minimum
clearance equal (1 mm) to an exhaustive exact-mesh sweep (tests/test_mesh_sweep.py checks that).
Also: mesh dies (a few thousand triangles each) against box dies. Run:
python benchmarks/bench_mesh_arms.py [arm ...]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import mesh_cell

from kinetime.run.pipeline import retime


def run(name: str, dies: str, folder: Path, n: int = 3000) -> tuple[dict, dict]:
    robot, traj, cell = mesh_cell.case(name, n, dies, folder)
    start, cpu = time.perf_counter(), time.process_time()
    res = retime(traj, cell, robot=robot)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    swept = res.collision.sweep
    counts = {"queries": swept.exact_queries, "mesh_queries": swept.mesh_queries}
    return res.seconds | {"wall": wall, "cpu": cpu}, res.standards["II"].figures | counts


def main(names: list[str]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            for dies in ("box", "mesh"):
                sec, fig = run(name, dies, Path(tmp))
                stages = ", ".join(f"{k} {v:.2f}" for k, v in sec.items() if v >= 0.01)
                print(
                    f"{name:6s} {dies:4s} dies: timing.total {sec['total']:.2f} s; min clearance "
                    f"{fig['min_clearance']:.4f} m {fig['pair']}; {fig['queries']} FCL queries "
                    f"({fig['mesh_queries']} on meshes)"
                    f"\n    {stages}"
                )


if __name__ == "__main__":
    main(sys.argv[1:] or ["ur5", "xarm7"])
