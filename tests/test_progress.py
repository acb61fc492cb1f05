"""Progress lines of the long stages: at most one a second (none in the first), the message made
only when said; the press phase search says how many sweeps it has run and its best so far."""

from __future__ import annotations

import re

from helpers import ROOT

import kinetime.progress as progress_module
from kinetime import retime
from kinetime.cell.reader import parse_cell
from kinetime.cell.toml import tomllib
from kinetime.method.trajectory import read_trajectory
from kinetime.progress import Progress

FEEDER = ROOT / "examples" / "feeder5"


def test_a_line_a_second_and_the_message_made_only_when_said(monkeypatch):
    now = iter([0.0, 0.5, 1.2, 1.5, 2.1, 2.3, 5.0, 6.0, 7.0])
    monkeypatch.setattr(progress_module.time, "perf_counter", lambda: next(now))
    said, made = [], []

    def message():
        made.append(1)
        return f"step {len(made)}"

    lines = Progress(said.append)  # starts at 0.0
    for _ in range(6):  # at 0.5, 1.2, 1.5, 2.1, 2.3, 5.0
        lines.tick(message)
    # due at 1.2 (1.2 s after the start), 2.3 (1.1 s after 1.2) and 5.0; not at 2.1 (0.9 s)
    assert said == ["step 1, 1 s", "step 2, 2 s", "step 3, 5 s"]
    assert len(made) == 3
    quiet = Progress(None, every=0.0)
    quiet.tick(lambda: 1 / 0)  # nowhere to say it: the message is never made


def test_the_phase_search_says_its_sweeps_and_its_best(monkeypatch):
    monkeypatch.setattr(progress_module, "PROGRESS_EVERY", 0.0)  # every sweep says
    text = re.sub(r"phase_deg = [0-9.]+", 'phase_deg = "auto"', (FEEDER / "cell.toml").read_text())
    cell = parse_cell(tomllib.loads(text), FEEDER / "cell.toml")
    said = []
    result = retime(
        read_trajectory(FEEDER / "traj.csv"),
        cell,
        robot=ROOT / "robots/feeder5.urdf",
        progress=said.append,
    )
    pattern = re.compile(r"choosing (press-\d)'s phase: (\d+) sweeps, best clearance minus "
                         r"margin so far (-?\d+\.\d{4}) m, \d+ s")  # fmt: skip
    found = [m.groups() for m in map(pattern.fullmatch, said) if m]
    choices = {c.station: c for c in result.collision.phases}
    for station, choice in choices.items():
        mine = [(int(n), float(best)) for s, n, best in found if s == station]
        assert [n for n, _ in mine] == list(range(1, choice.evaluations + 1))
        bests = [b for _, b in mine]
        assert bests == sorted(bests)  # a best so far never falls
        assert abs(bests[-1] - choice.clearance) <= 5e-5 or bests[-1] > choice.clearance
    # the presses are chosen one after the other: every press-1 line before press-2's
    order = [s for s, _, _ in found]
    assert order == sorted(order) and set(order) == set(choices)


def test_a_lines_offset_search_says_its_trials(monkeypatch, tmp_path):
    from kinetime.line import read_line
    from kinetime.line.offset_search import choose_offsets
    from kinetime.line.run import retime_robot

    monkeypatch.setattr(progress_module, "PROGRESS_EVERY", 0.0)
    example = ROOT / "examples" / "line" / "line.toml"
    text = example.read_text().replace("offset = 2.2426", 'offset = "auto"')
    assert 'offset = "auto"' in text
    text = text.replace('"../', f'"{example.parent}/../')  # its paths from anywhere
    path = tmp_path / "line.toml"
    path.write_text(text)
    line = read_line(path)
    results = {r.name: retime_robot(line, r.name, 9.0) for r in line.robots}
    said = []
    _, choices = choose_offsets(line, 9.0, results, said.append)
    counts = [
        int(m.group(1))
        for m in map(re.compile(r"choosing tender's offset: (\d+) trials, \d+ s").fullmatch, said)
        if m
    ]
    assert counts == list(range(1, choices["tender"].evaluations + 1))


