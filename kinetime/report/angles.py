"""Angles as a press-line engineer reads them: a crank phase rounded, then in [0, 360) (never
"360.00"), and a range of phases by its two ends in [0, 360), saying so where it runs across
0 or is the whole turn."""

from __future__ import annotations

import math

#: A range at least this wide [deg] is every angle (a range stops a resolution short of a turn).
WHOLE_TURN_DEG = 359.9


def angle_text(deg: float, digits: int = 2) -> str:
    """``deg`` [deg] rounded to ``digits``, then in [0, 360): 359.999 -> "0.00"."""
    return f"{round(float(deg), digits) % 360.0:.{digits}f}"


def range_text(low: float, high: float, digits: int = 2) -> str:
    """The phases ``low`` .. ``high`` [deg] (``low <= high``, either maybe outside [0, 360)):
    "every phase (the whole turn)", or both ends in [0, 360) and " (across 0)" where the
    range runs through 0 (one that ends at 0 ends at "360")."""
    if high < low:
        raise ValueError(
            f"a range of phases from {low} to {high} deg: its high end is below its low"
        )
    if high - low >= WHOLE_TURN_DEG:
        return "every phase (the whole turn)"
    lo, hi = round(float(low), digits), round(float(high), digits)
    start, end = angle_text(lo, digits), angle_text(hi, digits)
    turns = math.floor(lo / 360.0), math.floor(hi / 360.0)
    if hi > lo and hi % 360.0 == 0.0:  # ends where a turn does
        end, turns = f"{360.0:.{digits}f}", (turns[0], turns[0])
    across = " (across 0)" if turns[0] != turns[1] else ""
    return f"{start} .. {end} deg{across}"


def phases_text(phases) -> str:
    """The progress line of chosen press phases, from (press, phase [deg]) pairs:
    "press phases: press-1 2.11 deg, press-2 177.96 deg"."""
    return "press phases: " + ", ".join(f"{name} {angle_text(deg)} deg" for name, deg in phases)
