"""A line's cycles read once per file (kinetime.line.reader.line_cycles): robots that run one CSV
share its reading, and the periods and retimes are those of reading it for each robot."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from helpers import ROOT

import kinetime.method.trajectory as trajectory_module
from kinetime.line import read_line
from kinetime.line.reader import line_cycles
from kinetime.line.run import own_periods, retime_robot
from kinetime.method.trajectory import format_csv

EXAMPLE = ROOT / "examples" / "line" / "line.toml"


def test_robots_on_one_csv_read_it_once(monkeypatch):
    line = read_line(EXAMPLE)
    feeder, tender = line.robots
    shared = replace(line, robots=(feeder, replace(tender, trajectory=feeder.trajectory)))
    reads = []
    real = trajectory_module.read_trajectory

    def counted(path, *args, **kwargs):
        reads.append(path)
        return real(path, *args, **kwargs)

    monkeypatch.setattr(trajectory_module, "read_trajectory", counted)
    cycles = line_cycles(shared)
    assert len(reads) == 1 and cycles["feeder"] is cycles["tender"]
    assert len(line_cycles(line)) == 2 and len(reads) == 3  # two files: two reads
    alone = real(feeder.trajectory)
    assert own_periods(shared, cycles) == {"feeder": alone.period, "tender": alone.period}
    assert np.array_equal(cycles["tender"].values, alone.values)


def test_a_retime_given_its_cycle_is_the_retime_that_reads_it(monkeypatch):
    line = read_line(EXAMPLE)
    cycles = line_cycles(line)
    real = trajectory_module.read_trajectory

    def unread(path, *args, **kwargs):
        raise AssertionError(f"{path} read again")

    monkeypatch.setattr(trajectory_module, "read_trajectory", unread)  # the given cycle is used
    given = retime_robot(line, "feeder", 9.0, trajectory=cycles["feeder"])
    monkeypatch.setattr(trajectory_module, "read_trajectory", real)
    read = retime_robot(line, "feeder", 9.0)
    assert format_csv(given.output) == format_csv(read.output)  # retimed.csv, byte for byte
    assert given.timing.districts == read.timing.districts
