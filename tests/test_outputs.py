"""The output folder: checked before any stage runs, locked against a second run, published
whole (old or new, never a mix), inputs never overwritten; kills leave a whole folder."""

import os
import shutil
import signal
import subprocess
import sys
import time

import pytest
from helpers import PAPER_CELL, ROOT

from kinetime.cli import main
from kinetime.files import OutputFolder

#: The shipped example's task channels, retimed robot-free with the paper's parameters.
#: The paper's ignore = 200 moves the tool 15.7 mm in the die: allowed here.
CELL = PAPER_CELL.replace("tune = false\n", "tune = false\nmax_die_move = [0.02, 0.02]\n")
NEW = {"retimed.csv", "report.json", "report.txt", "plots"}


@pytest.fixture
def case(tmp_path):
    traj = tmp_path / "in" / "traj.csv"
    traj.parent.mkdir()
    traj.write_bytes((ROOT / "examples" / "feeder5" / "traj.csv").read_bytes())
    (traj.parent / "cell.toml").write_text(CELL)
    return traj


def old_folder(out):
    (out / "plots").mkdir(parents=True)
    (out / "plots" / "stale.png").write_bytes(b"old")
    (out / "playback.html").write_text("old")
    (out / "report.json").write_text("{}")


def test_a_rerun_replaces_the_whole_folder(case, tmp_path):
    out = tmp_path / "out"
    old_folder(out)
    assert main(["retime", str(case), "--out", str(out), "-q"]) == 0
    assert {p.name for p in out.iterdir()} == NEW  # no stale playback.html
    assert [p.name for p in (out / "plots").iterdir()] == ["channels.png"]  # no stale.png
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in", "out"]  # no stage, no lock


def test_a_second_run_into_a_locked_folder_is_refused(case, tmp_path, capsys):
    out = tmp_path / "out"
    with OutputFolder(out):
        assert main(["retime", str(case), "--out", str(out), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"another kinetime run (pid {os.getpid()})" in err[0]
    assert main(["retime", str(case), "--out", str(out), "-q"]) == 0  # free again


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda p: p.write_text("x"), "is a file, not a folder"),
        (lambda p: p.symlink_to(p.parent / "nowhere"), "dangling symbolic link"),
        (lambda p: (p.parent / "file").write_text("x"), "cannot be written"),
    ],
)
def test_an_unwritable_location_is_refused_before_computing(case, tmp_path, capsys, make, message):
    out = tmp_path / "out"
    make(out)
    target = tmp_path / "file" / "sub" if message == "cannot be written" else out
    start = time.perf_counter()
    assert main(["retime", str(case), "--out", str(target), "-q"]) == 2
    assert time.perf_counter() - start < 1.0  # refused up front, not after the retime
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_an_output_folder_that_holds_an_input_is_refused(case, tmp_path, capsys):
    before = case.read_bytes()
    assert main(["retime", str(case), "--out", str(tmp_path), "-q"]) == 2
    assert "holds the input" in capsys.readouterr().err
    assert case.read_bytes() == before


def test_view_html_never_overwrites_an_input(tmp_path, capsys):
    urdf = tmp_path / "feeder5.urdf"
    urdf.write_bytes((ROOT / "robots" / "feeder5.urdf").read_bytes())
    retimed = tmp_path / "retimed.csv"
    retimed.write_text("t,D1\n0,1\n")
    before = urdf.read_bytes()
    assert main(["view", str(urdf), str(retimed), "--html", str(urdf)]) == 2
    assert "is the input" in capsys.readouterr().err
    assert urdf.read_bytes() == before


def test_a_failed_run_leaves_no_folder_behind(case, tmp_path):
    out = tmp_path / "new" / "deeper" / "out"
    bad = case.parent / "cell.toml"
    bad.write_text(CELL.replace("3552]]", "9999]]"))  # a window past the cycle: exit 2 in a stage
    assert main(["retime", str(case), "--out", str(out), "-q"]) == 2
    assert not (tmp_path / "new").exists()


