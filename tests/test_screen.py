"""The sweep's screening and refinement pieces against plain references: the batched golden
section against a scalar one, partial box bounds against full ones, the motion's upper bound
against the motion, a body frame component-major against the matrix product."""

import numpy as np
from helpers import ROOT

from kinetime.cell.geometry import make_body, robot_bodies
from kinetime.cell.refine import G, golden_minima
from kinetime.cell.scene import Scene, Track
from kinetime.cell.screen import Screen, components, frames_of


def _rotation(rng, n):
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=1,
    )


def _golden_minimum(f, lo, hi, steps):
    """The textbook scalar golden-section search: the smallest value seen and where."""
    x1, x2 = hi - G * (hi - lo), lo + G * (hi - lo)
    f1, f2 = f(x1), f(x2)
    for _ in range(steps):
        if f1 < f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - G * (hi - lo)
            f1 = f(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + G * (hi - lo)
            f2 = f(x2)
    return (x1, f1) if f1 < f2 else (x2, f2)


def _moving_scene(n=2000, seed=3):
    """The feeder's bodies swinging about, against a moving box and a still one."""
    rng = np.random.default_rng(seed)
    bodies = robot_bodies(ROOT / "robots" / "feeder5.urdf")
    t = np.linspace(0, 2 * np.pi, n)
    tracks = [Track(b, "robot") for b in bodies]
    tracks.append(
        Track(make_body("box", None, "box", (0.5, 0.3, 0.2), np.eye(4)), "s", "upper_die")
    )
    tracks.append(
        Track(make_body("die", None, "box", (2.0, 1.0, 0.5), np.eye(4)), "s", "lower_die")
    )
    place = np.zeros((len(tracks), n, 4, 4))
    place[:, :, 3, 3] = 1.0
    for i in range(len(bodies)):
        turn = _rotation(rng, 1)[0]
        angle = 0.7 * np.sin(t + i)
        c, s = np.cos(angle), np.sin(angle)
        spin = np.zeros((n, 3, 3))
        spin[:, 0, 0], spin[:, 0, 1], spin[:, 1, 0], spin[:, 1, 1], spin[:, 2, 2] = c, -s, s, c, 1
        place[i, :, :3, :3] = spin @ turn
        place[i, :, :3, 3] = np.stack([np.cos(t), 0.3 * np.sin(2 * t), 1.0 + 0.2 * t / t[-1]], -1)
        place[i, 500:700] = place[i, 500]  # a dwell
    box, die = len(bodies), len(bodies) + 1
    place[box, :, :3, :3] = _rotation(rng, n)
    place[box, :, :3, 3] = np.stack([1.5 + 0.5 * np.sin(3 * t), np.zeros(n), 1.2 + 0 * t], -1)
    place[die, :, :3, :3] = np.eye(3)
    place[die, :, :3, 3] = (0.0, 1.5, 0.4)
    return Scene(tracks, None), place, box, die


def test_batched_golden_sections_equal_the_scalar_one_bit_for_bit():
    rng = np.random.default_rng(0)
    lo = rng.uniform(-3, 3, 40)
    hi = lo + rng.uniform(1e-4, 2.0, 40)
    centre, width = rng.uniform(-3, 5, 40), rng.uniform(0.1, 3, 40)

    def f_i(i):
        return lambda x: np.cos((x - centre[i]) / width[i]) * width[i] + 0.01 * x * x

    def f(x):  # one point per bracket
        return np.array([f_i(i)(xi) for i, xi in enumerate(x)])

    x, fx = golden_minima(f, lo, hi, 10)
    for i in range(40):
        xs, fs = _golden_minimum(f_i(i), lo[i], hi[i], 10)
        assert x[i] == xs and fx[i] == fs


def test_batched_golden_sections_by_hand():
    """On [0, 1]: no step gives the better inner point (1 - G or G); n steps leave a bracket
    G**n wide around a parabola's minimum."""
    centre = np.array([0.3, 0.7, 0.5])

    def f(x):
        return (x - centre) ** 2

    x, fx = golden_minima(f, np.zeros(3), np.ones(3), 0)
    assert np.array_equal(x, [1 - G, G, G])  # at 0.5 a tie: the upper point
    assert np.array_equal(fx, (x - centre) ** 2)
    for steps in (5, 10, 20):
        x, _ = golden_minima(f, np.zeros(3), np.ones(3), steps)
        assert np.all(np.abs(x - centre) <= G**steps)


def test_partial_box_bounds_equal_the_full_ones_where_they_matter():
    """Rows made only where wanted equal the full bounds wherever either is at most the floor,
    have their least at the same sample, and are never above the full bounds' floor elsewhere."""
    scene, place, box, die = _moving_scene()
    screen = Screen(scene, place)
    robot, partial = scene.robot, 0
    for b in (box, die):
        full, floors_full = screen.against(b, robot)
        assert np.all(np.isinf(floors_full))
        below = np.full(len(robot), 0.4)
        part, floors = screen.against(b, robot, below)
        partial += np.isfinite(floors).all()
        for row in range(len(robot)):
            sure = (full[row] <= floors[row]) | (part[row] <= floors[row])
            assert np.array_equal(part[row, sure], full[row, sure])
            assert np.all(part[row, ~sure] > floors[row]) and np.all(full[row, ~sure] > floors[row])
            assert np.argmin(part[row]) == np.argmin(full[row])
            assert np.all(part[row] <= full[row])  # a lower bound everywhere
    assert partial  # some rows made in part: the checks above are not empty


def test_the_motion_bound_is_above_the_motion_and_still_bodies_do_not_move():
    scene, place, box, die = _moving_scene()
    screen = Screen(scene, place)
    for i in range(len(scene.tracks)):
        step = screen.step(i)
        if i == die:
            assert step == 0.0 and screen.still[i].all()
            continue
        assert screen.step_bound(i) >= step > 0.0
        fresh = Screen(scene, place)
        assert fresh.step_bound(i) >= step
        assert fresh.step_bound(i) < 3 * step + 1e-6  # and not far above it
    dwell = screen.still[0]
    assert dwell[500:699].all() and not dwell[:499].any()


def test_a_body_frame_component_major_is_the_matrix_product():
    rng = np.random.default_rng(1)
    n = 50
    place = np.zeros((n, 4, 4))
    place[:, :3, :3], place[:, :3, 3], place[:, 3, 3] = (
        _rotation(rng, n),
        rng.normal(size=(n, 3)),
        1,
    )
    local = np.eye(4)
    local[:3, :3], local[:3, 3] = _rotation(rng, 1)[0], (0.1, -0.2, 0.3)
    rot, t = frames_of(components(place), local)
    expected = place @ local
    assert np.allclose(rot.transpose(2, 0, 1), expected[:, :3, :3], atol=1e-14)
    assert np.allclose(t.T, expected[:, :3, 3], atol=1e-14)
    still = np.broadcast_to(place[0], (n, 4, 4))  # one placement: one frame
    rot, t = frames_of(components(still), local)
    assert rot.shape == (3, 3) and t.shape == (3, 1)
    assert np.allclose(t[:, 0], expected[0, :3, 3], atol=1e-14)
