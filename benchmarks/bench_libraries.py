"""Issue 24's costs of running on the libraries (scipy, matplotlib, one process) against the tree
before it (fadb96f: ``git archive fadb96f | tar -x -C OLD``), interleaved: old, new, old, new, ...
in fresh processes, so a loaded machine slows both alike.

Measured on the shipped example (``--example press7`` for the other), each a ratio new / old of
the medians:
- the ``--no-plots`` command's CPU (user + system, child processes included: the old tree forks);
- the one-process compute (report.json ``timing.total``; the old tree with ``KINETIME_FORK=0``);
- the whole README command's wall time (figures included);
- peak RSS (the largest process).

Run: python benchmarks/bench_libraries.py OLD_TREE [--runs 5] [--example press7]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
from pathlib import Path

from _common import ROOT
from before_after import run

#: name -> (extra arguments, the old tree's extra environment)
RUNS = {
    "no-plots": (["--no-plots"], {}),
    "one process": (["--no-plots"], {"KINETIME_FORK": "0"}),
    "README command": ([], {}),
}


def measure(old: Path, new: Path, runs: int, example: str) -> dict[str, dict[str, list]]:
    """Every figure of every run, by tree: {"old"|"new": {figure: [value per run]}}."""
    rows: dict[str, dict[str, list]] = {"old": {}, "new": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(runs):
            for name, (extra, old_env) in RUNS.items():
                for tag, tree in (("old", old), ("new", new)):
                    out = Path(tmp) / f"{tag}-{i}-{name.replace(' ', '_')}"
                    env = old_env if tag == "old" else {}
                    got = run(tree.resolve(), out, extra, example, env)
                    figures = rows[tag]
                    figures.setdefault(f"{name} cpu", []).append(got["cpu"])
                    figures.setdefault(f"{name} wall", []).append(got["wall"])
                    figures.setdefault(f"{name} compute", []).append(got["timing"]["total"])
                    rss = max(got["rss"], got["worker_rss"])
                    figures.setdefault("peak rss", []).append(rss)
    return rows


#: The figures issue 24 bounds, and the bound of each ratio.
BOUNDS = {
    "no-plots cpu": 1.3,
    "one process compute": 1.3,
    "README command wall": 2.5,
    "peak rss": 1.3,
}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("old", type=Path)
    parser.add_argument("--new", type=Path, default=ROOT)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--example", default="feeder5", help="feeder5 (the shipped one), press7")
    ns = parser.parse_args()
    rows = measure(ns.old, ns.new, ns.runs, ns.example)
    with open("/proc/loadavg") as f:
        load = " ".join(f.read().split()[:3])
    print(f"{ns.example}: {ns.runs} interleaved runs of each; load average at the end {load}")
    print(f"{'figure':<26} {'old':>9} {'new':>9} {'new/old':>8} {'bound':>6}")
    for figure in rows["old"]:
        old, new = (statistics.median(rows[t][figure]) for t in ("old", "new"))
        bound = BOUNDS.get(figure)
        mark = (
            "" if bound is None else f"{bound:>6.1f}" + (" ok" if new / old <= bound else " OVER")
        )
        print(f"{figure:<26} {old:>9.3f} {new:>9.3f} {new / old:>8.2f} {mark}")


if __name__ == "__main__":
    main()
