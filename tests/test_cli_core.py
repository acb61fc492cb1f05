"""The robot-free command: outputs, report keys, exit codes, and bad input."""

import json

import numpy as np
import pytest
from helpers import METRIC_KEYS, P_M_PAPER, P_S_PAPER, PAPER_CELL, smooth_cycle

from kinetime.cli import main
from kinetime.method.trajectory import read_trajectory, write_trajectory

CELL = PAPER_CELL


@pytest.fixture
def case(tmp_path):
    traj = tmp_path / "traj.csv"
    write_trajectory(traj, smooth_cycle(channels=3))
    (tmp_path / "cell.toml").write_text(CELL)
    return traj


def test_writes_the_outputs_and_the_report_keys(case, capsys):
    out = case.parent / "out"
    code = main(["retime", str(case), "--out", str(out), "-q"])
    # the paper's fixed parameters on a cycle at speed at every district end: I and III fail,
    # the outputs are written and marked
    assert code == 1
    assert sorted(p.name for p in out.iterdir()) == [
        "plots",
        "report.json",
        "report.txt",
        "retimed.csv",
    ]
    assert [p.name for p in (out / "plots").iterdir()] == ["channels.png"]
    assert (out / "plots" / "channels.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    doc = json.loads((out / "report.json").read_text())
    p = doc["period"]
    assert p["robot"] == pytest.approx(P_M_PAPER)
    assert p["line"] == p["retimed"] == pytest.approx(P_S_PAPER, abs=1e-12)
    assert p["samples"] == 4097 and p["in_die_intervals"] == 2561
    assert [d["intervals"] for d in doc["districts"]] == [460, 1076]
    assert [d["ignored"] for d in doc["districts"]] == [200, 0]
    for name in ("c0", "c1", "c2"):
        assert set(doc["channels"][name]) >= METRIC_KEYS
    assert {"I", "III"} <= set(doc["standards"])
    assert doc["timing"]["total"] > 0
    out_traj = read_trajectory(out / "retimed.csv")
    assert out_traj.n_samples == round(P_S_PAPER / (P_M_PAPER / 4097))  # the nearest step
    assert out_traj.dt * out_traj.n_samples == pytest.approx(P_S_PAPER, abs=1e-12)  # divides P_S
    assert code == (0 if doc["passed"] else 1)
    assert capsys.readouterr().out == ""


def test_default_out_and_dt_option(case):
    code = main(["retime", str(case), "--dt", "0.002", "-q", "--line-period", "6.0", "--no-plots"])
    out = case.parent / "traj-retimed"
    assert code == 1  # fixed parameters, a cycle at speed at the district ends (see above)
    doc = json.loads((out / "report.json").read_text())
    assert doc["period"]["line"] == 6.0
    assert read_trajectory(out / "retimed.csv").n_samples == 3000


def test_the_file_is_one_line_period_where_the_step_does_not_divide_it(tmp_path):
    """The issue's case: a cycle of 3 ms samples on a 1.4 s line, 1.4 / 0.003 = 466.67 rows. The
    output step is the nearest that divides P_S (1.4 / 467 s), so the rows replayed at that step
    run 1.4 s exactly (with 3 ms rows, 467 of them would run 1.401 s: 1 ms a stroke of drift)."""
    traj = tmp_path / "traj.csv"
    write_trajectory(traj, smooth_cycle(n=333, period=0.999, channels=2))
    out = tmp_path / "out"
    args = ["retime", str(traj), "--line-period", "1.4", "--die-area", "100:200", "--no-tune"]
    main([*args, "--out", str(out), "-q", "--no-plots"])
    result = read_trajectory(out / "retimed.csv")
    assert result.n_samples == 467
    assert result.dt == pytest.approx(1.4 / 467, rel=1e-12)
    assert result.times[-1] == pytest.approx(1.4 - 1.4 / 467, abs=1e-12)
    doc = json.loads((out / "report.json").read_text())
    assert doc["period"]["output_samples"] * doc["period"]["output_dt"] == pytest.approx(1.4)
    assert "467 samples of 2.997859 ms = P_S exactly" in (out / "report.txt").read_text()


def bad_cases():
    return {
        "nan": (lambda p: _set_value(p, 3, 2, "nan"), [], "line 3, column 2: 'nan' is not finite"),
        "non-uniform t": (lambda p: _break_spacing(p), [], "not uniformly spaced"),
        "missing t": (
            lambda p: p.write_text(p.read_text().replace("t,", "time,", 1)),
            [],
            "first column",
        ),
        "empty": (lambda p: p.write_text(""), [], "empty"),
        "window out of range": (None, ["--die-area", "531:9000"], "outside the cycle"),
        "overlapping windows": (
            None,
            ["--die-area", "100:900", "--die-area", "800:1000"],
            "overlap",
        ),
        "no district": (None, ["--die-area", "0:2000", "--die-area", "2000:0"], "no district"),
        "P_S < P_M": (None, ["--line-period", "3.0"], "shorter than the robot"),
        "negative dt": (None, ["--dt", "-0.001"], "--dt"),
        "malformed cell": ("cell", [], "cell.toml"),
        "unknown cell key": ("cell-key", [], "is not a known key"),
        "bad die-area text": (None, ["--die-area", "531-1846"], "START:END"),
        "replay without a robot": (None, ["--html"], "a replay needs a robot"),
        "underscored number": (lambda p: _set_value(p, 4, 2, "1_000"), [], "'1_000' is not a num"),
        "non-ASCII digits": (lambda p: _set_value(p, 4, 2, "\u0661\u0662"), [], "is not a number"),
        "huge value": (lambda p: _set_value(p, 5, 3, "1e300"), [], "'1e300' is out of range"),
        "unterminated quote": (
            lambda p: p.write_text(p.read_text() + '0.5,"' + "1" * 140_000 + "\n"),
            [],
            "not a valid CSV",
        ),
        "huge dt": (None, ["--dt", "1e300"], "output samples"),
        "tiny dt": (None, ["--dt", "1e-300"], "output samples"),
        "huge line period": (None, ["--line-period", "1e300"], "output samples"),
        "too many samples": (None, ["--max-samples", "1000"], "more than the 1000 accepted"),
    }


def _set_value(p, line, column, text):
    lines = p.read_text().splitlines()
    cells = lines[line - 1].split(",")
    cells[column - 1] = text
    lines[line - 1] = ",".join(cells)
    p.write_text("\n".join(lines) + "\n")


def _break_spacing(p):
    lines = p.read_text().splitlines()
    t, rest = lines[100].split(",", 1)
    lines[100] = f"{float(t) + 0.0004:.9f},{rest}"
    p.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("name", list(bad_cases()))
def test_bad_input_exits_2_with_one_line_and_writes_nothing(case, capsys, name):
    change, extra, message = bad_cases()[name]
    if change == "cell":
        (case.parent / "cell.toml").write_text("line_period = = 5\n")
    elif change == "cell-key":
        (case.parent / "cell.toml").write_text(CELL.replace("tune = false", "tuen = false"))
    elif change is not None:
        change(case)
    before = {p.name: p.read_bytes() for p in case.parent.iterdir()}
    code = main(["retime", str(case), *extra])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert message in lines[0]
    after = {p.name: p.read_bytes() for p in case.parent.iterdir()}
    assert after == before  # nothing written, the input untouched


def test_missing_line_period_names_the_fix(tmp_path, capsys):
    traj = tmp_path / "traj.csv"
    write_trajectory(traj, smooth_cycle(channels=1))
    assert main(["retime", str(traj), "--die-area", "531:1846"]) == 2
    assert "--line-period" in capsys.readouterr().err


@pytest.mark.parametrize("kind", ["folder", "fifo"])
def test_a_trajectory_that_is_not_a_regular_file_is_refused_at_once(tmp_path, capsys, kind):
    import os

    path = tmp_path / "traj.csv"
    if kind == "folder":
        path.mkdir()
    else:
        os.mkfifo(path)  # reading it would block for ever
    assert main(["retime", str(path), "--line-period", "6"]) == 2
    err = capsys.readouterr().err
    assert ("is a folder" if kind == "folder" else "not a regular file") in err


def test_p_s_below_p_m_is_refused_before_any_stage(case, capsys, monkeypatch):
    import kinetime.run.pipeline

    def no_stage(*args, **kwargs):
        raise AssertionError("a stage ran")

    monkeypatch.setattr(kinetime.run.pipeline, "prepare", no_stage)
    assert main(["retime", str(case), "--line-period", "3.0"]) == 2
    assert "shorter than the robot" in capsys.readouterr().err


def test_written_values_read_back_to_the_same_floats(tmp_path):
    traj = smooth_cycle(channels=2)
    write_trajectory(tmp_path / "t.csv", traj)
    back = read_trajectory(tmp_path / "t.csv")
    assert np.array_equal(back.values, traj.values)


@pytest.mark.parametrize(
    "argv", [["retime"], ["retime", "x.csv", "--dt", "abc"], ["frobnicate"], ["view", "a.urdf"]]
)
def test_usage_errors_are_one_line_with_the_help_hint(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("kinetime: error: ") and "--help)" in err[0], err


def test_a_closed_stdout_ends_the_run_quietly_as_sigpipe(case):
    """``kinetime retime ... | head``: the reader leaves before the report is printed. The run
    stops with 128 + SIGPIPE like other Unix tools, not exit 3 and a BrokenPipeError."""
    import os
    import signal
    import subprocess
    import sys

    from helpers import ROOT

    cli = "import sys; from kinetime.cli import main; sys.exit(main(sys.argv[1:]))"
    argv = ["retime", str(case), "--out", str(case.parent / "out"), "--no-plots"]
    proc = subprocess.Popen(
        [sys.executable, "-c", cli, *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    proc.stdout.close()  # every write to stdout now fails with EPIPE
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 128 + signal.SIGPIPE, err
    assert "error" not in err and "Broken" not in err, err
    assert (case.parent / "out" / "retimed.csv").is_file()  # written before the report's print


def test_a_progress_line_naming_an_odd_path_is_one_plain_line(capsys):
    from kinetime.progress import RunLines

    RunLines(quiet=False, verbose=True)("read /tmp/a\nb\x1b[2J.csv (16 samples)")
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and err.rstrip("\n").isprintable(), err
    assert err.endswith("read /tmp/a\\nb\\x1b[2J.csv (16 samples)\n")


def test_a_die_area_given_on_the_command_line_is_named_as_given(case, capsys):
    """A window of ``--die-area`` outside the cycle: the error names the option, not the
    cell's ``die_areas``."""
    code = main(["retime", str(case), "--die-area", "100:99999", "--die-area", "1200:1500", "-q"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert err.startswith("kinetime: error: --die-area: window [100, 99999] is outside")
