"""``report.txt``: the report as a person reads it: the periods, the districts, the search, the
paper's Table II (f1, f2 before and after per channel and joint), the standards, the closest
clearances and the press phases."""

from __future__ import annotations

from .angles import WHOLE_TURN_DEG, angle_text, range_text
from .dynamics_text import dynamics_lines


def report_text(doc: dict) -> str:
    """Table II and the standards, as a person reads them."""
    units = doc.get("units", {})
    lines = _periods_text(doc)
    lines += _districts_text(doc, units)
    lines += _tuning_text(doc.get("tuning"), doc.get("timing", {}).get("search", 0.0))
    lines += _die_move_text(doc.get("die_area_move"))
    lines += _path_speed_text(doc.get("path_speed"))
    lines += _table_ii_text(doc, units)
    lines += dynamics_lines(doc)
    lines += _standards_text(doc)
    lines += press_phase_lines(doc.get("press_phases", []))
    lines += phase_choice_lines(doc.get("phase_choices", []))
    lines.append("")
    for warning in doc.get("warnings", ()):
        lines.append(f"Warning: {warning}")
    lines.append(f"All standards hold: {'yes' if doc['passed'] else 'NO'}")
    lines += [f"  failed: {f}" for f in doc.get("failed", [])]
    return "\n".join(lines) + "\n"


def _periods_text(doc: dict) -> list[str]:
    """The title, the periods (Eqs. 2 and 3), the die areas and the robot's task."""
    p = doc["period"]
    lines = [
        "kinetime retime report",
        "",
        f"Robot period P_M  {p['robot']:.4f} s  ({p['samples']} samples of {p['dt'] * 1e3:.4f} ms)",
        f"Line period P_S   {p['line']:.4f} s   retimed cycle {p['retimed']:.4f} s",
        f"Output            {p['output_samples']} samples of {p['output_dt'] * 1e3:.6f} ms = "
        "P_S exactly (the step nearest --dt that divides it)",
        f"In-die intervals  n_in = {p['in_die_intervals']} (Eq. 2), kept at t_M",
        f"District time     P_d = P_S - n_in t_M = {p['P_d']:.4f} s (Eq. 3): the time left "
        "for the districts",
    ]
    windows = ", ".join(f"[{w['enter']}, {w['exit']}]" for w in doc["die_areas"])
    found = {"die_area_x": "found from the stations' die_area_x"}.get(
        doc.get("die_areas_from", ""), "as given"
    )
    lines.append(f"Die areas         {windows} ({found})")
    robot = doc.get("robot")
    if robot:
        held = held_text(robot)
        lines.append(
            f"Robot             {robot['name']} ({robot['input']} input): task "
            f"{','.join(robot['task'])}; redundant {','.join(robot['redundant']) or 'none'}; "
            f"IK for {','.join(robot['solved'])}; held {held}"
        )
    return lines


#: The Robot line lists the held joints' values up to this many; more are counted by kind.
LISTED_HELD = 4


def held_text(robot: dict) -> str:
    """The held joints: their values (a few), or their count by kind; and those near a die."""
    held = robot["held"]
    if len(held) <= LISTED_HELD:
        text = ", ".join(f"{k} = {v:.4g}" for k, v in held.items()) or "none"
    else:
        kinds = ", ".join(f"{n} {k}" for k, n in robot.get("held_kinds", {}).items())
        text = f"{len(held)} joints ({kinds})"
    near = robot.get("held_near_die") or []
    if near:
        text += "; near a die: " + ", ".join(
            f"{e['joint']} ({e['body']} {e['clearance']:.3f} m from {e['die']})" for e in near
        )
    return text


def _table_ii_text(doc: dict, units: dict) -> list[str]:
    """Table II: the channels, then the joints, without the held ones (nor, among the joints,
    the redundant ones: retimed, they are channels above)."""
    robot = doc.get("robot")
    lines = ["", "Table II: RMS acceleration f1 and RMS jerk f2, each over its own cycle"]
    held = set(robot["held"]) if robot else set()
    names = [n for key in ("channels", "joints") for n in doc.get(key, {}) if n not in held]
    redundant = set(robot["redundant"]) if robot else set()
    for title, key in (("channels", "channels"), ("joints", "joints")):
        if key in doc:
            skip = held | (redundant if key == "joints" else set())  # retimed: a channel above
            rows = {k: v for k, v in doc[key].items() if k not in skip}
            lines += _table(title, rows, units, max([10, *map(len, names)]))
    return lines


