"""Step 7's search: deterministic, never worse than the given parameters, within max_die_move,
and its predicted verdict is the final run's."""

from dataclasses import replace

import numpy as np
import pytest
from helpers import P_S_PAPER, PARAMS_PAPER, ROOT, WINDOWS_PAPER, smooth_cycle

from kinetime.allocation.die_move import die_area_moves
from kinetime.allocation.search import search
from kinetime.allocation.verdict import judge
from kinetime.cell.model import Cell
from kinetime.method.timing import DistrictParams
from kinetime.method.trajectory import Trajectory
from kinetime.run.problem import prepare

GENEROUS = {n: {"a_max": 1e6, "j_max": 1e6} for n in ("x", "z", "pitch")}


def planar_problem(max_die_move=(0.01, 0.01), limits=None):
    """The smooth cycle as a planar tool path: x, z [m] and pitch [rad]."""
    t = smooth_cycle(channels=3)
    t = Trajectory(t.dt, ("x", "z", "pitch"), t.values)
    cell = Cell(line_period=P_S_PAPER, die_areas=tuple(WINDOWS_PAPER), max_die_move=max_die_move)
    return prepare(t, cell, limits=limits)


def test_the_search_is_deterministic():
    problem = planar_problem()
    a = search(problem, list(PARAMS_PAPER), problem.trajectory.dt)
    b = search(problem, list(PARAMS_PAPER), problem.trajectory.dt)
    assert a.params == b.params
    assert a.report.f2_score_chosen == b.report.f2_score_chosen  # bit for bit
    assert (a.report.candidates, a.report.candidates_judged) == (
        b.report.candidates,
        b.report.candidates_judged,
    )


@pytest.mark.parametrize(
    "given",
    [
        list(PARAMS_PAPER),
        [DistrictParams(sigma=2.0)] * 2,
        [DistrictParams(0.5, 2.5, 8.0, 8.0, 100), DistrictParams(sigma=1.0)],
    ],
)
@pytest.mark.parametrize("limits", [None, GENEROUS])
def test_never_worse_than_the_given_parameters(given, limits):
    problem = planar_problem(limits=limits)
    dt = problem.trajectory.dt
    choice = search(problem, given, dt)
    mine, theirs = choice.report.verdict, judge(problem, given, dt)
    assert choice.report.f2_score_given == theirs.f2_score
    assert theirs.die_move.within  # so the given parameters compete
    # a verdict at least as good; on an equal verdict, an f2 score at most theirs
    assert mine.key()[:2] <= theirs.key()[:2]
    if mine.key()[:2] == theirs.key()[:2]:
        assert mine.f2_score <= theirs.f2_score
    # on this case the given parameters are beaten by a margin
    assert mine.f2_score < 0.9 * theirs.f2_score


def test_the_search_keeps_the_die_areas_within_max_die_move():
    dt = smooth_cycle(channels=1).dt
    loose = search(planar_problem((1.0, 1.0)), list(PARAMS_PAPER), dt)
    tight_problem = planar_problem((1e-4, 1e-4))
    tight = search(tight_problem, list(PARAMS_PAPER), dt)
    # measured as the pipeline measures it, from the whole refit at the new sample times
    timing, fitted, _ = tight_problem.evaluate(tight.params, dt)
    moved = die_area_moves(tight_problem, timing, fitted.spline)
    assert moved.within and max(moved.largest().values()) <= 1e-4
    assert moved.largest() == pytest.approx(tight.report.verdict.die_move.largest(), abs=1e-15)
    # the limit binds: without it the search ignores more and moves the die areas further
    timing, fitted, _ = tight_problem.evaluate(loose.params, dt)
    assert max(die_area_moves(tight_problem, timing, fitted.spline).largest().values()) > 1e-3
    assert loose.params != tight.params


