"""The line's report: ``line.json`` (machine-readable) and ``line.txt`` (the same, as a person
reads it): the period and SPM, the bottleneck, each robot's standards and Table II summary, the
presses' phases and their feasible ranges, the die-area visits, and the closest approach of every
pair of machines. Times are line times.
"""

from __future__ import annotations

from ..allocation.verdict import result_failures
from ..report.angles import angle_text, range_text
from ..report.document import _clean, report_dict
from .run import LineResult


def line_dict(result: LineResult, fastest: dict | None = None) -> dict:
    """line.json's content (``fastest``: the period search's findings, when run)."""
    period = result.period
    doc = {
        "line": str(result.line.path.resolve()),
        "period": {
            "line": period,
            "spm": 60.0 / period,
            "given": "auto" if result.line.period is None else result.line.period,
        },
        "bottleneck": {
            "robot": result.bottleneck,
            "own_period": result.own_periods[result.bottleneck],
            "spm_alone": 60.0 / result.own_periods[result.bottleneck],
        },
        "passed": result.passed,
        "failed": [f"{name}: {f}" for name, r in result.robots.items() for f in _failed(r)],
        "robots": {name: _robot(result, name) for name in result.robots},
        "presses": {p.name: _press(result, p.name) for p in result.line.presses},
        "phases": dict(result.phases),
        "visits": [
            {
                "robot": v.robot,
                "press": v.press,
                "start": v.start,
                "end": (v.start + v.duration) % period,
                "duration": v.duration,
            }
            for v in result.visits
        ],
        "pairs": machine_pairs(result),
        "timing": result.seconds,
    }
    doc["energy"] = line_energy(doc["robots"], period)
    if fastest is not None:
        doc["fastest"] = fastest
    return _clean(doc)


def _failed(result) -> list[str]:
    return result_failures(result.standards, result.die_move, result.path_speed)


def _robot(result: LineResult, name: str) -> dict:
    r, robot = result.robots[name], result.line.robot(name)
    doc = report_dict(r)
    ratios = {
        key: [v[f"{key}_after"] / v[f"{key}_before"] for v in _measured(doc) if v[f"{key}_before"]]
        for key in ("f1", "f2")
    }
    worst = r.collision.sweep.worst if r.collision is not None else None
    return {
        "folder": name,
        "urdf": str(robot.urdf),
        "trajectory": str(robot.trajectory),
        "base": list(robot.cell.base.xyz),
        "offset": robot.offset,
        "offset_auto": robot.auto_offset,
        "offset_range": _offset_range(result, name),
        "unloads": robot.unloads,
        "loads": robot.loads,
        "own_period": result.own_periods[name],
        "spm_alone": 60.0 / result.own_periods[name],
        "retimed_period": r.timing.line_period,
        "passed": r.passed,
        "standards": {k: s.passed for k, s in r.standards.items()},
        "failed": _failed(r),
        "table_ii": {
            "mean_f1_ratio": sum(ratios["f1"]) / len(ratios["f1"]) if ratios["f1"] else None,
            "mean_f2_ratio": sum(ratios["f2"]) / len(ratios["f2"]) if ratios["f2"] else None,
            "worst_f2_ratio": max(ratios["f2"]) if ratios["f2"] else None,
        },
        "min_clearance": None if worst is None else worst.clearance,
        "closest_pair": None if worst is None else [f"{name}/{worst.a}", _other(worst.b)],
        "closest_time": None if worst is None else (worst.time + robot.offset) % result.period,
        "dynamics": _robot_dynamics(doc.get("dynamics")),
    }


def _robot_dynamics(dyn: dict | None) -> dict | None:
    """A robot's energy per cycle [J], mean power [W] and the joints past their torque limit,
    before and after (None: its URDF has no inertias)."""
    if dyn is None:
        return None
    return {
        "energy_per_cycle": dyn["energy_per_cycle"],
        "mean_power": dyn["mean_power"],
        "original_exceeds": dyn["original_exceeds"],
        "retimed_exceeds": [n for n, j in dyn["joints"].items() if j["retimed_exceeds"]],
        "payload_mass": None if dyn["payload"] is None else dyn["payload"]["mass"],
    }


