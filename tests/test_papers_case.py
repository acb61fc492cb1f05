"""The paper's own case run as the paper runs it (``tune = false``, its district parameters,
the default ``max_die_move`` of 10 mm / 10 mrad): its 200 ignored samples move the tool more
than that inside the die areas. A result that misses a bound is a failed check: exit 1 with the
outputs written and the bound named, in ``retime`` and in ``line``."""

import json
import shutil

from helpers import ROOT

from kinetime.cli import main

EXAMPLE = ROOT / "examples" / "feeder5"
DISTRICTS = "[[districts]]\nsigma = 3.2\nignore = 200\n[[districts]]\nsigma = 1.0\n"


def _without_max_die_move(text: str) -> str:
    return "\n".join(line for line in text.splitlines() if not line.startswith("max_die_move"))


def test_the_papers_case_untuned_exits_1_naming_the_die_move_bound(tmp_path, capsys):
    for name in ("traj.csv", "joint_limits.yaml"):
        shutil.copy(EXAMPLE / name, tmp_path / name)
    cell = _without_max_die_move((EXAMPLE / "cell.toml").read_text())
    (tmp_path / "cell.toml").write_text(cell.replace("tune = true", "tune = false"))
    out = tmp_path / "out"
    urdf = str(ROOT / "robots" / "feeder5.urdf")
    code = main(["retime", urdf, str(tmp_path / "traj.csv"), "--out", str(out), "-q", "--no-plots"])
    assert code == 1
    doc = json.loads((out / "report.json").read_text())
    assert (out / "retimed.csv").is_file() and (out / "report.txt").is_file()
    assert [(d["sigma"], d["ignored"]) for d in doc["districts"]] == [(3.2, 200), (1.0, 0)]
    move = doc["die_area_move"]
    x = move["channels"]["x"]["value"]
    assert 0.01 < x < 0.02 and not move["within"] and move["limit"] == {"m": 0.01, "rad": 0.01}
    # the standards the paper judges hold (the shipped example passes them at 20 mm): only the
    # bound fails, and it is named first, in the report and on stderr
    assert all(s["pass"] for s in doc["standards"].values()) and not doc["passed"]
    bound = f"die-area move x {x:.4g} m > 0.01 m (max_die_move)"
    assert doc["failed"][0] == bound and bound in capsys.readouterr().err
    assert "BEYOND max_die_move" in (out / "report.txt").read_text()


def test_the_papers_case_untuned_in_a_line_exits_1_with_its_outputs(tmp_path):
    text = (ROOT / "examples" / "line" / "line.toml").read_text()
    text = text.replace('"../', f'"{ROOT}/examples/line/../')
    text = text.replace("max_die_move = [0.02, 0.02]\n", "tune = false\n" + DISTRICTS.replace(
        "[[districts]]", "[[robots.districts]]"))  # fmt: skip
    # the paper's fixed districts bring the feeder 0.24 s from the tender in press-2
    text = text.replace("min_separation = 0.25", "min_separation = 0.1")
    path = tmp_path / "line.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["line", str(path), "--out", str(out), "--workers", "1", "-q"]) == 1
    doc = json.loads((out / "line.json").read_text())
    feeder = doc["robots"]["feeder"]
    assert not feeder["passed"] and feeder["failed"][0].startswith("die-area move ")
    assert feeder["failed"][0].endswith("> 0.01 m (max_die_move)")
    assert (out / "feeder" / "retimed.csv").is_file()
