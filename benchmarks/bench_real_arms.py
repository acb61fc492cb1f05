"""Real arms in press cells written as TOML files (``real_arms/``), as a newcomer writes them
from the README: example-robot-data's TIAGo (torso and arm), PR2 (torso and left arm), Talos
(left arm) and UR10, each picking a part in press-1 and placing it in press-2 (two crank presses
with moving upper dies, ``phase_deg = "auto"``, a neighbour), a line of two of them, and a
newcomer's line of a Panda and a Kinova (``real_arms/line_panda_kinova.toml``).

Per arm it prints the line period, the compute (report.json ``timing.total`` and its stages)
and the whole command's wall time (the figures included); for the line, its wall time against
its slowest robot alone, and against its robots' commands alone run side by side (at once, one
process each, on the cores the line has): what two robots cost on those cores with no line work
at all. Targets: compute at most half the line period, the command within one line period, the
line within 1.3x its slowest robot alone (the line at 12 s, where no offset keeps the two PR2s
clear, and at 20 s, where one does). Run from the repository root:
python benchmarks/real_arms/make_cycles.py && python benchmarks/bench_real_arms.py [arm ...]
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import tomllib

HERE = Path(__file__).resolve().parent / "real_arms"
sys.path.insert(0, str(HERE))

import make_cycles  # noqa: E402

ROBOTS = HERE / "robots"
#: The lines: two PR2s over three presses at 12 s (no offset keeps them clear) and at 20 s, and
#: a newcomer's Panda and Kinova over three presses at 14 s.
LINES = (HERE / "line.toml", HERE / "line_20s.toml", HERE / "line_panda_kinova.toml")


def kinetime(args: list[str]) -> tuple[float, int, str, float]:
    """Run ``kinetime ARGS`` in a fresh process: wall [s], exit code, stderr's last line, and
    the CPU time of it and its workers (user + system) [s]."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(["kinetime", *args], capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    tail = (done.stderr.strip().splitlines() or [""])[-1]
    return wall, done.returncode, tail, cpu


def side_by_side(commands: list[list[str]]) -> tuple[float, list[int]]:
    """Every ``kinetime ARGS`` of ``commands`` started at once: the wall time until the last
    ends [s], and their exit codes."""
    start = time.perf_counter()
    running = [
        subprocess.Popen(["kinetime", *a], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        for a in commands
    ]
    codes = [process.wait() for process in running]
    return time.perf_counter() - start, codes


def arm(name: str, out: Path) -> dict:
    """One arm's retime in its cell: the figures of one row."""
    a = make_cycles.ARMS[name]
    cell = HERE / f"{name}.toml"
    args = ["retime", str(ROBOTS / a.urdf), str(HERE / f"{name}.csv"), "--cell", str(cell)]
    wall, code, tail, _ = kinetime([*args, "--package-dir", str(ROBOTS), "--out", str(out), "-q"])
    if not (out / "report.json").exists():
        raise SystemExit(f"{name}: exit {code}: {tail}")
    report = json.loads((out / "report.json").read_text())
    period = tomllib.loads(cell.read_text())["line_period"]
    return {
        "name": name,
        "period": period,
        "wall": wall,
        "exit": code,
        "tail": tail,
        "timing": report["timing"],
        "passed": report.get("passed"),
    }


def line(path: Path, out: Path) -> dict:
    """The line of two arms, each of its robots alone in the cell the line gives it, and those
    commands side by side."""
    spec = tomllib.loads(path.read_text())
    alone, commands = {}, []
    for robot in spec["robots"]:  # its URDF found from the line file (a path or package://)
        traj = (path.parent / robot["trajectory"]).resolve()
        args = ["retime", str(traj), "--cell", str(path), "--robot", robot["name"]]
        folder = out / f"alone-{robot['name']}"
        args += ["--package-dir", str(ROBOTS), "--out", str(folder), "-q"]
        alone[robot["name"]] = kinetime(args)
        commands.append(args)
    both, codes = side_by_side(commands)
    args = ["line", str(path), "--workers", "2", "--out", str(out / "line"), "-q"]
    wall, code, tail, cpu = kinetime(args)
    return {
        "wall": wall, "exit": code, "tail": tail, "cpu": cpu, "alone": alone, "both": both,
        "both_exits": codes,
    }  # fmt: skip


def main(names: list[str]) -> None:
    make_cycles.main()
    with tempfile.TemporaryDirectory() as tmp:
        print(
            "| robot | line period [s] | compute [s] | compute / period | command wall [s] "
            "| exit | stages [s] |"
        )
        print("|---|---|---|---|---|---|---|")
        for name in names:
            r = arm(name, Path(tmp) / name)
            t = r["timing"]
            stages = ", ".join(f"{k} {v:.2f}" for k, v in t.items() if k != "total" and v >= 0.05)
            share = t["total"] / r["period"]
            print(
                f"| {name} | {r['period']:.1f} | {t['total']:.2f} | {share:.2f} "
                f"| {r['wall']:.1f} | {r['exit']} | {stages} |",
                flush=True,
            )
        for path in LINES if not names_only(names) else ():
            r = line(path, Path(tmp) / path.stem)
            slowest = max(w for w, _, _, _ in r["alone"].values())
            alone = ", ".join(
                f"{k} {w:.1f} s, CPU {cpu:.1f} s (exit {c})"
                for k, (w, c, _, cpu) in r["alone"].items()
            )
            cores = min(2, os.cpu_count() or 1)  # the line runs --workers 2
            print(
                f"{path.name}: {r['wall']:.1f} s, CPU {r['cpu']:.1f} s (exit {r['exit']}), "
                f"{r['wall'] / slowest:.2f}x its slowest robot alone (its CPU on {cores} cores "
                f"with no wait: {r['cpu'] / cores / slowest:.2f}x); alone: {alone}; side by "
                f"side {r['both']:.1f} s (exits {r['both_exits']}; {r['both'] / slowest:.2f}x the "
                f"slowest alone; the line {r['wall'] / r['both']:.2f}x that)",
                flush=True,
            )


def names_only(names: list[str]) -> bool:
    return names != list(make_cycles.ARMS)


if __name__ == "__main__":
    main(sys.argv[1:] or list(make_cycles.ARMS))