def line_energy(robots: dict, period: float) -> dict:
    """The line's mechanical work per line period [J] and mean power [W]: every robot with
    torques, each running one retimed cycle a period; the robots without (no inertias)
    named."""
    known = {n: r["dynamics"] for n, r in robots.items() if r["dynamics"] is not None}
    work = sum(d["energy_per_cycle"]["after"] for d in known.values())
    return {
        "energy_per_cycle": work if known else None,
        "mean_power": work / period if known else None,
        "robots": list(known),
        "without_inertias": [n for n in robots if n not in known],
    }


def _offset_range(result: LineResult, name: str):
    """The offsets [s] that keep the robot clear with the others fixed (an ``"auto"`` one)."""
    choice = result.offsets.get(name)
    return None if choice is None or choice.range is None else list(choice.range)


def _measured(doc: dict) -> list[dict]:
    """Table II's entries that standards I and III judge: channels, then the solved joints;
    neither held nor still ones (a still channel's ratio is noise over noise)."""
    redundant = set(doc.get("robot", {}).get("redundant", ()))
    skip = set(doc.get("robot", {}).get("held", {}))
    skip |= set(doc["standards"].get("III", {}).get("still", ()))
    channels = [v for k, v in doc["channels"].items() if k not in skip]
    joints = [v for k, v in doc.get("joints", {}).items() if k not in redundant | skip]
    return channels + joints


def _other(label: str) -> str:
    """A sweep's other body as the line names it: "press-2.upper_die", "tender/forearm"."""
    owner, _, body = label.partition("/")
    return body if body.startswith(owner + ".") else label


def _press(result: LineResult, name: str) -> dict:
    station = result.line.press(name)
    choice = result.choices.get(name)
    out = {
        "phase_deg": result.phases.get(name),
        "auto": station.auto_phase,
        "served_by": [r.name for r in result.line.served_by(name)],
        "open_windows": [],
    }
    for robot in result.line.served_by(name):
        r = result.robots[robot.name]
        for p in r.press_phases:
            if p.station == name and p.open is not None:
                out["open_windows"].append(
                    {
                        "robot": robot.name,
                        "height": p.open.height,
                        "start": (p.open.start + robot.offset) % result.period,
                        "end": (p.open.end + robot.offset) % result.period,
                    }
                )
    if choice is not None:
        out.update(choice.as_dict())
        del out["station"]
    return out


def machine_pairs(result: LineResult) -> list[dict]:
    """The closest approach of every pair of machines (robot-press and robot-robot) over the
    line period, worst first: from each robot's sweep, the pair of bodies with the smallest
    clearance minus margin (a robot pair seen from both robots is given once, its worse side)."""
    found: dict[tuple[str, str], dict] = {}
    for name, r in result.robots.items():
        if r.collision is None:
            continue
        offset = result.line.robot(name).offset
        for p in r.collision.sweep.pairs:
            if p.excluded:
                continue
            owner = p.b.partition("/")[0]
            key = tuple(sorted((name, owner))) if owner in result.robots else (name, owner)
            entry = {
                "machines": list(key),
                "bodies": [f"{name}/{p.a}", _other(p.b)],
                "clearance": p.clearance,
                "margin": p.margin,
                "time": (p.time + offset) % result.period,
                "ok": p.ok,
            }
            old = found.get(key)
            if old is None or p.clearance - p.margin < old["clearance"] - old["margin"]:
                found[key] = entry
    return sorted(found.values(), key=lambda e: e["clearance"] - e["margin"])