def _run(case, out):
    return subprocess.Popen(
        [sys.executable, "-m", "kinetime.cli", "retime", str(case), "--out", str(out), "-q"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )


def test_a_signal_whose_unwinding_a_library_breaks_is_still_the_signal(
    case, tmp_path, capsys, monkeypatch
):
    """SIGTERM arriving inside matplotlib's drawing, whose own cleanup then raises (its Agg
    renderer: "Invalid bounding box"), is the signal's exit, 143, not an internal error; the
    old folder is kept whole and nothing is left behind."""
    import kinetime.plots
    from kinetime.termination import Terminated

    def stopped_in_a_draw(spec):
        try:
            raise Terminated(signal.SIGTERM)
        finally:
            raise ValueError("Invalid bounding box")  # noqa: B012 (a library's cleanup failing)

    monkeypatch.setattr(kinetime.plots, "render", stopped_in_a_draw)
    out = tmp_path / "out"
    old_folder(out)
    assert main(["retime", str(case), "--out", str(out), "-q"]) == 128 + signal.SIGTERM
    assert "stopped by SIGTERM" in capsys.readouterr().err
    assert {p.name for p in out.iterdir()} == {"plots", "playback.html", "report.json"}
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_a_kill_at_any_moment_leaves_the_old_folder_or_the_new_one(case, tmp_path, sig):
    out = tmp_path / "out"
    start = time.perf_counter()
    assert _run(case, tmp_path / "timed").wait(60) == 0
    whole = time.perf_counter() - start
    old_folder(out)
    # imports, reading, the stages, the figures, the files, the exchange, the exit
    delays = [f * whole for f in (0.15, 0.4, 0.7, 0.9, 1.0)]
    outcomes = set()
    for delay in delays:
        proc = _run(case, out)
        time.sleep(delay)
        proc.send_signal(sig)
        code = proc.wait(30)
        names = {p.name for p in out.iterdir()}
        assert names in ({"plots", "playback.html", "report.json"}, NEW), (delay, names)
        outcomes.add("new" if names == NEW else "old")
        if sig == signal.SIGTERM and code != 0:
            # 143: kinetime unwound; -15: killed while Python started, before any handler
            assert code in (128 + signal.SIGTERM, -signal.SIGTERM), proc.stderr.read()
            leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
            assert leftovers == []  # the stage and the lock are removed on SIGTERM
        if names == NEW:
            shutil.rmtree(out)
            old_folder(out)
    print(f"kill outcomes at {[round(d, 2) for d in delays]} s: {sorted(outcomes)}")
    proc = _run(case, out)  # a run after the kills clears any stale stage and publishes
    assert proc.wait(60) == 0
    assert {p.name for p in out.iterdir()} == NEW
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
    assert "old" in outcomes  # a kill before the exchange keeps the old folder whole


@pytest.mark.parametrize("seconds", ["nan", "-1", "inf"])
def test_view_seconds_must_be_a_positive_duration(seconds, capsys):
    urdf, csv = (
        str(ROOT / "robots" / "feeder5.urdf"),
        str(ROOT / "examples" / "feeder5" / "traj.csv"),
    )
    assert main(["view", urdf, csv, "--seconds", seconds]) == 2  # nan once served for ever
    assert "--seconds" in capsys.readouterr().err


@pytest.fixture
def mount(tmp_path):
    """A small tmpfs mounted at a folder (root only; skipped where mounting is not allowed)."""
    point = tmp_path / "mnt"
    point.mkdir()

    def make(size: str):
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(point)])
        if done.returncode != 0:
            pytest.skip("cannot mount a tmpfs here (needs root)")
        return point

    yield make
    subprocess.run(["umount", str(point)], stderr=subprocess.DEVNULL)


def test_an_output_folder_that_is_a_mount_point_is_filled_in_place(case, mount, capsys):
    out = mount("64m")  # the folder itself cannot be renamed or exchanged (EBUSY)
    (out / "report.json").write_text("{}")  # an earlier run's outputs
    (out / "stale.txt").write_text("old")
    assert main(["retime", str(case), "--out", str(out), "-q"]) == 0
    assert {p.name for p in out.iterdir()} == NEW


def test_no_space_left_is_bad_input_and_keeps_the_old_folder(case, mount, tmp_path, capsys):
    disk = mount("300k")  # room for the lock and a few files, not for the outputs
    out = disk / "out"
    old_folder(out)
    assert main(["retime", str(case), "--out", str(out), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "could not be written (no space left on device)" in err[0], err
    assert {p.name for p in out.iterdir()} == {"plots", "playback.html", "report.json"}
    assert [p.name for p in disk.iterdir()] == ["out"]  # no stage, no lock left


def test_a_folder_that_is_not_an_output_is_not_replaced(case, tmp_path, capsys):
    """--out naming a folder of the user's (no report.json or line.json): exit 2, kept as it
    was, rather than replaced whole."""
    home = tmp_path / "home"
    (home / "sub").mkdir(parents=True)
    (home / "notes.txt").write_text("mine")
    assert main(["retime", str(case), "--out", str(home), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not an output folder of kinetime" in err[0], err
    assert sorted(p.name for p in home.iterdir()) == ["notes.txt", "sub"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["home", "in"]  # no stage, no lock
