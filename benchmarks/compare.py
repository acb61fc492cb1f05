"""kinetime side by side with the alternatives, on the same inputs, districts and extra time.

Methods, each retiming the same columns (task channels, redundant joints and the joints'
samples, each as an axis):
- uniform: each district's intervals stretched equally;
- toppra: TOPPRAsd on each district's path, the specified duration, the original's path speed at
  both ends (velocity and acceleration limits 1.5 x the original's peaks);
- ruckig: each district replaced by a minimum_duration state-to-state motion (the original's
  position, velocity and acceleration at both ends; limits 1.5 x the original's peaks);
- kinetime-paper: the normal curve with the given (the paper's) parameters, no search;
- kinetime: step 7's search;
- kinetime-optimal: the jerk-optimal smooth allocation (``--allocation optimal``).

Every result is refitted with the same periodic quintic spline and measured the same way: f1, f2
(mean over the columns of after / before), the peak jerk (largest after / before), the largest
path deviation (from the original path, in the columns' units, m or rad), the largest jump of
velocity and of acceleration at the district ends (relative to the column's peak, from the
method's own samples), and compute seconds.

Run: python benchmarks/compare.py [--json FILE] [--readme]
(--readme rewrites the table in README.md and the figure docs/compare.png). Needs the bench
extra: pip install -e '.[bench]'.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace

import numpy as np
from _common import ROOT

from kinetime.cell.reader import Cell, read_cell
from kinetime.problem import prepare
from kinetime.refit import refit
from kinetime.robot.model import Robot
from kinetime.robot.roles import resolve_roles
from kinetime.spline import fit_periodic
from kinetime.standards import measure
from kinetime.timing import DieArea, DistrictParams
from kinetime.trajectory import Trajectory, read_trajectory

METHODS = ("uniform", "toppra", "ruckig", "kinetime-paper", "kinetime", "kinetime-optimal")


def cases():
    """(name, problem, given params) of every case."""
    out = []
    for name, urdf in (("feeder5", "robots/feeder5.urdf"), ("press7", "robots/press7.urdf")):
        folder = ROOT / "examples" / name
        cell = read_cell(folder / "cell.toml")
        traj = read_trajectory(folder / "traj.csv")
        robot = Robot(ROOT / urdf)
        roles = resolve_roles(robot, traj.names, cell.redundant, cell.hold, cell.task)
        limits = None
        if cell.limits:
            from kinetime.limits import read_limits_file

            limits = read_limits_file(cell.limits)
        out.append((name, prepare(traj, cell, robot, roles, limits), list(cell.districts)))
    # a generated cycle: six smooth axes on the paper's sampling and windows
    n, period = 4097, 3.75
    t = np.arange(n) * period / n
    w = 2 * np.pi / period
    cols = [0.8 * np.sin(w * t + 0.3 * c) + 0.25 * np.sin(2 * w * t + 1 + c) for c in range(6)]
    traj = Trajectory(period / n, tuple(f"a{c}" for c in range(6)), np.column_stack(cols))
    cell = Cell(line_period=5.6881, die_areas=(DieArea(531, 1846), DieArea(2306, 3552)))
    given = [DistrictParams(0.0, 3.2, 8.0, 8.0, 200), DistrictParams(0.0, 1.0, 8.0, 8.0, 0)]
    out.append(("generated", prepare(traj, cell), given))
    return out


def figures(problem, times, values, boundaries) -> dict:
    """Measure a retimed cycle given as samples at new times (one line period)."""
    spline = fit_periodic(times, values, problem.line_period, problem.drift)
    after = measure(spline, problem.trajectory.dt)
    before = problem.metrics
    cols = problem.measured
    scale = lambda a, b: a[cols] / np.where(b[cols] > 1e-12, b[cols], 1.0)  # noqa: E731
    vpk = np.abs(np.gradient(problem.samples, problem.trajectory.dt, axis=0)).max(axis=0)
    vpk = np.maximum(vpk, 1e-3 * vpk.max())  # a still column: relative to the moving ones
    apk = np.maximum(before.a_peak, 1e-3 * before.a_peak.max())
    jv = ja = 0.0
    for k in boundaries:
        i = np.arange(k - 2, k + 3) % len(times)
        tt = np.unwrap(times[i], period=problem.line_period)
        q = values[i]
        v = np.diff(q, axis=0) / np.diff(tt)[:, None]
        jv = max(jv, float(np.max(np.abs(v[2] - v[1]) / vpk)))
        a = np.diff(v, axis=0) / (0.5 * (tt[2:] - tt[:-2]))[:, None]
        ja = max(ja, float(np.max(np.abs(a[2] - a[1]) / apk)))
    return {
        "f1": float(np.mean(scale(after.f1, before.f1))),
        "f2": float(np.mean(scale(after.f2, before.f2))),
        "j_peak": float(np.max(scale(after.j_peak, before.j_peak))),
        "velocity_jump": jv,
        "acceleration_jump": ja,
    }


def kinetime_method(problem, params) -> dict:
    timing = problem.timing(params)
    fit = refit(problem.samples, timing, problem.drift)
    values = fit.spline(timing.times)  # the kept samples, and the ignored ones as re-created
    out = figures(problem, timing.times, values, _boundaries(timing))
    out["path_dev"] = float(fit.ignored_displacement.max()) if len(fit.ignored) else 0.0
    return out


def _boundaries(timing):
    return [d.start % timing.n_samples for d in timing.districts] + [
        d.end % timing.n_samples for d in timing.districts
    ]


def spliced(problem, params, district_samples) -> dict:
    """Splice each district's replacement samples into the original cycle at new times."""
    timing = problem.timing(params)
    n, dt = timing.n_samples, timing.dt
    times = np.array(timing.times)
    values = np.array(problem.samples)
    dev = 0.0
    for d in timing.districts:
        idx = np.arange(d.start, d.end + 1) % n
        t0 = times[d.start % n]
        duration = d.intervals * dt + d.extra_time
        new_t = t0 + np.linspace(0, duration, d.intervals + 1)
        new_q, path_dev = district_samples(problem, d, duration)
        inner = idx[1:-1]
        times[inner] = new_t[1:-1]
        values[inner] = new_q[1:-1]
        dev = max(dev, path_dev)
    order = np.argsort(times % problem.line_period)
    times = (times % problem.line_period)[order]
    values = values[order]
    bounds = [int(np.nonzero(order == (b % n))[0][0]) for b in _boundaries(timing)]
    out = figures(problem, times, values, bounds)
    out["path_dev"] = dev
    return out


