"""report.txt's joint torques beside Table II: per joint the peak |tau| before and after with
their times, the RMS and the torque limit (the held joints only where they exceed it: the
others are counted); the energy per cycle; the joints the original already drives past their
limit. One line when the URDF has no inertias."""

from __future__ import annotations


def dynamics_lines(doc: dict) -> list[str]:
    """The torque table and the energy lines of report.json's ``dynamics`` (robot runs)."""
    if "dynamics" not in doc:
        return []
    dyn = doc["dynamics"]
    if dyn is None:
        return ["", "Joint torques: none (the URDF has no <inertial> masses; nothing computed)"]
    held = set(doc.get("robot", {}).get("held", ()))
    over = {n for n, j in dyn["joints"].items() if j["original_exceeds"] or j["retimed_exceeds"]}
    rows = {n: j for n, j in dyn["joints"].items() if n not in held or n in over}
    width = max([6, *map(len, rows)])
    lines = ["", f"Joint torques (RNEA, URDF inertias{_payload_text(dyn['payload'])})"]
    lines.append(
        f"  {'joint':<{width}} {'|tau| before':>12} {'at t [s]':>9} {'|tau| after':>12} "
        f"{'at t [s]':>9} {'RMS before':>11} {'RMS after':>11} {'effort':>9}  unit, from"
    )
    for name, j in rows.items():
        flag = "  ORIGINAL EXCEEDS" if j["original_exceeds"] else ""
        flag += "  RETIMED EXCEEDS" if j["retimed_exceeds"] else ""
        effort = "-" if j["effort"] is None else f"{j['effort']:.5g}"
        lines.append(
            f"  {name:<{width}} {j['tau_peak_before']:>12.5g} {j['tau_peak_time_before']:>9.4f} "
            f"{j['tau_peak_after']:>12.5g} {j['tau_peak_time_after']:>9.4f} "
            f"{j['tau_rms_before']:>11.5g} {j['tau_rms_after']:>11.5g} {effort:>9}  "
            f"{j['unit']}, {j['effort_from']}{flag}"
        )
    lines.append("  (times: the original's over P_M, the retimed cycle's over P_S)")
    quiet = len(dyn["joints"]) - len(rows)
    if quiet:
        lines.append(f"  {quiet} held joints not listed: none past a torque limit")
    lines += energy_lines(dyn)
    for name in dyn["original_exceeds"]:
        j = dyn["joints"][name]
        verdict = "so does the retime" if j["retimed_exceeds"] else "the retime keeps within it"
        lines.append(
            f"  the original already exceeds {name}'s torque limit ({j['tau_peak_before']:.5g} > "
            f"{j['effort']:.5g} {j['unit']}, {j['effort_from']}): {verdict}"
        )
    return lines


def energy_lines(dyn: dict) -> list[str]:
    """The energy per cycle before and after [J], motoring only, and the mean power [W]."""
    e, pos, p = dyn["energy_per_cycle"], dyn["positive_energy_per_cycle"], dyn["mean_power"]
    return [
        f"  Energy per cycle: sum |tau q'| dt {e['before']:.5g} J before, {e['after']:.5g} J "
        f"after (motoring only {pos['before']:.5g} J, {pos['after']:.5g} J); mean power "
        f"{p['before']:.5g} W before, {p['after']:.5g} W after",
    ]


def _payload_text(payload: dict | None) -> str:
    if payload is None:
        return ""
    when = (
        "always"
        if payload["carried"] is None
        else "in samples " + ", ".join(f"[{a}, {b}]" for a, b in payload["carried"])
    )
    return f"; payload {payload['mass']:g} kg carried {when}"
