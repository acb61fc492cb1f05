"""Run seeded mutations of the shipped feeder5 example through ``kinetime retime`` in one
process and write each case's outcome as a JSON line.

Used by tests/test_fuzz.py, which runs this script in a subprocess: a crash (a signal) or a
hang then fails the test naming the case instead of taking pytest down. Each case runs
``main()`` on a fresh copy of the example with one mutation of the CSV, the cell file, the
URDF or the command line, its stderr (the C++ parsers' included) captured at the descriptor.

    python tests/fuzz_driver.py OUT.jsonl --seed 0 --cases 60
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "feeder5"
URDF = ROOT / "robots" / "feeder5.urdf"
#: Seconds one case may take before it counts as a hang.
CASE_TIMEOUT = 60

TOKENS = [
    "",
    "nan",
    "-inf",
    "1e400",
    "1e300",
    "-1e155",
    "0",
    "-1",
    "1_000",
    "\u0661",
    "abc",
    '"',
    "1,2",
    "true",
    "[]",
    "[[1]]",
    '"x"',
    "{a = 1}",
    "0x10",
    " ",
]


def mutate_csv(text: str, rng: random.Random) -> str:
    lines = text.splitlines()
    kind = rng.choice(["cell", "cell", "drop-rows", "header", "row", "truncate", "bytes"])
    if kind == "cell":
        i = rng.randrange(len(lines))
        cells = lines[i].split(",")
        cells[rng.randrange(len(cells))] = rng.choice(TOKENS)
        lines[i] = ",".join(cells)
    elif kind == "drop-rows":
        a = rng.randrange(1, len(lines))
        del lines[a : a + rng.choice([1, 10, 1000, 4000])]
    elif kind == "header":
        cells = lines[0].split(",")
        cells[rng.randrange(len(cells))] = rng.choice(["t", "x", "", "D1", "y", "R2", "roll"])
        lines[0] = ",".join(cells)
    elif kind == "row":
        i = rng.randrange(1, len(lines))
        lines.insert(i, rng.choice([lines[i], lines[0], "1,2", ",,,,,", lines[i] + ",1"]))
    elif kind == "truncate":
        return text[: rng.randrange(len(text))]
    else:
        data = bytearray(text.encode())
        for _ in range(rng.randint(1, 5)):
            data[rng.randrange(len(data))] = rng.randrange(256)
        return data.decode("latin-1")
    return "\n".join(lines) + "\n"


def mutate_toml(text: str, rng: random.Random) -> str:
    lines = text.splitlines()
    value_lines = [i for i, ln in enumerate(lines) if "=" in ln]
    kind = rng.choice(["value", "value", "value", "drop", "unknown", "bytes"])
    if kind == "value":
        i = rng.choice(value_lines)
        key = lines[i].split("=")[0]
        lines[i] = f"{key}= {rng.choice(TOKENS + ['1e155', '1e20', '-5.0', '[1e155, 1, 1]'])}"
    elif kind == "drop":
        del lines[rng.choice(value_lines)]
    elif kind == "unknown":
        lines.insert(rng.randrange(len(lines)), "colour = 3")
    else:
        data = bytearray(text.encode())
        data[rng.randrange(len(data))] = rng.randrange(32, 127)
        return data.decode("latin-1")
    return "\n".join(lines) + "\n"


def mutate_urdf(text: str, rng: random.Random) -> str:
    import re

    attrs = [m for m in re.finditer(r'(\w+)="([^"]*)"', text)]
    kind = rng.choice(["attr", "attr", "attr", "drop", "bytes"])
    if kind == "attr":
        m = rng.choice(attrs)
        new = rng.choice(["-1", "nan", "1e300", "", "0 0", "1 2 3 4", "abc", "-0.5 1 1", "1e-300"])
        return text[: m.start(2)] + new + text[m.end(2) :]
    if kind == "drop":
        tags = [m for m in re.finditer(r"<(collision|visual|geometry|origin|limit)[^>]*/?>", text)]
        m = rng.choice(tags)
        return text[: m.start()] + text[m.end() :]
    data = bytearray(text.encode())
    data[rng.randrange(len(data))] = rng.randrange(32, 127)
    return data.decode("latin-1")


FLAGS = [
    ["--dt", "1e-300"],
    ["--dt", "nan"],
    ["--dt", "0"],
    ["--line-period", "inf"],
    ["--line-period", "1e6"],
    ["--die-area", "5000:10"],
    ["--die-area", "10:10"],
    ["--redundant", "D4,D4"],
    ["--redundant", "nope"],
    ["--tool", "base_link"],
    ["--tool", "R2"],
    ["--task", "x,y"],
    ["--task", ""],
    ["--limits", "cell.toml"],
    ["--allocation", "optimal"],
    ["--max-samples", "-1"],
]


def make_case(rng: random.Random, folder: Path) -> tuple[str, list[str]]:
    """Copy the example into ``folder``, mutate one input; the command line and a label."""
    shutil.copy(EXAMPLE / "traj.csv", folder / "traj.csv")
    shutil.copy(EXAMPLE / "cell.toml", folder / "cell.toml")
    shutil.copy(EXAMPLE / "joint_limits.yaml", folder / "joint_limits.yaml")
    shutil.copy(URDF, folder / "feeder5.urdf")
    target = rng.choice(["csv", "csv", "cell", "cell", "urdf", "urdf", "flags", "limits"])
    extra: list[str] = []
    if target == "csv":
        p = folder / "traj.csv"
        p.write_text(mutate_csv(p.read_text(), rng), encoding="latin-1")
    elif target == "cell":
        p = folder / "cell.toml"
        p.write_text(mutate_toml(p.read_text(), rng), encoding="latin-1")
    elif target == "urdf":
        p = folder / "feeder5.urdf"
        p.write_text(mutate_urdf(p.read_text(), rng), encoding="latin-1")
    elif target == "limits":
        p = folder / "joint_limits.yaml"
        p.write_bytes(
            rng.choice(
                [b"\x00\xff\xfe", b"joint_limits: 3", b"joint_limits:\n  R2: {max_jerk: -1}"]
            )
        )
    else:
        extra = rng.choice(FLAGS)
    argv = ["retime", str(folder / "feeder5.urdf"), str(folder / "traj.csv"), "--no-plots", "-q"]
    return target, argv + extra


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


class _Hang(Exception):
    pass


def _alarm(_signum, _frame):
    raise _Hang


def run_case(argv: list[str], folder: Path) -> dict:
    from kinetime.cli import main

    before = snapshot(folder)
    err_file = tempfile.TemporaryFile()
    saved = os.dup(2)
    os.dup2(err_file.fileno(), 2)
    sys.stderr = os.fdopen(os.dup(2), "w", buffering=1)
    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(CASE_TIMEOUT)
    start = time.perf_counter()
    try:
        code = main(argv)
    except _Hang:
        code = "hang"
    except BaseException as exc:  # noqa: BLE001 - any escape is a finding
        code = f"raised {type(exc).__name__}"
    finally:
        signal.alarm(0)
        sys.stderr.flush()
        sys.stderr.close()
        os.dup2(saved, 2)
        os.close(saved)
        sys.stderr = sys.__stderr__
    err_file.seek(0)
    err = err_file.read().decode(errors="replace")
    after = snapshot(folder)
    out_dir = folder / "traj-retimed"
    inputs_same = all(after.get(k) == v for k, v in before.items())
    written = sorted(set(after) - set(before))
    return {
        "code": code,
        "seconds": round(time.perf_counter() - start, 2),
        "stderr": err.strip().splitlines(),
        "inputs_unchanged": inputs_same,
        "written": written if code == 2 else [],
        "out_dir": out_dir.exists(),
    }


def main_() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("out", type=Path)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cases", type=int, default=60)
    parser.add_argument("--budget", type=float, default=60.0, help="stop after this long [s]")
    parser.add_argument("--only", type=int, help="run only this case (to reproduce it)")
    parser.add_argument("--keep", type=Path, help="with --only: leave the case's files here")
    args = parser.parse_args()
    rng = random.Random(args.seed)
    start = time.perf_counter()
    with open(args.out, "w") as log:
        for k in range(args.cases):
            if time.perf_counter() - start > args.budget:
                break
            with tempfile.TemporaryDirectory() as tmp:
                folder = Path(tmp)
                target, argv = make_case(rng, folder)
                if args.only is not None and k != args.only:
                    continue
                if args.keep is not None:
                    shutil.copytree(folder, args.keep, dirs_exist_ok=True)
                log.write(json.dumps({"case": k, "target": target, "argv": argv[3:]}) + "\n")
                log.flush()  # the last case started, should this process die
                outcome = run_case(argv, folder)
                log.write(json.dumps({"case": k, **outcome}) + "\n")
                log.flush()


if __name__ == "__main__":
    main_()