def test_the_predicted_verdict_is_the_final_runs_on_a_robot():
    """Standards I and III of the chosen parameters as the search judged them are those of the
    final report, figure for figure (a_max, j_max included)."""
    from kinetime.cell.reader import read_cell
    from kinetime.method.trajectory import read_trajectory
    from kinetime.report import report_dict
    from kinetime.robot.model import Robot
    from kinetime.run.pipeline import retime

    example = ROOT / "examples" / "feeder5"
    cell = replace(read_cell(example / "cell.toml"), stations=(), neighbours=())
    result = retime(
        read_trajectory(example / "traj.csv"), cell, robot=Robot(ROOT / "robots" / "feeder5.urdf")
    )
    doc = report_dict(result)
    tuning = doc["tuning"]
    assert tuning["predicted_standards_I_III"] is result.passed is True
    assert tuning["predicted_failures"] == []
    assert tuning["predicted_die_move"] == doc["die_area_move"]["largest"]
    assert doc["die_area_move"]["within"]
    # the tool inside the die areas, from FK of the retimed joints at the die-area samples' new
    # times, stays within the default max_die_move of the original tool path
    problem = _feeder5_problem(cell)
    die = result.timing.die_area_samples()
    robot, task = problem.robot, problem.roles.task
    tool = robot.task_values(result.joints.after(result.timing.times[die]), task)
    assert np.abs(tool - problem.samples[die, : task.dim]).max() <= 0.01
    # the search's verdict, recomputed: the same figures as the final run's
    # on the final run's output grid (the step nearest t_M that divides P_S)
    again = judge(problem, [d.params for d in result.timing.districts], result.output.dt)
    for name in ("I", "III"):
        final = result.standards[name].figures["channels"]
        assert set(final) == set(again.standards[name].figures["channels"])
        for channel, figures in final.items():
            for key, value in figures.items():
                got = again.standards[name].figures["channels"][channel][key]
                if isinstance(value, float):
                    assert got == pytest.approx(value, rel=1e-12), (name, channel, key)
                else:
                    assert got == value, (name, channel, key)


def _feeder5_problem(cell):
    from kinetime.method.limits import read_limits_file
    from kinetime.method.trajectory import read_trajectory
    from kinetime.robot.model import Robot
    from kinetime.robot.roles import resolve_roles

    traj = read_trajectory(ROOT / "examples" / "feeder5" / "traj.csv")
    robot = Robot(ROOT / "robots" / "feeder5.urdf")
    roles = resolve_roles(robot, traj.names, cell.redundant, cell.hold, cell.task)
    return prepare(traj, cell, robot, roles, read_limits_file(cell.limits))


def test_a_failing_run_names_the_figure_that_failed(tmp_path, capsys):
    """Issue 10 item 7: the report and stderr name the failing figure, and the search predicted
    exactly that failure."""
    import json

    from kinetime.cli import main
    from kinetime.method.trajectory import write_trajectory

    t = smooth_cycle(channels=3)
    write_trajectory(tmp_path / "traj.csv", Trajectory(t.dt, ("x", "z", "pitch"), t.values))
    (tmp_path / "cell.toml").write_text(
        f"line_period = {P_S_PAPER}\ndie_areas = [[531, 1846], [2306, 3552]]\n"
        'limits = "limits.yaml"\n'
    )
    (tmp_path / "limits.yaml").write_text(
        "joint_limits:\n"
        + "".join(
            f"  {n}:\n    max_acceleration: 1000000.0\n    max_jerk: {j}\n"
            for n, j in (("x", 1e6), ("z", 40.0), ("pitch", 1e6))
        )
    )
    out = tmp_path / "out"
    code = main(["retime", str(tmp_path / "traj.csv"), "--out", str(out), "-q", "--no-plots"])
    doc = json.loads((out / "report.json").read_text())
    assert code == 1
    z = doc["standards"]["III"]["channels"]["z"]
    assert z["j_peak"] > 40.0 == z["j_max"]
    figure = f"|j| peak {z['j_peak']:.4g} > j_max 40"  # not the worst f2 ratio: the j_max
    (line,) = [f for f in doc["failed"] if f.startswith("III: z ")]
    assert figure in line and f"I: z {figure}" in doc["failed"]
    assert doc["tuning"]["predicted_failures"] == doc["failed"]
    assert f"kinetime: standard {line}" in capsys.readouterr().err
    assert f"failed: {line}" in (out / "report.txt").read_text()
