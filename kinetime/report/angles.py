"""Angles as a press-line engineer reads them: a crank phase rounded, then in [0, 360) (never
"360.00"), and a range of phases by its two ends in [0, 360), saying so where it runs across
0 or is the whole turn."""

from __future__ import annotations

#: A range at least this wide [deg] is every angle (a range stops a resolution short of a turn).
WHOLE_TURN_DEG = 359.9


def angle_text(deg: float, digits: int = 2) -> str:
    """``deg`` [deg] rounded to ``digits``, then in [0, 360): 359.999 -> "0.00"."""
    return f"{round(float(deg), digits) % 360.0:.{digits}f}"


def range_text(low: float, high: float, digits: int = 2) -> str:
    """The phases ``low`` .. ``high`` [deg] (``low <= high``, either maybe outside [0, 360)):
    "every phase (the whole turn)", or both ends in [0, 360) and " (across 0)" where the
    range runs through 0."""
    if high - low >= WHOLE_TURN_DEG:
        return "every phase (the whole turn)"
    start, end = angle_text(low, digits), angle_text(high, digits)
    across = " (across 0)" if float(end) < float(start) else ""
    return f"{start} .. {end} deg{across}"
