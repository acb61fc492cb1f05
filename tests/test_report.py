"""The report's text and its press-phase section: die-area line times, crank angles and open
windows computed by hand, the station of each die area, and Table II's layout."""

from dataclasses import replace

import numpy as np
import pytest
from helpers import ROOT, WINDOWS_PAPER, smooth_cycle
from scipy.stats import norm

from kinetime.cell.reader import read_cell
from kinetime.method.trajectory import Trajectory, read_trajectory
from kinetime.report import report_dict, report_text
from kinetime.robot.model import Robot
from kinetime.run.pipeline import retime

EXAMPLE = ROOT / "examples" / "feeder5"
FEEDER5 = ROOT / "robots" / "feeder5.urdf"


@pytest.fixture(scope="module")
def cell():
    return read_cell(EXAMPLE / "cell.toml")


@pytest.fixture(scope="module")
def result(cell):
    return retime(read_trajectory(EXAMPLE / "traj.csv"), cell, robot=Robot(FEEDER5), tune=False)


def phases_of(result):
    """The press phases as the report's JSON gives them."""
    return [p.as_dict() for p in result.press_phases]


def slide(theta_deg, stroke=1.7, rod_ratio=0.2):
    """DOMAIN's slider-crank, written out: s = r (1 - cos) + l - sqrt(l^2 - r^2 sin^2)."""
    r = stroke / 2
    rod = r / rod_ratio
    th = np.radians(theta_deg)
    return r * (1 - np.cos(th)) + rod - np.sqrt(rod**2 - (r * np.sin(th)) ** 2)


def test_die_area_line_times_and_crank_angles_by_hand(result):
    t_m, p_s = 3.75 / 4097, 5.6881
    p_d = p_s - 2561 * t_m  # Eq. (3)
    dp = [p_d * k / 1536 - k * t_m for k in (460, 1076)]  # Eq. (8)
    # samples 0..531 end the return district (3552..531+n, sigma 1, t_i = t_j = 8): its last
    # 531 of 1076 slices of [-8, 8] carry their share of the normal curve's area (Eq. 5-7)
    x = -8 + 545 * 16 / 1076
    share = (norm.cdf(8) - norm.cdf(x)) / (norm.cdf(8) - norm.cdf(-8))
    enter1 = 531 * t_m + dp[1] * share
    exit1 = enter1 + 1315 * t_m  # die-area intervals keep t_M
    enter2 = exit1 + 460 * t_m + dp[0]  # the whole transfer district in between
    exit2 = enter2 + 1246 * t_m
    phases = phases_of(result)
    got = [(ph["enter_time"], ph["exit_time"]) for ph in phases]
    assert np.ravel(got) == pytest.approx([enter1, exit1, enter2, exit2], abs=1e-9)
    assert [ph["station"] for ph in phases] == ["press-1", "press-2"]
    assert [ph["matched_by"] for ph in phases] == ["tool x", "tool x"]  # windows were given
    for ph, phase, times in zip(phases, (249.0, 135.0), got, strict=True):
        for when, t in zip(("enter", "exit"), times, strict=True):
            theta = (phase + 360 * t / p_s) % 360
            assert ph[f"at_{when}"]["angle_deg"] == pytest.approx(theta, abs=1e-9)
            assert ph[f"at_{when}"]["underside"] == pytest.approx(3.2 - slide(theta), abs=1e-9)
    # the figures quoted in the README
    assert phases[0]["at_enter"]["angle_deg"] == pytest.approx(319.16, abs=0.01)
    assert phases[1]["at_exit"]["angle_deg"] == pytest.approx(56.90, abs=0.01)


