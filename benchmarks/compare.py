"""kinetime side by side with the alternatives, on the same inputs, districts and extra time.

Rows (each retiming the same columns: task channels, redundant joints and the joints' samples):
- floor: the lower bound of any retime that keeps the die-area timing (district acceleration
  and jerk taken to zero; ``compare_measure.floor_row``); no motion, figures only;
- whole-cycle: every interval x P_S / P_M (an electronic cam); standard II at the shipped press
  phases and, in ``II_best``, at the best phases found (``compare_cam``); die-area occupancy;
- district-uniform: each district's intervals stretched equally;
- toppra: TOPPRAsd (made to run, ``compare_peers``) on each district's path, the district's
  duration, the original's path speed at both ends, limits 1.5 x the original's peaks;
  toppra-gentle: the same at the smallest acceleration factor each district allows;
- ruckig: each district a state-to-state motion of minimum duration (limits 1.5 x);
- warp-C3, warp-C4: closed-form time warps, warp-opt: the optimised C3 warp (``compare_warp``):
  every path point kept;
- kinetime-paper (the given parameters), kinetime-normal (step 7's search of the normal curve,
  weighing the warp: ``--allocation normal``), kinetime-optimal (``--allocation optimal``),
  kinetime-convex (``--allocation convex``), kinetime (``--allocation best``, the default of
  ``kinetime retime``: per district the best-judged of them).

Every row goes through the same refit and measurement (``compare_measure``): f1, f2 (mean over
the measured columns of after / before), peak jerk (largest after / before), path deviation
(nearest point, m and rad), jumps at the district ends, standards I-III; s: compute seconds,
best of N in this run (the measurement not included).

Run: python benchmarks/compare.py [--json FILE] [--readme] [--repeat N] [--from-json FILE]
(--readme rewrites the table in README.md and the figure docs/compare.png). Needs the bench
extra: pip install -e '.[bench]'.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import compare_methods as cm
import numpy as np
from _common import ROOT
from compare_cam import best_phases, occupancy, rephased
from compare_measure import clearance, floor_row, row
from compare_peers import gentlest_acceleration

from kinetime.method.spline import fit_periodic

METHODS = (
    "floor",
    "whole-cycle",
    "district-uniform",
    "toppra",
    "toppra-gentle",
    "ruckig",
    "warp-C3",
    "warp-C4",
    "warp-opt",
    "kinetime-paper",
    "kinetime-normal",
    "kinetime-optimal",
    "kinetime-convex",
    "kinetime",
)


def method_table(case, gentle) -> dict:
    """Label -> a function computing that row's samples."""
    return {
        "whole-cycle": lambda: cm.whole(case),
        "district-uniform": lambda: cm.district_uniform(case),
        "toppra": lambda: cm.peer(case, "toppra"),
        "toppra-gentle": lambda: cm.peer(case, "toppra", gentle),
        "ruckig": lambda: cm.peer(case, "ruckig"),
        "warp-C3": lambda: cm.warp(case, 3),
        "warp-C4": lambda: cm.warp(case, 4),
        "warp-opt": lambda: cm.warp(case, 3, optimised=True),
        "kinetime-paper": lambda: cm.kinetime(case, "paper"),
        "kinetime-normal": lambda: cm.kinetime(case, "normal"),
        "kinetime-optimal": lambda: cm.kinetime(case, "optimal"),
        "kinetime-convex": lambda: cm.kinetime(case, "convex"),
        "kinetime": lambda: cm.kinetime(case, "best"),
    }


def timed(compute) -> tuple[float, object]:
    """Seconds [s] of one run of ``compute()``, and its result."""
    start = time.perf_counter()
    out = compute()
    return time.perf_counter() - start, out


def run_case(case, repeat: int) -> dict:
    """Every row of one case."""
    timing = case.timing
    gentle = []
    for d in timing.districts:
        try:
            gentle.append(
                gentlest_acceleration(case.problem, d, d.intervals * timing.dt + d.extra_time)
            )
        except Exception:  # toppra missing: the row records the failure below
            gentle.append(1.5)
    methods = {"floor": floor_row(case.problem)}
    for label, compute in method_table(case, gentle).items():
        try:
            seconds, samples = timed(compute)
            res = row(case.problem, samples, case)
            res["seconds"] = min([seconds] + [timed(compute)[0] for _ in range(repeat - 1)])
        except Exception as exc:  # a method that fails is recorded, with its reason
            res = {"failed": f"{type(exc).__name__}: {exc}".strip()}
        methods[label] = res
    methods["toppra-gentle"]["acceleration_factors"] = gentle
    extra = whole_cycle_extra(case) if case.cell is not None else {}
    methods["whole-cycle"].update(extra)
    return {"name": case.name, "methods": methods, "occupancy": occupancy_of(case)}


