"""A press line as values: presses in line order, the robots that unload and load them, and the
line period. Each robot's :class:`~kinetime.cell.model.Cell` is derived from the line
(:meth:`Line.cell_for`), so one robot of a line runs as a cell of its own.

Line time ``t`` runs from 0 to P_S; a robot whose ``offset`` is ``o`` is at sample 0 of its
retimed cycle at line time ``o``, so its own time is ``(t - o) mod P_S``. A press's ``phase_deg``
is its crank angle at line time 0; in a robot's own time frame it is
``phase_deg + 360 * o / P_S``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from ..cell.model import Cell, Station


@dataclass(frozen=True)
class LineRobot:
    """One robot of the line.

    Attributes:
        name: its name in reports and folder names ("feeder-1").
        urdf: its URDF.
        trajectory: its own cycle's CSV (period P_M).
        unloads: the press it takes parts out of, or None.
        loads: the press it puts parts into, or None.
        offset: the line time [s] at which its retimed cycle starts.
        cell: its own settings as a cell (base, tool, roles, die areas, districts, limits,
            pairs, ...), without line period or stations.
        auto_offset: ``offset = "auto"``: the line run chooses it
            (:mod:`~kinetime.line.offsets`); ``offset`` is 0 until then.
    """

    name: str
    urdf: Path
    trajectory: Path
    unloads: str | None
    loads: str | None
    offset: float
    cell: Cell
    auto_offset: bool = False

    @property
    def presses(self) -> tuple[str, ...]:
        """The presses it serves, unloaded first."""
        return tuple(p for p in (self.unloads, self.loads) if p is not None)


@dataclass(frozen=True)
class Line:
    """A line file's content.

    Attributes:
        path: the line file.
        period: P_S [s], or None for ``"auto"`` (the slowest robot's own period).
        presses: the presses in line order, each a station (dies, press, ``die_area_x``).
        robots: the robots in file order.
        safety_margin: the clearance every pair needs unless a rule says otherwise [m].
        package_dirs: where the robots' ``package://`` URIs resolve (the file's
            ``package_dirs`` and ``--package-dir``).
        min_separation: the least time between one robot leaving a press's die area and the
            next entering it [s].
    """

    path: Path
    period: float | None
    presses: tuple[Station, ...]
    robots: tuple[LineRobot, ...]
    safety_margin: float = 0.05
    package_dirs: tuple[Path, ...] = ()
    min_separation: float = 0.0

    def press(self, name: str) -> Station:
        return next(p for p in self.presses if p.name == name)

    def robot(self, name: str) -> LineRobot:
        return next(r for r in self.robots if r.name == name)

    def served_by(self, press: str) -> tuple[LineRobot, ...]:
        """The robots that unload or load ``press``."""
        return tuple(r for r in self.robots if press in r.presses)

    def cell_for(self, name: str, period: float, phases: dict[str, float] | None = None) -> Cell:
        """Robot ``name``'s cell at line period ``period`` [s]: its presses as stations, their
        phases in its own time frame (``phases``: press -> line phase [deg], for the ``"auto"``
        ones once chosen; an unchosen ``"auto"`` press stays ``"auto"``), no neighbours (a
        line's robots are each other's neighbours, :mod:`~kinetime.line.check`)."""
        robot = self.robot(name)
        phases = phases or {}
        stations = []
        for press_name in robot.presses:
            st = self.press(press_name)
            if st.press is not None:
                line_phase = phases.get(st.name, st.press.phase_deg)
                own = (line_phase + 360.0 * robot.offset / period) % 360.0
                auto = st.auto_phase and st.name not in phases
                st = replace(st, press=replace(st.press, phase_deg=own), auto_phase=auto)
            stations.append(st)
        return replace(robot.cell, path=self.path, line_period=period, stations=tuple(stations))