def test_the_open_window_and_the_phase_range_fit_the_crank(result):
    p_s = 5.6881
    for ph in phases_of(result):
        w = ph["open"]
        under = result.collision.interference[f"{ph['station']}.upper_die"]
        assert w["robot_top"] == pytest.approx(np.nanmax(under["robot_top"]), abs=1e-12)
        assert w["height"] == pytest.approx(w["robot_top"] + 0.05, abs=1e-12)
        a = (ph["phase_deg"] + 360 * w["start"] / p_s) % 360
        b = (ph["phase_deg"] + 360 * w["end"] / p_s) % 360
        assert 3.2 - slide(a) == pytest.approx(w["height"], abs=1e-9)  # opens at that height
        assert 3.2 - slide(b) == pytest.approx(w["height"], abs=1e-9)
        assert a == pytest.approx(360 - b, abs=1e-6)  # a crank opens symmetrically about TDC
        low, high = w["phase_range_deg"]
        # at either end of the range the robot's visit touches the window's edge
        assert (low + 360 * w["robot_start"] / p_s) % 360 == pytest.approx(a, abs=1e-6)
        assert (high + 360 * w["robot_end"] / p_s) % 360 == pytest.approx(b, abs=1e-6)
        assert low < ph["phase_deg"] < high  # the shipped phases keep the robot inside
        assert w["centred_phase_deg"] == pytest.approx(0.5 * (low + high) % 360, abs=1e-9)


def test_windows_found_from_die_area_x_take_their_stations(cell):
    found = replace(cell, die_areas=())
    res = retime(read_trajectory(EXAMPLE / "traj.csv"), found, robot=Robot(FEEDER5), tune=False)
    phases = phases_of(res)
    assert [(ph["enter"], ph["exit"]) for ph in phases] == [(531, 1846), (2306, 3552)]
    assert [(ph["station"], ph["matched_by"]) for ph in phases] == [
        ("press-1", "die_area_x"),
        ("press-2", "die_area_x"),
    ]


def test_without_the_tools_x_the_stations_go_in_order(cell):
    res = retime(smooth_cycle(channels=2), cell, die_areas=WINDOWS_PAPER, tune=False)
    phases = phases_of(res)
    assert [(ph["station"], ph["matched_by"]) for ph in phases] == [
        ("press-1", "order"),
        ("press-2", "order"),
    ]
    assert all(ph["open"] is None for ph in phases)  # no robot: no visit under a die
    t = phases[1]["exit_time"]
    assert phases[1]["at_exit"]["angle_deg"] == pytest.approx((135 + 360 * t / 5.6881) % 360)


def test_the_report_text_gives_the_phases_and_names_p_d(result):
    text = report_text(report_dict(result))
    ph = phases_of(result)[0]
    assert "P_d = P_S - n_in t_M = 3.3440 s (Eq. 3): the time left for the districts" in text
    row = next(line for line in text.splitlines() if line.startswith("  [531, 1846]"))
    assert row.split() == [
        "[531,",
        "1846]",
        "press-1",
        "tool",
        "x",
        f"{ph['enter_time']:.4f}",
        f"{ph['at_enter']['angle_deg']:.1f}",
        f"{ph['at_enter']['underside']:.4g}",
        f"{ph['exit_time']:.4f}",
        f"{ph['at_exit']['angle_deg']:.1f}",
        f"{ph['at_exit']['underside']:.4g}",
    ]
    lo, hi = ph["open"]["phase_range_deg"]
    assert 0 <= lo <= hi < 360  # so printed as they are, one decimal
    assert f"phase_deg {lo:.1f} .. {hi:.1f} deg keeps that visit inside it" in text


def test_report_txt_gives_the_chosen_phases_in_0_to_360():
    from kinetime.report.text import phase_choice_lines

    chosen = {"station": "press-1", "phase_deg": 359.99999998, "range_deg": [-1.2, 3.4]}
    chosen |= {"pair": ["tool", "press-1.upper_die"], "clearance_minus_margin": 0.0056}
    shut = chosen | {"station": "press-2", "phase_deg": 180.004, "range_deg": None}
    shut |= {"clearance_minus_margin": -0.0035}
    assert phase_choice_lines([chosen, shut])[2:] == [
        "  press-1        0.00 deg: every pair clear for 358.80 .. 3.40 deg (across 0)",
        "               worst tool ~ press-1.upper_die: clearance minus margin 0.0056 m",
        "  press-2      180.00 deg: no phase keeps the robot clear of its upper die",
        "               worst tool ~ press-1.upper_die: clearance minus margin -0.0035 m",
    ]
    assert phase_choice_lines([]) == []


