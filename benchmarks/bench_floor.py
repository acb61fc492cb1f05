"""What the shipped example's compute is made of, and how far two lanes can take it.

Four measurements, each of the shipped example (``robots/feeder5.urdf examples/feeder5/traj.csv``):

1. ``timing.total`` and its stages in fresh processes: two lanes with figures (the README
   command), two lanes with ``--no-plots``, and one process (``KINETIME_FORK=0 --no-plots``),
   runs alternating.
2. The search's tasks timed one by one in one process (each district's normal-curve finalists,
   each warp, the given parameters' f2 score): their sum is the work two lanes share, so half of
   it is the least the search's lanes can take; the largest task is the least one lane takes.
3. A candidate's score (:class:`~kinetime.allocation.scoring.Window`) on each district's window,
   split into a part per candidate (Python's calls: what batching candidates would share out)
   and a part per window sample (the arithmetic), and the window's B-spline fit on 1x and 4x the
   samples.
4. The figure worker's imports (matplotlib) in a fresh process against the main process's time
   from launch to the compute's start: the imports still running when the compute starts share
   the cores with it.

Run from the repository root: ``python benchmarks/bench_floor.py [--runs 5]``.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from _common import ROOT, best_of

EXAMPLE = ["robots/feeder5.urdf", "examples/feeder5/traj.csv"]
STAGES = ("prepare", "search", "collision", "total")

#: Prints the wall-clock time at the compute's start (the pipeline's clock made), then runs.
STARTED = """
import sys, time
import kinetime.run.pipeline as p
made = p._Clock.__init__
def clock(self):
    print("compute-start", time.time(), file=sys.stderr, flush=True)
    made(self)
p._Clock.__init__ = clock
from kinetime.cli import main
sys.exit(main(sys.argv[1:]))
"""

PRELOAD = """
import time
start = time.perf_counter()
from kinetime.figure_workers import _preload
_preload()
print(time.perf_counter() - start)
"""


def _run(extra: list[str], env: dict[str, str], out: Path) -> tuple[dict, float]:
    """One fresh ``kinetime retime`` of the example: its timing, and seconds from launch to the
    compute's start."""
    launched = time.time()
    proc = subprocess.run(
        [sys.executable, "-c", STARTED, "retime", *EXAMPLE, *extra, "-q", "--out", str(out)],
        cwd=ROOT,
        env={**os.environ, **env},
        capture_output=True,
        text=True,
        check=True,
    )
    started = float(proc.stderr.split("compute-start")[1].split()[0])
    return json.loads((out / "report.json").read_text())["timing"], started - launched


def fresh_runs(runs: int) -> dict[str, float]:
    """Section 1; returns the seconds from launch to the compute's start (median)."""
    kinds = {
        "two lanes, figures": ([], {}),
        "two lanes, --no-plots": (["--no-plots"], {}),
        "one process, --no-plots": (["--no-plots"], {"KINETIME_FORK": "0"}),
    }
    timings: dict[str, list[dict]] = {k: [] for k in kinds}
    to_start = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(runs):
            for kind, (extra, env) in kinds.items():
                timing, started = _run(extra, env, Path(tmp) / f"{i}-{len(timings[kind])}")
                timings[kind].append(timing)
                if kind == "two lanes, figures":
                    to_start.append(started)
    print(f"1. timing.total and its stages, fresh processes ({runs} alternating runs, medians)")
    print("   " + " | ".join(["run".ljust(24), *(s.rjust(9) for s in STAGES)]))
    for kind, rows in timings.items():
        cells = [f"{statistics.median(r[s] for r in rows):9.3f}" for s in STAGES]
        print("   " + " | ".join([kind.ljust(24), *cells]))
    return {"to_start": statistics.median(to_start)}