def _standards_text(doc: dict) -> list[str]:
    """The standards' verdicts, then the closest approach per body pair."""
    lines = ["", "Standards"]
    for name, s in doc["standards"].items():
        verdict = "pass" if s["pass"] else "FAIL"
        lines.append(f"  {name:<4} {verdict}  {_standard_line(name, s)}")
    still = doc["standards"].get("III", {}).get("still")
    if still:
        lines.append(f"  still in the original, judged only on staying still: {', '.join(still)}")
    lines += joint_limit_lines(doc["standards"].get("III", {}))
    if "collision" in doc and doc["collision"].get("pairs"):
        lines += ["", "Closest approach per body pair (clearance [m], at line time [s])"]
        for row in doc["collision"]["pairs"][:12]:
            lines.append(
                f"  {row['clearance']:>8.4f}  t = {row['time']:>7.4f}  {row['a']} ~ {row['b']}"
                + ("" if row["margin"] is None else f"  (margin {row['margin']:.3f})")
            )
    unchecked = doc.get("collision", {}).get("unchecked_links")
    if unchecked:
        lines.append(f"  not checked (no collision geometry): {', '.join(unchecked)}")
    return lines


def joint_limit_lines(three: dict) -> list[str]:
    """The joints the retimed motion takes outside their URDF range, and those it brings
    within 1% of the range's width of a limit (standard III's figures)."""
    per = three.get("channels", {})
    lines = []
    for name, excess in three.get("outside_range", {}).items():
        lo, hi = per[name]["range"]
        how = (
            "fails III"
            if three.get("range_enforced", True)
            else 'allowed: limits_outside = "report"'
        )
        lines.append(
            f"  OUTSIDE its range: {name} spans {per[name]['low']:.6g} .. {per[name]['high']:.6g} "
            f"against [{lo:.6g}, {hi:.6g}], {excess:.3g} beyond ({how})"
        )
    near = [n for n in three.get("near_limits", []) if n not in three.get("outside_range", {})]
    if near:
        parts = [f"{n} ({per[n]['limit_margin']:.2%} of its range)" for n in near]
        lines.append(f"  within 1% of a joint limit: {', '.join(parts)}")
    return lines


def _districts_text(doc: dict, units: dict) -> list[str]:
    """The districts (Eq. 8): extent, extra time, ignored samples and their allocation's shape."""
    kinds = ", ".join(dict.fromkeys(d["allocation"] for d in doc["districts"]))
    lines = [
        "",
        f"Districts (Eq. 8; {kinds} allocation)",
        f"  {'start':>6} {'end':>6} {'n_k':>6} {'dP_k [s]':>9} {'ignore':>6}  shape",
    ]
    for d in doc["districts"]:
        lines.append(
            f"  {d['start']:>6} {d['end']:>6} {d['intervals']:>6} {d['extra_time']:>9.4f} "
            f"{d['ignored']:>6}  {d['shape_text']}"
        )
    disp = doc["refit"]["ignored_displacement"]
    if doc["refit"]["ignored_samples"]:
        worst = max(disp, key=disp.get)
        lines.append(
            f"  {doc['refit']['ignored_samples']} samples ignored before the refit; the largest "
            f"move {disp[worst]:.3g} {units.get(worst, '')} ({worst})".rstrip()
        )
    return lines


