"""The sweep's distance queries (:class:`~kinetime.cell.distance.Distance`, coal) against
hand-computed gaps, in the placements where python-fcl's libccd GJK comes out too long
(flexible-collision-library/fcl#508): boxes, and a box mesh's hull against a box, with parallel
faces, as a press cell's dies and boxes stand."""

import numpy as np
import pytest
from trimesh.creation import box as box_mesh

from kinetime.cell.distance import Distance
from kinetime.cell.geometry import make_body


def _at(x, y=0.0, z=0.0) -> np.ndarray:
    tf = np.eye(4)
    tf[:3, 3] = (x, y, z)
    return tf


def _aligned_gap(a, b, offset) -> float:
    """The distance of two axis-aligned boxes of edges a, b whose centres are ``offset`` apart."""
    return float(np.linalg.norm(np.maximum(np.abs(offset) - (np.add(a, b)) / 2, 0.0)))


def test_unit_boxes_four_metres_apart_are_three_metres_apart():
    exact = Distance()
    cube = make_body("cube", "cube", "box", (1.0, 1.0, 1.0), np.eye(4))
    mesh = make_body("mesh", "mesh", "mesh", None, np.eye(4), box_mesh((1.0, 1.0, 1.0)))
    assert mesh.convex and mesh.hull is not None
    # python-fcl 0.7: 3.3166 for the hull against the box here
    assert exact(0, mesh, np.eye(4), 1, cube, _at(4.0), hull=True) == pytest.approx(3.0, abs=1e-9)
    assert exact(0, cube, np.eye(4), 1, cube, _at(4.0)) == pytest.approx(3.0, abs=1e-9)
    assert exact(0, mesh, np.eye(4), 1, cube, _at(4.0)) == pytest.approx(3.0, abs=1e-9)


def test_aligned_boxes_on_a_grid_match_the_hand_gap():
    """Box pairs on a 0.1 m grid of edges and offsets (python-fcl overstates about 3% of these
    by up to 0.35 m box-box and 0.69 m hull-box); every query within 1e-9 m of the gap, and a
    penetration is negative."""
    rng = np.random.default_rng(3)
    exact = Distance()
    for _ in range(300):
        a, b = np.round(rng.uniform(0.1, 1.0, (2, 3)), 1)
        offset = np.round(rng.uniform(-2.0, 2.0, 3), 1)
        gap = _aligned_gap(a, b, offset)
        ba = make_body("a", "a", "box", tuple(a), np.eye(4))
        mesh = make_body("m", "m", "mesh", None, np.eye(4), box_mesh(tuple(a)))
        bb = make_body("b", "b", "box", tuple(b), np.eye(4))
        for body, hull in ((ba, False), (mesh, True), (mesh, False)):
            d = exact(0, body, np.eye(4), 1, bb, _at(*offset), hull=hull)
            if gap > 1e-9:
                assert d == pytest.approx(gap, abs=1e-9)
            elif np.all(np.abs(offset) < (a + b) / 2 - 1e-6):  # overlapping by a volume
                assert d < 0.0


def test_a_penetration_is_the_depth():
    exact = Distance()
    cube = make_body("cube", "cube", "box", (1.0, 1.0, 1.0), np.eye(4))
    mesh = make_body("mesh", "mesh", "mesh", None, np.eye(4), box_mesh((1.0, 1.0, 1.0)))
    for body, hull in ((cube, False), (mesh, True), (mesh, False)):
        assert exact(0, body, np.eye(4), 1, cube, _at(0.8), hull=hull) == pytest.approx(
            -0.2, abs=1e-9
        )
