"""The ``kinetime`` command's one-shot run (``main(..., one_shot=True)``): what lives to the
exit is frozen out of the garbage collector, and the outputs are those of an ordinary call."""

import json
import subprocess
import sys

from helpers import ROOT

EXAMPLE = ROOT / "examples" / "feeder5"
#: In a fresh process: the example retimed by ``main`` (one-shot or not), then the number of
#: objects frozen out of the collector.
RUN = """
import gc, sys
from kinetime.cli import main
code = main(sys.argv[2:], one_shot=sys.argv[1] == "1")
print(gc.get_freeze_count(), code)
"""


def _run(one_shot: bool, out) -> tuple[int, int]:
    args = ["retime", str(ROOT / "robots" / "feeder5.urdf"), str(EXAMPLE / "traj.csv")]
    args += ["--out", str(out), "-q", "--no-plots"]
    proc = subprocess.run(
        [sys.executable, "-c", RUN, "1" if one_shot else "0", *args],
        capture_output=True,
        text=True,
        check=True,
    )
    frozen, code = proc.stdout.split()
    return int(frozen), int(code)


def test_a_one_shot_retime_freezes_what_lives_to_the_exit_and_writes_the_same(tmp_path):
    frozen, code = _run(True, tmp_path / "one")
    plain, plain_code = _run(False, tmp_path / "plain")
    assert plain == 0  # a caller in one process keeps its collector as it was
    assert frozen > 10_000  # the modules (numpy, scipy, pinocchio: 60,000 objects), the result
    assert code == plain_code == 0
    one, two = (tmp_path / d for d in ("one", "plain"))
    assert (one / "retimed.csv").read_bytes() == (two / "retimed.csv").read_bytes()
    a, b = (json.loads((d / "report.json").read_text()) for d in (one, two))
    a.pop("timing"), b.pop("timing")
    assert a == b