def _tuning_text(tuning: dict | None, seconds: float) -> list[str]:
    """What the chooser of the allocation saw, and the verdict it predicted."""
    if not tuning:
        return []
    predicted = tuning.get("predicted_standards_I_III")
    lines = [
        "",
        f"Step 7 ({tuning.get('allocation', 'normal')} allocation): {tuning['candidates']} "
        f"candidates ({tuning['candidates_with_ik']} with IK, "
        f"{tuning.get('candidates_judged', 0)} judged whole) in {seconds:.2f} s; "
        f"kept: {tuning['kept']}",
        f"  f2 score (sum of f2 after / before): chosen {tuning['f2_score_chosen']:.4f}, "
        f"given {_score(tuning['f2_score_given'])}",
    ]
    if predicted is not None:
        failures = "; ".join(tuning.get("predicted_failures") or [])
        held = "standards I, III and max_die_move hold"
        if tuning.get("predicted_upper_dies_clear"):
            held += ", and the upper dies clear the robot at every sample"
        lines.append("  predicted: " + (held if predicted else f"fails: {failures}"))
    for row in tuning["districts"]:
        lines.append(
            f"  district {row['district']}: {row['chosen_text']}  (given: {row['given_text']})"
        )
    return lines


def _score(v) -> str:
    return "-" if v is None else f"{v:.4f}"


def _die_move_text(move: dict | None) -> list[str]:
    """The largest die-area move per unit, its channel or joint, and max_die_move."""
    if not move:
        return []
    parts = []
    for unit, limit in move["limit"].items():
        rows = [
            (v["value"], name)
            for group in ("channels", "joints")
            for name, v in move[group].items()
            if v["unit"] == unit
        ]
        if rows:
            value, name = max(rows)
            parts.append(f"{value:.3g} {unit} ({name}; max {limit:g} {unit})")
    verdict = "within max_die_move" if move["within"] else "BEYOND max_die_move"
    return ["", f"Die-area move     largest {', '.join(parts) or 'none'}: {verdict}"]


def _path_speed_text(speed: dict | None) -> list[str]:
    """The slowest path speed, where, and ``min_speed``."""
    if not speed:
        return []
    line = f"Path speed        slowest {speed['slowest']:.3g} of the original's at t = "
    line += f"{speed['time']:.4f} s"
    if speed["min_speed"] is not None:
        verdict = "within" if speed["within"] else "BELOW"
        line += f": {verdict} min_speed {speed['min_speed']:g}"
    return [line]


def _table(title: str, group: dict, units: dict, width: int = 10) -> list[str]:
    """Table II rows; the name column ``width`` wide, or as wide as the longest name here."""
    width = max([width, len(title), *map(len, group)])
    out = [
        f"  {title:<{width}} {'f1 before':>11} {'f1 after':>11} {'f2 before':>11} "
        f"{'f2 after':>11} {'|v| peak':>10} {'v_max':>10} {'|a| peak':>10} {'a_max':>10} "
        f"{'|j| peak':>10} {'j_max':>10}  unit (v; a; j)"
    ]
    for name, m in group.items():
        u = units.get(name, "")
        out.append(
            f"  {name:<{width}} {m['f1_before']:>11.4g} {m['f1_after']:>11.4g} "
            f"{m['f2_before']:>11.4g} {m['f2_after']:>11.4g} {_num(m.get('v_peak_after')):>10} "
            f"{_num(m.get('v_max')):>10} {m['a_peak_after']:>10.4g} {_num(m['a_max']):>10} "
            f"{m['j_peak_after']:>10.4g} {_num(m['j_max']):>10}  {u}/s; {u}/s^2; {u}/s^3"
        )
    return out


def _num(v) -> str:
    return "-" if v is None else f"{v:.4g}"


def _standard_line(name: str, s: dict) -> str:
    if name == "I":
        worst = s.get("worst")
        ch = s["channels"].get(worst, {}) if worst else {}
        return (
            f"no sharp point: worst {worst} sharpness {ch.get('sharpness_after', 0):.2f} "
            f"(allowed {ch.get('sharpness_allowed', 0):.2f})"
            + (f"; failing {', '.join(s['failing'])}" if s["failing"] else "")
        )
    if name == "II":
        if s.get("min_clearance") is None:
            return "no collision bodies to check"
        return (
            f"min clearance {s['min_clearance']:.4f} m ({s['pair'][0]} ~ {s['pair'][1]}) at "
            f"t = {s['time']:.4f} s; margin {s['margin']:.3f} m"
        )
    worst = max(
        s["channels"].items(),
        key=lambda kv: kv[1]["f2_ratio"] if kv[1]["f2_ratio"] is not None else -1.0,
        default=(None, {}),
    )
    return (
        f"f1, f2 within +{s['f_tolerance']:.0%}: worst f2 ratio "
        f"{_num(worst[1].get('f2_ratio'))} "
        f"({worst[0]})" + (f"; failing {', '.join(s['failing'])}" if s["failing"] else "")
    )


