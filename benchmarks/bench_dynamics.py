"""What the dynamics stage (joint torques by the batched RNEA, energy, the effort check) adds to
a retime's compute: press7, press7 with its payload, and example-robot-data's UR10 and TIAGo in
their press cells (``real_arms/``), each retimed in this process with the stage on and off
(``pipeline._dynamics`` replaced by one returning None), alternately, best of ``REPEAT``.
Prints a Markdown table: the compute with and without, the stage's own lap, the samples it
evaluates. Run from the repository root:
python benchmarks/real_arms/make_cycles.py && python benchmarks/bench_dynamics.py
"""

from __future__ import annotations

import sys
from unittest import mock

from _common import ROOT

from kinetime.cell import read_cell
from kinetime.method.trajectory import read_trajectory
from kinetime.run import pipeline

REPEAT = 3
ARMS = ROOT / "benchmarks" / "real_arms"
CASES = {
    "press7": (ROOT / "robots/press7.urdf", ROOT / "examples/press7/traj.csv", None),
    "press7 + 30 kg": (
        ROOT / "robots/press7.urdf",
        ROOT / "examples/press7/traj.csv",
        ROOT / "examples/press7_payload/cell.toml",
    ),
    "ur10": (ARMS / "robots/ur_description/urdf/ur10_robot.urdf", ARMS / "ur10.csv", None),
    "tiago": (ARMS / "robots/tiago_description/robots/tiago.urdf", ARMS / "tiago.csv", None),
}


def run(urdf, traj_path, cell_path, dynamics: bool):
    traj = read_trajectory(traj_path)
    default = traj_path.parent / "cell.toml"
    cell = read_cell(
        cell_path or (default if default.is_file() else ARMS / f"{traj_path.stem}.toml")
    )
    dirs = (ARMS / "robots",)
    if dynamics:
        return pipeline.retime(traj, cell, robot=urdf, package_dirs=dirs)
    with mock.patch.object(pipeline, "_dynamics", lambda *_a: None):
        return pipeline.retime(traj, cell, robot=urdf, package_dirs=dirs)


def main(names: list[str]) -> None:
    print(
        "| case | samples (before, after) | compute on [s] | compute off [s] | dynamics lap [s] |"
    )
    print("|---|---|---|---|---|")
    for name in names:
        on, off, lap = [], [], []
        for _ in range(REPEAT):
            with_ = run(*CASES[name], dynamics=True)
            on.append(with_.seconds["total"])
            lap.append(with_.seconds["dynamics"])
            off.append(run(*CASES[name], dynamics=False).seconds["total"])
        dyn = with_.dynamics
        samples = "-" if dyn is None else f"{len(dyn.before.times)}, {len(dyn.after.times)}"
        print(
            f"| {name} | {samples} | {min(on):.3f} | {min(off):.3f} | {min(lap):.4f} |", flush=True
        )


if __name__ == "__main__":
    main(sys.argv[1:] or list(CASES))
