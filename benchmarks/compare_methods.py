"""The cases and the methods of the comparison: each method turns a case into :class:`Samples`.

Cases: the feeder5 and press7 examples (their cells, limits, given district parameters) and a
generated six-axis cycle on the paper's sampling and windows (no robot, no cell).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from _common import ROOT
from compare_cam import whole_cycle
from compare_measure import OriginalPath, Samples
from compare_peers import ruckig_district, spliced, toppra_district
from compare_warp import optimise_warp, warp_weights

from kinetime.cell.reader import Cell, read_cell
from kinetime.method.timing import DieArea, DistrictParams, Timing
from kinetime.method.trajectory import Trajectory, read_trajectory
from kinetime.robot.model import Robot
from kinetime.robot.roles import resolve_roles
from kinetime.run.problem import Problem, prepare


@dataclass(frozen=True)
class Case:
    """One comparison case.

    Attributes:
        name: its label; problem: the prepared retime problem; given: the district parameters
        of its cell (the paper's on feeder5); cell: the cell with bodies, or None; path: the
        original task path for the path deviation.
    """

    name: str
    problem: Problem
    given: tuple[DistrictParams, ...]
    cell: Cell | None
    path: OriginalPath

    @property
    def timing(self) -> Timing:
        """The districts and their extra times (Eq. (8); the same for every allocation)."""
        return self.problem.timing(self.given)


def cases() -> list[Case]:
    """The three cases."""
    out = []
    for name, urdf in (("feeder5", "robots/feeder5.urdf"), ("press7", "robots/press7.urdf")):
        folder = ROOT / "examples" / name
        cell = read_cell(folder / "cell.toml")
        traj = read_trajectory(folder / "traj.csv")
        robot = Robot(ROOT / urdf)
        roles = resolve_roles(robot, traj.names, cell.redundant, cell.hold, cell.task)
        limits = None
        if cell.limits:
            from kinetime.method.limits import read_limits_file

            limits = read_limits_file(cell.limits)
        problem = prepare(traj, cell, robot, roles, limits)
        bodies = cell if (cell.stations or cell.neighbours) else None
        out.append(Case(name, problem, tuple(cell.districts), bodies, OriginalPath.of(problem)))
    n, period = 4097, 3.75
    t = np.arange(n) * period / n
    w = 2 * np.pi / period
    cols = [0.8 * np.sin(w * t + 0.3 * c) + 0.25 * np.sin(2 * w * t + 1 + c) for c in range(6)]
    traj = Trajectory(period / n, tuple(f"a{c}" for c in range(6)), np.column_stack(cols))
    cell = Cell(line_period=5.6881, die_areas=(DieArea(531, 1846), DieArea(2306, 3552)))
    given = (DistrictParams(0.0, 3.2, 8.0, 8.0, 200), DistrictParams(0.0, 1.0, 8.0, 8.0, 0))
    problem = prepare(traj, cell)
    out.append(Case("generated", problem, given, None, OriginalPath.of(problem)))
    return out


def _ends(timing: Timing) -> tuple[int, ...]:
    n = timing.n_samples
    return tuple([d.start % n for d in timing.districts] + [d.end % n for d in timing.districts])


def allocated(problem: Problem, timing: Timing, weights: list[np.ndarray]) -> Samples:
    """Every sample kept, interval I of district k lengthened by ``dP_k w_k[I]``."""
    n, dt = timing.n_samples, timing.dt
    intervals = np.full(n, dt)
    for d, w in zip(timing.districts, weights, strict=True):
        intervals[d.interval_indices(n)] += d.extra_time * w
    times = np.concatenate(([0.0], np.cumsum(intervals)[:-1]))
    return Samples(times, np.array(problem.samples), _ends(timing))


def warp_coefficients(problem: Problem, timing: Timing) -> list[np.ndarray]:
    """The optimised warp's coefficients of every district (kinetime's warp allocation)."""
    return [optimise_warp(problem, d) for d in timing.districts]


def warp(case: Case, order: int = 3, optimised: bool = False) -> Samples:
    """A path-exact warp of every district (closed form, or optimised: C3 either way)."""
    timing = case.timing
    coefs = warp_coefficients(case.problem, timing) if optimised else [()] * len(timing.districts)
    weights = [
        warp_weights(d.intervals, c, order) for d, c in zip(timing.districts, coefs, strict=True)
    ]
    return allocated(case.problem, timing, weights)


def kinetime_samples(problem: Problem, params) -> Samples:
    """kinetime's timing and refit; the samples at their new times (the ignored ones as the
    refit re-creates them)."""
    timing = problem.timing(params)
    fit = problem.refit(timing)
    return Samples(np.array(timing.times), fit.spline(timing.times), _ends(timing))


def kinetime(case: Case, how: str) -> Samples:
    """kinetime with the given parameters ("paper"), the jerk-optimal allocation ("optimal"),
    or the whole run of an allocation, standard II judged by it: "normal" (step 7's search,
    weighing the warp), "convex" (the cell's presses bounding it) or "best" (the default of
    ``kinetime retime``)."""
    from kinetime.allocation.optimal import optimise
    from kinetime.run.pipeline import retime

    p, base, dt = case.problem, [replace(g) for g in case.given], case.problem.trajectory.dt
    if how == "paper":
        return kinetime_samples(p, base)
    if how == "optimal":
        return kinetime_samples(p, list(optimise(p, base, dt).params))
    cell = case.cell or Cell()
    done = retime(
        p.trajectory,
        cell,
        robot=p.robot,
        roles=p.roles,
        line_period=p.line_period,
        die_areas=list(p.die_areas),
        districts=base,
        allocation=how,
    )
    return kinetime_samples(p, [d.params for d in done.timing.districts])


def peer(case: Case, which: str, acc_factors=None) -> Samples:
    """toppra (per-district acceleration factors, default 1.5) or ruckig, spliced."""
    timing = case.timing
    if which == "ruckig":
        return spliced(case.problem, timing, ruckig_district)
    factors = acc_factors or [1.5] * len(timing.districts)
    factors = {d.start: f for d, f in zip(timing.districts, factors, strict=True)}

    def one(problem, d, duration):
        return toppra_district(problem, d, duration, factors[d.start])

    return spliced(case.problem, timing, one)


def district_uniform(case: Case) -> Samples:
    """Each district's intervals stretched equally (the extra time spread evenly)."""
    timing = case.timing
    weights = [np.full(d.intervals, 1.0 / d.intervals) for d in timing.districts]
    return allocated(case.problem, timing, weights)


def whole(case: Case) -> Samples:
    """Whole-cycle uniform scaling (every interval x P_S / P_M)."""
    return whole_cycle(case.problem, case.timing)