def test_long_names_keep_table_two_in_columns():
    base = smooth_cycle(channels=3)
    names = ("shoulder_pan_joint_of_the_left_arm", "c1", "elbow")
    traj = Trajectory(base.dt, names, base.values)
    res = retime(traj, line_period=5.6881, die_areas=WINDOWS_PAPER, tune=False)
    lines = report_text(report_dict(res)).splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("  channels "))
    rows = lines[head : head + 4]
    end = rows[0].index("f1 before") + len("f1 before")
    for row, name in zip(rows[1:], names, strict=True):
        assert row.startswith(f"  {name} ")
        assert row[end - 1] != " " and row[end] == " "  # the f1 column ends under its header
        assert row[:end].split()[-1] == f"{res.channels.metrics_before.f1[names.index(name)]:.4g}"


def test_the_readmes_press_phase_table_is_the_examples(result):
    text = (ROOT / "README.md").read_text()
    rows = [line for line in text.splitlines() if line.startswith("| 531..1846 |")]
    rows += [line for line in text.splitlines() if line.startswith("| 2306..3552 |")]
    assert len(rows) == 2
    for row, ph in zip(rows, phases_of(result), strict=True):
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[1] == ph["station"]
        assert cells[2:6] == [
            f"{ph['enter_time']:.4f}",
            f"{ph['at_enter']['angle_deg']:.1f}",
            f"{ph['exit_time']:.4f}",
            f"{ph['at_exit']['angle_deg']:.1f}",
        ]


def test_a_servo_table_and_a_window_across_the_wrap():
    from kinetime.cell.model import Station
    from kinetime.cell.phases import press_phases
    from kinetime.cell.press import TablePress
    from kinetime.method.timing import DieArea, plan_timing

    servo = TablePress(None, (0.0, 1.0, 2.0, 3.0, 4.0), (3.0, 2.6, 1.5, 2.4, 2.9))
    station = Station("servo", None, None, None, servo)
    windows = [DieArea(3552, 531), DieArea(1846, 2306)]  # the first wraps past the cycle's end
    timing = plan_timing(4097, 3.75 / 4097, 5.6881, windows)
    (first, second) = press_phases(timing, (station,), None, False)
    assert (first.station, first.matched_by) == ("servo", "order")
    assert second.station is None and second.at_enter is None  # no second station
    assert first.enter_time == timing.times[3552] and first.exit_time == timing.times[531]
    assert first.at_enter.angle_deg is None  # a table of times has no crank angle
    want = servo.underside(np.array([first.exit_time]), 5.6881)[0]
    assert first.at_exit.underside == pytest.approx(want, abs=1e-12)
    assert first.at_enter.underside == pytest.approx(
        servo.underside(np.array([timing.times[3552]]), 5.6881)[0], abs=1e-12
    )


def test_a_press_that_never_opens_high_enough_is_said_not_crashed_on(cell):
    # the robot's highest point under press-1 raised above the press's top (3.2 m)
    cell = replace(
        cell, stations=tuple(replace(s, press=replace(s.press, top=2.0)) for s in cell.stations)
    )
    res = retime(
        read_trajectory(ROOT / "examples" / "feeder5" / "traj.csv"),
        cell,
        robot=Robot(ROOT / "robots" / "feeder5.urdf"),
        tune=False,
    )
    text = report_text(report_dict(res))  # a TypeError on a None start once
    assert "never open: z_ud never rises above" in text
