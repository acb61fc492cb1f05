"""The line's phase and check stages, overlapped: each robot's standard II is measured in two
parts, which together are the one sweep of its check (:func:`~kinetime.line.check.check_in_line`).

- its bodies against the line's other robots (:func:`robot_pairs`): no press phase moves them,
  so this part is submitted to the pool as soon as the offsets are fixed, and runs while this
  process chooses the presses' phases;
- its bodies against its presses' dies (:func:`~kinetime.line.run.checked_robot` with the
  robot alone), submitted as soon as the last of its ``"auto"`` presses is phased.

A sweep measures each body pair on its own (its screening, branch and bound and refinement
depend on that pair's bodies alone), so each part's figures are those the whole sweep makes;
:func:`joined` puts them in its order. Each part measures its own worst pair on the exact
meshes where its figure is a hull's; the whole sweep does so only for the worst of all, so a
part's worst may be exact where the whole's is a hull's lower bound of it (never lower, and
the worst of all is exact either way).
"""

from __future__ import annotations

import time
from dataclasses import replace

from ..cell.collision import SweepResult, sweep
from ..cell.phase_choice import PhaseChoice
from ..cell.scene import RunningRobot, build_scene
from ..method.spline import PeriodicSpline
from ..method.standards import standard_two
from ..robot.model import Robot
from ..run.result import RetimeResult
from .check import (
    CHECKED_FIELDS,
    Placed,
    check_in_line,
    others_of,
    press_phase,
    tops_under_presses,
)
from .model import Line
from .shared_pairs import measured_by, needs_own_sweep, with_pairs_of


def robot_pairs(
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
    # the rules are the sweep's; the scene's bodies are only some of those they name
    bare = replace(cell, stations=(), neighbours=(), pairs=())
    scene = build_scene(robot, joints, bare, period, others=others)
    swept = sweep(scene, grid, cell.safety_margin, cell.pairs, period)
    return swept, time.perf_counter() - start


def joined(result: RetimeResult, pairs: SweepResult | None, seconds: float = 0.0) -> RetimeResult:
    """A robot's check against its dies with its sweep against other robots (``pairs``, which
    took ``seconds``) added: the pairs in the whole sweep's order (worst first, ties in the
    scene's order: the robot's bodies, the other robots', the dies'), its query counts and
    bodies, and standard II judged on them all."""
    if pairs is None:
        return result
    dies = result.collision.sweep
    geometry = {**pairs.geometry, **dies.geometry}
    order = {label: i for i, label in enumerate(geometry)}
    merged = sorted(
        [*dies.pairs, *pairs.pairs], key=lambda p: (p.clearance - p.margin, order[p.a], order[p.b])
    )
    swept = replace(
        dies,
        pairs=merged,
        exact_queries=dies.exact_queries + pairs.exact_queries,
        mesh_queries=dies.mesh_queries + pairs.mesh_queries,
        geometry=geometry,
    )
    standards = {**result.standards, "II": standard_two(swept)}
    spent = {k: result.seconds.get(k, 0.0) + seconds for k in ("line.collision", "line.total")}
    return replace(
        result,
        collision=replace(result.collision, sweep=swept),
        standards=standards,
        seconds={**result.seconds, **spent},
    )


def submit_robot_pairs(line, period, results, pool, taken: dict) -> dict:
    """Every robot's sweep against the other robots it measures itself (all but those whose
    figures it takes, ``taken``) submitted: robot -> its future (none where it measures no
    other robot). A task is sent the robots and their joints, not their whole results."""
    futures = {}
    for name, result in results.items():
        mine = {n: r for n, r in results.items() if n not in taken[name]}
        others = others_of(line, name, mine)
        if others:
            futures[name] = pool.submit(
                robot_pairs, line, name, period, result.robot, result.joints.after,
                result.grid, others,
            )  # fmt: skip
    return futures


def phase_presses(
    line: Line, period: float, placed: dict[str, Placed], ready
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
    tops: dict[str, dict] = {}

    def call_ready() -> None:
        for robot in [r for r in waiting if not pending & set(r.presses)]:
            waiting.remove(robot)
            ready(robot.name, dict(phases), tops.get(robot.name))

    call_ready()
    for press in line.presses:
        if press.auto_phase:
            for robot in line.served_by(press.name):
                if robot.name not in tops:
                    tops[robot.name] = tops_under_presses(
                        line, period, robot.name, placed[robot.name]
                    )
            choices[press.name] = press_phase(line, period, press.name, placed, tops)
            phases[press.name] = choices[press.name].phase_deg
            pending.discard(press.name)
            call_ready()
    return choices, phases


def checked_robot(
    line: Line,
    name: str,
    period: float,
    phases: dict[str, float],
    results: dict,
    figures: bool,
    tops: dict | None = None,
):
    """Robot ``name``'s standard II in the line (a worker's task,
    :func:`~kinetime.line.check.check_in_line`, beside the other robots of ``results``, its
    ``tops`` under its presses' dies where made): the
    fields of its result the check replaces (:data:`~kinetime.line.check.CHECKED_FIELDS`: the
    rest is the retime's, which the caller has), its scene left out (it holds FCL objects, and
    the reports read the sweep); and its check's figure drawn (name -> PNG content) when asked
    (:func:`~kinetime.line.figures.check_figures`: its retime's are drawn apart)."""
    result = check_in_line(results[name], line, name, period, phases, results, tops=tops)
    result = replace(result, collision=replace(result.collision, scene=None))
    changed = {key: getattr(result, key) for key in CHECKED_FIELDS}
    if not figures:
        return changed, None
    from .figures import check_figures

    return changed, check_figures(result)


def check_line(line, period, results, pool, placed, overlapping, figures, say=lambda _m: None):
    """The ``"auto"`` presses phased and every robot checked beside the others, each pair of
    robots measured once (:mod:`~kinetime.line.shared_pairs`; but the ``overlapping``
    robots'), the two parts of each check overlapping the phases (see the module's docstring);
    ``placed``: the robots' placements (:func:`~kinetime.line.check.placed_robots`), for the
    ``"auto"`` presses; ``say`` hears the chosen phases.

    Returns:
        The phase choices, every press's phase [deg], robot -> its checked result, robot ->
        its check's figures where drawn, and the stages' times [s] ("phases", "check": the
        time this process spent submitting, and running where the pool is this process, the
        checks counted in "check").
    """
    start = time.perf_counter()
    taken = measured_by(line, results, overlapping)
    pairs = submit_robot_pairs(line, period, results, pool, taken)
    dies, spent = {}, [time.perf_counter() - start]

    def ready(name: str, phases: dict[str, float], tops: dict | None) -> None:
        mark = time.perf_counter()
        alone = {name: results[name]}
        dies[name] = pool.submit(checked_robot, line, name, period, phases, alone, figures, tops)
        spent.append(time.perf_counter() - mark)

    mark = time.perf_counter()
    choices, phases = phase_presses(line, period, placed, ready)
    clock = {"phases": time.perf_counter() - mark - sum(spent[1:])}
    if choices:
        say("press phases: " + ", ".join(f"{n} {c.phase_deg:.2f} deg" for n, c in choices.items()))
    mark = time.perf_counter()
    checked, drawn = {}, {}
    for name in results:  # file order: the robots a check takes from are in
        changed, png = dies[name].result()
        result = replace(results[name], **changed)
        if name in pairs:
            result = joined(result, *pairs[name].result())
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
