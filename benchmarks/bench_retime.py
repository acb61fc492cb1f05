"""The whole ``kinetime retime robots/feeder5.urdf examples/feeder5/traj.csv``.

Budgets: compute (report.json timing.total: stages only, imports and figures excluded) 1.0 s;
peak memory 400 MB; the whole command, interpreter start and figures included, 5 s of wall time;
``kinetime --help`` 0.5 s. Each run is a fresh process. Run: python benchmarks/bench_retime.py
"""

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import ROOT

PROBE = """
import resource, sys, time
from kinetime.cli import main
code = main(sys.argv[1:])
print("maxrss_kb", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)
sys.exit(code)
"""


def run(args, out):
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", PROBE, *args, "--out", str(out), "-q"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - start
    rss = int(proc.stderr.split("maxrss_kb")[-1].split()[0]) / 1024
    doc = json.loads((out / "report.json").read_text())
    return proc.returncode, wall, rss, doc


def main() -> None:
    args = ["retime", "robots/feeder5.urdf", "examples/feeder5/traj.csv"]
    with tempfile.TemporaryDirectory() as tmp:
        rows = [run(args, Path(tmp) / f"run{i}") for i in range(5)]
    codes = {r[0] for r in rows}
    total = sorted(r[3]["timing"]["total"] for r in rows)
    wall = sorted(r[1] for r in rows)
    rss = max(r[2] for r in rows)
    stages = rows[0][3]["timing"]
    print(f"exit codes {sorted(codes)}")
    print(
        f"compute (timing.total), 5 runs: median {total[2]:.3f} s, best {total[0]:.3f} s "
        "(budget 1.0 s)"
    )
    print("  stages of one run: " + ", ".join(f"{k} {v:.3f}" for k, v in stages.items()))
    print(f"whole command (interpreter, imports, figures): median {wall[2]:.2f} s (budget 5 s)")
    print(f"peak memory: {rss:.0f} MB (budget 400 MB)")
    helps = []
    for _ in range(5):
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "kinetime.cli", "--help"], capture_output=True, check=True
        )
        helps.append(time.perf_counter() - start)
    print(
        f"kinetime --help: {min(helps):.3f} s best, {sorted(helps)[2]:.3f} s median (budget 0.5 s)"
    )


if __name__ == "__main__":
    main()