def _district_path(problem, d):
    n, dt = problem.trajectory.n_samples, problem.trajectory.dt
    idx = np.arange(d.start, d.end + 1)
    turns = np.floor_divide(idx, n)
    q = problem.samples[idx % n] + turns[:, None] * problem.drift[None, :]
    return idx * dt, q


def toppra_district(problem, d, duration):
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    ta.setup_logging("WARNING")
    s, q = _district_path(problem, d)
    dt = problem.trajectory.dt
    vel = np.abs(np.gradient(problem.samples, dt, axis=0)).max(axis=0) * 1.5 + 1e-6
    acc = problem.metrics.a_peak * 1.5 + 1e-6
    path = ta.SplineInterpolator(s - s[0], q)
    cons = [
        constraint.JointVelocityConstraint(np.column_stack([-vel, vel])),
        constraint.JointAccelerationConstraint(np.column_stack([-acc, acc])),
    ]
    inst = algo.TOPPRAsd(cons, path)
    inst.set_desired_duration(duration)
    traj = inst.compute_trajectory(sd_start=1.0, sd_end=1.0)
    if traj is None:
        fastest = algo.TOPPRA(cons, path).compute_trajectory(1.0, 1.0)
        need = f"; time-optimal TOPPRA takes {fastest.duration:.3f} s" if fastest else ""
        raise RuntimeError(
            f"TOPPRAsd returned no trajectory of {duration:.3f} s (its forward pass failed){need}"
        )
    got = traj(np.linspace(0, traj.duration, d.intervals + 1))
    ref = path(np.clip(np.linspace(0, s[-1] - s[0], 4 * len(s)), 0, s[-1] - s[0]))
    dev = float(np.max(np.min(np.linalg.norm(got[:, None, :] - ref[None, ::4, :], axis=2), axis=1)))
    return got, dev