def test_the_command_says_its_progress_and_q_silences_it(monkeypatch, tmp_path, capsys):
    """``kinetime retime`` of the feeder with its phases ``"auto"``: the phase search's lines
    and the stages' on stderr (its clock made to run 10 s a reading, so every line is due);
    with ``-q`` not one line."""
    from types import SimpleNamespace

    from kinetime.cli import main

    readings = iter(range(0, 10**7, 10))
    clock = SimpleNamespace(perf_counter=lambda: float(next(readings)))
    monkeypatch.setattr(progress_module, "time", clock)
    text = re.sub(r"phase_deg = [0-9.]+", 'phase_deg = "auto"', (FEEDER / "cell.toml").read_text())
    text = text.replace('"joint_limits.yaml"', f'"{FEEDER / "joint_limits.yaml"}"')
    cell = tmp_path / "cell.toml"
    cell.write_text(text)
    args = ["retime", str(ROOT / "robots/feeder5.urdf"), str(FEEDER / "traj.csv")]
    args += ["--cell", str(cell), "--no-plots"]
    assert main([*args, "--out", str(tmp_path / "loud")]) == 0
    loud = capsys.readouterr().err.splitlines()
    assert any(re.search(r"choosing press-1's phase: 1 sweeps", line) for line in loud)
    assert all(line.startswith("kinetime: [") for line in loud)
    assert len(loud) > 10
    assert main([*args, "--out", str(tmp_path / "quiet"), "-q"]) == 0
    assert capsys.readouterr().err == ""
    assert (tmp_path / "quiet" / "report.json").is_file()


def test_a_lines_phase_stage_says_each_press_s_sweeps(monkeypatch):
    """``kinetime line``'s phase stage says, for each ``"auto"`` press in turn, how many
    sweeps its search has run (as a retime's does), counting to the sweeps its choice ran."""
    from kinetime.line import read_line
    from kinetime.line.run import run_line

    monkeypatch.setattr(progress_module, "PROGRESS_EVERY", 0.0)
    said = []
    result = run_line(read_line(ROOT / "examples" / "line" / "line.toml"), say=said.append)
    pattern = re.compile(r"choosing (press-\d)'s phase: (\d+) sweeps, best clearance minus "
                         r"margin so far (-?\d+\.\d{4}) m, \d+ s")  # fmt: skip
    found = [m.groups() for m in map(pattern.fullmatch, said) if m]
    assert {s for s, _, _ in found} == set(result.choices)
    for press, choice in result.choices.items():
        counts = [int(n) for s, n, _ in found if s == press]
        assert counts == list(range(1, choice.evaluations + 1))


def test_fastest_says_each_trial_as_it_ends_and_how_many_while_none_does(monkeypatch):
    """``--fastest``'s batch of trials: each said as it ends (the quick one first), a line of
    how many have ended while none does, and the trials returned in the order submitted."""
    import time
    from concurrent.futures import ThreadPoolExecutor

    import kinetime.line.fastest as fastest
    from kinetime.line.fastest import Trial

    monkeypatch.setattr(fastest, "HEARTBEAT", 0.05)

    def slow(period: float, seconds: float) -> Trial:
        time.sleep(seconds)
        return Trial(period, period > 12.0, "" if period > 12.0 else "tender: II: clearance")

    said = []
    with ThreadPoolExecutor(2) as pool:
        futures = [pool.submit(slow, 12.5, 0.6), pool.submit(slow, 11.9, 0.2)]
        found = fastest._collected(futures, said.append)
    assert [t.period for t in found] == [12.5, 11.9]
    ends = [s for s in said if s.startswith("period ")]
    assert ends == ["period 11.9000 s: tender: II: clearance", "period 12.5000 s: holds"]
    beats = [s for s in said if s.startswith("trials: ")]
    assert any(s.startswith("trials: 0 of 2 done") for s in beats)
    assert any(s.startswith("trials: 1 of 2 done") for s in beats)
    assert said.index(ends[0]) < said.index(next(b for b in beats if b.startswith("trials: 1")))