def line_text(doc: dict) -> str:
    """line.txt: the line at a glance."""
    p, b = doc["period"], doc["bottleneck"]
    lines = [
        "kinetime line report",
        "",
        f"Line period       {p['line']:.4f} s  ({p['spm']:.3f} SPM; given: {p['given']})",
        f"Bottleneck        {b['robot']}: its own period {b['own_period']:.4f} s "
        f"({b['spm_alone']:.3f} SPM) is the shortest the line can run at",
    ]
    fastest = doc.get("fastest")
    if fastest:
        lines.append(
            f"Fastest period    {fastest['period']:.4f} s ({fastest['spm']:.3f} SPM); just below "
            f"it: {fastest['binding']}"
        )
    lines += ["", "Robots (times in line time)"]
    lines.append(
        f"  {'robot':<12} {'own P_M':>8} {'offset':>7}  {'I':<4}  {'II':<4}  {'III':<4}  "
        f"{'mean f2':>8} {'worst f2':>8} {'min clr':>8}  closest"
    )
    for name, r in doc["robots"].items():
        s, t = r["standards"], r["table_ii"]
        flags = "  ".join(_flag(s.get(k)) for k in ("I", "II", "III"))
        lines.append(
            f"  {name:<12} {r['own_period']:8.4f} {r['offset']:7.3f}  {flags}  "
            f"{_num(t['mean_f2_ratio'])} {_num(t['worst_f2_ratio'])} "
            f"{_num(r['min_clearance'])}  {' ~ '.join(r['closest_pair'] or [])}"
        )
    lines += ["", "Presses (phase: crank angle at line time 0)"]
    for name, pr in doc["presses"].items():
        rng = pr.get("range_deg")
        how = "chosen" if pr["auto"] else "given"
        text = f"  {name:<10} phase {_phase(pr['phase_deg'])} deg ({how})"
        if pr["auto"]:
            text += (
                f"; keeps every pair clear for {range_text(*rng)}"
                if rng
                else "; no phase keeps every robot clear of its upper die"
            )
            text += f"; worst {_pair_figure(doc['pairs'], pr)}"
        lines.append(text + f"; served by {', '.join(pr['served_by'])}")
    lines += ["", "Die-area visits [s]"]
    for v in doc["visits"]:
        lines.append(
            f"  {v['press']:<10} {v['robot']:<12} {v['start']:8.4f} .. {v['end']:8.4f}  "
            f"({v['duration']:.4f} s)"
        )
    lines += ["", "Closest approach of every pair of machines [m]"]
    for e in doc["pairs"]:
        mark = "ok  " if e["ok"] else "FAIL"
        lines.append(
            f"  {mark} {e['clearance']:8.4f} (margin {e['margin']:.3f}) at t = {e['time']:.4f}  "
            f"{' ~ '.join(e['bodies'])}"
        )
    lines += energy_text(doc)
    verdict = "yes" if doc["passed"] else "no: " + "; ".join(doc["failed"][:3])
    lines += ["", f"Every robot meets standards I-III: {verdict}", ""]
    return "\n".join(lines)


def energy_text(doc: dict) -> list[str]:
    """The energy per cycle of each robot (before: over its own period; after: over the
    line's) and of the line."""
    lines = ["", "Energy per cycle (sum |tau q'| dt over the joints) [J]"]
    for name, r in doc["robots"].items():
        dyn = r["dynamics"]
        if dyn is None:
            lines.append(f"  {name:<12} none: its URDF has no inertias")
            continue
        e, p = dyn["energy_per_cycle"], dyn["mean_power"]
        over = ", ".join(dyn["retimed_exceeds"]) or "none"
        lines.append(
            f"  {name:<12} {e['before']:10.5g} before, {e['after']:10.5g} after "
            f"(mean {p['after']:.5g} W); past a torque limit: {over}"
        )
    line = doc["energy"]
    if line["energy_per_cycle"] is not None:
        lines.append(
            f"  {'line':<12} {line['energy_per_cycle']:10.5g} a line period (mean "
            f"{line['mean_power']:.5g} W)"
        )
    return lines


def _pair_figure(pairs: list[dict], press: dict) -> str:
    """A press's worst pair with one labelled figure: its clearance and margin as the pairs'
    table gives them (the final sweep's), else the phase choice's clearance minus margin."""
    bodies = [p for p in press["pair"] if p]
    same = [e for e in pairs if set(e["bodies"]) == set(bodies)]
    if same:
        e = same[0]
        return (
            f"{' ~ '.join(bodies)}: clearance {e['clearance']:.4f} m (margin {e['margin']:.3f} m)"
        )
    slack = press["clearance_minus_margin"]
    figure = "not measurable" if slack is None else f"{slack:+.4f} m"
    return f"{' ~ '.join(bodies) or '-'}: clearance minus margin {figure}"


def _phase(deg) -> str:
    """A press's phase as line.txt prints it: in [0, 360), right-aligned in 7."""
    return f"{'-':>7}" if deg is None else f"{angle_text(deg):>7}"


def _flag(passed) -> str:
    return " -  " if passed is None else ("pass" if passed else "FAIL")


def _num(value, width: int = 8, digits: int = 4) -> str:
    return f"{'-':>{width}}" if value is None else f"{value:{width}.{digits}f}"
