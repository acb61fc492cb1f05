"""The figures' drawing time: this tree's matplotlib Axes against another tree's (the baseline).

The shipped example's four figures (``robots/feeder5.urdf examples/feeder5/traj.csv``) are
specified once here (:func:`~kinetime.plots.figure_specs`: plain arrays, pickled), then drawn to
PNG content by each tree's :func:`~kinetime.plots.render` in fresh processes, runs interleaved
(A B A B ...) so a busy machine slows both alike. With ``--arm NAME`` the figures are a real
arm's (``benchmarks/real_arms``, see bench_real_arms.py: run make_cycles.py once first), each
tree retiming it and specifying its own (what a tree draws is part of what it costs), and each
tree drawing its own. Each process reports

- ``cold``: importing ``kinetime.plots`` (matplotlib) and drawing the four figures once, as a
  ``kinetime retime`` run pays it;
- ``warm``: the best of ``--repeat`` further drawings of the four (matplotlib's own time);

each as wall-clock and CPU time [s]. With ``--e2e`` it also times whole ``kinetime retime`` runs
with figures (of the example, or of ``--arm``), fresh processes interleaved the same way: wall,
CPU (the process's user + system: less moved by a busy machine than the wall) and report.json's
``timing.total`` (the compute), and the wall outside the compute.

Run from the repository root: ``python benchmarks/bench_figures.py BASE_TREE [--runs 5]
[--repeat 3] [--e2e] [--arm tiago]`` (BASE_TREE: a checkout holding ``kinetime/``, e.g.
``git worktree add ../base HEAD~5``).
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import ROOT

EXAMPLE = [str(ROOT / "robots" / "feeder5.urdf"), str(ROOT / "examples" / "feeder5" / "traj.csv")]
ARMS = ROOT / "benchmarks" / "real_arms"

#: In a fresh process of one tree: ``kinetime retime`` of the arguments argv[2:] (a real arm
#: in its cell), its figures' specs pickled into argv[1], their Axes counted on stdout.
ARM_SPECS = """
import pickle, sys
from kinetime.cli import build_parser
from kinetime.plots import figure, figure_specs
from kinetime.run.job import job_from_args
args = build_parser().parse_args(["retime", *sys.argv[2:]])
specs = figure_specs(job_from_args(args).run(lambda m: None))
open(sys.argv[1], "wb").write(pickle.dumps(specs))
print(sum(len(figure(spec).axes) for spec in specs))
"""


def arm_inputs(name: str) -> list[str]:
    """``kinetime retime``'s inputs of the real arm ``name`` in its cell (``real_arms/``)."""
    sys.path.insert(0, str(ARMS))
    import make_cycles

    urdf, here = make_cycles.ARMS[name].urdf, str(ARMS)
    inputs = [f"{here}/robots/{urdf}", f"{here}/{name}.csv", "--cell", f"{here}/{name}.toml"]
    return [*inputs, "--package-dir", f"{here}/robots"]


#: In a fresh process: the cold and the warm drawing of the pickled specs, as JSON on stdout.
DRAW = """
import json, pickle, sys, time
wall, cpu = time.perf_counter(), time.process_time()
from kinetime.plots import render
specs = pickle.loads(open(sys.argv[1], "rb").read())
sizes = [len(render(spec)) for spec in specs]
cold = (time.perf_counter() - wall, time.process_time() - cpu)
warm = []
for _ in range(int(sys.argv[2])):
    wall, cpu = time.perf_counter(), time.process_time()
    for spec in specs:
        render(spec)
    warm.append((time.perf_counter() - wall, time.process_time() - cpu))
print(json.dumps({"cold": cold, "warm": min(warm), "bytes": sum(sizes)}))
"""


def make_specs(path: Path) -> int:
    """Retime the example here and pickle its figures' specs into ``path``; their count."""
    from kinetime.cell import read_cell
    from kinetime.method.trajectory import read_trajectory
    from kinetime.plots import figure_specs
    from kinetime.run.pipeline import retime

    example = ROOT / "examples" / "feeder5"
    result = retime(
        read_trajectory(example / "traj.csv"),
        read_cell(example / "cell.toml"),
        robot=ROOT / "robots" / "feeder5.urdf",
    )
    specs = figure_specs(result)
    path.write_bytes(pickle.dumps(specs))
    return len(specs)