def ruckig_district(problem, d, duration):
    from ruckig import InputParameter, Result, Ruckig
    from ruckig import Trajectory as RTraj

    s, q = _district_path(problem, d)
    orig = problem.original
    dofs = q.shape[1]
    p0, p1 = q[0], q[-1]
    v0, v1 = orig(s[0], 1), orig(s[-1], 1)
    a0, a1 = orig(s[0], 2), orig(s[-1], 2)
    dt = problem.trajectory.dt
    inp = InputParameter(dofs)
    inp.current_position, inp.current_velocity, inp.current_acceleration = p0, v0, a0
    inp.target_position, inp.target_velocity, inp.target_acceleration = p1, v1, a1
    inp.max_velocity = np.abs(np.gradient(problem.samples, dt, axis=0)).max(axis=0) * 1.5 + 1e-6
    inp.max_acceleration = problem.metrics.a_peak * 1.5 + 1e-6
    inp.max_jerk = problem.metrics.j_peak * 1.5 + 1e-6
    inp.minimum_duration = duration
    traj = RTraj(dofs)
    result = Ruckig(dofs).calculate(inp, traj)
    if result not in (Result.Working, Result.Finished):
        raise RuntimeError(f"ruckig: {result}")
    if abs(traj.duration - duration) > 1e-6:
        raise RuntimeError(f"ruckig needs {traj.duration:.4f} s, not the {duration:.4f} s given")
    got = np.array([traj.at_time(t)[0] for t in np.linspace(0, duration, d.intervals + 1)])
    dev = float(np.max(np.min(np.linalg.norm(got[:, None, :] - q[None, :, :], axis=2), axis=1)))
    return got, dev


def run_case(name, problem, given) -> dict:
    from kinetime.allocation.optimal import optimise
    from kinetime.allocation.search import search

    dt_out = problem.trajectory.dt
    methods = {}

    def timed(label, fn):
        start = time.perf_counter()
        try:
            res = fn()
            res["seconds"] = time.perf_counter() - start
            methods[label] = res
        except Exception as exc:  # a method that fails is recorded, with its reason
            methods[label] = {"failed": f"{type(exc).__name__}: {exc}".strip()}

    base = [replace(p) for p in given]
    timed("uniform", lambda: kinetime_method(problem, [DistrictParams(sigma=1e6)] * len(base)))
    timed("toppra", lambda: spliced(problem, base, toppra_district))
    timed("ruckig", lambda: spliced(problem, base, ruckig_district))
    timed("kinetime-paper", lambda: kinetime_method(problem, base))
    timed("kinetime", lambda: kinetime_method(problem, list(search(problem, base, dt_out).params)))
    timed(
        "kinetime-optimal",
        lambda: kinetime_method(problem, list(optimise(problem, base, dt_out).params)),
    )
    return {"name": name, "methods": methods}


def table(doc) -> str:
    head = "| case | method | f1 | f2 | peak jerk | path dev | v jump | a jump | s |\n"
    head += "|---|---|---|---|---|---|---|---|---|\n"
    rows = []
    for case in doc["cases"]:
        for m in METHODS:
            r = case["methods"][m]
            if "failed" in r:
                why = r["failed"].replace("|", "/")
                rows.append(f"| {case['name']} | {m} | failed: {why} | | | | | | |")
                continue
            rows.append(
                f"| {case['name']} | {m} | {r['f1']:.3f} | {r['f2']:.3f} | {r['j_peak']:.2f} | "
                f"{r['path_dev']:.4f} | {r['velocity_jump']:.3f} | {r['acceleration_jump']:.3f} | "
                f"{r['seconds']:.2f} |"
            )
    return head + "\n".join(rows) + "\n"


def figure(doc, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 3.6))
    width = 0.13
    for k, m in enumerate(METHODS):
        ys = [c["methods"][m].get("f2", np.nan) for c in doc["cases"]]
        xs = np.arange(len(doc["cases"])) + (k - 2.5) * width
        ax.bar(xs, ys, width, label=m)
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xticks(np.arange(len(doc["cases"])), [c["name"] for c in doc["cases"]])
    ax.set_ylabel("f2 after / before (mean)")
    ax.set_title("RMS jerk of the retimed cycle, by method (lower is smoother; missing: failed)")
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write the figures as JSON here")
    ap.add_argument(
        "--readme", action="store_true", help="rewrite README.md's table and docs/compare.png"
    )
    args = ap.parse_args(argv)
    doc = {"cases": [run_case(*c) for c in cases()]}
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
