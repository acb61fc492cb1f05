"""``report.json``: the machine-readable report of a retime (the keys DESIGN.md promises other
tools, and more), built from the typed :class:`~kinetime.run.result.RetimeResult`."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np

from ..allocation.verdict import result_failures
from ..robot.roles import joint_kinds, links_moved_by
from ..run.result import Group, RetimeResult

_METRIC_KEYS = (
    ("f1", "f1"),
    ("f2", "f2"),
    ("a_peak", "a_peak"),
    ("j_peak", "j_peak"),
    ("sharpness", "sharpness"),
    ("v_peak", "v_peak"),
    ("low", "low"),
    ("high", "high"),
)


def report_dict(result: RetimeResult) -> dict:
    """The machine-readable report: the keys of DESIGN.md, and more."""
    doc = {
        "period": _period(result),
        "die_areas": [{"enter": w.enter, "exit": w.exit} for w in result.timing.die_areas],
        "districts": _districts(result.timing),
        "refit": {
            "ignored_samples": int(len(result.refit.ignored)),
            "ignored_displacement": dict(
                zip(
                    result.channels.names,
                    map(float, result.refit.ignored_displacement),
                    strict=True,
                )
            ),
        },
        "channels": _group(result.channels, result),
        "standards": {k: v.as_dict() for k, v in result.standards.items()},
        "passed": result.passed,
        "failed": result_failures(result.standards, result.die_move, result.path_speed),
        "timing": result.seconds,
        "warnings": list(result.warnings),
    }
    if result.joints is not None:
        doc["joints"] = _group(result.joints, result)
    doc["units"] = result.units
    if result.robot is not None:
        doc["robot"] = _robot(result)
        doc["dynamics"] = None if result.dynamics is None else result.dynamics.as_dict()
    if result.ik is not None:
        doc["ik"] = dataclasses.asdict(result.ik)
    if result.collision is not None:
        doc["collision"] = _collision(result.collision.sweep)
        doc["collision"]["unchecked_links"] = _unchecked(result.robot)
        if result.collision.phases:
            doc["phase_choices"] = [c.as_dict() for c in result.collision.phases]
        if result.collision.shifts:
            doc["shift_choices"] = [c.as_dict() for c in result.collision.shifts]
    if result.search is not None:
        doc["tuning"] = result.search.report.as_dict()
    if result.die_move is not None:
        doc["die_area_move"] = result.die_move.as_dict()
    if result.path_speed is not None:
        doc["path_speed"] = result.path_speed.as_dict()
    doc["die_areas_from"] = result.die_areas_from
    if result.press_phases:
        doc["press_phases"] = [p.as_dict() for p in result.press_phases]
    return _clean(doc)


def _period(result: RetimeResult) -> dict:
    t = result.timing
    return {
        "robot": t.robot_period,
        "line": t.line_period,
        "samples": t.n_samples,
        "dt": t.dt,
        "in_die_intervals": t.in_die_intervals,
        "P_d": t.district_time,
        "retimed": float(np.sum(t.intervals)),
        "output_dt": result.output.dt,
        "output_samples": result.output.n_samples,
    }


def _districts(t) -> list[dict]:
    return [
        {
            "start": d.start,
            "end": d.end_sample(t.n_samples),
            "intervals": d.intervals,
            "extra_time": d.extra_time,
            **d.params.shape.report(),
            "ignored": int(d.params.ignore),
            "allocation": d.params.shape.kind,
            "shape_text": d.params.shape.text(),
        }
        for d in t.districts
    ]


#: A held joint "comes near a die" when a link it moves is this close to one [m].
HELD_NEAR_DIE = 0.1


def _robot(result: RetimeResult) -> dict:
    robot, roles = result.robot, result.roles
    return {
        "urdf": str(robot.urdf),
        "name": robot.name,
        "tool": robot.tool_name,
        "task": list(roles.task.channels),
        "redundant": list(roles.redundant),
        "solved": list(roles.solved),
        "held": roles.held,
        "held_kinds": joint_kinds(roles.held),
        "held_near_die": held_near_die(result),
        "input": roles.form,
    }


def held_near_die(result: RetimeResult) -> list[dict]:
    """The held joints that move a link within HELD_NEAR_DIE of a die: each with its closest
    such link, die and clearance [m]."""
    if result.collision is None or not result.roles.held:
        return []
    dies = [
        p
        for p in result.collision.sweep.pairs
        if p.b.rpartition(".")[2] in ("lower_die", "upper_die") and p.clearance < HELD_NEAR_DIE
    ]
    out = []
    for joint in result.roles.held:
        moved = links_moved_by(result.robot, joint)
        near = [p for p in dies if p.a.partition("#")[0] in moved]
        if near:
            p = min(near, key=lambda p: p.clearance)
            out.append({"joint": joint, "body": p.a, "die": p.b, "clearance": p.clearance})
    return out


def _unchecked(robot) -> list[str]:
    """The robot's links with a visual but no collision element: drawn, never checked."""
    from ..cell.geometry import robot_bodies

    checked = {b.link for b in robot_bodies(robot.document, robot.package_dirs)}
    return [n for n in robot.visual_links() if n not in checked]


def _collision(swept) -> dict:
    """The closest approach per body pair, and the rules applied."""
    return {
        "samples": swept.samples,
        "exact_queries": swept.exact_queries,
        "mesh_queries": swept.mesh_queries,
        "geometry": swept.geometry,
        "safety_margin": swept.margin,
        "rules": [
            {"a": r.a, "b": r.b, "margin": r.margin, "exclude": r.exclude, "reason": r.reason}
            for r in swept.rules
        ],
        "pairs": [
            {
                "a": p.a,
                "b": p.b,
                "clearance": p.clearance,
                "time": p.time,
                "margin": p.margin,
                "excluded": p.excluded,
                "refined": p.exact,
                "measured": p.measured,
            }
            for p in swept.pairs
        ],
    }


def _group(group: Group, result: RetimeResult) -> dict:
    out = {}
    for i, name in enumerate(group.names):
        entry = {}
        for key, attr in _METRIC_KEYS:
            entry[f"{key}_before"] = float(getattr(group.metrics_before, attr)[i])
            entry[f"{key}_after"] = float(getattr(group.metrics_after, attr)[i])
        entry["v_max"] = result.limits.v_max.get(name)
        entry["range"] = result.limits.position.get(name)
        entry["a_max"] = result.limits.a_max.get(name)
        entry["j_max"] = result.limits.j_max.get(name)
        out[name] = entry
    return out


def _clean(value):
    """JSON-safe: numpy scalars to Python, non-finite floats to None."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def report_json(doc: dict) -> str:
    return json.dumps(doc, indent=2) + "\n"
