"""Allocations as strategies: the registry, a new allocation added in one file plus one line
(here: in the test), the shapes' report fields and the district header."""

import json
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest
from helpers import P_M_PAPER, P_S_PAPER, PAPER_CELL, WINDOWS_PAPER, smooth_cycle

from kinetime.allocation import ALLOCATIONS, Allocation, Choice, get_allocation, register
from kinetime.cli import main
from kinetime.errors import ConfigError
from kinetime.method.timing import DistrictParams, Shape
from kinetime.method.trajectory import write_trajectory
from kinetime.report import report_dict, report_text
from kinetime.run.pipeline import retime


# --- the whole of a new allocation: what kinetime/allocation/uniform.py would hold ------------
@dataclass(frozen=True)
class Uniform:
    """Every interval of a district gets the same increment, dP_k / n_k."""

    kind: ClassVar[str] = "uniform"

    def weights(self, n_intervals: int) -> np.ndarray:
        return np.full(n_intervals, 1.0 / n_intervals)

    def check(self, label: str) -> None:
        pass

    def report(self) -> dict:
        return {}

    def text(self) -> str:
        return "uniform increments"


def choose_uniform(problem, given, dt_out, tune) -> Choice:
    n = len(problem.timing(given).districts)
    return Choice(tuple(DistrictParams(shape=Uniform()) for _ in range(n)))


# ---------------------------------------------------------------------------------------------


@pytest.fixture
def uniform():
    """The registration line, undone after the test."""
    allocation = register(Allocation("uniform", "the same increment everywhere", choose_uniform))
    yield allocation
    del ALLOCATIONS["uniform"]


def test_the_registry_offers_its_allocations_on_the_command_line(capsys):
    assert list(ALLOCATIONS) == ["normal", "best", "convex", "optimal", "warp"]
    assert main(["retime", "--help"]) == 0
    help_text = " ".join(capsys.readouterr().out.split())
    assert "kinetime.allocation: normal, best, convex, optimal, warp (default best" in help_text
    with pytest.raises(
        ConfigError, match="'spline' is not one of 'normal', 'best', 'convex', 'optimal', 'warp'"
    ):
        get_allocation("spline")
    with pytest.raises(ValueError, match="already registered"):
        register(Allocation("normal", "another", ALLOCATIONS["optimal"].choose))


def test_a_new_allocation_runs_through_the_api_and_the_command_line(uniform, tmp_path, capsys):
    assert isinstance(Uniform(), Shape)
    traj = smooth_cycle(channels=2)
    from kinetime.cell.model import Cell

    cell = Cell(line_period=P_S_PAPER, die_areas=tuple(WINDOWS_PAPER))
    result = retime(traj, cell, allocation="uniform")
    t = result.timing
    dt = P_M_PAPER / 4097
    for d in t.districts:  # each interval gets dP_k / n_k, by hand
        inc = t.intervals[d.interval_indices(t.n_samples)] - dt
        assert np.allclose(inc, d.extra_time / d.intervals, rtol=0, atol=1e-15)
    assert t.intervals.sum() == pytest.approx(P_S_PAPER, abs=1e-12)
    doc = report_dict(result)
    assert [d["allocation"] for d in doc["districts"]] == ["uniform", "uniform"]
    assert "Districts (Eq. 8; uniform allocation)" in report_text(doc)
    assert "uniform increments" in report_text(doc)
    # and the command line offers it, from the same registry
    write_trajectory(tmp_path / "traj.csv", traj)
    (tmp_path / "cell.toml").write_text(
        f"line_period = {P_S_PAPER}\ndie_areas = [[531, 1846], [2306, 3552]]\n"
    )
    out = tmp_path / "out"
    argv = ["retime", str(tmp_path / "traj.csv"), "--out", str(out), "-q", "--no-plots"]
    assert main(["retime", "--help"]) == 0
    assert "normal, best, convex, optimal, warp, uniform (default" in " ".join(
        capsys.readouterr().out.split()
    )
    # a jump of the intervals at every district end: sharp points, as the paper warns
    assert main([*argv, "--allocation", "uniform"]) == 1
    doc = json.loads((out / "report.json").read_text())
    assert doc["districts"][0]["allocation"] == "uniform" and "tuning" not in doc
    assert doc["standards"]["I"]["pass"] is False


def test_the_district_header_names_the_allocation_used(tmp_path):
    """Issue 10 item 13: --allocation optimal is not reported as the normal curve."""
    write_trajectory(tmp_path / "traj.csv", smooth_cycle(channels=2))
    (tmp_path / "cell.toml").write_text(
        f"line_period = {P_S_PAPER}\ndie_areas = [[531, 1846], [2306, 3552]]\n"
    )
    out = tmp_path / "out"
    argv = ["retime", str(tmp_path / "traj.csv"), "--out", str(out), "-q", "--no-plots"]
    main([*argv, "--allocation", "optimal"])
    text = (out / "report.txt").read_text()
    assert "Districts (Eq. 8; optimal allocation)" in text and "normal-curve" not in text
    doc = json.loads((out / "report.json").read_text())
    assert doc["tuning"]["allocation"] == "optimal"
    for d in doc["districts"]:
        assert d["allocation"] == "optimal" and len(d["shape"]) == 5 and d["ignored"] == 0
        assert "sigma" not in d  # no placeholder of the normal curve
        assert d["shape_text"].startswith("smooth shape c ")


def test_normal_districts_report_the_curve_and_their_ignored_samples(tmp_path):
    write_trajectory(tmp_path / "traj.csv", smooth_cycle(channels=2))
    (tmp_path / "cell.toml").write_text(PAPER_CELL)
    out = tmp_path / "out"
    main(["retime", str(tmp_path / "traj.csv"), "--out", str(out), "-q", "--no-plots"])
    doc = json.loads((out / "report.json").read_text())
    first = doc["districts"][0]
    assert {k: first[k] for k in ("mu", "sigma", "t_i", "t_j", "ignored")} == {
        "mu": 0.0,
        "sigma": 3.2,
        "t_i": 8.0,
        "t_j": 8.0,
        "ignored": 200,
    }
    text = (out / "report.txt").read_text()
    assert "Districts (Eq. 8; normal allocation)" in text
    assert "normal curve mu 0.00 sigma 3.200 t_i 8.00 t_j 8.00" in text
