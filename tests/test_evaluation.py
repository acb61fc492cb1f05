"""The search's evaluation of its chosen parameters travels with the choice, and the final run
takes it as it is: the same result as evaluating again, and never another parameters' result."""

import pickle
from dataclasses import replace

import numpy as np
import pytest
from helpers import feeder5_problem

from kinetime.allocation import Choice
from kinetime.allocation.verdict import judge
from kinetime.run.evaluation import evaluate
from kinetime.run.pipeline import finish


@pytest.fixture(scope="module")
def feeder5():
    problem, cell = feeder5_problem()
    return problem, replace(cell, stations=(), neighbours=())  # standard II is not the subject


def test_the_verdicts_evaluation_is_the_final_runs_and_equals_a_fresh_one(feeder5):
    problem, cell = feeder5
    params = list(cell.districts)
    dt = problem.trajectory.dt
    verdict = judge(problem, params, dt)
    done = verdict.evaluation
    assert done.of(params, dt) and not done.of(params, dt / 2)
    fresh = evaluate(problem, params, dt)
    assert np.array_equal(done.on_grid, fresh.on_grid)
    assert np.array_equal(done.solved.values, fresh.solved.values)
    assert np.array_equal(done.joint_metrics.f2, fresh.joint_metrics.f2)
    # the final run of a choice carrying it computes nothing again and says the same
    carried = finish(problem, Choice(tuple(params), _report(verdict)), dt, cell)
    again = finish(problem, params, dt, cell)
    assert np.array_equal(carried.output.values, again.output.values)
    assert carried.standards["III"].as_dict() == again.standards["III"].as_dict()
    assert carried.ik.max_error == again.ik.max_error < 1e-9


def test_an_evaluation_of_other_parameters_is_not_taken(feeder5):
    problem, cell = feeder5
    params = list(cell.districts)
    dt = problem.trajectory.dt
    other = [replace(p, ignore=0) for p in params]
    assert other != params
    wrong = judge(problem, other, dt)  # a verdict of other parameters, as if chosen
    result = finish(problem, Choice(tuple(params), _report(wrong)), dt, cell)
    expected = finish(problem, params, dt, cell)
    assert np.array_equal(result.output.values, expected.output.values)
    assert not np.array_equal(result.output.values, finish(problem, other, dt, cell).output.values)


def test_a_pickled_verdict_leaves_its_arrays_behind(feeder5):
    problem, cell = feeder5
    verdict = judge(problem, list(cell.districts), problem.trajectory.dt)
    back = pickle.loads(pickle.dumps(verdict))
    assert back.evaluation is None and back.f2_score == verdict.f2_score
    assert len(pickle.dumps(verdict)) < 20_000


def _report(verdict):
    """The smallest report that carries a verdict (what a chooser returns)."""
    from kinetime.allocation.choice import ChoiceReport

    return ChoiceReport("normal", 1, 0, 1, 0.0, "chosen", 1.0, 1.0, verdict, (), "")


def test_untuned_parameters_are_evaluated_once(feeder5, monkeypatch):
    """``--no-tune`` with ignored samples judges the given parameters (their die-area move is
    checked); the final run takes that evaluation instead of making it again."""
    import kinetime.allocation.verdict as verdict_module
    import kinetime.run.pipeline as pipeline_module
    from kinetime.allocation.normal import choose

    problem, cell = feeder5
    params = list(cell.districts)
    assert any(p.ignore for p in params)
    dt = problem.trajectory.dt
    calls = []

    def counted(*args):
        calls.append(args[1])
        return evaluate(*args)

    monkeypatch.setattr(verdict_module, "evaluate", counted)
    monkeypatch.setattr(pipeline_module, "evaluate", counted)
    choice = choose(problem, params, dt, tune=False)
    assert choice.report is None and choice.evaluation.of(params, dt)
    result = finish(problem, choice, dt, cell)
    assert len(calls) == 1
    expected = finish(problem, params, dt, cell)  # evaluated afresh: the same output
    assert len(calls) == 2
    assert np.array_equal(result.output.values, expected.output.values)
    assert pickle.loads(pickle.dumps(choice)).evaluation is None