def search_tasks() -> None:
    """Section 2 and 3 (one process)."""
    os.environ["KINETIME_FORK"] = "0"
    from kinetime.allocation import search as s
    from kinetime.allocation.scoring import Window
    from kinetime.bspline import interpolate
    from kinetime.cli import build_parser
    from kinetime.memo import Recent
    from kinetime.run.job import job_from_args

    timed: dict[str, list[float]] = {}
    windows: dict[int, tuple] = {}

    def timing(name, fn, label):
        def run(*args, **kwargs):
            start = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                timed.setdefault(label(*args), []).append(time.perf_counter() - start)

        setattr(s, name, run)

    timing("_normal_finalists", s._normal_finalists, lambda w, *_: f"normal, window {len(w.idx)}")
    timing("_warp_finalist", s._warp_finalist, lambda w, *_: f"warp, window {len(w.idx)}")
    timing("whole_score", s.whole_score, lambda *_: "the given parameters' f2 score")
    scored = s._Scorer.score

    def record(self, win, p, dt_out=None):
        if dt_out is None:
            windows.setdefault(len(win.idx), (win, []))[1].append(p)
        return scored(self, win, p, dt_out)

    s._Scorer.score = record
    with tempfile.TemporaryDirectory() as out:
        args = build_parser().parse_args(["retime", *EXAMPLE, "--no-plots", "-q", "--out", out])
        job = job_from_args(args)
    for _ in range(3):
        for kept in (o for o in gc.get_objects() if isinstance(o, Recent)):
            kept.kept.clear()  # each run does the work again (a run's repeats are kept)
        job.run()
    s._Scorer.score = scored
    best = {task: min(times) for task, times in timed.items()}
    work, largest = sum(best.values()), max(best.values())
    print("2. the search's tasks, one process (best of 3 runs each)")
    for task, seconds in sorted(best.items(), key=lambda kv: -kv[1]):
        print(f"   {task:34s} {seconds * 1e3:7.1f} ms")
    print(
        f"   all tasks {work * 1e3:.0f} ms: two lanes take at least {work / 2 * 1e3:.0f} ms "
        f"(the largest task alone {largest * 1e3:.0f} ms), before the fork's tax"
    )
    print("3. a candidate's score (refit only) against its window's samples (best of 45 each)")
    for _, (win, params) in sorted(windows.items()):
        p = replace(params[0], ignore=0)  # one candidate, on windows of four sizes
        sizes, seconds = [], []
        for ig_max in (0, 100, 200, 300):
            w = Window(win.problem, win.district, ig_max)
            sizes.append(len(w.idx))
            # the least of three series of 15: a noisy neighbour spoils a series, not all three
            seconds.append(min(best_of(lambda w=w, p=p: w.score(p), 15) for _ in range(3)))
        slope, fixed = np.polyfit(sizes, seconds, 1)
        print(
            f"   district of {win.district.intervals} intervals, windows of {sizes[0]}-{sizes[-1]} "
            f"samples: {seconds[0] * 1e3:.2f}-{seconds[-1] * 1e3:.2f} ms = {fixed * 1e3:.2f} ms a "
            f"candidate (Python's calls: what batching candidates would share out) + "
            f"{slope * 1e6:.2f} ms per 1000 samples"
        )
    rng = np.random.default_rng(0)
    fits = {}
    for scale in (1, 4):
        m = 1437 * scale
        x = np.cumsum(rng.uniform(0.5, 1.5, m)) * 1e-3
        y = rng.standard_normal((m, 8))
        fits[scale] = best_of(lambda x=x, y=y: interpolate(x, y, 5).derivatives(x, (2, 3)), 7)
    print(
        f"   the quintic fit and its acceleration and jerk at the sites, 8 columns: "
        f"{fits[1] * 1e3:.2f} ms on 1437 samples, {fits[4] * 1e3:.2f} ms on 4 x 1437 "
        f"({fits[4] / fits[1]:.1f}x)"
    )


def figure_imports(to_start: float, runs: int) -> None:
    """Section 4."""
    seconds = []
    for _ in range(runs):
        proc = subprocess.run(
            [sys.executable, "-c", PRELOAD], cwd=ROOT, capture_output=True, text=True, check=True
        )
        seconds.append(float(proc.stdout.split()[-1]))
    preload = statistics.median(seconds)
    print("4. the figure worker's imports against the main process's start")
    print(
        f"   matplotlib's and the figures' imports, a fresh process: {preload:.2f} s (median of "
        f"{runs}); from launch to the compute's start (the README command): {to_start:.2f} s"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    found = fresh_runs(args.runs)
    search_tasks()
    figure_imports(found["to_start"], args.runs)


if __name__ == "__main__":
    main()
