"""An example (the shipped one unless --example) before and after a change, in the same
conditions: runs alternate between two source trees (fresh processes), so a loaded machine slows
both alike.

Run: python benchmarks/before_after.py OLD_TREE [NEW_TREE] [--runs 5] [--example press7]
[-- extra retime args]
(each tree a checkout holding ``kinetime/``; NEW_TREE defaults to this one). Prints, per tree,
the median and best ``timing.total``, the median of every stage, the whole command's wall time
and what of it is outside the compute (the interpreter's start, imports, outputs and figures),
its CPU time (user + system, child processes included: less sensitive to load than wall time)
and peak memory (the main process's, and the largest child process's: an older tree may fork).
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
import resource, sys
from kinetime.cli import main
code = main(sys.argv[1:])
me, kids = (resource.getrusage(w) for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
cpu = me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime
print("probe", me.ru_maxrss, kids.ru_maxrss, cpu, file=sys.stderr)
sys.exit(code)
"""


def run(
    tree: Path, out: Path, extra: list[str], example: str = "feeder5", env: dict | None = None
) -> dict:
    """One fresh process of ``kinetime retime`` on the example, with ``tree`` on the path (and
    ``env`` added to the environment): its wall, CPU, peak RSS and report timing."""
    urdf, traj = f"robots/{example}.urdf", f"examples/{example}/traj.csv"
    args = ["retime", urdf, traj, "--out", str(out), "-q"]
    env = {**os.environ, "PYTHONPATH": str(tree), "MPLBACKEND": "Agg", **(env or {})}
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", PROBE, *args, *extra],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - start
    rss_kb, worker_rss_kb, cpu = proc.stderr.split("probe")[-1].split()[:3]
    doc = json.loads((out / "report.json").read_text())
    return {
        "wall": wall,
        "cpu": float(cpu),
        "rss": int(rss_kb) / 1024,
        "worker_rss": int(worker_rss_kb) / 1024,
        "timing": doc["timing"],
    }


def summary(rows: list[dict]) -> str:
    med = statistics.median
    total = [r["timing"]["total"] for r in rows]
    stages = {k: med(r["timing"].get(k, 0.0) for r in rows) for k in rows[0]["timing"]}
    outside = med(r["wall"] - r["timing"]["total"] for r in rows)
    return (
        f"timing.total median {med(total):.3f} s (best {min(total):.3f}); whole command wall "
        f"median {med(r['wall'] for r in rows):.2f} s (best {min(r['wall'] for r in rows):.2f};"
        f" outside the compute: start, imports, outputs and figures {outside:.2f} s), CPU "
        f"(with child processes) median {med(r['cpu'] for r in rows):.2f} s; peak RSS "
        f"{max(r['rss'] for r in rows):.0f} MB (a child process "
        f"{max(r['worker_rss'] for r in rows):.0f} MB)\n    stage medians: "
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
