"""Each pair of a line's robots measured once: the distance between a body of robot ``q`` and a
body of robot ``r`` is the same whichever robot's check measures it, so ``r``'s check leaves out
the robots before it in file order (where the pair rules give every such body pair the same
margin from both sides) and takes its figures from theirs.

A figure from ``q``'s sweep, seen from ``r``: the bodies swapped and named as ``r``'s sweep
names them (``r``'s own body bare, ``q``'s as ``q/body``), the time moved into ``r``'s own frame
(``r`` at ``q``'s own time ``tau`` is at its own time ``tau + o_q - o_r``), the margin and
exclusion ``r``'s rules give it. A sweep measures its worst pair on the exact meshes; where the
worst of ``r``'s pairs is a figure ``q`` kept on a hull, ``r`` is checked again with ``q`` in
its scene (:func:`needs_own_sweep`).

Where two bodies overlap, the figure is coal's depth with ``q``'s body asked first. The depth of
two overlapping meshes depends on which is asked first (by up to 17 mm on the PR2s' grippers),
so each robot measuring its own would give one pair two depths; measured once, the line's
reports give it one (but where a robot is checked again with the other in its scene, its worst
a hull's figure). Either way the pair is below its margin: the verdicts are the same.
"""

from __future__ import annotations

from dataclasses import replace

from ..cell.collision import PairResult, SweepResult
from ..cell.rules import pair_rule, rule_margin
from ..method.standards import standard_two
from ..run.result import RetimeResult
from .model import Line


def _same_margins(labels_r, labels_q, q_name: str, r_name: str, line: Line) -> bool:
    """Whether r's cell and q's give every (r body, q body) pair the same margin (a rule's,
    else the cell's ``safety_margin``)."""
    cell_r, cell_q = line.robot(r_name).cell, line.robot(q_name).cell

    def margin(a: str, b: str, cell) -> float:
        return rule_margin(pair_rule(a, b, cell.pairs), cell.safety_margin)

    return all(
        margin(a, f"{q_name}/{b}", cell_r) == margin(b, f"{r_name}/{a}", cell_q)
        for a in labels_r
        for b in labels_q
    )


def _out(rule) -> bool:
    return bool(rule is not None and rule.exclude)


def body_labels(result: RetimeResult) -> list[str]:
    """The robot's collision bodies as its own sweep names them."""
    from ..cell.geometry import robot_bodies

    return [b.name for b in robot_bodies(result.robot.document, result.robot.package_dirs)]


def measured_by(line: Line, results: dict[str, RetimeResult]) -> dict[str, tuple[str, ...]]:
    """Robot -> the robots before it whose pairs with it its check takes from theirs: those
    whose rules give every body pair between them the same margin from both sides."""
    labels = {name: body_labels(r) for name, r in results.items()}
    out = {}
    for j, r in enumerate(line.robots):
        out[r.name] = tuple(
            q.name
            for q in line.robots[:j]
            if _same_margins(labels[r.name], labels[q.name], q.name, r.name, line)
        )
    return out


def mirrored(
    line: Line, r_name: str, q_name: str, sweep_q: SweepResult, period: float
) -> list[PairResult]:
    """``q``'s figures against ``r``'s bodies as ``r``'s sweep gives them (see the module's
    docstring; ``period``: P_S [s])."""
    shift = line.robot(q_name).offset - line.robot(r_name).offset
    rules, prefix = line.robot(r_name).cell.pairs, f"{r_name}/"
    out = []
    for p in sweep_q.pairs:
        if p.b.startswith(prefix):
            a, b = p.b[len(prefix) :], f"{q_name}/{p.a}"
            time = (p.time + shift) % period
            out.append(replace(p, a=a, b=b, time=time, excluded=_out(pair_rule(a, b, rules))))
    return out


def with_pairs_of(
    result: RetimeResult, line: Line, name: str, checked: dict[str, RetimeResult]
) -> RetimeResult:
    """Robot ``name``'s check (its sweep without the robots ``checked``) with their figures
    against it added (:func:`mirrored`), and its standard II judged on them all."""
    collision, period = result.collision, result.timing.line_period
    swept = collision.sweep
    pairs = list(swept.pairs)
    geometry = dict(swept.geometry)
    for q, other in checked.items():
        pairs += mirrored(line, name, q, other.collision.sweep, period)
        theirs = other.collision.sweep.geometry
        geometry.update({f"{q}/{label}": theirs[label] for label in body_labels(other)})
    pairs.sort(key=lambda p: p.clearance - p.margin)
    swept = replace(swept, pairs=pairs, geometry=geometry)
    standards = {**result.standards, "II": standard_two(swept)}
    return replace(result, collision=replace(collision, sweep=swept), standards=standards)


def needs_own_sweep(result: RetimeResult, others: tuple[str, ...]) -> bool:
    """Whether a robot's check must measure the robots ``others`` itself: the worst of its
    pairs is their figure on a mesh's hull (its own sweep measures its worst on the exact
    meshes)."""
    sweep = result.collision.sweep
    worst = sweep.worst
    theirs = worst is not None and worst.b.partition("/")[0] in others
    return theirs and worst.measured != "exact"
