"""Whole-cycle uniform scaling: the robot phase-locked to the press, as an electronic cam does.

Every interval becomes ``t_M P_S / P_M``: the path and every sample are kept, and f1, f2 fall to
``(P_M / P_S)^2`` and ``(P_M / P_S)^3`` of the original's. The price is the die areas: the robot
now spends ``P_S / P_M`` times longer in each press opening, so it meets the upper dies at other
crank angles. Standard II is judged with the cell's presses at their shipped phases, and at the
best phases :func:`best_phases` finds (each press's phase swept alone: a press's upper die only
meets the robot, so its pairs' clearance depends on its own phase only).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from compare_measure import Samples

from kinetime.method.spline import uniform_grid

#: Phase offsets tried per press [deg].
PHASE_OFFSETS = np.arange(-45.0, 45.1, 5.0)


def whole_cycle(problem, timing) -> Samples:
    """Every sample at ``k t_M P_S / P_M``; the district ends of ``timing`` as boundaries."""
    n, dt = problem.trajectory.n_samples, problem.trajectory.dt
    times = np.arange(n) * dt * problem.line_period / (n * dt)
    ends = [d.start % n for d in timing.districts] + [d.end % n for d in timing.districts]
    return Samples(times, np.array(problem.samples), tuple(ends))


def occupancy(problem, scale: float) -> list[float]:
    """Seconds the robot spends in each die area (entry to exit), its intervals times ``scale``
    (1 for a retime that keeps the die-area timing, P_S / P_M for the whole-cycle scaling)."""
    n, dt = problem.trajectory.n_samples, problem.trajectory.dt
    out = []
    for w in problem.die_areas:
        out.append(float(((w.exit - w.enter) % n) * dt * scale))
    return out


def rephased(cell, offsets: dict[str, float]):
    """The cell with press ``name``'s phase moved by ``offsets[name]`` [deg]."""
    stations = []
    for st in cell.stations:
        if st.name in offsets and st.press is not None and hasattr(st.press, "phase_deg"):
            press = replace(st.press, phase_deg=st.press.phase_deg + offsets[st.name])
            st = replace(st, press=press)
        stations.append(st)
    return replace(cell, stations=tuple(stations))


def _press_margin(problem, spline, cell, name: str) -> float:
    """The least clearance over margin of the robot's pairs with station ``name``'s upper die
    (the cell reduced to that station, neighbours left out: they do not depend on its phase)."""
    from kinetime.cell.collision import sweep
    from kinetime.cell.scene import build_scene

    alone = replace(
        cell, stations=tuple(st for st in cell.stations if st.name == name), neighbours=()
    )
    n_ch = problem.n_channels
    joints = spline.columns(n_ch, n_ch + len(problem.joint_names))
    grid = uniform_grid(problem.line_period, problem.trajectory.dt)
    scene = build_scene(problem.robot, joints, alone, problem.line_period)
    swept = sweep(scene, grid, alone.safety_margin, alone.pairs, problem.line_period)
    upper = [p for p in swept.pairs if p.b.endswith("upper_die") and not p.excluded]
    return min((p.clearance - p.margin for p in upper), default=np.inf)


def best_phases(problem, spline, cell) -> dict[str, float]:
    """Per crank press, the phase offset [deg] of PHASE_OFFSETS with the most clearance over
    margin between the robot and its upper die (ties: the smallest offset)."""
    best = {}
    for st in cell.stations:
        if st.upper_die is None or not hasattr(st.press, "phase_deg"):
            continue
        order = sorted(PHASE_OFFSETS, key=abs)
        scores = [
            _press_margin(problem, spline, rephased(cell, {st.name: o}), st.name) for o in order
        ]
        best[st.name] = float(order[int(np.argmax(scores))])
    return best
