"""How the retime's compute and peak memory grow: output samples (the shipped example at a finer
``--dt``), neighbours and mesh against box dies (the UR5 cell of mesh_cell.py). Every case runs in
a fresh process (peak RSS is the process's). Prints a Markdown table and the growth exponent of
compute and of the sweep in the number of samples (least squares on log-log).

Run: python benchmarks/bench_scaling.py [--quick]
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile

import numpy as np
from _common import ROOT

EXAMPLE = """
import json, resource, sys
from kinetime.cli import main
main(["retime", "robots/feeder5.urdf", "examples/feeder5/traj.csv", "--dt", sys.argv[1],
      "--out", sys.argv[2], "-q", "--no-plots"])
doc = json.load(open(sys.argv[2] + "/report.json"))
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"timing": doc["timing"], "rss": rss, "samples": doc["collision"]["samples"],
                  "clearance": doc["standards"]["II"]["min_clearance"]}))
"""

ARM = """
import json, resource, sys
sys.path.insert(0, "benchmarks")
import mesh_cell
from pathlib import Path
from kinetime.run.pipeline import retime
robot, traj, cell = mesh_cell.case("ur5", int(sys.argv[1]), sys.argv[2], Path(sys.argv[3]),
                                   int(sys.argv[4]))
res = retime(traj, cell, robot=robot)
rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"timing": res.seconds, "rss": rss, "samples": len(res.grid),
                  "clearance": res.standards["II"].figures["min_clearance"]}))
"""


def probe(code: str, *args: str) -> dict:
    proc = subprocess.run(
        [sys.executable, "-c", code, *args], cwd=ROOT, capture_output=True, text=True, check=True
    )
    return json.loads(proc.stdout.strip().splitlines()[-1])


def row(label: str, r: dict) -> str:
    t = r["timing"]
    return (
        f"| {label} | {r['samples']} | {t['total']:.2f} | {t.get('collision', 0):.2f} | "
        f"{t.get('scene', 0):.2f} | {r['rss']:.0f} | {r['clearance']:.4f} |"
    )


def main(quick: bool) -> None:
    print(
        "| case | output samples | compute [s] | sweep [s] | scene [s] | peak RSS [MB] | "
        "min clearance [m] |"
    )
    print("|---|---|---|---|---|---|---|")
    n_out = [1024, 4096, 16384] + ([] if quick else [65536])
    fits = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in n_out:
            r = probe(EXAMPLE, repr(5.6881 / n), f"{tmp}/ex{n}")
            fits.append((n, r["timing"]["total"], r["timing"]["collision"]))
            print(row("feeder5 example, box dies, 2 neighbours", r), flush=True)
        for nb in (0, 2, 4, 6):
            r = probe(ARM, "3000", "box", tmp, str(nb))
            print(row(f"UR5 (meshes), box dies, {nb} neighbours", r), flush=True)
        r = probe(ARM, "3000", "mesh", tmp, "2")
        print(row("UR5 (meshes), mesh dies (4 x 3840 triangles), 2 neighbours", r), flush=True)
    n, total, sweep = (np.log(np.array(v)) for v in zip(*fits, strict=True))
    slope_total, slope_sweep = np.polyfit(n, total, 1)[0], np.polyfit(n, sweep, 1)[0]
    print(
        f"\ngrowth exponent in the samples (log-log slope): compute {slope_total:.2f}, "
        f"sweep {slope_sweep:.2f}"
    )


if __name__ == "__main__":
    main("--quick" in sys.argv)