def occupancy_of(case) -> dict:
    """Seconds in each die area: retimed (die-area timing kept) and whole-cycle scaled."""
    p = case.problem
    ratio = p.line_period / (p.trajectory.n_samples * p.trajectory.dt)
    return {"kept": occupancy(p, 1.0), "whole-cycle": occupancy(p, ratio)}


def whole_cycle_extra(case) -> dict:
    """The whole-cycle row's standard II at the best press phases found."""
    samples = cm.whole(case)
    p = case.problem
    spline = fit_periodic(samples.times, samples.values, p.line_period, p.drift)
    offsets = best_phases(p, spline, case.cell)
    verdict = clearance(p, spline, rephased(case.cell, offsets))
    return {
        "II_best": verdict.passed,
        "phase_offsets_deg": offsets,
        "min_clearance_best": verdict.figures["min_clearance"],
    }


def _mark(r: dict) -> str:
    marks = [("I", "I"), ("II", "II"), ("III", "III")]
    held = [label for key, label in marks if r.get(key)]
    failed = [label for key, label in marks if key in r and not r[key]]
    text = ",".join(held) if held else "-"
    return text + (" (not " + ",".join(failed) + ")" if failed else "")


def table(doc) -> str:
    head = (
        "| case | method | f1 | f2 | peak jerk | path dev m | path dev rad | v jump | a jump "
        "| standards | s |\n|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    rows = []
    for case in doc["cases"]:
        for m in METHODS:
            r = case["methods"][m]
            if "failed" in r:
                why = r["failed"].replace("|", "/")
                rows.append(f"| {case['name']} | {m} | failed: {why} |" + " |" * 8)
                continue
            if m == "floor":
                rows.append(
                    f"| {case['name']} | floor | {r['f1']:.3f} | {r['f2']:.3f} | "
                    f"{r['j_peak']:.2f} | | | | | lower bound | |"
                )
                continue
            ang = f"{r['path_dev_angle']:.2e}" if "path_dev_angle" in r else ""
            std = _mark(r)
            if "II_best" in r:
                std += f"; II at best phases: {'yes' if r['II_best'] else 'no'}"
            rows.append(
                f"| {case['name']} | {m} | {r['f1']:.3f} | {r['f2']:.3f} | {r['j_peak']:.2f} | "
                f"{r['path_dev']:.2e} | {ang} | {r['velocity_jump']:.3f} | "
                f"{r['acceleration_jump']:.3f} | {std} | {r['seconds']:.3f} |"
            )
    return head + "\n".join(rows) + "\n"


def figure(doc, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown = [m for m in METHODS if m != "district-uniform"]
    fig, ax = plt.subplots(figsize=(11, 3.8))
    width = 0.8 / len(shown)
    for k, m in enumerate(shown):
        ys = [c["methods"][m].get("f2", np.nan) for c in doc["cases"]]
        xs = np.arange(len(doc["cases"])) + (k - (len(shown) - 1) / 2) * width
        ax.bar(xs, ys, width, label=m, color=plt.cm.tab20(k / 20))
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xticks(np.arange(len(doc["cases"])), [c["name"] for c in doc["cases"]])
    ax.set_ylabel("f2 after / before (mean)")
    ax.set_ylim(0, 2.5)
    ax.set_title("RMS jerk of the retimed cycle, by method (lower is smoother; clipped at 2.5)")
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write the figures as JSON here")
    ap.add_argument(
        "--repeat",
        type=int,
        default=3,
        help="timed runs per row, the measured one included (best of N)",
    )
    ap.add_argument(
        "--readme", action="store_true", help="rewrite README.md's table and docs/compare.png"
    )
    ap.add_argument("--from-json", help="take the figures from this earlier --json output")
    args = ap.parse_args(argv)
    if args.from_json:
        with open(args.from_json) as f:
            doc = json.load(f)
    else:
        doc = {"cases": [run_case(c, args.repeat) for c in cm.cases()]}
    text = table(doc)
    print(text)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(doc, f, indent=2)
    if args.readme:
        readme = (ROOT / "README.md").read_text()
        a, b = "<!-- compare:start -->", "<!-- compare:end -->"
        if a not in readme:
            print("README.md has no compare markers", file=sys.stderr)
            return 1
        head, rest = readme.split(a, 1)
        _, tail = rest.split(b, 1)
        (ROOT / "README.md").write_text(head + a + "\n" + text + b + tail)
        figure(doc, ROOT / "docs" / "compare.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
