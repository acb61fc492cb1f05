"""The default allocation (``best``, issue 27): per district the best-judged of the normal
curve's finalists and the convex stretch, cross-checked against the two allocations run alone
on the shipped examples."""

import pytest
from helpers import ROOT

from kinetime.cell.reader import read_cell
from kinetime.method.trajectory import read_trajectory
from kinetime.robot.model import Robot
from kinetime.run.pipeline import retime

CASES = {
    "feeder5": ("robots/feeder5.urdf", "examples/feeder5"),
    "press7": ("robots/press7.urdf", "examples/press7"),
}


def _run(name: str, allocation: str | None, said: list | None = None):
    urdf, folder = CASES[name]
    traj = read_trajectory(ROOT / folder / "traj.csv")
    cell = read_cell(ROOT / folder / "cell.toml")
    extra = {} if allocation is None else {"allocation": allocation}
    say = said.append if said is not None else None
    return retime(traj, cell, robot=Robot(ROOT / urdf), progress=say, **extra)


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_default_is_at_most_the_lower_of_normal_and_convex(name):
    """Both allocations hold I-III on the shipped examples; the default's f2 score is at most
    the lower of theirs, it holds I-III, and its districts are the normal curve's, the warp or
    the convex stretch, a convex one the convex allocation's own. Its choice is finished once:
    the combinations whose timing brings an upper die down on the robot (press7's warps) are
    not chosen (the die visits predict standard II)."""
    said: list[str] = []
    normal, convex, best = _run(name, "normal"), _run(name, "convex"), _run(name, None, said)
    assert not any("fail standard II" in line for line in said)
    assert sum(line.startswith("IK at") for line in said) == 1
    # the visits predicted standard II under the upper dies, and the final sweep agrees
    assert best.search.report.as_dict()["predicted_upper_dies_clear"] is True
    assert best.standards["II"].passed
    assert normal.search.report.as_dict()["predicted_upper_dies_clear"] is None  # no visits
    assert normal.passed and convex.passed and best.passed
    assert best.search.report.allocation == "best"
    scores = [r.search.report.f2_score_chosen for r in (normal, convex)]
    assert best.search.report.f2_score_chosen <= min(scores) + 1e-9
    kinds = {d.params.shape.kind for d in best.timing.districts}
    assert kinds <= {"normal", "warp", "convex"}
    convex_shapes = {d.params.shape for d in convex.timing.districts}
    for d in best.timing.districts:  # a convex district is the convex allocation's own
        assert d.params.shape.kind != "convex" or d.params.shape in convex_shapes
    # the period is exact whatever each district takes
    assert best.timing.intervals.sum() == pytest.approx(best.timing.line_period, abs=1e-9)