def arm_specs(tree: Path, name: str, path: Path) -> int:
    """Retime the real arm ``name`` with ``tree`` and pickle its figures' specs into ``path``;
    their Axes in all."""
    env = {**os.environ, "PYTHONPATH": str(tree), "MPLBACKEND": "Agg"}
    args = [*arm_inputs(name), "--out", f"{path}.out"]
    command = [sys.executable, "-c", ARM_SPECS, str(path), *args]
    proc = subprocess.run(command, cwd=path.parent, env=env, capture_output=True, text=True)
    if proc.returncode:
        raise SystemExit(f"{tree}: {name}: {proc.stderr.strip().splitlines()[-1]}")
    return int(proc.stdout)


def draw(tree: Path, specs: Path, repeat: int) -> dict:
    """One fresh process of ``tree`` drawing ``specs``: its cold and warm times."""
    env = {**os.environ, "PYTHONPATH": str(tree), "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, "-c", DRAW, str(specs), str(repeat)],
        cwd=specs.parent,  # not this tree: ``-c`` puts the working folder first on the path
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(proc.stdout)


def retime_run(tree: Path, out: Path, arm: str | None = None) -> tuple[float, float, float]:
    """One fresh ``kinetime retime`` with figures from ``tree`` (``cli.command``, the console
    script's entry), of the example or of the real arm ``arm`` in its cell: wall, CPU (the
    child's user + system) and report.json's ``timing.total`` [s]."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    main = "from kinetime.cli import command; command()"  # as the console script runs it
    inputs = EXAMPLE if arm is None else arm_inputs(arm)
    command = [sys.executable, "-c", main, "retime", *inputs, "-q", "--out", str(out)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command, cwd=out.parent, env=env, capture_output=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    total = json.loads((out / "report.json").read_text())["timing"]["total"]
    return wall, cpu, total


def _line(name: str, new: list[float], old: list[float]) -> str:
    a, b = statistics.median(new), statistics.median(old)
    unit = "MB" if name == "PNG MB" else "s"
    return f"{name:<16} new {a:6.3f} {unit}  base {b:6.3f} {unit}  new/base {a / b:5.2f}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("base", type=Path, help="the baseline: a checkout holding kinetime/")
    parser.add_argument("--runs", type=int, default=5, help="fresh processes per side")
    parser.add_argument("--repeat", type=int, default=3, help="warm drawings per process")
    parser.add_argument("--e2e", action="store_true", help="also time whole retime runs")
    parser.add_argument("--arm", help="a real arm's figures (tiago, pr2, talos, ur10)")
    parser.add_argument("--no-draw", action="store_true", help="only the --e2e runs")
    args = parser.parse_args(argv)
    trees = {"new": ROOT, "base": args.base.resolve()}
    with tempfile.TemporaryDirectory() as tmp:
        specs = {side: Path(tmp) / f"specs-{side}.pickle" for side in trees}
        if args.arm is None:
            print(f"{make_specs(specs['new'])} figures of the example", end="")
            specs["base"] = specs["new"]
        else:
            axes = {side: arm_specs(tree, args.arm, specs[side]) for side, tree in trees.items()}
            print(f"{args.arm}'s figures: {axes['new']} Axes new, {axes['base']} base", end="")
        print(f"; {args.runs} runs a side, interleaved")
        times: dict[str, dict[str, list[float]]] = {side: {} for side in trees}
        for _ in range(0 if args.no_draw else args.runs):
            for side, tree in trees.items():  # A B A B ...
                got = draw(tree, specs[side], args.repeat)
                for key in ("cold", "warm"):
                    for clock, value in zip(("wall", "cpu"), got[key], strict=True):
                        times[side].setdefault(f"{key} {clock}", []).append(value)
                times[side].setdefault("PNG MB", []).append(got["bytes"] / 1e6)
        if args.e2e:
            for k in range(args.runs):
                for side, tree in trees.items():
                    got = retime_run(tree, Path(tmp) / f"{side}{k}", args.arm)
                    for key, value in zip(
                        ("retime wall", "retime cpu", "compute"), got, strict=True
                    ):
                        times[side].setdefault(key, []).append(value)
                    times[side].setdefault("wall - compute", []).append(got[0] - got[2])
    for key in times["new"]:
        print(_line(key, times["new"][key], times["base"][key]))
    print("(medians over the runs; new/base < 1: this tree is faster)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
