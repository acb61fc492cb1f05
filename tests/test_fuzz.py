"""Seeded mutations of the shipped example's CSV, cell, URDF, limits file and flags: never an
internal error, a crash or a hang; on bad input exactly one stderr line naming the input, no
file written; the inputs byte-identical afterwards. The driver runs in its own process
(tests/fuzz_driver.py), so a crash fails this test instead of ending pytest."""

import json
import subprocess
import sys

import pytest
from helpers import ROOT

#: What an exit-2 line names: the mutated file, the option, or the cell key at fault.
NAMED = ("traj.csv", "cell.toml", "feeder5.urdf", "joint_limits.yaml", "--", "die_areas")


@pytest.mark.parametrize("seed", [0, 1])
def test_mutated_inputs_give_exit_0_1_or_2_and_one_clear_line(tmp_path, seed):
    log = tmp_path / "fuzz.jsonl"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "tests" / "fuzz_driver.py"), str(log), "--seed", str(seed)]
        + ["--cases", "40", "--budget", "600"],
        cwd=ROOT,
        capture_output=True,
        timeout=900,
    )
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    started = {r["case"]: r for r in rows if "target" in r}
    ended = {r["case"]: r for r in rows if "code" in r}
    last = max(started)
    assert proc.returncode == 0, f"the driver died ({proc.returncode}) in case {started[last]}"
    assert len(ended) == 40
    problems = []
    for k, case in started.items():
        out = ended[k]
        if out["code"] not in (0, 1, 2) or not out["inputs_unchanged"]:
            problems.append((case, out))
        elif out["code"] == 2:
            lines = out["stderr"]
            named = len(lines) == 1 and any(n in lines[0] for n in NAMED)
            if not (named and lines[0].startswith("kinetime: error: ")) or out["written"]:
                problems.append((case, out))
    codes = sorted(str(o["code"]) for o in ended.values())
    print(f"seed {seed}: {len(ended)} cases, exits {dict((c, codes.count(c)) for c in set(codes))}")
    assert problems == []
