"""An example (the shipped one unless --example) before and after a change, in the same
conditions: runs alternate between two source trees (fresh processes), so a loaded machine slows
both alike.

Run: python benchmarks/before_after.py OLD_TREE [NEW_TREE] [--runs 5] [--example press7]
[-- extra retime args]
(each tree a checkout holding ``kinetime/``; NEW_TREE defaults to this one). Prints, per tree,
the median and best ``timing.total``, the median of every stage, the whole command's wall time,
its CPU time (user + system: less sensitive to load than wall time), peak memory, and the
figures' time (``write_plots``; matplotlib's import apart).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import ROOT

PROBE = """
import resource, sys, time
import kinetime.plots
draw, seconds = kinetime.plots.write_plots, [0.0, 0.0]

def timed(*args, **kwargs):  # matplotlib's import, then the figures
    start = time.perf_counter()
    import matplotlib.backends.backend_agg, matplotlib.figure
    seconds[0] = time.perf_counter() - start
    out = draw(*args, **kwargs)
    seconds[1] = time.perf_counter() - start - seconds[0]
    return out

kinetime.plots.write_plots = timed
from kinetime.cli import main
code = main(sys.argv[1:])
r = resource.getrusage(resource.RUSAGE_SELF)
print("probe", r.ru_maxrss, r.ru_utime + r.ru_stime, *seconds, file=sys.stderr)
sys.exit(code)
"""


def run(tree: Path, out: Path, extra: list[str], example: str = "feeder5") -> dict:
    urdf, traj = f"robots/{example}.urdf", f"examples/{example}/traj.csv"
    args = ["retime", urdf, traj, "--out", str(out), "-q"]
    env = {**os.environ, "PYTHONPATH": str(tree), "MPLBACKEND": "Agg"}
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", PROBE, *args, *extra],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - start
    rss_kb, cpu, mpl, figures = proc.stderr.split("probe")[-1].split()[:4]
    doc = json.loads((out / "report.json").read_text())
    return {
        "wall": wall,
        "cpu": float(cpu),
        "rss": int(rss_kb) / 1024,
        "timing": doc["timing"],
        "figures": float(figures),
        "mpl": float(mpl),
    }


def summary(rows: list[dict]) -> str:
    med = statistics.median
    total = [r["timing"]["total"] for r in rows]
    stages = {k: med(r["timing"].get(k, 0.0) for r in rows) for k in rows[0]["timing"]}
    figures = med(r["figures"] for r in rows)
    return (
        f"timing.total median {med(total):.3f} s (best {min(total):.3f}); whole command wall "
        f"median {med(r['wall'] for r in rows):.2f} s (best {min(r['wall'] for r in rows):.2f}),"
        f" CPU median {med(r['cpu'] for r in rows):.2f} s; peak RSS "
        f"{max(r['rss'] for r in rows):.0f} MB; figures median {figures:.3f} s (+ matplotlib's "
        f"import {med(r['mpl'] for r in rows):.3f} s)\n    stage medians: "
        + ", ".join(f"{k} {v:.3f}" for k, v in stages.items())
    )


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("old", type=Path)
    parser.add_argument("new", type=Path, nargs="?", default=ROOT)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--example", default="feeder5", help="feeder5 (the shipped one), press7")
    parser.add_argument("extra", nargs="*")
    ns = parser.parse_args()
    rows: dict[str, list[dict]] = {"old": [], "new": []}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(ns.runs):
            for tag, tree in (("old", ns.old), ("new", ns.new)):
                out = Path(tmp) / f"{tag}{i}"
                rows[tag].append(run(tree.resolve(), out, ns.extra, ns.example))
    with open("/proc/loadavg") as f:
        load = f.read().split()[:3]
    print(f"{ns.runs} alternating runs each; load average at the end {' '.join(load)}")
    for tag, tree in (("old", ns.old), ("new", ns.new)):
        print(f"{tag} ({tree}): {summary(rows[tag])}")


if __name__ == "__main__":
    main()
