"""The example line (examples/line): the whole ``kinetime line`` with two workers against each of
its robots retimed alone (``kinetime retime --cell line.toml --robot NAME``), and ``--fastest``.
Wall times of fresh processes, median of ``--runs``. Run from the repository root:
``python benchmarks/bench_line.py``."""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LINE = ROOT / "examples" / "line" / "line.toml"
ROBOTS = {
    "feeder": ("robots/feeder5.urdf", "examples/feeder5/traj.csv"),
    "tender": ("robots/press7.urdf", "examples/press7/traj.csv"),
}


def wall(args: list[str], runs: int) -> float:
    times = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "kinetime.cli", *args, "--out", f"{out}/o", "-q"],
                cwd=ROOT,
                check=True,
            )
            times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--no-fastest", action="store_true")
    args = parser.parse_args()
    alone = {}
    for name, (urdf, csv) in ROBOTS.items():
        cmd = ["retime", urdf, csv, "--cell", str(LINE), "--robot", name]
        alone[name] = wall(cmd, args.runs)
        print(f"{name} alone: {alone[name]:.2f} s")
    line = wall(["line", str(LINE), "--workers", "2"], args.runs)
    slowest = max(alone.values())
    print(f"kinetime line --workers 2: {line:.2f} s = {line / slowest:.2f} x the slowest robot")
    if not args.no_fastest:
        fastest = wall(["line", str(LINE), "--workers", "2", "--fastest"], 1)
        print(f"kinetime line --workers 2 --fastest: {fastest:.1f} s")


if __name__ == "__main__":
    main()
