"""The cases of the input fuzz tests (tests/test_fuzz_inputs.py, tests/test_fuzz_input_values.py):
the shipped feeder5 example and the example line copied into a folder with one input changed,
and the contract a refusal keeps: exit 2, exactly one line on stderr (before any progress line,
so ``-v`` shows none), nothing written, every input's bytes unchanged, in bounded time."""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import time
from pathlib import Path

import numpy as np
from helpers import ROOT
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from kinetime.cli import main

EXAMPLE = ROOT / "examples" / "feeder5"
URDF = (ROOT / "robots" / "feeder5.urdf").read_text()
FAST = settings(max_examples=10, deadline=None, suppress_health_check=list(HealthCheck))
#: The longest a refusal may take [s]: a read that blocks or a parse that runs away fails.
BOUNDED_S = 15.0
TRIANGLE = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0]]


def case(folder: Path, urdf: str = URDF, cell: str | None = None, limits: str | None = None):
    """The feeder5 example in ``folder``, with the URDF, cell or limits text given."""
    for name in ("traj.csv", "cell.toml", "joint_limits.yaml"):
        shutil.copy(EXAMPLE / name, folder / name)
    (folder / "feeder5.urdf").write_text(urdf)
    if cell is not None:
        (folder / "cell.toml").write_text(cell)
    if limits is not None:
        (folder / "joint_limits.yaml").write_text(limits)


def hashes(folder: Path) -> dict[str, str]:
    return {
        str(p): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def refused(folder: Path, argv: list[str], capsys) -> str:
    """Run ``kinetime retime`` on the case; assert the contract; its one stderr line."""
    before = hashes(folder)
    names = set(os.listdir(folder))
    capsys.readouterr()
    start = time.perf_counter()
    code = main(["retime", *argv, "--out", str(folder / "out"), "--no-plots", "-v"])
    assert time.perf_counter() - start < BOUNDED_S
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("kinetime: error: "), err
    assert set(os.listdir(folder)) == names and hashes(folder) == before
    return lines[0]


def robot_args(folder: Path, *extra: str) -> list[str]:
    return [str(folder / "feeder5.urdf"), str(folder / "traj.csv"), *extra]


def with_tool_mesh(uri: str, attributes: str = "") -> str:
    """The feeder5 URDF with its tool's collision a mesh ``uri``."""
    i = URDF.index('<link name="tool">')
    j = URDF.index("<collision>", i)
    k = URDF.index("</collision>", j) + len("</collision>")
    mesh = f'<collision><geometry><mesh filename="{uri}" {attributes}/></geometry></collision>'
    return URDF[:j] + mesh + URDF[k:]


def ascii_stl(vertices) -> str:
    rows = []
    for a, b, c in np.asarray(vertices, dtype=float).reshape(-1, 3, 3):
        corners = "".join("vertex " + " ".join(map(repr, map(float, v))) + "\n" for v in (a, b, c))
        rows.append(f"facet normal 0 0 1\nouter loop\n{corners}endloop\nendfacet\n")
    return "solid t\n" + "".join(rows) + "endsolid t\n"


BAD_NUMBER = st.sampled_from([float("nan"), float("inf"), -float("inf"), 1e300, -1e30, 2e6])


LINE = ROOT / "examples" / "line" / "line.toml"


def line_case(folder: Path, urdf: str = URDF, edit=lambda text: text) -> Path:
    """The example line in ``folder``: its files copied there, the feeder's URDF ``urdf``."""
    text = LINE.read_text()
    for name in re.findall(r'(?:urdf|trajectory|limits) = "(\.\./[^"]+)"', text):
        copy = folder / name.replace("../", "").replace("/", "_")
        if not copy.exists():
            shutil.copy((LINE.parent / name).resolve(), copy)
        text = text.replace(f'"{name}"', f'"{copy.name}"')
    (folder / "robots_feeder5.urdf").write_text(urdf)
    (folder / "line.toml").write_text(edit(text))
    return folder / "line.toml"


def line_refused(folder: Path, path: Path, capsys) -> str:
    """Run ``kinetime line`` on the case; assert the contract; its one stderr line."""
    before, names = hashes(folder), set(os.listdir(folder))
    capsys.readouterr()
    start = time.perf_counter()
    code = main(["line", str(path), "--out", str(folder / "out"), "--workers", "1", "-v"])
    assert time.perf_counter() - start < BOUNDED_S
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("kinetime: error: "), err
    assert set(os.listdir(folder)) == names and hashes(folder) == before
    return lines[0]
