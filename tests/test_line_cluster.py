"""``kinetime line`` through its pools: a local Dask cluster gives the same outputs as the default
process pool (timings aside), and ``--fastest`` finds a period that holds with a failure 1% below
it, as named."""

from __future__ import annotations

import json

import pytest
from helpers import ROOT

from kinetime.cli import main
from kinetime.line import read_line
from kinetime.line.executor import executor
from kinetime.line.fastest import RESOLUTION, fastest_period, trial

EXAMPLE = ROOT / "examples" / "line" / "line.toml"


def _without_timing(doc):
    """The document without its timings, every float compared to 9 digits and the body pairs
    by name (a phase or a clearance found in another worker process, after other work there,
    may differ in its 10th-12th digit: 2e-9 deg of a phase chosen to 0.05 deg, 1e-10 m of a
    clearance, which reorders pairs of nearly equal clearance)."""
    if isinstance(doc, dict):
        return {k: _without_timing(v) for k, v in doc.items() if k != "timing"}
    if isinstance(doc, list):
        if doc and all(isinstance(v, dict) and {"a", "b"} <= set(v) for v in doc):
            doc = sorted(doc, key=lambda v: (v["a"], v["b"]))  # body pairs: near-ties swap
        return [_without_timing(v) for v in doc]
    if isinstance(doc, float):
        return pytest.approx(doc, rel=1e-9, abs=1e-9)
    return doc


def test_a_dask_cluster_gives_the_default_runs_outputs(tmp_path):
    distributed = pytest.importorskip("distributed")
    local, remote = tmp_path / "local", tmp_path / "dask"
    assert main(["line", str(EXAMPLE), "--out", str(local), "--no-plots", "-q"]) == 0
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        args = ["line", str(EXAMPLE), "--out", str(remote), "--no-plots", "-q"]
        assert main([*args, "--scheduler", cluster.scheduler_address]) == 0
    one = json.loads((local / "line.json").read_text())
    two = json.loads((remote / "line.json").read_text())
    assert _without_timing(one) == _without_timing(two)
    for robot in ("feeder", "tender"):
        assert (local / robot / "retimed.csv").read_bytes() == (
            remote / robot / "retimed.csv"
        ).read_bytes()
        a = json.loads((local / robot / "report.json").read_text())
        b = json.loads((remote / robot / "report.json").read_text())
        assert _without_timing(a) == _without_timing(b)


def test_no_scheduler_there_is_one_line(tmp_path, capsys):
    args = ["line", str(EXAMPLE), "--out", str(tmp_path / "o"), "-q"]
    assert main([*args, "--scheduler", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--scheduler" in err
    assert not (tmp_path / "o").exists()


def test_the_fastest_period_holds_and_one_percent_below_fails():
    line = read_line(EXAMPLE)
    with executor(2) as (pool, width):
        found = fastest_period(line, pool, width)
    assert found.lower == pytest.approx(7.0)
    assert found.lower < found.period < 9.0
    at = [t for t in found.trials if t.period == found.period]
    assert at and at[0].holds
    assert found.below is not None and not found.below.holds
    assert found.period - found.below.period <= RESOLUTION
    below = trial(line, 0.99 * found.period)
    assert not below.holds
    # what binds just below is what fails 1% below: the two robots' visits to press-2 overlap
    assert below.kind == found.below.kind == "separation"
    assert "press-2" in below.failure and "press-2" in found.binding
    assert found.below.separation < 0 < at[0].separation


def test_several_line_files_share_one_pool_and_one_table(tmp_path, capsys):
    """Two die sets of one line (here the same file twice, under two names): one summary row
    each, one output folder each, and the same results whatever the number of workers."""
    import re

    text = EXAMPLE.read_text()
    base = EXAMPLE.parent
    text = re.sub(
        r'(urdf|trajectory|limits) = "(\.\./[^"]+)"',
        lambda m: f'{m.group(1)} = "{(base / m.group(2)).resolve()}"',
        text,
    )
    a, b = tmp_path / "die-set-a.toml", tmp_path / "die-set-b.toml"
    a.write_text(text)
    b.write_text(text)
    out = tmp_path / "out"
    argv = ["line", str(a), str(b), "--out", str(out), "--no-plots", "--workers", "2"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    table = printed[printed.rindex("line file") :].splitlines()
    assert len(table) == 3 and "die-set-a.toml" in table[1] and "die-set-b.toml" in table[2]
    assert all(" yes " in row for row in table[1:])
    one = json.loads((out / "die-set-a-retimed" / "line.json").read_text())
    two = json.loads((out / "die-set-b-retimed" / "line.json").read_text())
    del one["line"], two["line"]
    assert _without_timing(one) == _without_timing(two)
    alone = tmp_path / "alone"
    assert main(["line", str(a), "--out", str(alone), "--no-plots", "--workers", "1", "-q"]) == 0
    three = json.loads((alone / "line.json").read_text())
    del three["line"]
    assert _without_timing(three) == _without_timing(one)
