"""The line's phase and check stages, overlapped: each robot's standard II is measured in two
parts, which together are the one sweep of its check (:func:`~kinetime.line.check.check_in_line`).

- its bodies against the line's other robots (:func:`robot_part`): no press phase moves them,
  so this part is submitted to the pool as soon as the offsets are fixed, and runs while this
  process chooses the presses' phases;
- its bodies against its presses' dies, with the interference diagram and its figure
  (:func:`die_part`): submitted as soon as the last of its ``"auto"`` presses is phased.

A sweep measures each body pair on its own (its screening, branch and bound and refinement
depend on that pair's bodies alone), so each part's figures are those the whole sweep makes;
:func:`assembled` puts them in its order. Each part measures its own worst pair on the exact
meshes where its figure is a hull's; the whole sweep does so only for the worst of all, so a
part's worst may be exact where the whole's is a hull's lower bound of it (never lower, and
the worst of all is exact either way); such a pair is more than ``BAND`` beyond its margin.
On the 20 s and 12 s real-arm lines and ``examples/line`` the robot part's worst is exact
either way (its robots come within ``BAND`` of their margin, or their bodies are primitives),
so every figure is the whole sweep's. The lower dies, whose pairs often stay a hull's figure
(the 20 s line's pr2-b: 0.12 m at a margin of 0), are measured with the upper dies for that
reason, though no phase moves them.
"""

from __future__ import annotations

import time
from dataclasses import replace

from ..cell.collision import SweepResult, sweep
from ..cell.model import Cell
from ..cell.phase_choice import PhaseChoice
from ..cell.scene import RunningRobot, build_scene
from ..method.spline import PeriodicSpline
from ..report.angles import phases_text
from ..robot.model import Robot
from ..run.clock import Clock
from ..run.result import CollisionCheck, RetimeResult
from .check import (
    CHECKED_FIELDS,
    Placed,
    check_in_line,
    fill_tops,
    others_of,
    press_phase,
    with_check,
)
from .model import Line
from .shared_pairs import measured_by, needs_own_sweep, with_pairs_of


def _bare(cell: Cell, dies: bool) -> Cell:
    """The cell with its stations' dies or none, no neighbours and no rules (the sweep takes
    the rules: a part's scene holds only some of the bodies they name)."""
    return replace(cell, stations=cell.stations if dies else (), neighbours=(), pairs=())


def robot_part(
    line: Line,
    name: str,
    period: float,
    robot: Robot,
    joints: PeriodicSpline,
    grid,
    others: tuple[RunningRobot, ...],
) -> tuple[SweepResult, float]:
    """Robot ``name``'s bodies against the line's ``others`` (a worker's task): the sweep its
    check makes of those pairs, with the margins and rules of its cell, and its time [s].

    Args:
        robot, joints: the robot at its base and its retimed joints (its own time frame).
        grid: its output samples [s], shape (n_out,).
        others: the other robots as it sees them (:func:`~kinetime.line.check.others_of`).
    """
    start = time.perf_counter()
    cell = line.cell_for(name, period)
    scene = build_scene(robot, joints, _bare(cell, False), period, others=others)
    swept = sweep(scene, grid, cell.safety_margin, cell.pairs, period)
    return swept, time.perf_counter() - start


def die_part(
    line: Line,
    name: str,
    period: float,
    phases: dict[str, float],
    result: RetimeResult,
    tops: dict | None,
    figures: bool,
) -> tuple[CollisionCheck, dict[str, float], dict | None]:
    """Robot ``name``'s bodies against its presses' dies at the line's ``phases`` [deg]
    (a worker's task): the check's collision data of those pairs and the interference diagram
    (its ``tops`` under them where made; no scene: it holds FCL objects), its stage times
    [s], and the check's figure (name -> PNG content) when asked
    (:func:`~kinetime.line.figures.check_figures`)."""
    clock = Clock()
    cell = line.cell_for(name, period, phases)
    scene = build_scene(result.robot, result.joints.after, _bare(cell, True), period)
    clock.lap("scene")
    swept = sweep(
        scene, result.grid, cell.safety_margin, cell.pairs, period, diagram=True, tops=tops
    )
    clock.lap("collision")
    collision = CollisionCheck(None, swept, swept.interference, cell)
    if not figures:
        return collision, clock.seconds, None
    from .figures import check_figures

    return collision, clock.seconds, check_figures(replace(result, collision=collision))


def assembled(
    result: RetimeResult,
    dies: CollisionCheck,
    seconds: dict[str, float],
    robots: tuple[SweepResult, float] | None = None,
) -> RetimeResult:
    """A robot's check from its two parts (:func:`die_part`'s collision data and stage times
    [s], :func:`robot_part`'s sweep and time, or None where it measures no other robot): the
    pairs in the whole sweep's order (worst first, ties in its scene's order: the robot's
    bodies, the other robots', the dies'), its query counts, bodies and rules, judged as
    :func:`~kinetime.line.check.check_again` judges the whole."""
    cell, swept = dies.cell, dies.sweep
    parts = [swept] if robots is None else [robots[0], swept]
    # each part's geometry in its scene's order: the robot, the other robots, then the dies
    kinds = {label: kind for part in parts for label, kind in part.geometry.items()}
    labels = list(kinds)
    order = {label: i for i, label in enumerate(labels)}
    pairs = sorted(
        (p for part in parts for p in part.pairs),
        key=lambda p: (p.clearance - p.margin, order[p.a], order[p.b]),
    )
    whole = SweepResult(
        pairs,
        swept.samples,
        sum(part.exact_queries for part in parts),
        cell.safety_margin,
        tuple(cell.pairs),
        sum(part.mesh_queries for part in parts),
        {label: kinds[label] for label in labels},
        swept.interference,
    )
    extra = 0.0 if robots is None else robots[1]
    times = {"scene": seconds["scene"], "collision": seconds["collision"] + extra}
    times["total"] = sum(times.values())
    return with_check(result, replace(dies, sweep=whole), times)


