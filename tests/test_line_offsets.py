"""The offset search's branch and bound: its bounds hold, it finds what an exhaustive search of
its grid finds, and it agrees with the coarse-scan-and-Brent search it replaced."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from kinetime.cell.grid_search import GridSearch

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "line" / "line.toml"


def _tent_search(values: np.ndarray, step: float, fixed=None, lazy=False) -> GridSearch:
    """A search of ``values`` whose bound is the true Lipschitz tent of each evaluation; with
    ``lazy``, an evaluation that may stop below ``enough`` returns the point halfway between
    its value and ``enough`` (an upper bound, as a sweep that stops early gives)."""
    n = len(values)

    def evaluate(k, enough):
        gap = np.abs(np.arange(n) - k)
        value = values[k]
        if lazy and value < enough:
            value = 0.5 * (value + enough)
        return value, value + step * np.minimum(gap, n - gap)

    return GridSearch(evaluate, np.full(n, np.nan) if fixed is None else fixed)


def test_the_grid_search_finds_the_exhaustive_maximum_evaluating_few():
    n = 3600
    angle = np.arange(n) * 2 * np.pi / n
    values = 0.3 * np.sin(angle) + 0.1 * np.sin(5 * angle + 1.0) - 0.2  # humps, one best
    step = float(np.abs(np.diff(np.append(values, values[0]))).max())
    search = _tent_search(values, step)
    best = search.maximise(1e-9)
    assert best == int(np.argmax(values))
    assert len(search.evaluated) < n / 10


def test_evaluations_that_stop_below_the_best_known_change_nothing():
    """Upper bounds in place of the values the search ruled out: the same maximum, the same
    range ends, and the exact value wherever a range end is decided."""
    n = 3600
    angle = np.arange(n) * 2 * np.pi / n
    values = 0.3 * np.sin(angle) + 0.1 * np.sin(5 * angle + 1.0) - 0.2
    step = float(np.abs(np.diff(np.append(values, values[0]))).max())
    exact, lazy = _tent_search(values, step), _tent_search(values, step, lazy=True)
    best = exact.maximise(1e-9)
    assert lazy.maximise(1e-9) == best == int(np.argmax(values))
    assert lazy.bounded.any()  # some evaluations stopped early
    assert lazy.at(best) == values[best]
    for direction in (-1, +1):
        assert lazy.edge(best, direction, 40) == exact.edge(best, direction, 40)


def test_the_range_ends_are_found_to_one_index():
    """Around one hump, the run of values >= 0 as a walk over every index finds it (the ends
    are narrowed between probes: a second run beyond a dip would be taken for this one's
    continuation)."""
    n = 3600
    values = 0.3 * np.sin(np.arange(n) * 2 * np.pi / n) - 0.2
    step = float(np.abs(np.diff(np.append(values, values[0]))).max())
    search = _tent_search(values, step)
    best = search.maximise(1e-9)
    lo = hi = best
    while values[(lo - 1) % n] >= 0:
        lo -= 1
    while values[(hi + 1) % n] >= 0:
        hi += 1
    assert (search.edge(best, -1, 40), search.edge(best, +1, 40)) == (lo, hi)


class _Bisecting(GridSearch):
    """The range ends by plain bisection: every probe at the middle of the bracket."""

    def _between(self, good: int, bad: int) -> int:
        return (good + bad) // 2


def test_range_ends_narrowed_where_the_figures_cross_0_are_a_bisections_in_fewer_probes():
    """Where the value crosses 0 once between the bracket's ends, the probes placed where the
    line through the two sides' figures crosses 0 end where a bisection ends, and where the
    value is nearly linear there (a hump's flank) in fewer probes. Where it is not (a step,
    and a flat stretch below 0 that makes the line's crossing useless), the same ends in at
    most twice a bisection's probes."""
    n = 3600
    angle = np.arange(n) * 2 * np.pi / n
    step_values = np.where(np.abs(angle - np.pi) < 1.0, 0.5, -0.3)  # a plateau between cliffs
    flat = np.maximum(0.3 * np.sin(angle) - 0.2, -1e-4)  # just below 0 away from the hump
    for values, fewer in ((0.3 * np.sin(angle) - 0.2, True), (step_values, False), (flat, False)):
        step = float(np.abs(np.diff(np.append(values, values[0]))).max())
        found, bisected = _tent_search(values, step), _Bisecting(**_fields(values, step))
        best = found.maximise(1e-9)
        assert bisected.maximise(1e-9) == best
        before, before_b = len(found.evaluated), len(bisected.evaluated)
        ends = [found.edge(best, d, 40) for d in (-1, +1)]
        assert ends == [bisected.edge(best, d, 40) for d in (-1, +1)]
        probes, probes_b = len(found.evaluated) - before, len(bisected.evaluated) - before_b
        assert probes < probes_b if fewer else probes <= 2 * probes_b


def _fields(values: np.ndarray, step: float) -> dict:
    search = _tent_search(values, step)
    return {"evaluate": search.evaluate, "fixed": search.fixed}


def test_a_certificate_of_clear_values_changes_no_range_end_and_saves_evaluations():
    """Indices shown >= 0 without an evaluation (here: where the value is at least 0.02) give
    the same range ends as the evaluations alone, from fewer evaluations."""
    n = 3600
    values = 0.3 * np.sin(np.arange(n) * 2 * np.pi / n) - 0.2
    step = float(np.abs(np.diff(np.append(values, values[0]))).max())
    plain, certified = _tent_search(values, step), _tent_search(values, step)
    certified.certify = lambda k: bool(values[k] >= 0.02)
    best = plain.maximise(1e-9)
    assert certified.maximise(1e-9) == best
    ends = [certified.edge(best, d, 40) for d in (-1, +1)]
    assert ends == [plain.edge(best, d, 40) for d in (-1, +1)]
    assert len(certified.evaluated) < len(plain.evaluated)


def test_fixed_values_are_never_evaluated_and_a_floor_stops_the_search():
    n = 720
    values = -0.5 + 0.4 * np.cos(np.arange(n) * 2 * np.pi / n)  # below 0 everywhere
    fixed = np.full(n, np.nan)
    fixed[300:420] = -2.0  # known: a forbidden stretch
    step = 0.4 * 2 * np.pi / n
    search = _tent_search(values, step, fixed)
    assert search.maximise(1e-9, floor=-0.05) is None  # nothing reaches -0.05
    assert not set(search.evaluated) & set(range(300, 420))
    assert len(search.evaluated) < 20
    full = _tent_search(values, step, fixed)
    assert full.maximise(1e-9) == 0


def test_every_evaluations_bounds_hold_at_every_other_offset(auto_line):
    """Upper bounds from each evaluation (press term and binding pair moved along the other
    robot's trajectory) never fall below the exact objective anywhere evaluated."""
    from kinetime.line.offsets import OffsetObjective

    line, results = auto_line
    objective = OffsetObjective(line, "tender", 9.0, results)
    n = 7200
    apart = np.nonzero(objective.separations(np.arange(n) * 360.0 / n) >= 0)[0]
    ks = apart[:: len(apart) // 24]
    found = [objective.evaluate(int(k), n) for k in ks]
    values = np.array([v for v, _ in found])
    for _, ceiling in found:
        assert (ceiling[ks] >= values - 1e-9).all()
    assert values.max() - values.min() > 0.3  # the bounds were put to the test


def test_the_press_ceiling_bounds_the_press_term_at_every_offset(auto_line):
    """The press term of every offset at once (the robot's surrogate over its own phases, its
    best phase against the others') is at or above the term each evaluation computes, and
    within twice what the press moves in half a ceiling step of it (the term at the nearest
    ceiling offset, raised by that move)."""
    from kinetime.line.offsets import CEILING_STEP_DEG, OffsetObjective

    line, results = auto_line
    objective = OffsetObjective(line, "tender", 9.0, results)
    n = 7200
    ceiling = objective.press_ceiling(n)
    ks = np.arange(0, n, 37)
    exact = np.array([objective._press_slack(360.0 * k / n) for k in ks])
    assert (ceiling[ks] >= exact).all()
    ratio = round(CEILING_STEP_DEG * n / 360.0)
    assert (ceiling[ks] - exact).max() <= 2 * objective.press_step(n) * (ratio // 2) + 1e-8
    assert exact.max() - exact.min() > 0.1  # the term varies: the bound was put to the test


def test_the_press_term_with_the_others_part_made_once_is_the_whole_surrogates(auto_line):
    """The press term of an evaluation (the other robots' part of each press's surrogate made
    once, the robot's own at each offset) equals the surrogate of every robot at once at the
    best phase, at offsets all round the period; so does the term made at the phases whose
    bound from the ceiling's grid may beat the best (the bound never below the surrogate)."""
    from kinetime.line.offsets import PHASE_STEP_DEG, OffsetObjective

    line, results = auto_line
    objective = OffsetObjective(line, "tender", 9.0, results)
    pruned = OffsetObjective(line, "tender", 9.0, results)
    pruned.press_ceiling(7200)  # the robot's part then made only at the phases that may win
    phases = np.arange(0.0, 360.0, PHASE_STEP_DEG)
    terms = []
    for angle in np.arange(0.0, 360.0, 7.3):
        whole = np.inf
        for press, servers in objective.presses:
            offsets = [
                angle if s == "tender" else 360.0 * line.robot(s).offset / 9.0 for s in servers
            ]
            whole = min(whole, float(press.surrogate(phases, offsets).max()))
        assert objective._press_slack(angle) == pytest.approx(whole, abs=1e-12)
        assert pruned._press_slack(angle) == objective._press_slack(angle)
        for k, (press, servers) in enumerate(pruned.presses):
            own = press.visitor_surrogate(servers.index("tender"), phases + angle)
            assert (pruned._own_bound(k, phases + angle) >= own).all()  # never below
        terms.append(whole)
    assert max(terms) - min(terms) > 0.1  # the term varies: the cross-check was put to the test


def test_an_evaluation_stops_at_the_press_term_below_what_is_of_use(auto_line):
    """Where the robot pairs on every 8th sample stay above ``enough`` and the press term falls
    below it, the evaluation's figure is the press term (exact, below ``enough``) and the
    pairs are not swept on every sample."""
    from kinetime.line.offsets import OffsetObjective

    line, results = auto_line
    stopped = 0
    for angle in np.arange(0.0, 360.0, 15.0):
        objective = OffsetObjective(line, "tender", 9.0, results)
        if objective.separations(np.array([angle]))[0] < 0:
            continue
        press = objective._press_slack(angle)
        pairs = objective.others[0](angle, 8)[0]
        if not press < pairs - 0.01:
            continue
        enough = 0.5 * (press + pairs)
        value, term, _ = objective._clearances(angle, enough)
        assert value == term == pytest.approx(press, abs=1e-12)
        assert (round(angle, 9), 1) not in objective.others[0]._cache
        exact = OffsetObjective(line, "tender", 9.0, results)._clearances(angle)
        assert exact[0] == pytest.approx(press, abs=1e-12)  # the press term is c there
        stopped += 1
    assert stopped >= 2


def test_a_range_end_probe_takes_the_press_term_first_and_the_pairs_exact_minima(auto_line):
    """``decide``: its sign is c's (measured whole); where the press term is below 0 its
    figure is that term and no robot pair is swept; where c keeps clear its figure is c and
    the pairs' figures are their exact minima, kept for the floors of the next probes."""
    from kinetime.line.offsets import OffsetObjective

    line, results = auto_line
    n = 7200
    probe = OffsetObjective(line, "tender", 9.0, results)
    whole = OffsetObjective(line, "tender", 9.0, results)
    signs = OffsetObjective(line, "tender", 9.0, results)
    seen = {"press": 0, "clear": 0, "sign": 0}
    for k in range(0, n, 150):
        angle = 360.0 * k / n
        if probe.separations(np.array([angle]))[0] < 0:
            continue
        exact, press = whole(angle), probe._press_slack(angle)
        pair = probe.others[0]
        sweeps = pair.evaluations
        figure, ceiling = probe.decide(k, n)
        key = (round(angle, 9), 1)
        assert (figure >= 0) == (exact >= 0) and ceiling[k] >= exact - 1e-12
        # a sign alone (a bracketing probe): the same sign, upper bounds, no floor's source
        sign, bounds = signs.decide(k, n, exact=False)
        assert (sign >= 0) == (exact >= 0) and sign >= exact - 1e-12 and bounds[k] >= exact - 1e-12
        if press >= 0 and sign >= 0:
            assert key in signs.others[0]._bounds  # no floor made from it
            seen["sign"] += 1
        if press < 0:
            assert figure == press and pair.evaluations == sweeps  # no sweep at any stride
            seen["press"] += 1
        elif figure >= 0:
            assert figure == pytest.approx(exact, abs=1e-12)
            assert key in pair._cache and key not in pair._bounds  # a floor's source
            seen["clear"] += 1
    assert min(seen.values()) >= 1, seen


def test_a_pairs_floor_never_exceeds_its_figure_near_the_shifts_measured(auto_line):
    """The lower bound of a robot pair's figure from the figures made (each less the sweeps'
    tolerance and what the other robot can travel between the two shifts) is at or below the
    figure measured afresh at shifts 1 to 40 grid steps from them, and within 5 cm of it
    a step or two away."""
    from kinetime.line.offsets import OffsetObjective

    line, results = auto_line
    measured = OffsetObjective(line, "tender", 9.0, results).others[0]
    fresh = OffsetObjective(line, "tender", 9.0, results).others[0]
    n, checked = 7200, 0
    assert measured.floor(10.0, n) == -np.inf  # nothing measured yet
    for centre in (30.0, 130.0, 145.0, 170.0):
        measured(centre)
        for steps in (1, 2, 5, 13, 40, -3, -20):
            angle = centre + steps * 360.0 / n
            exact = fresh(angle)[0]
            floor = measured.floor(angle, n)
            assert floor <= exact + 1e-12
            if abs(steps) <= 2 and exact < 0.2:
                assert floor > exact - 0.05
                checked += 1
    assert checked >= 2


def test_the_chosen_offset_matches_the_coarse_scan_and_brent_search(auto_line):
    """Against the search this one replaced (a 72-offset coarse scan, Brent's method and
    bisected range ends, on the same objective: run on integrate at 744ba6a, clearance
    0.185014 m at 2.276145 s, range 1.751563 .. 2.292552 s): the same clearance (the best
    offsets are a plateau), the range's ends within a grid step, in a fifth of the trials."""
    from kinetime.line.offset_search import choose_offsets

    line, results = auto_line
    chosen, choices = choose_offsets(line, 9.0, results)
    choice = choices["tender"]
    assert choice.clearance == pytest.approx(0.18501432, abs=1e-6)
    low, high = choice.range
    assert low == pytest.approx(1.751563, abs=choice.resolution)
    assert high == pytest.approx(2.292552, abs=choice.resolution)
    assert low <= choice.time_shift <= high
    assert choice.evaluations <= 105 // 4
    assert chosen.robot("tender").offset == choice.time_shift


def test_an_auto_offset_on_the_motions_of_another_round_starts_there(auto_line):
    """A hint (the first round's offset) is evaluated first and the result is the same."""
    from kinetime.line.offset_search import choose_offsets

    line, results = auto_line
    _, first = choose_offsets(line, 9.0, results)
    _, again = choose_offsets(line, 9.0, results, hints={"tender": first["tender"].time_shift})
    assert again["tender"].clearance == pytest.approx(first["tender"].clearance, abs=1e-9)
    assert again["tender"].evaluations <= first["tender"].evaluations


def test_a_robot_that_must_clear_but_cannot_ends_the_search(auto_line):
    """With a safety margin no offset meets, the search for a robot that must pass stops (no
    line), in fewer trials than the full search, which finds it below 0 too."""
    from dataclasses import replace

    from kinetime.cell.collision import SEARCH_TOLERANCE
    from kinetime.line.offset_search import choose_offsets

    line, results = auto_line
    tight = replace(line, safety_margin=0.6)
    said = []
    none, _ = choose_offsets(tight, 9.0, results, said.append, must_clear=("tender",))
    assert none is None
    _, full = choose_offsets(tight, 9.0, results)
    assert full["tender"].clearance < -SEARCH_TOLERANCE
    assert full["tender"].range is None
    assert any("no offset keeps tender clear" in line for line in said) is False
    # the least bad offset (chosen on every 8th sample): its c measured on every sample
    from kinetime.line.offsets import OffsetObjective

    objective = OffsetObjective(tight, "tender", 9.0, results)
    angle = full["tender"].time_shift / 9.0 * 360.0
    assert full["tender"].clearance == pytest.approx(objective(angle), abs=1e-12)
    coarse = [objective(a) for a in np.arange(0.0, 360.0, 10.0)]
    assert full["tender"].clearance >= max(coarse) - 0.02  # near the best of a plain scan


def test_range_ends_decided_by_sign_alone_are_the_exact_ones():
    """A search told the sign of a value more cheaply (``decide``: here a figure above the
    value where it is >= 0, as a sweep that stops once a pair is shown clear gives) finds the
    same range ends, and evaluates no index while finding them."""
    n = 3600
    values = 0.3 * np.sin(np.arange(n) * 2 * np.pi / n) - 0.2
    step = float(np.abs(np.diff(np.append(values, values[0]))).max())
    plain, signed = _tent_search(values, step), _tent_search(values, step)

    asked = []

    def decide(k, exact):
        asked.append((k, exact))
        value = values[k] + 0.05 if values[k] >= 0 else values[k]
        gap = np.abs(np.arange(n) - k)
        return value, value + step * np.minimum(gap, n - gap)

    signed.decide = decide
    best = plain.maximise(1e-9)
    assert signed.maximise(1e-9) == best
    before = len(signed.evaluated)
    ends = [signed.edge(best, d, 40) for d in (-1, +1)]
    assert ends == [plain.edge(best, d, 40) for d in (-1, +1)]
    assert len(signed.evaluated) == before
    # the bracketing probes (40, 120, 280, ... indices out) ask for a sign alone, the rest not
    far = {(best + d * 40 * (2**i - 1)) % n for d in (-1, 1) for i in range(1, 12)}
    assert {k % n for k, exact in asked if not exact} <= far
    assert any(not exact for _, exact in asked) and any(exact for _, exact in asked)


def test_a_range_never_spans_a_whole_turn():
    """Every offset clear: the range is one index short of a whole turn (each end was
    bracketed up to a turn on its own: two turns' worth); below 0 on one stretch: the low end
    beside it, the high end bracketed up to a turn on from the low end, where it finds the
    stretch's other side."""
    n = 720
    clear = 0.1 + 0.05 * np.cos(np.arange(n) * 2 * np.pi / n)
    step = 0.05 * 2 * np.pi / n
    search = _tent_search(clear, step)
    best = search.maximise(1e-9)
    low = search.edge(best, -1, 40)
    high = search.edge(best, +1, 40, low + n)
    assert best == 0 and (low, high) == (-(n - 1), 0)
    dip = clear.copy()
    dip[650:700] = -0.01  # 20-70 indices below the best: the first bracket's probe at -40
    search = _tent_search(dip, 1.0)
    best = search.maximise(1e-9)
    low = search.edge(best, -1, 40)
    assert best == 0 and low == -20
    assert search.edge(best, +1, 40, low + n) == 649  # the dip's other side
