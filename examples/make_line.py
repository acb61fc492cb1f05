"""Make ``examples/line/line.toml``: a tandem line of three crank presses and two robots of
different kinds, each with its own period.

- ``feeder``: the 5-axis feeder (``robots/feeder5.urdf``, ``examples/feeder5/traj.csv``, its own
  period 3.75 s, 16 SPM) at x = 0 unloads press-1 (x = -3 m) and loads press-2 (x = +3 m).
- ``tender``: the 7-axis press-tending arm (``robots/press7.urdf``, ``examples/press7/traj.csv``,
  7.0 s, 8.6 SPM) at x = 6 m unloads press-2 and loads press-3 (x = 9 m).

The line runs at :data:`PERIOD` (both robots are retimed to it). Press-2 is shared: the tender
takes the stamped part out, then the feeder puts the next blank in, both in one opening of the
press. The feeder starts the line clock (offset 0); the tender's offset is chosen so that it
leaves press-2's die area :data:`GAP` seconds before the feeder enters it (the visits' line
times come from the retimes at the line period, Eq. (1)-(8)); the line accepts no less than
:data:`MIN_SEPARATION`. Every press's phase is ``"auto"``:
``kinetime line`` chooses it. Run from the repository root: ``python examples/make_line.py``.
"""

from __future__ import annotations

from pathlib import Path

from kinetime.line import read_line
from kinetime.line.run import retime_robot

HERE = Path(__file__).resolve().parent
OUT = HERE / "line" / "line.toml"
#: The line period [s] (6.7 SPM).
PERIOD = 9.0
#: Between the tender's exit from press-2's die area and the feeder's entry [s].
GAP = 0.3
#: The least such time the line accepts (``min_separation``) [s].
MIN_SEPARATION = 0.25
#: Press centres along the line [m].
PRESS_X = (-3.0, 3.0, 9.0)

HEADER = """# Made by examples/make_line.py: three crank presses and two robots of different
# kinds on one line clock. The feeder (16 SPM alone) and the tender (8.6 SPM alone)
# both run at {period} s.
# Press-2 is shared: the tender unloads it, then the feeder loads it, in one opening.
period = {period}
safety_margin = 0.05
# one robot out of a press's die area this long [s] before the next comes in
min_separation = {min_separation}
"""

PRESS = """
[[presses]]
name = "press-{i}"
[presses.lower_die]
size = [2.5, 2.0, 0.7]
center = [{x}, 0.0, 1.15]
[presses.upper_die]
size = [2.5, 2.0, 0.7]
center_xy = [{x}, 0.0]
[presses.press]
kind = "crank"
stroke = 2.0
rod_ratio = 0.2
top = 3.6
phase_deg = "auto"
"""

ROBOTS = """
[[robots]]
name = "feeder"
urdf = "../../robots/feeder5.urdf"
trajectory = "../feeder5/traj.csv"
unloads = "press-1"
loads = "press-2"
offset = 0.0
die_areas = [[531, 1846], [2306, 3552]]
redundant = ["D4", "R6"]
limits = "../feeder5/joint_limits.yaml"
max_die_move = [0.02, 0.02]
# the crossbar takes the part 0.05 m above the pass line
[[robots.pairs]]
a = "tool"
b = "*.lower_die"
margin = 0.0
reason = "the crossbar on the part at pick and place"
[[robots.pairs]]
a = "wrist"
b = "*.lower_die"
margin = 0.02
reason = "the wrist over the part at pick and place"

[[robots]]
name = "tender"
urdf = "../../robots/press7.urdf"
trajectory = "../press7/traj.csv"
base = [6.0, 0.0, 0.0]
unloads = "press-2"
loads = "press-3"
offset = {offset}
die_areas = [[550, 1350], [2550, 3350]]
redundant = ["J7"]
limits = "../press7/joint_limits.yaml"
# the cups take the part
[[robots.pairs]]
a = "crossbar#*"
b = "*.lower_die"
margin = 0.0
reason = "the cups on the part"
"""


def write(offset: float) -> None:
    presses = "".join(PRESS.format(i=i + 1, x=x) for i, x in enumerate(PRESS_X))
    header = HEADER.format(period=PERIOD, min_separation=MIN_SEPARATION)
    text = header + presses + ROBOTS.format(offset=f"{offset:.4f}")
    OUT.parent.mkdir(exist_ok=True)
    OUT.write_text(text, encoding="utf-8")


def main() -> None:
    write(0.0)
    line = read_line(OUT)
    visits = {}
    for name in ("feeder", "tender"):
        result = retime_robot(line, name, PERIOD)
        for phase in result.press_phases:
            span = (phase.exit - phase.enter) * result.timing.dt
            visits[name, phase.station] = (phase.enter_time, span)
    feeder_in, _ = visits["feeder", "press-2"]
    tender_in, tender_span = visits["tender", "press-2"]
    offset = (feeder_in - GAP - tender_span - tender_in) % PERIOD
    write(offset)
    print(f"wrote {OUT} (tender offset {offset:.4f} s)")


if __name__ == "__main__":
    main()