def submit_robot_parts(line, period, results, pool, taken: dict) -> dict:
    """Every robot's :func:`robot_part` submitted (against all the other robots but those
    whose figures it takes, ``taken``): robot -> its future (none where it measures no other
    robot). A task is sent the robots and their joints, not their whole results."""
    futures = {}
    for name, result in results.items():
        mine = {n: r for n, r in results.items() if n not in taken[name]}
        others = others_of(line, name, mine)
        if others:
            futures[name] = pool.submit(
                robot_part, line, name, period, result.robot, result.joints.after,
                result.grid, others,
            )  # fmt: skip
    return futures


def phase_presses(
    line: Line, period: float, placed: dict[str, Placed], ready, tops: dict | None = None, say=None
) -> tuple[dict[str, PhaseChoice], dict[str, float]]:
    """Every ``"auto"`` press phased (:func:`~kinetime.line.check.press_phase`), in file order;
    ``ready(name, phases, tops)`` is called for each robot as soon as all its presses have
    their phases (``phases``: press -> line phase [deg], those known then; ``tops``: its
    :func:`~kinetime.line.check.tops_under_presses`, made for the first of its presses phased,
    or None). Returns the choices and every press's phase. In this process, on the robots'
    placements the offset search made (``placed``): a worker would be sent every robot's whole
    result (about 16 MB for a PR2) to place it again."""
    phases = {p.name: p.press.phase_deg for p in line.presses if p.press is not None}
    pending = {p.name for p in line.presses if p.auto_phase}
    choices: dict[str, PhaseChoice] = {}
    waiting = list(line.robots)
    tops = {} if tops is None else tops  # made already for the offset search, or here

    def call_ready() -> None:
        for robot in [r for r in waiting if not pending & set(r.presses)]:
            waiting.remove(robot)
            ready(robot.name, dict(phases), tops.get(robot.name))

    call_ready()
    for press in line.presses:
        if press.auto_phase:
            fill_tops(line, period, placed, tops, [r.name for r in line.served_by(press.name)])
            choices[press.name] = press_phase(line, period, press.name, placed, tops, say)
            phases[press.name] = choices[press.name].phase_deg
            pending.discard(press.name)
            call_ready()
    return choices, phases


def checked_robot(
    line: Line, name: str, period: float, phases: dict[str, float], results: dict, figures: bool
):
    """Robot ``name``'s whole check in one sweep (:func:`~kinetime.line.check.check_in_line`,
    beside the other robots of ``results``), where it must measure a robot whose figures it
    would take (:func:`~kinetime.line.shared_pairs.needs_own_sweep`): the fields of its result
    the check replaces (:data:`~kinetime.line.check.CHECKED_FIELDS`), its scene left out (it
    holds FCL objects, and the reports read the sweep); and its check's figure drawn (name ->
    PNG content) when asked (:func:`~kinetime.line.figures.check_figures`)."""
    result = check_in_line(results[name], line, name, period, phases, results)
    result = replace(result, collision=replace(result.collision, scene=None))
    changed = {key: getattr(result, key) for key in CHECKED_FIELDS}
    if not figures:
        return changed, None
    from .figures import check_figures

    return changed, check_figures(result)


def check_line(line, period, results, pool, placed, figures, say=lambda _m: None, tops=None):
    """The ``"auto"`` presses phased and every robot checked beside the others, each pair of
    robots measured once (:mod:`~kinetime.line.shared_pairs`), the two parts of each check
    overlapping the phases (see the module's docstring); ``placed``: the robots' placements
    (:func:`~kinetime.line.check.placed_robots`), for the ``"auto"`` presses, ``tops`` their
    tops under the dies made so far (:func:`~kinetime.line.check.fill_tops`; filled here);
    ``say`` hears the chosen phases.

    Returns:
        The phase choices, every press's phase [deg], robot -> its checked result, robot ->
        its check's figures where drawn, and the stages' times [s] ("phases", "check": the
        time this process spent submitting, and running where the pool is this process, the
        checks counted in "check").
    """
    start = time.perf_counter()
    taken = measured_by(line, results)
    pairs = submit_robot_parts(line, period, results, pool, taken)
    dies, spent = {}, [time.perf_counter() - start]

    def ready(name: str, phases: dict[str, float], tops: dict | None) -> None:
        mark = time.perf_counter()
        task = (line, name, period, phases, results[name], tops, figures)
        dies[name] = pool.submit(die_part, *task)
        spent.append(time.perf_counter() - mark)

    mark = time.perf_counter()
    choices, phases = phase_presses(line, period, placed, ready, tops, say)
    clock = {"phases": time.perf_counter() - mark - sum(spent[1:])}
    if choices:
        say(phases_text((n, c.phase_deg) for n, c in choices.items()))
    mark = time.perf_counter()
    checked, drawn = {}, {}
    for name in results:  # file order: the robots a check takes from are in
        collision, seconds, png = dies[name].result()
        measured = pairs[name].result() if name in pairs else None
        result = assembled(results[name], collision, seconds, measured)
        if taken[name]:
            result = with_pairs_of(result, line, name, {q: checked[q] for q in taken[name]})
            if needs_own_sweep(result, taken[name]):
                changed, png = checked_robot(line, name, period, phases, results, figures)
                result = replace(results[name], **changed)
        checked[name] = result
        if png is not None:
            drawn[name] = png
    clock["check"] = time.perf_counter() - mark + sum(spent)
    return choices, phases, checked, drawn, clock
