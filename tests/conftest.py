"""Shared fixtures (the helpers they use live in ``helpers.py``)."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers import smooth_cycle

from kinetime.method.trajectory import Trajectory

EXAMPLE_LINE = Path(__file__).resolve().parents[1] / "examples" / "line" / "line.toml"


@pytest.fixture
def paper_cycle() -> Trajectory:
    return smooth_cycle()


@pytest.fixture(scope="session")
def auto_line(tmp_path_factory):
    """The example line with the tender's offset "auto", its robots retimed to 9 s."""
    from kinetime.line import read_line
    from kinetime.line.run import retime_robot

    text = EXAMPLE_LINE.read_text().replace("offset = 2.2426", 'offset = "auto"')
    text = text.replace('"../', f'"{EXAMPLE_LINE.parent}/../')
    path = tmp_path_factory.mktemp("line") / "line.toml"
    path.write_text(text)
    line = read_line(path)
    return line, {r.name: retime_robot(line, r.name, 9.0) for r in line.robots}