def press_phase_lines(phases: list[dict]) -> list[str]:
    """The press-phase section: each die area's retimed entry and exit in line time, the crank
    angle (or table height) of its station's press then, and the press's open window."""
    if not phases:
        return []
    out = [
        "",
        "Press phases at the die areas (line time t: 0 at sample 0 of the retimed cycle;",
        "  crank angle theta(t) = phase_deg + 360 deg t / P_S [deg]; z_ud: the underside [m])",
        f"  {'die area':<14} {'station':<12} {'by':<10}"
        + "".join(
            f" {label:>11} {'theta':>7} {'z_ud':>7}" for label in ("enter t [s]", "exit t [s]")
        ),
    ]
    for ph in phases:
        window = f"[{ph['enter']}, {ph['exit']}]"
        row = f"  {window:<14} {ph['station'] or '-':<12} {ph['matched_by']:<10}"
        for when in ("enter", "exit"):
            state = ph[f"at_{when}"] or {}
            row += f" {ph[f'{when}_time']:>11.4f} {_angle(state.get('angle_deg')):>7} "
            row += f"{_num(state.get('underside')):>7}"
        out.append(row)
    for ph in phases:
        out += _open_lines(ph)
    return out


def _open_lines(ph: dict) -> list[str]:
    w = ph.get("open")
    if not w:
        return []
    out = [
        f"  {ph['station']}: the robot under its upper die {w['robot_start']:.4f} .. "
        f"{w['robot_end']:.4f} s, highest point {w['robot_top']:.3f} m",
    ]
    if w["start"] is None:  # the underside never rises that high
        out.append(
            f"    never open: z_ud never rises above {w['height']:.3f} m (that + margin "
            f"{w['margin']:.3f} m); no phase_deg keeps the visit clear"
        )
        return out
    out.append(
        f"    open (z_ud above {w['height']:.3f} m: that + margin {w['margin']:.3f} m) "
        f"{w['start']:.4f} .. {w['end']:.4f} s"
    )
    r = w.get("phase_range_deg")
    if r is not None and None not in r and r[1] - r[0] >= WHOLE_TURN_DEG:
        out.append(
            f"    every phase_deg keeps that visit inside it (set {_angle(ph['phase_deg'])})"
        )
    elif r is not None and None not in r and r[0] <= r[1]:
        out.append(
            f"    phase_deg {range_text(r[0], r[1], 1)} keeps that visit inside it (set "
            f"{angle_text(ph['phase_deg'], 1)}; centred {angle_text(w['centred_phase_deg'], 1)})"
        )
    elif r is not None and None not in r:
        out += [
            "    it opens more briefly than the robot stays under it: no phase_deg keeps the",
            "    whole visit inside it at the robot's highest point (standard II: each body)",
        ]
    return out


def phase_choice_lines(choices: list[dict]) -> list[str]:
    """The ``"auto"`` presses' chosen phases: each with the phases that keep every pair clear
    of its upper die, and its worst pair there."""
    if not choices:
        return []
    out = ["", 'Press phases chosen ("auto"; crank angle at line time 0)']
    for c in choices:
        figure = c["clearance_minus_margin"]
        rng = c.get("range_deg")
        held = (
            f"every pair clear for {range_text(*rng)}"
            if rng
            else "no phase keeps the robot clear of its upper die"
        )
        out.append(f"  {c['station']:<12} {angle_text(c['phase_deg']):>6} deg: {held}")
        out.append(
            f"  {'':<12} worst {' ~ '.join(c['pair'])}: clearance minus margin {figure:.4f} m"
        )
    return out


def _angle(v) -> str:
    return "-" if v is None else angle_text(v, 1)
